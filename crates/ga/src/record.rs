//! The running record every strategy keeps: generation and evaluation
//! counts, the best genome so far, when it last improved, and the statistics
//! history. It is part of every checkpoint.

use serde::{Deserialize, Serialize};

use crate::stats::{StatsContext, WallClock, compute};
use crate::{Bound, ConstraintHandling, Evaluation, GenerationStats, Individual};

/// Bookkeeping shared by the GA, CMA-ES and NSGA-II.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Record {
    /// Generations completed (batches told).
    pub generation: u64,
    /// Evaluations told.
    pub evaluations: u64,
    /// Best individual ever told, under the strategy's constraint handling.
    pub best: Option<Individual>,
    /// `generation` count right after the best last improved.
    pub improved_at: u64,
    /// One entry per completed generation.
    pub history: Vec<GenerationStats>,
    #[serde(skip)]
    pub clock: WallClock,
}

impl Record {
    /// Starts the wall clock (idempotent).
    pub fn start_clock(&mut self) {
        let before = self.history.last().map_or(0.0, |s| s.wall_time_s);
        self.clock.seconds(before);
    }

    /// Offers a told individual as a candidate for best so far.
    pub fn offer(&mut self, handling: ConstraintHandling, genome: &[f64], evaluation: Evaluation) {
        let better = self
            .best
            .as_ref()
            .is_none_or(|b| handling.compare(&evaluation, &b.evaluation).is_lt());
        if better {
            self.best = Some(Individual {
                genome: genome.to_vec(),
                evaluation,
            });
            self.improved_at = self.generation + 1;
        }
    }

    /// Closes a generation: counts it, computes its statistics over
    /// `members` and appends them to the history.
    pub fn finish_generation<'a, I>(
        &mut self,
        bounds: &[Bound],
        handling: ConstraintHandling,
        told: &[Evaluation],
        members: I,
    ) -> &GenerationStats
    where
        I: Iterator<Item = (&'a [f64], &'a Evaluation)> + Clone,
    {
        self.evaluations += told.len() as u64;
        let before = self.history.last().map_or(0.0, |s| s.wall_time_s);
        let ctx = StatsContext {
            bounds,
            handling,
            generation: self.generation,
            invalid: told.iter().filter(|e| !e.is_valid()).count(),
            evaluations: self.evaluations,
            wall_time_s: self.clock.seconds(before),
        };
        let stats = compute(members, &ctx);
        self.generation += 1;
        self.history.push(stats);
        let last = self.history.len() - 1;
        &self.history[last]
    }

    /// Generations since the best so far last improved.
    pub fn generations_since_improvement(&self) -> u64 {
        self.generation.saturating_sub(self.improved_at)
    }
}
