//! The batched rollouts: genomes' CPGs stepped together in SIMD lanes for cost-only scoring,
//! and the costs they sum.
//!
//! [`score`] steps one batch of [`LegCpg`](cpg::LegCpg)s as one
//! [`LegCpgLanes`](cpg::LegCpgLanes) driving one
//! [`LegLanes`](kinematics::LegLanes) or [`DynamicsLanes`](dynamics::DynamicsLanes), and
//! returns per lane the same bits `gait::Simulator::score` does: both run the same generic
//! model code, and its lane math (`lanes`) uses only operations IEEE 754 rounds identically
//! in scalar and vector registers. The instruction set is chosen at run time
//! ([`Kernel::detect`]); a kernel for AVX2 or AVX-512 holds the `lanes` token that proves
//! the machine has it.
//!
//! This crate is apart from `gait` so that it compiles once, whatever else changes: it has
//! no features (the test, Python and release builds share it) and depends only on the model
//! crates. `gait::Simulator::score_batch` cuts genomes into batches, picks the kernel, and
//! scores what no kernel batches (Matsuoka CPGs, mixed kinds) on its scalar path.
//!
//! The kernel matrix (`docs/performance.md`): per instruction set one wide kernel and one
//! tail width ([`Isa::lane_counts`]), Rowat-Selverston CPGs on each; the other batched
//! work shares the tail widths' lane types (one register per value, the cheapest to
//! compile): Hopf CPGs on AVX2 × 4 ([`Kernel::for_other_kinds`]), two legs on each
//! instruction set's tail width ([`Kernel::narrow`], [`score_two_legs`]).

#![no_std]

mod costs;
mod descriptors;
mod kernel;
mod rollout;

pub use costs::{CostAccumulator, CostLanes, Costs};
pub use descriptors::{DescriptorTally, Descriptors};
pub use kernel::{Isa, Kernel, KernelError};
pub use rollout::{
    Diverged, LegPair, MAX_LANES, Outcome, Plant, Spec, score, score_described, score_two_legs,
    score_two_legs_described,
};
