//! What an optimisation problem is: bounds, and a genome's cost and constraint
//! violation.

use serde::{Deserialize, Serialize};

use crate::Bound;

/// The result of evaluating one genome.
///
/// `cost` is minimised. `violation` is the total constraint violation: `0` (or
/// less, which counts as `0`) for a feasible genome, positive otherwise; a
/// problem without constraints returns `0`. A usual choice for inequality
/// constraints `g_i(x) <= 0` is `violation = Σ max(0, g_i(x))`.
///
/// An evaluation with a NaN or infinite cost or violation is *invalid*: it
/// ranks below every valid one, whatever the constraint handling, and is
/// counted in [`GenerationStats::invalid`](crate::GenerationStats::invalid).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// The cost to minimise.
    #[serde(with = "crate::float_serde")]
    pub cost: f64,
    /// Total constraint violation, `<= 0` when feasible.
    #[serde(with = "crate::float_serde", default)]
    pub violation: f64,
}

impl Evaluation {
    /// An evaluation of an unconstrained problem (violation `0`).
    #[must_use]
    pub const fn new(cost: f64) -> Self {
        Self {
            cost,
            violation: 0.0,
        }
    }

    /// An evaluation with a constraint violation.
    #[must_use]
    pub const fn constrained(cost: f64, violation: f64) -> Self {
        Self { cost, violation }
    }

    /// The evaluation given to genomes not evaluated yet and to failures:
    /// NaN cost and violation (so it is invalid).
    pub const INVALID: Self = Self {
        cost: f64::NAN,
        violation: f64::NAN,
    };

    /// Whether cost and violation are both finite.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.cost.is_finite() && self.violation.is_finite()
    }

    /// Whether the evaluation is valid and satisfies the constraints.
    #[must_use]
    pub fn is_feasible(&self) -> bool {
        self.is_valid() && self.violation <= 0.0
    }

    /// The violation, with negative values counted as `0`.
    #[must_use]
    pub fn violation_or_zero(&self) -> f64 {
        self.violation.max(0.0)
    }
}

/// A genome and its evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Individual {
    /// The genes, in problem units (inside the bounds).
    pub genome: Vec<f64>,
    /// How the genome scored.
    pub evaluation: Evaluation,
}

/// An optimisation problem: a bounded real genome, a cost to minimise and an
/// optional constraint violation.
///
/// Strategies never hold the problem: they only need its bounds. `run` takes
/// the problem by reference, so a problem that does not implement this trait
/// (a Python callable, a remote cluster, the physical bench) can drive a
/// strategy through [`Strategy::ask`](crate::Strategy::ask) and
/// [`Strategy::tell`](crate::Strategy::tell) instead.
pub trait Problem {
    /// The bounds of each gene; its length is the dimension.
    fn bounds(&self) -> &[Bound];

    /// The number of genes; by default `self.bounds().len()`.
    fn dimension(&self) -> usize {
        self.bounds().len()
    }

    /// Evaluates one genome. The genome is always inside the bounds.
    ///
    /// Must be a pure function of the genome for runs to be reproducible.
    fn evaluate(&self, genome: &[f64]) -> Evaluation;

    /// Evaluates a contiguous batch of genomes, writing `out[i]` for
    /// `genomes[i]` (`out.len() == genomes.len()`).
    ///
    /// The default loops over [`evaluate`](Problem::evaluate). Parallel
    /// evaluation hands each rayon task one contiguous chunk through this
    /// method, so an implementation can evaluate a whole chunk at once (a
    /// batched SIMD simulator, say).
    fn evaluate_batch(&self, genomes: &[Vec<f64>], out: &mut [Evaluation]) {
        for (genome, slot) in genomes.iter().zip(out.iter_mut()) {
            *slot = self.evaluate(genome);
        }
    }
}

impl<P: Problem + ?Sized> Problem for &P {
    fn bounds(&self) -> &[Bound] {
        (**self).bounds()
    }
    fn dimension(&self) -> usize {
        (**self).dimension()
    }
    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        (**self).evaluate(genome)
    }
    fn evaluate_batch(&self, genomes: &[Vec<f64>], out: &mut [Evaluation]) {
        (**self).evaluate_batch(genomes, out);
    }
}
