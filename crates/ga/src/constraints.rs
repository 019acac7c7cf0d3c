//! Constraint handling: how two evaluations are ordered when constraints may be
//! violated.

use core::cmp::Ordering;

use serde::{Deserialize, Serialize};

use crate::{Evaluation, GaError};

/// How constraint violations enter the ranking of the GA and CMA-ES
/// (NSGA-II always uses Deb's constrained dominance, see
/// [`pareto::constrained_dominates`](crate::pareto::constrained_dominates)).
///
/// In TOML: `constraints = { kind = "feasibility" }` or
/// `constraints = { kind = "penalty", weight = 1000.0 }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ConstraintHandling {
    /// Deb's feasibility rules (the default: they need no weight to tune and
    /// never let an infeasible genome beat a feasible one):
    /// a feasible genome beats an infeasible one; of two infeasible ones the
    /// smaller violation wins; of two feasible ones the lower cost wins.
    #[default]
    Feasibility,
    /// Static penalty: rank by `cost + weight * max(0, violation)`.
    Penalty {
        /// The penalty weight, finite and `>= 0`.
        #[serde(default = "default_penalty_weight")]
        weight: f64,
    },
}

/// The default penalty weight, `1000`.
#[must_use]
pub const fn default_penalty_weight() -> f64 {
    1000.0
}

impl ConstraintHandling {
    /// Checks the penalty weight.
    ///
    /// # Errors
    /// [`GaError::InvalidParameter`] for a NaN, infinite or negative weight.
    pub fn validate(&self) -> Result<(), GaError> {
        match *self {
            Self::Feasibility => Ok(()),
            Self::Penalty { weight } if weight.is_finite() && weight >= 0.0 => Ok(()),
            Self::Penalty { weight } => Err(GaError::InvalidParameter {
                name: "constraints.weight",
                value: weight,
                expected: "a finite number >= 0",
            }),
        }
    }

    /// Orders two evaluations: `Less` means `a` is better than `b`.
    ///
    /// Invalid evaluations (NaN or infinite parts) are worse than every valid
    /// one and equal to each other. The order is total, so sorting with it is
    /// deterministic (and stable sorting keeps ties in index order).
    #[must_use]
    pub fn compare(&self, a: &Evaluation, b: &Evaluation) -> Ordering {
        match (a.is_valid(), b.is_valid()) {
            (false, false) => return Ordering::Equal,
            (true, false) => return Ordering::Less,
            (false, true) => return Ordering::Greater,
            (true, true) => {}
        }
        match *self {
            Self::Feasibility => {
                let (va, vb) = (a.violation_or_zero(), b.violation_or_zero());
                match (va == 0.0, vb == 0.0) {
                    (true, true) => a.cost.total_cmp(&b.cost),
                    (true, false) => Ordering::Less,
                    (false, true) => Ordering::Greater,
                    (false, false) => va.total_cmp(&vb).then(a.cost.total_cmp(&b.cost)),
                }
            }
            Self::Penalty { weight } => {
                let fa = a.cost + weight * a.violation_or_zero();
                let fb = b.cost + weight * b.violation_or_zero();
                fa.total_cmp(&fb)
                    .then(a.violation_or_zero().total_cmp(&b.violation_or_zero()))
            }
        }
    }

    /// Indices of `evaluations` sorted best first (ties keep index order).
    #[must_use]
    pub fn ranking(&self, evaluations: &[Evaluation]) -> Vec<usize> {
        let mut order: Vec<usize> = (0..evaluations.len()).collect();
        order.sort_by(|&i, &j| self.compare(&evaluations[i], &evaluations[j]));
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feasibility_rules() {
        let h = ConstraintHandling::Feasibility;
        let feasible_bad = Evaluation::constrained(100.0, 0.0);
        let feasible_good = Evaluation::constrained(1.0, -3.0);
        let small_violation = Evaluation::constrained(-1e9, 0.1);
        let big_violation = Evaluation::constrained(-1e10, 2.0);
        assert_eq!(h.compare(&feasible_bad, &small_violation), Ordering::Less);
        assert_eq!(h.compare(&small_violation, &big_violation), Ordering::Less);
        assert_eq!(h.compare(&feasible_good, &feasible_bad), Ordering::Less);
        assert_eq!(
            h.compare(&big_violation, &Evaluation::INVALID),
            Ordering::Less
        );
    }

    #[test]
    fn penalty_adds_weighted_violation() {
        let h = ConstraintHandling::Penalty { weight: 10.0 };
        let a = Evaluation::constrained(0.0, 1.0); // 10
        let b = Evaluation::constrained(5.0, 0.0); // 5
        assert_eq!(h.compare(&b, &a), Ordering::Less);
        assert_eq!(h.ranking(&[a, b, Evaluation::new(f64::NAN)]), vec![1, 0, 2]);
    }
}
