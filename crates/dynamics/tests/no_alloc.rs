//! Stepping the dynamic model allocates nothing: a counting global allocator sees zero
//! allocations over a scalar rollout, a batched one and a two-leg one. (No test harness, so no other thread
//! allocates meanwhile.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use dynamics::{Bench, DynamicLeg, DynamicTwoLegs, DynamicsLanes};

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
    let bench = Bench::NOMINAL;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut leg = DynamicLeg::new((), &bench, 1e-3, 2).expect("nominal bench");
    let mut legs = DynamicsLanes::<lanes::Lanes<4>>::new((), &bench, 1e-3, 2).expect("nominal");
    let mut pair = DynamicTwoLegs::new((), &bench, [0.06, -0.06], 1e-3, 2).expect("nominal");
    let mut stance_steps = 0u32;
    for k in 0..2000 {
        let t = f64::from(k) * 1e-3;
        let (hip, knee) = (
            0.4 + 0.3 * (6.0 * t).sin(),
            0.5 + 0.4 * (6.0 * t + 1.0).sin(),
        );
        let s = leg.step(hip, knee);
        stance_steps += u32::from(s.stance);
        legs.step(lanes::Lanes([hip; 4]), lanes::Lanes([knee; 4]));
        let [_, rear] = pair.step([(hip, knee), (knee - 0.1, hip)]);
        stance_steps += u32::from(rear.stance);
    }
    let allocations = ALLOCATIONS.load(Ordering::SeqCst) - before;
    assert!(stance_steps > 0, "the rollout never touched the ground");
    assert_eq!(legs.q()[0].0[3].to_bits(), leg.q()[0].to_bits());
    assert_eq!(allocations, 0, "the dynamics allocated {allocations} times");
    println!(
        "no_alloc: a scalar, a 4-lane and a two-leg dynamic rollout of 2000 steps, 0 allocations"
    );
    println!("1 passed, 0 failed");
}
