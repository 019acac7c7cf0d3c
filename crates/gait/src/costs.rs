//! The costs J1 and J2 and the constraint violation, accumulated over samples `k = 1..N`.

use kinematics::LegPose;

/// The costs of one rollout.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Costs {
    /// `J1 = -sum_k x_b(k)`.
    pub j1: f64,
    /// `J2 = -sum_k x_b(k) + w_E sum_k (theta2(k)^2 + theta3(k)^2)`.
    pub j2: f64,
    /// The energy term `sum_k (theta2(k)^2 + theta3(k)^2)` (unweighted).
    pub energy: f64,
    /// `sum_k (max(0, -theta2(k)) + max(0, -theta3(k)))`: 0 iff both angles stay >= 0.
    pub violation: f64,
    /// Distance travelled, `x_b(N) - x_b(0)` (m).
    pub distance: f64,
}

impl Costs {
    /// Whether the constraints `theta2 >= 0`, `theta3 >= 0` held at every sample.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// Running sums for [`Costs`], fed one pose per sample `k = 1..N` in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostAccumulator {
    x_b0: f64,
    x_b: f64,
    sum_x_b: f64,
    energy: f64,
    violation: f64,
    energy_weight: f64,
}

impl CostAccumulator {
    /// Empty sums, with the body's start `x_b0` and the J2 weight `w_E`.
    pub fn new(x_b0: f64, energy_weight: f64) -> Self {
        Self {
            x_b0,
            x_b: x_b0,
            sum_x_b: 0.0,
            energy: 0.0,
            violation: 0.0,
            energy_weight,
        }
    }

    /// Adds one sample's pose.
    #[inline]
    pub fn add(&mut self, pose: &LegPose) {
        let (hip, knee) = (pose.angles.hip, pose.angles.knee);
        self.x_b = pose.x_b;
        self.sum_x_b += pose.x_b;
        self.energy += hip * hip + knee * knee;
        self.violation += positive_part(-hip) + positive_part(-knee);
    }

    /// The costs so far.
    pub fn costs(&self) -> Costs {
        Costs {
            j1: -self.sum_x_b,
            j2: -self.sum_x_b + self.energy_weight * self.energy,
            energy: self.energy,
            violation: self.violation,
            distance: self.x_b - self.x_b0,
        }
    }
}

/// `max(0, x)`, NaN-propagating (a NaN angle must not read as feasible).
#[inline]
fn positive_part(x: f64) -> f64 {
    if x > 0.0 || x.is_nan() { x } else { 0.0 }
}
