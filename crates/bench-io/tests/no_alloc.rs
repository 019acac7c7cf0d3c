//! The controller's cycle allocates nothing: a counting global allocator sees zero
//! allocations in `Controller::step` over a whole run against the mock bench, faults and the
//! safe stop included, open loop and with sensory feedback. (No test harness, so no other thread allocates meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use bench_io::controller::{Action, Controller, ControllerConfig, Inputs};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, Error as _, JointActuator, LinkHealth, Sensors};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged, only counting calls.
#[allow(unsafe_code, reason = "a global allocator is unsafe by definition")]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's contract is passed through.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract is passed through.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's contract is passed through.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let mut fed = gait::Genome::EXAMPLE;
    fed.feedback.joints.hip.gate = 0.5;
    fed.feedback.joints.knee.load = 0.3;
    fed.feedback.joints.knee.stretch = 2.0;
    fed.feedback.reset = Some(0.0);
    for (name, genome) in [("open loop", gait::Genome::EXAMPLE), ("feedback", fed)] {
        let cycles = run(&genome);
        println!("no_alloc ({name}): {cycles} controller cycles, 0 allocations");
    }
}

/// Runs the controller of `genome` against the mock; returns the cycles stepped.
fn run(genome: &gait::Genome) -> u64 {
    let settings = gait::Settings::default();
    let cpg = gait::Simulator::new(settings)
        .and_then(|s| s.cpg(genome))
        .expect("the gait is valid");
    assert_eq!(cpg.has_feedback(), !genome.feedback.is_none());
    let cal = Calibration::default();
    let config = ControllerConfig::new(100.0, settings.dt, 2.0).expect("valid settings");
    let mut ctrl = Controller::new(cal, config, cpg, &settings.leg);
    let mut bench = MockBench::new(cal, MockConfig::hobby(1)).expect("valid mock");
    let pose = ctrl.power_up(0, 0, 0).expect("starts");
    bench.write_angles(pose).expect("mock write");
    bench.enable_torque().expect("mock enable");
    let mut in_step = 0;
    let mut cycles = 0u64;
    for cycle in 0..1000u64 {
        bench.advance(Duration::from_millis(10));
        let inputs = Inputs {
            t_ns: cycle * 10_000_000,
            skipped: u64::from(cycle == 120) * 3,
            sample: bench.read_sample().map_err(|e| e.kind()),
            fresh: bench.fresh_readings(),
            garbage: bench.garbage(),
            // Ctrl-C late in the walk: the safe ramp runs too.
            stop_requests: u32::from(cycle >= 180),
        };
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let step = ctrl.step(&inputs);
        in_step += ALLOCATIONS.load(Ordering::SeqCst) - before;
        cycles += 1;
        match step.action {
            Action::Write(a) => bench.write_angles(a).expect("within the limits"),
            _ => break,
        }
    }
    assert!(cycles > 200, "ran {cycles} cycles");
    assert_eq!(in_step, 0, "Controller::step allocated {in_step} times");
    cycles
}
