//! The controller's cycle allocates nothing: a counting global allocator sees zero
//! allocations in `Controller::step` over a whole run against the mock bench, faults and the
//! safe stop included, open loop and with sensory feedback, on one leg and on two. (No test
//! harness, so no other thread allocates meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use bench_io::controller::{Action, Controller, ControllerConfig, Cpgs, Inputs};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, Error as _, JointActuator, LinkHealth, Sensors};
use gait::{Coupling, Mount, Name, Robot};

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
    for (name, genome) in [
        ("two legs", gait::Genome::EXAMPLE),
        ("two legs, feedback", fed),
    ] {
        let cycles = run_two_legs(&genome);
        println!("no_alloc ({name}): {cycles} controller cycles, 0 allocations");
    }
}

/// [`run`] on a two-leg robot (the rear leg half a period behind, coupled) and mock.
fn run_two_legs(genome: &gait::Genome) -> u64 {
    let name = |n: &str| Name::new(n).expect("a name");
    let legs = [
        Mount {
            name: name("front"),
            hip_x: 0.06,
        },
        Mount {
            name: name("rear"),
            hip_x: -0.06,
        },
    ];
    let controller = gait::Controller {
        phase: gait::Phase::Evolved,
        coupling: Coupling::Synaptic,
    };
    let settings = gait::Settings {
        robot: Robot::new(name("two-legs"), &legs, controller).expect("a robot"),
        ..gait::Settings::default()
    };
    let mut genome = *genome;
    genome.legs.phase = 0.5;
    genome.legs.coupling = 0.1;
    let cpgs = gait::Simulator::new(settings)
        .and_then(|s| s.robot_cpgs(&genome))
        .expect("the gait is valid");
    let pattern = Cpgs {
        first: cpgs.first,
        second: cpgs.second,
    };
    let cal = Calibration::default();
    let config = ControllerConfig::new(100.0, settings.dt, 2.0).expect("valid settings");
    let mut ctrl = Controller::new(cal, config, pattern, &settings.leg);
    let mock = MockConfig::hobby(1).two_legs([0.06, -0.06]);
    let mut bench = MockBench::new(cal, mock).expect("valid mock");
    let pose = ctrl.power_up_legs(0, 0, 0).expect("starts");
    bench.write_legs(pose).expect("mock write");
    bench.enable_torque().expect("mock enable");
    let mut in_step = 0;
    let mut cycles = 0u64;
    for cycle in 0..1000u64 {
        bench.advance(Duration::from_millis(10));
        let reading = bench.read_legs().expect("the mock reads");
        let inputs = Inputs {
            t_ns: cycle * 10_000_000,
            skipped: u64::from(cycle == 120) * 3,
            sample: Ok(reading.sample),
            fresh: bench.fresh_readings(),
            garbage: bench.garbage(),
            stop_requests: u32::from(cycle >= 180),
        };
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let step = ctrl.step_legs(&inputs, reading.second.as_ref());
        let refs = step.references();
        in_step += ALLOCATIONS.load(Ordering::SeqCst) - before;
        cycles += 1;
        match refs {
            Some(refs) => bench.write_legs(refs).expect("within the limits"),
            None => break,
        }
    }
    assert!(cycles > 200, "ran {cycles} cycles");
    assert_eq!(
        in_step, 0,
        "Controller::step_legs allocated {in_step} times"
    );
    cycles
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
