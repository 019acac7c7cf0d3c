//! The rollout allocates nothing: a counting global allocator sees zero allocations while a
//! genome is scored and while it is rolled out into a fixed-size sink. (No test harness, so no
//! other thread allocates meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use gait::{Genome, Model, Sample, SampleSink, Settings, Simulator};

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

/// A sink that keeps a summary in fixed-size fields.
#[derive(Default)]
struct Extremes {
    samples: u64,
    lowest_foot: f64,
}

impl SampleSink for Extremes {
    fn push(&mut self, s: &Sample) {
        self.samples += 1;
        self.lowest_foot = self.lowest_foot.min(s.foot.y);
    }
}

fn main() {
    for model in Model::ALL {
        check(model);
    }
    println!("1 passed, 0 failed");
}

fn check(model: Model) {
    let sim = Simulator::new(Settings::for_model(model)).expect("default settings are valid");
    let kernel = gait::Kernel::detect().expect("the test machine has a batched kernel (AVX2)");
    let genomes = [Genome::EXAMPLE; 5];
    let mut batch = [Ok(gait::Costs::default()); 5];
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let costs = sim
        .score(&Genome::EXAMPLE)
        .expect("the example genome is valid");
    let mut sink = Extremes::default();
    let traced = sim.rollout(&Genome::EXAMPLE, &mut sink).expect("valid");
    sim.score_batch(kernel, &genomes, &mut batch);
    let allocations = ALLOCATIONS.load(Ordering::SeqCst) - before;
    assert_eq!(costs, traced);
    assert!(batch.iter().all(|b| *b == Ok(costs)));
    assert_eq!(sink.samples, sim.steps() + 1);
    assert_eq!(allocations, 0, "the rollout allocated {allocations} times");
    println!(
        "no_alloc: {model} model, 2 rollouts and a {kernel} batch of 5, {} steps each, 0 allocations",
        sim.steps()
    );
}
