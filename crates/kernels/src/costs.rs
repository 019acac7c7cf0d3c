//! The costs J1 and J2 and the constraint violation, accumulated over samples `k = 1..N`.

use joints::JointAngles;
use kinematics::LegPose;
use lanes::Lane;

/// The costs of one rollout.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Costs {
    /// `J1 = -sum_k x_b(k)`.
    pub j1: f64,
    /// `J2 = -sum_k x_b(k) + w_E sum_k (theta2(k)^2 + theta3(k)^2)`.
    pub j2: f64,
    /// The energy term `sum_k (theta2(k)^2 + theta3(k)^2)` (unweighted).
    pub energy: f64,
    /// `sum_k (max(0, -theta2(k) - tol) + max(0, -theta3(k) - tol))`: 0 iff both angles stay
    /// at or above `-tol`, where the tolerance `tol` is 0 in the kinematic model and the stops'
    /// compliance ([`dynamics::MAX_STOP_OVERTRAVEL`], 0.01 rad) in the dynamic one. A robot
    /// with joint bounds (`gait::Robot::joint_max`) adds
    /// `max(0, theta(k) - theta_max - tol)` for each joint, so 0 means every angle stayed in
    /// `[-tol, theta_max + tol]`.
    pub violation: f64,
    /// Distance travelled, `x_b(N) - x_b(0)` (m).
    pub distance: f64,
}

impl Costs {
    /// Whether the constraints `theta2 >= 0`, `theta3 >= 0` (and the robot's upper bounds, if
    /// it has them) held at every sample.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// Running sums for [`Costs`], fed one pose per sample `k = 1..N` in order.
///
/// It is [`CostLanes`] at one lane (`f64`), so scalar and batched rollouts sum the same
/// bits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostAccumulator {
    sums: CostLanes<f64>,
    energy_weight: f64,
}

impl CostAccumulator {
    /// Empty sums, with the body's start `x_b0`, the J2 weight `w_E` and the constraints'
    /// tolerance (rad, see [`Costs::violation`]).
    pub fn new(x_b0: f64, energy_weight: f64, tolerance: f64) -> Self {
        Self {
            sums: CostLanes::new(x_b0, tolerance),
            energy_weight,
        }
    }

    /// These sums with the joints' upper bounds as constraints too (`None`: below only).
    pub fn with_joint_max(mut self, joint_max: Option<JointAngles>) -> Self {
        self.sums = self.sums.with_joint_max(joint_max);
        self
    }

    /// Adds one sample's pose.
    #[inline]
    pub fn add(&mut self, pose: &LegPose) {
        self.sums.add(pose.angles.hip, pose.angles.knee, pose.x_b);
    }

    /// Adds a further leg's actual angles at the same sample (a two-leg robot's second leg):
    /// its energy and its constraint violation; the body is counted once, by [`add`](Self::add).
    #[inline]
    pub fn add_leg(&mut self, pose: &LegPose) {
        self.sums.add_joints(pose.angles.hip, pose.angles.knee);
    }

    /// The costs so far.
    pub fn costs(&self) -> Costs {
        self.sums.costs(0, self.energy_weight)
    }
}

/// The running sums of rollouts, one per lane of `L`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostLanes<L> {
    x_b0: L,
    x_b: L,
    sum_x_b: L,
    energy: L,
    violation: L,
    tolerance: f64,
    joint_max: Option<JointAngles>,
}

impl<L: Lane> CostLanes<L> {
    /// Empty sums, with the bodies' starts `x_b0` and the constraints' tolerance (rad).
    pub fn new(x_b0: L, tolerance: f64) -> Self {
        let zero = x_b0.splat(0.0);
        Self {
            x_b0,
            x_b: x_b0,
            sum_x_b: zero,
            energy: zero,
            violation: zero,
            tolerance,
            joint_max: None,
        }
    }

    /// These sums with each joint's upper bound as a constraint too, within the same
    /// tolerance (`None`, the default: the paper's lower bounds only, and the same bits).
    pub fn with_joint_max(mut self, joint_max: Option<JointAngles>) -> Self {
        self.joint_max = joint_max;
        self
    }

    /// The constraint violation of one leg's angles at one sample.
    #[inline(always)]
    fn violation_of(&self, hip: L, knee: L) -> L {
        // `-x - 0.0` is `-x` to the bit: the kinematic model's sums are unchanged.
        let tol = self.tolerance;
        let below = positive_part(-hip - tol) + positive_part(-knee - tol);
        match self.joint_max {
            None => below,
            Some(max) => {
                below
                    + (positive_part(hip - (max.hip + tol))
                        + positive_part(knee - (max.knee + tol)))
            }
        }
    }

    /// Adds one sample's actual angles and body positions.
    #[inline(always)]
    pub fn add(&mut self, hip: L, knee: L, x_b: L) {
        self.x_b = x_b;
        self.sum_x_b = self.sum_x_b + x_b;
        self.energy = self.energy + (hip * hip + knee * knee);
        self.violation = self.violation + self.violation_of(hip, knee);
    }

    /// Adds a further leg's actual angles at the current sample: energy and violation only.
    #[inline(always)]
    pub fn add_joints(&mut self, hip: L, knee: L) {
        self.energy = self.energy + (hip * hip + knee * knee);
        self.violation = self.violation + self.violation_of(hip, knee);
    }

    /// The costs of lane `i` so far, with the J2 weight `w_E`.
    pub fn costs(&self, i: usize, energy_weight: f64) -> Costs {
        let sum_x_b = self.sum_x_b.lane(i);
        Costs {
            j1: -sum_x_b,
            j2: -sum_x_b + energy_weight * self.energy.lane(i),
            energy: self.energy.lane(i),
            violation: self.violation.lane(i),
            distance: self.x_b.lane(i) - self.x_b0.lane(i),
        }
    }
}

/// `max(0, x)`, NaN-propagating (a NaN angle must not read as feasible).
#[inline(always)]
fn positive_part<L: Lane>(x: L) -> L {
    let zero = x.splat(0.0);
    L::select(x.gt(zero) | !x.eq(x), x, zero)
}
