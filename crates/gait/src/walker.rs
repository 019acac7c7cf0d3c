//! The leg stepped in time: two CPGs commanding a plant, the hybrid kinematic leg or the
//! kinetic model.

use cpg::{LegCpg, NeuronState, Senses};
use dynamics::{DynamicLeg, DynamicTwoLegs, StepLanes};
use joints::{JointAngles, Joints};
use kinematics::{Leg, LegPose, Point, PoseLanes, TwoLegs};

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
    /// A two-leg robot's second leg (the fields above are then the first leg's, `x_b` the
    /// carriage's); `None` for one leg.
    pub second: Option<LegSample>,
}

/// One leg's part of a [`Sample`]: a two-leg robot's second leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegSample {
    /// Actual joint angles (rad).
    pub angles: JointAngles,
    /// Commanded joint angles, its CPGs' outputs (rad).
    pub commanded: JointAngles,
    /// Its neurons' states.
    pub neurons: Joints<NeuronState>,
    /// Its foot (m).
    pub foot: Point,
    /// Whether its foot is on the ground.
    pub stance: bool,
}

/// The CPGs of every leg of a robot at rest, as the simulator builds them from a genome
/// ([`crate::Simulator::robot_cpgs`]): what the walker and the bench's controller step (two
/// legs with `cpg::LegCpg::step_pair`).
#[derive(Debug, Clone, Copy)]
pub struct RobotCpgs {
    /// The first (or only) leg's.
    pub first: LegCpg,
    /// The second leg's, and the synaptic weight between the legs' neurons.
    pub second: Option<(LegCpg, f64)>,
}

impl RobotCpgs {
    /// One leg's CPGs.
    pub fn one(first: LegCpg) -> Self {
        Self {
            first,
            second: None,
        }
    }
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
        /// `fsr_gain / weight` (`Bench::load_per_newton`): the normal force as the foot's
        /// sensed load.
        inv_weight: f64,
    },
    /// Two kinematic legs on one carriage, the second with its own CPGs.
    TwoLegs {
        legs: TwoLegs,
        cpg: LegCpg,
        coupling: f64,
        /// The second leg's pose at the current sample.
        pose: LegPose,
    },
    /// Two legs of the kinetic model on one carriage, the second with its own CPGs.
    DynamicTwoLegs {
        legs: DynamicTwoLegs,
        cpg: LegCpg,
        coupling: f64,
        /// Each leg's velocities and forces at the current sample.
        states: [DynamicState; 2],
        /// `1 / weight` (both legs and the carriage): the normal forces as the feet's loads.
        inv_weight: f64,
        /// The second leg's pose at the current sample.
        pose: LegPose,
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
    /// is that pose, with no contact force yet. `load_per_newton` (1/N,
    /// `Bench::load_per_newton`: the FSRs' gain over the weight) scales the normal force into
    /// the feedback's foot load.
    pub fn dynamic(
        cpg: LegCpg,
        leg: DynamicLeg,
        geometry: kinematics::LegGeometry,
        load_per_newton: f64,
    ) -> Self {
        let pose = dynamic_pose(&leg, false);
        Self {
            closed_loop: cpg.has_feedback(),
            cpg,
            plant: Plant::Dynamic {
                leg,
                state: DynamicState::default(),
                inv_weight: load_per_newton,
            },
            pose,
            speed: 0.0,
            geometry,
        }
    }

    /// Two kinematic legs on one carriage (`kinematics::TwoLegs`): both at rest, the rule
    /// applied to their initial commands for sample 0. `coupling` is the synaptic weight
    /// `w`: each neuron gets `w V` of the other leg's neuron of its joint.
    pub(crate) fn two_legs(first: LegCpg, second: LegCpg, legs: TwoLegs, coupling: f64) -> Self {
        let mut legs = legs;
        let (a, b) = (first.output(), second.output());
        let [pa, pb] = legs.step([(a.hip, a.knee), (b.hip, b.knee)]);
        Self {
            closed_loop: first.has_feedback(),
            cpg: first,
            geometry: legs.geometry(),
            plant: Plant::TwoLegs {
                legs,
                cpg: second,
                coupling,
                pose: leg_pose(&pb),
            },
            pose: leg_pose(&pa),
            speed: 0.0,
        }
    }

    /// Two legs of the kinetic model on one carriage (`dynamics::DynamicTwoLegs`), in its
    /// start pose at rest: sample 0 is that pose, with no contact force yet. Each foot's
    /// load is its normal force over the whole robot's weight.
    pub(crate) fn dynamic_two_legs(
        first: LegCpg,
        second: LegCpg,
        legs: DynamicTwoLegs,
        coupling: f64,
        geometry: kinematics::LegGeometry,
    ) -> Self {
        let [pa, pb] = dynamic_two_leg_poses(&legs, [false; 2]);
        Self {
            closed_loop: first.has_feedback(),
            cpg: first,
            geometry,
            plant: Plant::DynamicTwoLegs {
                inv_weight: 1.0 / legs.weight(),
                legs,
                cpg: second,
                coupling,
                states: [DynamicState::default(); 2],
                pose: pb,
            },
            pose: pa,
            speed: 0.0,
        }
    }

    /// What the CPGs sense at the current sample: the foot's load (the kinematic leg's
    /// stance is 1, the dynamic leg's normal force over the weight), the actual angles and
    /// the body's speed (the kinematic body's over the last step, the dynamic one's `ẋ_b`).
    #[inline(always)]
    pub fn senses(&self) -> Senses<f64> {
        let (load, speed) = match &self.plant {
            Plant::Kinematic(_) | Plant::TwoLegs { .. } => {
                (if self.pose.stance { 1.0 } else { 0.0 }, self.speed)
            }
            Plant::Dynamic {
                state, inv_weight, ..
            } => (state.normal * inv_weight, state.dx_b),
            Plant::DynamicTwoLegs {
                states, inv_weight, ..
            } => (states[0].normal * inv_weight, states[0].dx_b),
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
        if matches!(
            self.plant,
            Plant::TwoLegs { .. } | Plant::DynamicTwoLegs { .. }
        ) {
            return self.step_two_legs();
        }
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
            // Stepped by `step_two_legs`.
            Plant::TwoLegs { .. } | Plant::DynamicTwoLegs { .. } => self.pose,
        };
        self.pose
    }

    /// [`Walker::step`] for two legs: both legs' CPGs stepped on what they sensed and on
    /// each other's outputs before the step, then the plant on their new outputs (the
    /// kinematic carrier rule, or the two-leg kinetic model).
    #[inline(always)]
    fn step_two_legs(&mut self) -> LegPose {
        let first_senses = self.senses();
        let speed = self.speed;
        let dt = self.cpg.dt();
        let (cpg, coupling, second_senses) = match &mut self.plant {
            Plant::TwoLegs {
                cpg,
                coupling,
                pose,
                ..
            } => (
                cpg,
                *coupling,
                Senses {
                    load: if pose.stance { 1.0 } else { 0.0 },
                    angles: pose.angles,
                    speed,
                },
            ),
            Plant::DynamicTwoLegs {
                cpg,
                coupling,
                states,
                inv_weight,
                pose,
                ..
            } => (
                cpg,
                *coupling,
                Senses {
                    load: states[1].normal * *inv_weight,
                    angles: pose.angles,
                    speed: states[1].dx_b,
                },
            ),
            _ => return self.pose,
        };
        if self.closed_loop {
            let senses = [&first_senses, &second_senses];
            LegCpg::step_pair(&mut self.cpg, cpg, coupling, Some(senses));
        } else {
            LegCpg::step_pair(&mut self.cpg, cpg, coupling, None);
        }
        let (a, b) = (self.cpg.output(), cpg.output());
        let commands = [(a.hip, a.knee), (b.hip, b.knee)];
        let first = match &mut self.plant {
            Plant::TwoLegs { legs, pose, .. } => {
                let [pa, pb] = legs.step(commands);
                *pose = leg_pose(&pb);
                let first = leg_pose(&pa);
                self.speed = (first.x_b - self.pose.x_b) / dt;
                first
            }
            Plant::DynamicTwoLegs {
                legs, states, pose, ..
            } => {
                let [sa, sb] = legs.step(commands);
                *states = [DynamicState::of(&sa), DynamicState::of(&sb)];
                let [pa, pb] = dynamic_two_leg_poses(legs, [sa.stance, sb.stance]);
                *pose = pb;
                pa
            }
            _ => self.pose,
        };
        self.pose = first;
        first
    }

    /// A two-leg robot's second leg's pose at the current sample (`None` for one leg).
    #[inline(always)]
    pub fn second_pose(&self) -> Option<LegPose> {
        match &self.plant {
            Plant::TwoLegs { pose, .. } | Plant::DynamicTwoLegs { pose, .. } => Some(*pose),
            _ => None,
        }
    }

    /// The distance a two-leg robot's dragged feet have slid so far in the kinematic carrier
    /// rule (m; 0 for one leg and on the kinetic model, whose feet slide by friction).
    pub fn slip(&self) -> f64 {
        match &self.plant {
            Plant::TwoLegs { legs, .. } => legs.slip(),
            _ => 0.0,
        }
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
            Plant::TwoLegs { cpg: second, .. } => {
                let s = second.state();
                let sum = s.hip.v + s.hip.q + s.knee.v + s.knee.q;
                cpg & sum.is_finite() & second.is_finite()
            }
            Plant::DynamicTwoLegs {
                legs, cpg: second, ..
            } => {
                let s = second.state();
                let sum = s.hip.v + s.hip.q + s.knee.v + s.knee.q;
                cpg & sum.is_finite() & second.is_finite() & legs.is_finite()
            }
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
        let (foot, dynamic, second) = match &self.plant {
            Plant::Kinematic(leg) => (
                leg.geometry().foot(self.pose.x_b, self.pose.angles),
                None,
                None,
            ),
            Plant::Dynamic { leg, state, .. } => {
                let (x, y) = leg.foot();
                (Point { x, y }, Some(*state), None)
            }
            Plant::TwoLegs {
                legs, cpg, pose, ..
            } => {
                let [hip0, hip1] = legs.hip_x();
                let g = &self.geometry;
                let second = LegSample {
                    angles: pose.angles,
                    commanded: cpg.output(),
                    neurons: cpg.state(),
                    foot: g.foot(pose.x_b + hip1, pose.angles),
                    stance: pose.stance,
                };
                (
                    g.foot(self.pose.x_b + hip0, self.pose.angles),
                    None,
                    Some(second),
                )
            }
            Plant::DynamicTwoLegs {
                legs,
                cpg,
                states,
                pose,
                ..
            } => {
                let [(xa, ya), (xb, yb)] = legs.feet();
                let second = LegSample {
                    angles: pose.angles,
                    commanded: cpg.output(),
                    neurons: cpg.state(),
                    foot: Point { x: xb, y: yb },
                    stance: pose.stance,
                };
                (Point { x: xa, y: ya }, Some(states[0]), Some(second))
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
            second,
        }
    }
}

/// A leg of the pair's pose.
#[inline(always)]
fn leg_pose(p: &PoseLanes<f64>) -> LegPose {
    LegPose {
        angles: JointAngles {
            hip: p.hip,
            knee: p.knee,
        },
        x_b: p.x_b,
        stance: p.stance,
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

/// The two dynamic legs' states as poses (the same `x_b`).
#[inline(always)]
fn dynamic_two_leg_poses(legs: &DynamicTwoLegs, stance: [bool; 2]) -> [LegPose; 2] {
    let [x_b, hip_a, knee_a, hip_b, knee_b] = legs.q();
    let pose = |hip, knee, stance| LegPose {
        angles: JointAngles { hip, knee },
        x_b,
        stance,
    };
    [
        pose(hip_a, knee_a, stance[0]),
        pose(hip_b, knee_b, stance[1]),
    ]
}
