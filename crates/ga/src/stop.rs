//! Stop criteria for [`run`](crate::run) and the reason a run stopped.

use serde::{Deserialize, Serialize};

use crate::GaError;

/// When [`run`](crate::run) stops. Any criterion that is set can stop it; at
/// least one must be set.
///
/// Generation and evaluation limits count over the strategy's whole life, not
/// just this call, so a run resumed from a checkpoint with the same criteria
/// stops exactly where the uninterrupted run would have. The wall-clock limit
/// counts from the start of the `run` call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StopCriteria {
    /// Stop once this many generations (batches told, the initial one
    /// included) are done. Default 100.
    pub max_generations: Option<u64>,
    /// Stop once this many evaluations are told (checked between
    /// generations, so the last generation may overshoot it).
    pub max_evaluations: Option<u64>,
    /// Stop once the best genome so far is feasible with `cost <= target_cost`.
    pub target_cost: Option<f64>,
    /// Stop after this many generations without the best so far improving.
    pub stagnation_generations: Option<u64>,
    /// Stop once this many seconds have passed since `run` started.
    pub max_wall_time_s: Option<f64>,
}

impl Default for StopCriteria {
    fn default() -> Self {
        Self {
            max_generations: Some(100),
            max_evaluations: None,
            target_cost: None,
            stagnation_generations: None,
            max_wall_time_s: None,
        }
    }
}

/// Why [`run`](crate::run) returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `max_generations` reached.
    Generations,
    /// `max_evaluations` reached.
    Evaluations,
    /// The best so far reached `target_cost`.
    TargetReached,
    /// No improvement for `stagnation_generations` generations.
    Stagnation,
    /// `max_wall_time_s` passed.
    WallTime,
    /// The observer asked to stop.
    Observer,
}

/// What the stop check needs to know about the strategy.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Progress {
    pub generation: u64,
    pub evaluations: u64,
    pub best_feasible_cost: Option<f64>,
    pub generations_since_improvement: u64,
    pub elapsed_s: f64,
}

impl StopCriteria {
    /// Checks that at least one criterion is set and all are sensible.
    ///
    /// # Errors
    /// [`GaError::NoStopCriterion`], or [`GaError::InvalidParameter`] for a
    /// NaN target or a NaN or negative wall-clock limit.
    pub fn validate(&self) -> Result<(), GaError> {
        if self.max_generations.is_none()
            && self.max_evaluations.is_none()
            && self.target_cost.is_none()
            && self.stagnation_generations.is_none()
            && self.max_wall_time_s.is_none()
        {
            return Err(GaError::NoStopCriterion);
        }
        if let Some(t) = self.target_cost.filter(|t| t.is_nan()) {
            return Err(GaError::InvalidParameter {
                name: "stop.target_cost",
                value: t,
                expected: "a number (not NaN)",
            });
        }
        if let Some(w) = self.max_wall_time_s.filter(|w| w.is_nan() || *w < 0.0) {
            return Err(GaError::InvalidParameter {
                name: "stop.max_wall_time_s",
                value: w,
                expected: "a number of seconds >= 0",
            });
        }
        Ok(())
    }

    /// The first criterion met, in the order target, generations,
    /// evaluations, stagnation, wall time.
    pub(crate) fn check(&self, p: &Progress) -> Option<StopReason> {
        if let (Some(target), Some(best)) = (self.target_cost, p.best_feasible_cost)
            && best <= target
        {
            return Some(StopReason::TargetReached);
        }
        if self.max_generations.is_some_and(|g| p.generation >= g) {
            return Some(StopReason::Generations);
        }
        if self.max_evaluations.is_some_and(|e| p.evaluations >= e) {
            return Some(StopReason::Evaluations);
        }
        if p.generation > 0
            && self
                .stagnation_generations
                .is_some_and(|k| p.generations_since_improvement >= k)
        {
            return Some(StopReason::Stagnation);
        }
        if self.max_wall_time_s.is_some_and(|w| p.elapsed_s >= w) {
            return Some(StopReason::WallTime);
        }
        None
    }
}
