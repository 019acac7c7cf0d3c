#![no_std]
#![doc = include_str!("../README.md")]

#[cfg(feature = "std")]
extern crate std;

mod bench;
#[cfg(feature = "std")]
mod mjcf;
mod model;
mod randomize;
mod step;
mod two_legs;

#[cfg(feature = "std")]
pub use bench::BenchFileError;
pub use bench::{
    BENCH_PARAMS, Bench, BenchError, BenchParam, Carriage, FootContact, Links, MAX_JOINT_ANGLE,
    Randomized, Servo, Shortest, Spread, StartPose, Stops,
};
#[cfg(feature = "std")]
pub use mjcf::{MJCF_TIMESTEP, mjcf, mjcf_two_legs};
pub use model::{ArrowMatrix, Inertia, Sym2, Sym3, Sym4, Trig, sym_mul, sym_solve, sym_solve4};
pub use randomize::{BenchRanges, DRAWS, FIRST_DRAWS};
pub use step::{
    CONVERGED_STEP, DynamicLeg, DynamicsError, DynamicsLanes, MAX_LATENCY_FRAMES,
    MAX_STOP_OVERTRAVEL, StepLanes, start_hip_angle, substeps_for,
};
pub use two_legs::{DynamicTwoLegs, TwoLegDynamicsLanes};
