//! Why a genome or settings cannot be simulated.

use dynamics::Shortest;
use joints::Joint;

/// A genome or settings the simulator cannot run, naming the field at fault.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// A CPG parameter of one joint is invalid.
    #[error("genome.{joint}.{source}")]
    Gene {
        /// Which joint.
        joint: Joint,
        /// What is wrong with which parameter.
        #[source]
        source: cpg::OscillatorError,
    },
    /// Randomised benches asked of the kinematic model, which has no bench.
    #[error(
        "randomize.benches = {benches}: randomised benches need the dynamic model (settings.model = \"dynamic\", --model dynamic); the kinematic model has no bench to randomise"
    )]
    RandomizeKinematic {
        /// The number of benches asked for.
        benches: usize,
    },
    /// More randomised benches than [`MAX_RANDOMIZED_BENCHES`](crate::limits::MAX_RANDOMIZED_BENCHES),
    /// refused before any is drawn.
    #[error(
        "randomize.benches = {benches}: at most {max} randomised benches per genome (each is a full rollout of every genome in every generation)",
        max = crate::limits::MAX_RANDOMIZED_BENCHES
    )]
    TooManyBenches {
        /// The number of benches asked for.
        benches: usize,
    },
    /// A two-leg robot on the one-sided rail, which the two-leg kinetic model does not have.
    #[error(
        "two legs on the one-sided rail (bench.carriage.one_sided = true) are not modelled: the two-leg kinetic model has the two-sided rail (docs/dynamics.md, \"Two legs\")"
    )]
    TwoLegsOneSided,
    /// A gene between two legs out of its range.
    #[error("genome.{gene} = {} must be {expected}", Shortest(*value))]
    LegGene {
        /// `legs.phase` or `legs.coupling`.
        gene: &'static str,
        /// Its value.
        value: f64,
        /// What would be valid.
        expected: &'static str,
    },
    /// The robot description is invalid.
    #[error("robot: {0}")]
    Robot(#[from] crate::robot::RobotError),
    /// A feedback gain is not finite or out of its range.
    #[error("genome.feedback: {0}")]
    Feedback(#[from] cpg::FeedbackError),
    /// A pulse amplitude `A` is NaN or infinite.
    #[error("genome.{joint}.A = {} is not a finite number; give a finite value", Shortest(*value))]
    Amplitude {
        /// Which joint.
        joint: Joint,
        /// The value.
        value: f64,
    },
    /// A gene is outside the range the model can simulate ([`GENE_LIMITS`](crate::limits::GENE_LIMITS)).
    #[error(
        "genome.{joint}.{gene} = {} is outside [{}, {}], the range the model can simulate; give a value within it",
        Shortest(*value), Shortest(*min), Shortest(*max)
    )]
    GeneOutOfRange {
        /// Which joint.
        joint: Joint,
        /// The gene's name (`A`, `A_f`, `tau_s`, …).
        gene: &'static str,
        /// Its value.
        value: f64,
        /// The smallest value allowed (excluded for `A_f` and the time constants).
        min: f64,
        /// The largest value allowed.
        max: f64,
    },
    /// A neuron is too fast for RK4 at this `dt`: the state would diverge.
    #[error(
        "genome.{joint}.{gene} = {}: this neuron changes at up to {rate:.4e} /s, too fast for RK4 at dt = {} s (dt times the rate must be at most {max}); raise tau_m and tau_s, lower sigma_s and sigma_f, or use a smaller dt",
        Shortest(*value), Shortest(*dt),
        max = crate::limits::MAX_RK4_RATE
    )]
    Stiff {
        /// Which joint.
        joint: Joint,
        /// The gene that contributes most to the rate (`tau_m`, `tau_s` or `sigma_s`).
        gene: &'static str,
        /// Its value.
        value: f64,
        /// The bound on the neuron's fastest rate (1/s).
        rate: f64,
        /// The integration step (s).
        dt: f64,
    },
    /// The rollout would take more than [`MAX_STEPS`](crate::limits::MAX_STEPS) steps.
    #[error(
        "settings.duration = {} s at dt = {} s is {steps:.4e} steps; a rollout takes at most {max} steps (a trace keeps every one): shorten the duration or use a larger dt",
        Shortest(*duration), Shortest(*dt),
        max = crate::limits::MAX_STEPS
    )]
    TooManySteps {
        /// The duration (s).
        duration: f64,
        /// The step (s).
        dt: f64,
        /// `duration / dt`.
        steps: f64,
    },
    /// A setting is out of its valid range.
    #[error("settings.{field} = {}: {expected}", Shortest(*value))]
    Setting {
        /// The setting's name as written in gait files (`dt`, `leg.l1`, …).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What would be valid.
        expected: &'static str,
    },
    /// A bench parameter of the dynamic model is out of range.
    #[error("settings.{0}")]
    Bench(dynamics::BenchError),
    /// The state became NaN or infinite during the rollout (parameters far outside the
    /// search box, e.g. a tiny `tau_m` that RK4 at this `dt` cannot follow).
    #[error(
        "the simulation diverged (non-finite CPG or leg state) at step {step}; use larger \
         time constants or a smaller dt"
    )]
    Diverged {
        /// The first step with a non-finite state.
        step: u64,
    },
}
