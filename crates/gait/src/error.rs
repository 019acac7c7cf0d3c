//! Why a genome or settings cannot be simulated.

use crate::genome::Joint;

/// A genome or settings the simulator cannot run, naming the field at fault.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// A neuron parameter of one joint is invalid.
    #[error("genome.{joint}.{source}")]
    Gene {
        /// Which joint.
        joint: Joint,
        /// What is wrong with which parameter.
        #[source]
        source: cpg::ParamError,
    },
    /// A pulse amplitude `A` is NaN or infinite.
    #[error("genome.{joint}.A = {value} is not a finite number; give a finite value")]
    Amplitude {
        /// Which joint.
        joint: Joint,
        /// The value.
        value: f64,
    },
    /// A setting is out of its valid range.
    #[error("settings.{field} = {value}: {expected}")]
    Setting {
        /// The setting's name as written in gait files (`dt`, `leg.l1`, …).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What would be valid.
        expected: &'static str,
    },
    /// The state became NaN or infinite during the rollout (parameters far outside the
    /// search box, e.g. a tiny `tau_m` that RK4 at this `dt` cannot follow).
    #[error(
        "the simulation diverged (non-finite CPG state) at step {step}; use larger time \
         constants or a smaller dt"
    )]
    Diverged {
        /// The first step with a non-finite state.
        step: u64,
    },
}
