//! Per-generation statistics and the wall clock behind their `wall_time_s`.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::bounds::genome_to_unit;
use crate::{Bound, ConstraintHandling, Evaluation};

/// What one generation looked like. Delivered to the
/// [`Observer`](crate::Observer) after every `tell` and kept in the
/// strategy's history (so it is in checkpoints).
///
/// Cost figures (`mean`, `worst`, `std`) are taken over the *valid* members of
/// the population (the GA's whole population including elites; CMA-ES's
/// sampled batch) and are NaN when no member is valid. Every field except
/// `wall_time_s` is deterministic for a given seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerationStats {
    /// 0-based index of the generation (the `n`-th `tell` has `generation = n - 1`).
    pub generation: u64,
    /// Cost of the population's best member under the constraint handling.
    #[serde(with = "crate::float_serde")]
    pub best_cost: f64,
    /// Violation of that same best member.
    #[serde(with = "crate::float_serde")]
    pub best_violation: f64,
    /// Mean cost of the valid members.
    #[serde(with = "crate::float_serde")]
    pub mean_cost: f64,
    /// Highest cost of the valid members.
    #[serde(with = "crate::float_serde")]
    pub worst_cost: f64,
    /// Standard deviation (population, `1/n`) of the valid members' cost.
    #[serde(with = "crate::float_serde")]
    pub std_cost: f64,
    /// Fraction of members that are valid and feasible.
    pub feasible_fraction: f64,
    /// Invalid (NaN or infinite) evaluations in the batch told this generation.
    pub invalid: usize,
    /// Mean distance to the centroid in the unit-scaled space, divided by
    /// `sqrt(n)`: 0 when the population has collapsed to a point, about 0.5
    /// for a uniform random population.
    pub diversity: f64,
    /// Evaluations told so far, this generation included.
    pub evaluations: u64,
    /// Seconds of wall time since the strategy was created, carried across
    /// checkpoints. Not deterministic: leave it out of reproducibility checks.
    pub wall_time_s: f64,
    /// [`Nsga2`](crate::Nsga2) only: the number of solutions in its archive of
    /// feasible non-dominated solutions after this generation. `None` for the
    /// other strategies (and then left out of the JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front_size: Option<usize>,
    /// [`Nsga2`](crate::Nsga2) with a
    /// [`reference_point`](crate::Nsga2Config::reference_point) only: the
    /// hypervolume of that archive against it (`0` while it is empty). `None`
    /// otherwise (and then left out of the JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hypervolume: Option<f64>,
}

impl GenerationStats {
    /// Equality of every field except `wall_time_s`, comparing floats by bits.
    #[must_use]
    pub fn same_result(&self, other: &Self) -> bool {
        let bits = |s: &Self| {
            [
                s.best_cost.to_bits(),
                s.best_violation.to_bits(),
                s.mean_cost.to_bits(),
                s.worst_cost.to_bits(),
                s.std_cost.to_bits(),
                s.feasible_fraction.to_bits(),
                s.diversity.to_bits(),
            ]
        };
        self.generation == other.generation
            && self.invalid == other.invalid
            && self.front_size == other.front_size
            && self.hypervolume.map(f64::to_bits) == other.hypervolume.map(f64::to_bits)
            && self.evaluations == other.evaluations
            && bits(self) == bits(other)
    }
}

/// Inputs for [`compute`] besides the population.
pub(crate) struct StatsContext<'a> {
    pub bounds: &'a [Bound],
    pub handling: ConstraintHandling,
    pub generation: u64,
    pub invalid: usize,
    pub evaluations: u64,
    pub wall_time_s: f64,
}

/// Statistics of a population given as genomes and their evaluations.
pub(crate) fn compute<'a, I>(members: I, ctx: &StatsContext<'_>) -> GenerationStats
where
    I: Iterator<Item = (&'a [f64], &'a Evaluation)> + Clone,
{
    let n = ctx.bounds.len();
    let mut best: Option<&Evaluation> = None;
    let (mut count, mut valid, mut feasible) = (0usize, 0usize, 0usize);
    let (mut sum, mut worst) = (0.0, f64::NAN);
    let mut centroid = vec![0.0; n];
    let mut unit = Vec::with_capacity(n);
    for (genome, eval) in members.clone() {
        count += 1;
        if best.is_none_or(|b| ctx.handling.compare(eval, b).is_lt()) {
            best = Some(eval);
        }
        if eval.is_valid() {
            valid += 1;
            sum += eval.cost;
            worst = if worst.is_nan() {
                eval.cost
            } else {
                worst.max(eval.cost)
            };
        }
        if eval.is_feasible() {
            feasible += 1;
        }
        genome_to_unit(ctx.bounds, genome, &mut unit);
        centroid.iter_mut().zip(&unit).for_each(|(c, u)| *c += u);
    }
    let mean = if valid > 0 {
        sum / valid as f64
    } else {
        f64::NAN
    };
    let mut var = 0.0;
    for (_, eval) in members.clone().filter(|(_, e)| e.is_valid()) {
        var += (eval.cost - mean) * (eval.cost - mean);
    }
    let std = if valid > 0 {
        (var / valid as f64).sqrt()
    } else {
        f64::NAN
    };
    let diversity = if count > 0 {
        centroid.iter_mut().for_each(|c| *c /= count as f64);
        let mut total = 0.0;
        for (genome, _) in members {
            genome_to_unit(ctx.bounds, genome, &mut unit);
            let d2: f64 = unit
                .iter()
                .zip(&centroid)
                .map(|(u, c)| (u - c) * (u - c))
                .sum();
            total += d2.sqrt();
        }
        total / count as f64 / (n as f64).sqrt()
    } else {
        0.0
    };
    let best = best.copied().unwrap_or(Evaluation::INVALID);
    GenerationStats {
        generation: ctx.generation,
        best_cost: best.cost,
        best_violation: if best.is_valid() {
            best.violation_or_zero()
        } else {
            best.violation
        },
        mean_cost: mean,
        worst_cost: worst,
        std_cost: std,
        feasible_fraction: if count > 0 {
            feasible as f64 / count as f64
        } else {
            0.0
        },
        invalid: ctx.invalid,
        diversity,
        evaluations: ctx.evaluations,
        wall_time_s: ctx.wall_time_s,
        front_size: None,
        hypervolume: None,
    }
}

/// Wall time since a strategy was created, carried over checkpoints through
/// the last statistics' `wall_time_s`. Never serialised itself.
#[derive(Debug, Clone, Default)]
pub(crate) struct WallClock {
    start: Option<(Instant, f64)>,
}

impl WallClock {
    /// Seconds so far, counting `before` seconds from earlier sessions; starts
    /// the clock on first use.
    pub fn seconds(&mut self, before: f64) -> f64 {
        let (start, base) = *self.start.get_or_insert_with(|| (Instant::now(), before));
        base + start.elapsed().as_secs_f64()
    }
}
