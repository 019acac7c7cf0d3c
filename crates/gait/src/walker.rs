//! The leg stepped in time: two CPGs commanding a plant, the hybrid kinematic leg or the
//! kinetic model.

use cpg::{LegCpg, NeuronState, Senses};
use dynamics::{DynamicLeg, StepLanes};
use joints::{JointAngles, Joints};
use kinematics::{Leg, LegPose, Point};

/// The dynamic model's state at a sample (zero at sample 0 but for the pose).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DynamicState {
    /// Body speed `ẋ_b` (m/s).
    pub dx_b: f64,
    /// Joint speeds `θ̇2`, `θ̇3` (rad/s).
    pub joint_speed: JointAngles,
    /// Foot contact normal force `F_n ≥ 0` (N).
    pub normal: f64,
    /// Foot contact tangential (friction) force on the foot along +x (N).
    pub tangential: f64,
    /// Servo torques on `θ2`, `θ3`, back-EMF damping included (N·m).
    pub torque: JointAngles,
}

impl DynamicState {
    fn of(step: &StepLanes<f64>) -> Self {
        Self {
            dx_b: step.v[0],
            joint_speed: JointAngles {
                hip: step.v[1],
                knee: step.v[2],
            },
            normal: step.normal,
            tangential: step.tangential,
            torque: JointAngles {
                hip: step.torque[0],
                knee: step.torque[1],
            },
        }
    }
}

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
    pub neurons: Joints<NeuronState>,
    /// Body position `x_b` (m).
    pub x_b: f64,
    /// Foot position (m): the foot point of the spec's formula (the foot sphere's centre in
    /// the dynamic model; `y < 0` there is penetration).
    pub foot: Point,
    /// Whether the foot is on the ground (the dynamic model: the normal force is above
    /// `contact.stance_force`).
    pub stance: bool,
    /// The dynamic model's velocities and forces; `None` with the kinematic model.
    pub dynamic: Option<DynamicState>,
}

/// What the CPGs drive.
#[derive(Debug, Clone, Copy)]
// Copy and held by value: one simulator, one walker per rollout; boxing would allocate.
#[allow(clippy::large_enum_variant)]
enum Plant {
    Kinematic(Leg),
    Dynamic {
        leg: DynamicLeg,
        state: DynamicState,
        /// `1 / weight`: the normal force as the foot's load.
        inv_weight: f64,
    },
}

/// The CPGs driving the leg, one step at a time: what every rollout steps.
#[derive(Debug, Clone, Copy)]
pub struct Walker {
    cpg: LegCpg,
    plant: Plant,
    pose: LegPose,
    /// The kinematic body's speed over the last step (m/s; the dynamic one is in `state`).
    speed: f64,
    geometry: kinematics::LegGeometry,
    closed_loop: bool,
}

impl Walker {
    /// The kinematic leg: starts from rest (`V = q = 0`, body at 0, flight) and applies the
    /// contact rule to the initial commands, giving sample 0 (at the defaults a touchdown).
    pub fn new(cpg: LegCpg, leg: Leg) -> Self {
        let mut leg = leg;
        let pose = leg.step(cpg.output());
        Self {
            closed_loop: cpg.has_feedback(),
            cpg,
            geometry: *leg.geometry(),
            plant: Plant::Kinematic(leg),
            pose,
            speed: 0.0,
        }
    }

    /// The dynamic leg, in its start pose at rest (`dynamics::DynamicsLanes::new`): sample 0
    /// is that pose, with no contact force yet. `weight` (N, `Bench::weight`) scales the
    /// normal force into the feedback's foot load.
    pub fn dynamic(
        cpg: LegCpg,
        leg: DynamicLeg,
        geometry: kinematics::LegGeometry,
        weight: f64,
    ) -> Self {
        let pose = dynamic_pose(&leg, false);
        Self {
            closed_loop: cpg.has_feedback(),
            cpg,
            plant: Plant::Dynamic {
                leg,
                state: DynamicState::default(),
                inv_weight: 1.0 / weight,
            },
            pose,
            speed: 0.0,
            geometry,
        }
    }

    /// What the CPGs sense at the current sample: the foot's load (the kinematic leg's
    /// stance is 1, the dynamic leg's normal force over the weight), the actual angles and
    /// the body's speed (the kinematic body's over the last step, the dynamic one's `ẋ_b`).
    #[inline(always)]
    pub fn senses(&self) -> Senses<f64> {
        let (load, speed) = match &self.plant {
            Plant::Kinematic(_) => (if self.pose.stance { 1.0 } else { 0.0 }, self.speed),
            Plant::Dynamic {
                state, inv_weight, ..
            } => (state.normal * inv_weight, state.dx_b),
        };
        Senses {
            load,
            angles: self.pose.angles,
            speed,
        }
    }

    /// Advances the CPGs by one RK4 step (with feedback, on what the leg sensed at the
    /// current sample) and the leg by one step on their new outputs.
    #[inline(always)]
    pub fn step(&mut self) -> LegPose {
        if self.closed_loop {
            let senses = self.senses();
            self.cpg.step_fed(&senses);
        } else {
            self.cpg.step();
        }
        let command = self.cpg.output();
        self.pose = match &mut self.plant {
            Plant::Kinematic(leg) => {
                let pose = leg.step(command);
                self.speed = (pose.x_b - self.pose.x_b) / self.cpg.dt();
                pose
            }
            Plant::Dynamic { leg, state, .. } => {
                let step = leg.step(command.hip, command.knee);
                *state = DynamicState::of(&step);
                dynamic_pose(leg, step.stance)
            }
        };
        self.pose
    }

    /// Whether the CPG and leg state are finite (the rollout stops at the first step where
    /// they are not).
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        let s = self.cpg.state();
        let cpg = (s.hip.v + s.hip.q + s.knee.v + s.knee.q).is_finite() & self.cpg.is_finite();
        match &self.plant {
            Plant::Kinematic(_) => cpg,
            Plant::Dynamic { leg, .. } => cpg & leg.is_finite(),
        }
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

    /// The leg geometry.
    pub fn geometry(&self) -> &kinematics::LegGeometry {
        &self.geometry
    }

    /// The full current sample, foot position included.
    #[inline(always)]
    pub fn sample(&self) -> Sample {
        let k = self.cpg.steps();
        let (foot, dynamic) = match &self.plant {
            Plant::Kinematic(leg) => (leg.geometry().foot(self.pose.x_b, self.pose.angles), None),
            Plant::Dynamic { leg, state, .. } => {
                let (x, y) = leg.foot();
                (Point { x, y }, Some(*state))
            }
        };
        Sample {
            k,
            t: k as f64 * self.cpg.dt(),
            angles: self.pose.angles,
            commanded: self.cpg.output(),
            neurons: self.cpg.state(),
            x_b: self.pose.x_b,
            foot,
            stance: self.pose.stance,
            dynamic,
        }
    }
}

/// The dynamic leg's state as a pose.
#[inline(always)]
fn dynamic_pose(leg: &DynamicLeg, stance: bool) -> LegPose {
    let [x_b, hip, knee] = leg.q();
    LegPose {
        angles: JointAngles { hip, knee },
        x_b,
        stance,
    }
}
