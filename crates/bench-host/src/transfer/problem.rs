//! Gaits judged on the trial's footing: each genome scored as a mock trial
//! ([`MockTrial`]) on every bench of a set (the identified bench and draws around it), so the
//! judgement is of what a trial on that bench would measure: the approach, the walk's
//! limits, the IR window's edge stop, the score.

use dynamics::Bench;
use ga::{Bound, Evaluation};
use gait::Objective;

use crate::trials::{MockTrial, objective_cost};

/// A failed trial's evaluation: infeasible, below every feasible one.
const FAILED: Evaluation = Evaluation::constrained(0.0, 1e6);

/// Genomes scored as mock trials on `benches`, their costs' mean.
pub(super) struct TrialProblem<'a> {
    pub(super) trial: &'a MockTrial,
    pub(super) benches: Vec<Bench>,
    pub(super) objective: Objective,
    pub(super) bounds: Vec<Bound>,
}

impl ga::Problem for TrialProblem<'_> {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        let (mut cost, mut violation) = (0.0, 0.0);
        for &bench in &self.benches {
            let Some(c) = self.trial.costs(genome, bench) else {
                return FAILED;
            };
            cost += objective_cost(self.objective, &c);
            violation += c.violation;
        }
        let n = self.benches.len().max(1) as f64;
        Evaluation::constrained(cost / n, violation / n)
    }
}
