//! The cycle loop allocates nothing per cycle, with the log on: a counting global allocator
//! counts the allocations made on the loop's thread during `drive` (not the log writer's,
//! which formats the messages), and finds only the loop's two histograms, allocated once
//! before the first cycle, whatever the run's length: in a 1 s and a 3 s walk that end at
//! the safe pose, and in a walk a stuck sensor stops (its events and the safe stop included).
//! (No test harness, so nothing else runs meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};

use bench_host::{BenchLog, SimulatedTime, drive};
use bench_io::controller::{Controller, ControllerConfig};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, Protocol};
use gait::{Genome, Settings, Simulator};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

// SAFETY: forwards to the system allocator unchanged, only counting calls.
#[allow(unsafe_code, reason = "a global allocator is unsafe by definition")]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed through.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract is passed through.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed through.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The allocations on this thread during one logged `drive` of `seconds` of walk, and the
/// cycles it ran.
fn allocations(seconds: f64, stuck: bool) -> (usize, u64) {
    let settings = Settings::default();
    let cpg = Simulator::new(settings)
        .unwrap()
        .cpg(&Genome::EXAMPLE)
        .unwrap();
    let config = ControllerConfig::new(100.0, 1e-3, seconds)
        .unwrap()
        .with_stuck_after(0.5)
        .unwrap();
    let mut ctrl = Controller::new(Calibration::default(), config, cpg, &settings.leg);
    let mut bench = MockBench::new(
        Calibration::default(),
        MockConfig::for_protocol(Protocol::Firmata, 1),
    )
    .unwrap();
    bench.set_proximity_stuck(stuck);
    let mut log = Some(BenchLog::create(None, None, BTreeMap::new(), 1 << 14, &[]).unwrap());
    let mut time = SimulatedTime::default();
    let interrupts = AtomicU32::new(0);
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTED.with(|c| c.set(true));
    drive(
        &mut bench,
        &mut time,
        &mut ctrl,
        &mut log,
        &interrupts,
        &mut |_| {},
    );
    COUNTED.with(|c| c.set(false));
    let made = ALLOCATIONS.load(Ordering::SeqCst);
    let counts = log.take().unwrap().finish(BTreeMap::new()).unwrap();
    assert_eq!(counts.samples, ctrl.summary().cycles, "every cycle logged");
    (made, ctrl.summary().cycles)
}

/// `LoopStats`' two histograms, allocated when the loop starts.
const HISTOGRAMS: usize = 2;

fn main() {
    for (seconds, stuck) in [(1.0, false), (3.0, false), (3.0, true)] {
        let (made, cycles) = allocations(seconds, stuck);
        println!("{seconds} s, stuck sensor {stuck}: {made} allocations in {cycles} cycles");
        assert!(cycles > 50, "{cycles}");
        assert_eq!(
            made, HISTOGRAMS,
            "{seconds} s, stuck {stuck}: {cycles} cycles"
        );
    }
    println!("1 passed, 0 failed");
}
