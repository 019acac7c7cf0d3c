//! The leg stepped in time: two CPGs commanding the hybrid kinematic leg.

use cpg::{HipKnee, LegCpg, NeuronState};
use kinematics::{JointAngles, Leg, LegPose, Point};

/// Everything the simulator knows at one sample `k` (the state after step `k`; `k = 0` is
/// the initial state).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Sample index `k`.
    pub k: u64,
    /// Time `k dt` (s).
    pub t: f64,
    /// Actual joint angles `theta2`, `theta3` (rad).
    pub angles: JointAngles,
    /// Commanded joint angles, the CPG outputs `V2`, `V3` (rad).
    pub commanded: JointAngles,
    /// Hip and knee neuron states (`V`, `q`).
    pub neurons: HipKnee<NeuronState>,
    /// Body position `x_b` (m).
    pub x_b: f64,
    /// Foot position (m).
    pub foot: Point,
    /// Whether the foot is on the ground.
    pub stance: bool,
}

/// The CPGs driving the leg, one step at a time. The rollout, the bench's real-time loop and
/// the mock bench all step this same type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walker {
    cpg: LegCpg,
    leg: Leg,
    pose: LegPose,
}

impl Walker {
    /// Starts from rest (`V = q = 0`, body at 0, flight) and applies the contact rule to the
    /// initial commands, giving sample 0 (at the defaults a touchdown).
    pub fn new(cpg: LegCpg, leg: Leg) -> Self {
        let mut leg = leg;
        let pose = leg.step(commanded(&cpg));
        Self { cpg, leg, pose }
    }

    /// Advances the CPGs by one RK4 step and applies the contact rule to their new outputs.
    #[inline(always)]
    pub fn step(&mut self) -> LegPose {
        self.cpg.step();
        self.pose = self.leg.step(commanded(&self.cpg));
        self.pose
    }

    /// The actual pose at the current sample.
    #[inline]
    pub fn pose(&self) -> LegPose {
        self.pose
    }

    /// The current sample index `k`.
    #[inline]
    pub fn k(&self) -> u64 {
        self.cpg.steps()
    }

    /// The CPGs.
    #[inline]
    pub fn cpg(&self) -> &LegCpg {
        &self.cpg
    }

    /// The leg.
    pub fn leg(&self) -> &Leg {
        &self.leg
    }

    /// The full current sample, foot position included.
    #[inline(always)]
    pub fn sample(&self) -> Sample {
        let k = self.cpg.steps();
        Sample {
            k,
            t: k as f64 * self.cpg.dt(),
            angles: self.pose.angles,
            commanded: commanded(&self.cpg),
            neurons: self.cpg.state(),
            x_b: self.pose.x_b,
            foot: self.leg.geometry().foot(self.pose.x_b, self.pose.angles),
            stance: self.pose.stance,
        }
    }
}

#[inline(always)]
fn commanded(cpg: &LegCpg) -> JointAngles {
    let v = cpg.output();
    JointAngles {
        hip: v.hip,
        knee: v.knee,
    }
}
