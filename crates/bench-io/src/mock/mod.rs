//! The mock bench: the leg driven by modelled servos, read through modelled sensors, in
//! simulated time.
//!
//! [`MockBench`] implements [`JointActuator`] and [`Sensors`] like the hardware back-ends. A
//! written angle goes through the calibration's quantisation (a hobby servo's whole µs, a
//! Dynamixel's ticks) to the plant ([`Plant`], [`MockConfig::plant`]):
//!
//! - **Dynamic** (the default): the kinetic model of `docs/dynamics.md`
//!   ([`dynamics::DynamicLeg`]). The quantised command is the reference of its servos, which
//!   *are* the servos: latched once per frame (20 ms for hobby servos, at every physics step
//!   for Dynamixels), torque-limited P control with back-EMF damping, so a step command is
//!   followed at no more than the no-load speed. The carriage has mass and rail friction, so
//!   it coasts after lift-off; the foot presses on and slides over a compliant ground, so it
//!   slips. A released servo exerts no torque but its damping, and the leg sinks under
//!   gravity. The measured angles, `x_b` and stance (contact force above
//!   `contact.stance_force`) are the model's; the FSRs feel its contact normal force (times
//!   the bench's `contact.fsr_gain`: 0 is a dead sensor).
//! - **Kinematic**: a [`ServoModel`] per joint (frame latch, deadband, slew, lag) whose
//!   output angles are the *commands* of the model's hybrid leg ([`kinematics::Leg`]), so the
//!   body moves by the same flight/touchdown/stance/lift-off rule as in `gait`, only with
//!   the servos' lag in between; no gravity, a released servo holds still; the FSRs feel the
//!   body's weight in stance ([`SensorParams::stance_force_n`]).
//! - **Two legs** ([`MockConfig::two_legs`], kinematic plant only: the kinetic model has one
//!   leg): each leg's two servo models drive [`kinematics::TwoLegs`], the simulator's
//!   two-leg plant (one carriage, the leg down longer carries the body, the other foot is
//!   dragged); each foot's FSRs feel the body's weight shared by the feet in stance.
//!
//! The sensors are computed from the plant ([`SensorModel`]).
//!
//! The leg starts at rest, torque off, at `initial_angles` (or the calibration's safe pose);
//! on the dynamic plant, where those angles would put the foot into the ground, the hip
//! swings back (or forward) until the foot rests on it, at the same knee angle.
//!
//! Time does not pass by itself: the caller moves it with [`MockBench::advance`], and the
//! physics steps at a fixed `physics_dt_s` (1 ms, the CPG's step; the dynamic model in
//! substeps of at most [`dynamics::CONVERGED_STEP`]) inside. So tests, and
//! `cpgwalk run --device mock`, run faster than real time and give the same numbers every
//! time; the board emulators advance it by the wall clock.
//!
//! ```
//! use std::time::Duration;
//! use bench_io::mock::{MockBench, MockConfig};
//! use bench_io::{Calibration, JointActuator, JointAngles, Sensors};
//!
//! let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(7))?;
//! bench.enable_torque()?;
//! bench.write_angles(JointAngles::new(0.3, 1.0))?; // the foot stays in the air
//! bench.advance(Duration::from_millis(500));
//! assert!((bench.servo_angles().hip - 0.3).abs() < 0.01);
//! let sample = bench.read_sample()?;
//! // The body is at x_b = 0, 0.70 m from the IR sensor at the rail's end (its noise there is
//! // about 2.5 cm, σ).
//! assert!((sample.proximity_m? - 0.70).abs() < 0.1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod sensor_model;
mod servo_model;

use core::time::Duration;

use dynamics::{DynamicLeg, StepLanes};
use kinematics::{LegGeometry, LegPose};

pub use sensor_model::{SensorModel, SensorParams};
pub use servo_model::{ServoModel, ServoParams};

use joints::{Joint, JointAngles, Joints};

use crate::actuator::JointActuator;
use crate::calibration::{AngleError, Calibration};
use crate::error::{ErrorKind, ErrorType};
use crate::legs::{LegId, Legs};
use crate::sensors::{BenchSample, FOOT_SENSORS, RawSensors, SensorSample, Sensors};

/// Which servos the mock models, which decides how commands are quantised and whether the
/// bench reports measured joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServoKind {
    /// Hobby servos on a Firmata board: whole-µs pulses, no feedback.
    Hobby,
    /// Dynamixel X-series: goal ticks, present position reported.
    Dynamixel,
}

/// What the servos drive: the kinetic model or the kinematic rule.
// A configuration value, built once per bench: `Copy` matters more than its size.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plant {
    /// The kinetic model of this bench (`docs/dynamics.md`): its servos, carriage, links and
    /// foot contact. Slip, servo lag and coasting show.
    Dynamic(dynamics::Bench),
    /// The kinematic hybrid leg (`docs/model.md`) behind these servo models (both joints).
    Kinematic(ServoParams),
}

impl Plant {
    /// The dynamic plant of `kind`'s servos: [`dynamics::Bench::NOMINAL`], whose servos latch
    /// a 50 Hz hobby-servo frame; for Dynamixels (goal positions apply at once) the frame is
    /// 1 ms, the mock's physics step, and the rest as nominal (its 6 rad/s no-load speed is
    /// the XL430's 57 rpm).
    pub fn dynamic(kind: ServoKind) -> Self {
        let mut bench = dynamics::Bench::NOMINAL;
        if kind == ServoKind::Dynamixel {
            bench.servo.frame = 1e-3;
        }
        Self::Dynamic(bench)
    }

    /// The kinematic plant with `kind`'s servo model ([`ServoParams::HOBBY`],
    /// [`ServoParams::DYNAMIXEL`]).
    pub fn kinematic(kind: ServoKind) -> Self {
        Self::Kinematic(match kind {
            ServoKind::Hobby => ServoParams::HOBBY,
            ServoKind::Dynamixel => ServoParams::DYNAMIXEL,
        })
    }

    /// Whether this is the dynamic plant.
    pub fn is_dynamic(&self) -> bool {
        matches!(self, Self::Dynamic(_))
    }
}

/// How the mock bench is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MockConfig {
    /// The servos' kind.
    pub kind: ServoKind,
    /// The plant the servos drive. Default [`Plant::dynamic`] of the kind.
    pub plant: Plant,
    /// The sensor models.
    pub sensors: SensorParams,
    /// The kinematic plant's leg geometry (the model's defaults: L1 = L2 = 0.10 m,
    /// h = 0.18 m); the dynamic plant's is its bench's `links`.
    pub leg: LegGeometry,
    /// The physics step (s). Default 0.001.
    pub physics_dt_s: f64,
    /// The joints' angles at power-on (rad); `None` for the calibration's safe pose.
    pub initial_angles: Option<JointAngles>,
    /// The body's position at power-on (m). Default 0.
    pub initial_x_b_m: f64,
    /// The seed of every random number (the kinematic servos' frame phases, sensor noise).
    pub seed: u64,
    /// A two-leg bench: its hips' positions on the carriage (m from `x_b` along the rail,
    /// `+` ahead; the first leg's, then the second's, as a robot file's `hip_x`). `None`
    /// (the default) is the one-leg bench. Two legs need the kinematic plant.
    pub hips: Option<[f64; 2]>,
}

impl MockConfig {
    /// Hobby servos on the dynamic plant ([`Plant::dynamic`]) and the default sensors.
    pub fn hobby(seed: u64) -> Self {
        Self {
            kind: ServoKind::Hobby,
            plant: Plant::dynamic(ServoKind::Hobby),
            sensors: SensorParams::default(),
            leg: LegGeometry::default(),
            physics_dt_s: 0.001,
            initial_angles: None,
            initial_x_b_m: 0.0,
            seed,
            hips: None,
        }
    }

    /// Dynamixel servos on the dynamic plant ([`Plant::dynamic`]) and the default sensors.
    pub fn dynamixel(seed: u64) -> Self {
        Self {
            kind: ServoKind::Dynamixel,
            plant: Plant::dynamic(ServoKind::Dynamixel),
            ..Self::hobby(seed)
        }
    }

    /// The servos a bench of `protocol` has: hobby servos on Firmata, Dynamixels on a
    /// Dynamixel bus.
    pub fn for_protocol(protocol: crate::Protocol, seed: u64) -> Self {
        match protocol {
            crate::Protocol::Firmata => Self::hobby(seed),
            crate::Protocol::Dynamixel => Self::dynamixel(seed),
        }
    }

    /// The same bench on the kinematic plant, with the servo model of its kind
    /// ([`Plant::kinematic`]).
    pub fn kinematic(self) -> Self {
        Self {
            plant: Plant::kinematic(self.kind),
            ..self
        }
    }

    /// The same bench on the dynamic plant of `bench`.
    pub fn with_dynamics(self, bench: dynamics::Bench) -> Self {
        Self {
            plant: Plant::Dynamic(bench),
            ..self
        }
    }

    /// The same bench with two legs, their hips at `hips` on the carriage (see
    /// [`hips`](Self::hips)), on the kinematic plant of its servos: the simulator's two-leg
    /// plant, `kinematics::TwoLegs`, behind four servo models.
    pub fn two_legs(self, hips: [f64; 2]) -> Self {
        Self {
            hips: Some(hips),
            ..self.kinematic()
        }
    }
}

/// Why the mock refused a call.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MockError {
    /// A commanded angle outside the calibrated limits.
    #[error(transparent)]
    Angle(#[from] AngleError),
    /// The configuration cannot be simulated.
    #[error("mock bench: {field} = {value} {problem}")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// The dynamic plant cannot be built from its bench and the physics step.
    #[error("mock bench: the dynamic plant: {0}")]
    Dynamics(#[from] dynamics::DynamicsError),
    /// A second leg's references for a one-leg bench.
    #[error("mock bench: a second leg's angles were written to a one-leg bench")]
    NoSecondLeg,
}

impl crate::error::Error for MockError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Angle(_) | Self::NoSecondLeg => ErrorKind::OutOfRange,
            Self::Config { .. } | Self::Dynamics(_) => ErrorKind::Other,
        }
    }
}

/// The in-process bench. See the module docs.
#[derive(Debug, Clone)]
pub struct MockBench {
    calibration: Calibration,
    config: MockConfig,
    body: Body,
    /// The (first) leg's pose.
    pose: LegPose,
    /// A two-leg bench's second leg's pose.
    second: Option<LegPose>,
    sensors: SensorModel,
    /// Simulated time stepped so far (physics steps).
    steps: u64,
    /// Time handed to `advance` but not yet stepped (s).
    carry: f64,
}

/// The plant's state.
// One per bench, never moved in a loop: every variant inline.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Body {
    Kinematic {
        servos: Joints<ServoModel>,
        leg: kinematics::Leg,
    },
    Dynamic(DynamicBody),
    /// Two kinematic legs on one carriage, each behind its servo models.
    TwoLegs {
        servos: [Joints<ServoModel>; 2],
        legs: kinematics::TwoLegs,
        /// The carriage at power-on (m): `TwoLegs` starts at `x_b = 0`.
        x0: f64,
    },
}

/// The dynamic plant: the model, what its servos are told, and its last step.
#[derive(Debug, Clone)]
struct DynamicBody {
    leg: DynamicLeg,
    bench: dynamics::Bench,
    /// The commands (rad, clamped to the calibrated limits).
    command: JointAngles,
    torque: Joints<bool>,
    /// The last step's output (`None` before the first).
    last: Option<StepLanes<f64>>,
}

/// A two-leg plant's step: both legs' poses on the carriage at `x0 +` its `x_b`.
fn two_leg_poses(
    legs: &mut kinematics::TwoLegs,
    x0: f64,
    angles: [JointAngles; 2],
) -> (LegPose, LegPose) {
    let [a, b] = angles;
    let [pa, pb] = legs.step([(a.hip, a.knee), (b.hip, b.knee)]);
    let pose = |p: kinematics::PoseLanes<f64>| LegPose {
        angles: JointAngles::new(p.hip, p.knee),
        x_b: x0 + p.x_b,
        stance: p.stance,
    };
    (pose(pa), pose(pb))
}

/// `a`, or where the foot would be in the ground, the same knee with the hip swung until the
/// foot centre is at the ground's height (toward the side the foot points, forward if
/// straight down): a leg at power-on rests on its foot, it does not start inside the ground.
fn resting_angles(bench: &dynamics::Bench, a: JointAngles) -> JointAngles {
    let l = &bench.links;
    let y_f = l.hip_height - l.l1 * libm::cos(a.hip) - l.l2 * libm::cos(a.hip - a.knee);
    if y_f >= 0.0 || y_f.is_nan() {
        return a;
    }
    // Hip to foot: L1 e^{iθ2} + L2 e^{i(θ2 − θ3)} = e^{iθ2} (L1 + L2 e^{−iθ3}), so its
    // length d and its angle from the vertical ψ = θ2 − β.
    let (s3, c3) = (libm::sin(a.knee), libm::cos(a.knee));
    let beta = libm::atan2(l.l2 * s3, l.l1 + l.l2 * c3);
    let d = libm::sqrt(l.l1 * l.l1 + l.l2 * l.l2 + 2.0 * l.l1 * l.l2 * c3);
    // y_f < 0 means d cos ψ > h, so h/d < 1.
    let psi = libm::acos((l.hip_height / d).min(1.0));
    let psi = if a.hip - beta < 0.0 { -psi } else { psi };
    JointAngles::new(psi + beta, a.knee)
}

impl MockBench {
    /// A bench at rest: servos released at `config.initial_angles` (or the safe pose; on the
    /// dynamic plant with the foot on the ground if those angles reach below it), the body at
    /// `config.initial_x_b_m`.
    ///
    /// # Errors
    /// [`MockError::Config`] for a physics step, leg or start position that cannot be
    /// simulated, [`MockError::Dynamics`] for a dynamic bench that cannot (its validation,
    /// or a servo frame that is not a whole number of internal steps).
    pub fn new(calibration: Calibration, config: MockConfig) -> Result<Self, MockError> {
        if !(config.physics_dt_s.is_finite() && config.physics_dt_s > 0.0) {
            return Err(MockError::Config {
                field: "physics_dt_s",
                value: config.physics_dt_s,
                problem: "must be a positive number of seconds",
            });
        }
        if let Err(e) = config.leg.validate() {
            return Err(MockError::Config {
                field: e.field,
                value: e.value,
                problem: "is not a usable leg dimension",
            });
        }
        if !config.initial_x_b_m.is_finite() {
            return Err(MockError::Config {
                field: "initial_x_b_m",
                value: config.initial_x_b_m,
                problem: "must be a finite position",
            });
        }
        let start = config
            .initial_angles
            .unwrap_or(calibration.safe_pose.angles());
        // Frame phases of the kinematic servos: one number per servo from the seed (the
        // sensors use seed + 1), salts 1, 2, … in joint order, the first leg's first.
        let servo = |params: ServoParams, leg: LegId, joint: Joint, angle: f64| {
            let mixed = config
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(2 * leg.index() as u64 + joint as u64 + 1);
            let phase = (mixed >> 11) as f64 / (1u64 << 53) as f64 * params.frame_s;
            let j = *calibration.leg(leg).joint(joint);
            ServoModel::new(params, angle, j.min_rad, j.max_rad, phase)
        };
        let mut second = None;
        let (body, pose) = match (config.plant, config.hips) {
            (Plant::Kinematic(params), None) => {
                let servos =
                    Joints::from_fn(|joint| servo(params, LegId::First, joint, start[joint]));
                let mut leg = kinematics::Leg::at(config.leg, config.initial_x_b_m);
                let pose = leg.step(start);
                (Body::Kinematic { servos, leg }, pose)
            }
            (Plant::Kinematic(params), Some(hips)) => {
                if !hips.iter().all(|x| x.is_finite()) {
                    return Err(MockError::Config {
                        field: "hips",
                        value: hips[0] + hips[1],
                        problem: "must be finite positions on the carriage",
                    });
                }
                let start2 = config
                    .initial_angles
                    .unwrap_or(calibration.leg2.safe_pose.angles());
                let servos = [(LegId::First, start), (LegId::Second, start2)]
                    .map(|(leg, a)| Joints::from_fn(|joint| servo(params, leg, joint, a[joint])));
                let mut legs = kinematics::TwoLegs::new((), config.leg, hips);
                let x0 = config.initial_x_b_m;
                let (pose, pose2) = two_leg_poses(&mut legs, x0, [start, start2]);
                second = Some(pose2);
                (Body::TwoLegs { servos, legs, x0 }, pose)
            }
            (Plant::Dynamic(_), Some(_)) => {
                return Err(MockError::Config {
                    field: "plant",
                    value: f64::NAN,
                    problem: "is the mock's dynamic plant, which has one leg so far: a two-leg \
                              bench runs on the kinematic plant",
                });
            }
            (Plant::Dynamic(bench), None) => {
                let dt = config.physics_dt_s;
                let mut leg = DynamicLeg::new((), &bench, dt, dynamics::substeps_for(dt))?;
                let rest = if start.hip.is_finite() && start.knee.is_finite() {
                    resting_angles(&bench, start)
                } else {
                    calibration.safe_pose.angles()
                };
                leg.set_state([config.initial_x_b_m, rest.hip, rest.knee], [0.0; 3]);
                let torque = Joints::from_fn(|_| false);
                leg.set_torque_enabled(torque.into_array());
                let body = DynamicBody {
                    leg,
                    bench,
                    command: Joints::from_fn(|joint| {
                        let j = calibration.joint(joint);
                        rest[joint].clamp(j.min_rad, j.max_rad)
                    }),
                    torque,
                    last: None,
                };
                let pose = LegPose {
                    angles: rest,
                    x_b: config.initial_x_b_m,
                    // At rest on the ground the contact force is still zero.
                    stance: false,
                };
                (Body::Dynamic(body), pose)
            }
        };
        let mut sensors = SensorModel::new(config.sensors, config.seed.wrapping_add(1));
        if second.is_some() {
            sensors = sensors.with_second_foot();
        }
        Ok(Self {
            calibration,
            config,
            body,
            pose,
            second,
            sensors,
            steps: 0,
            carry: 0.0,
        })
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The configuration.
    pub fn config(&self) -> &MockConfig {
        &self.config
    }

    /// The simulated time stepped so far.
    pub fn time(&self) -> Duration {
        Duration::from_secs_f64(self.steps as f64 * self.config.physics_dt_s)
    }

    /// How many physics steps have run.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Moves simulated time forward by `dt`, in whole physics steps (a remainder carries over
    /// to the next call).
    pub fn advance(&mut self, dt: Duration) {
        let h = self.config.physics_dt_s;
        self.carry += dt.as_secs_f64();
        // A tolerance of 1e-9 steps, so 10 × 1 ms is 10 steps and not 9.
        while self.carry >= h * (1.0 - 1e-9) {
            self.carry -= h;
            self.step(h);
        }
    }

    fn step(&mut self, h: f64) {
        match &mut self.body {
            Body::Kinematic { servos, leg } => {
                for joint in Joint::ALL {
                    servos[joint].step(h);
                }
                self.pose = leg.step(servos.as_ref().map(ServoModel::angle));
            }
            Body::TwoLegs { servos, legs, x0 } => {
                for leg in servos.iter_mut() {
                    for joint in Joint::ALL {
                        leg[joint].step(h);
                    }
                }
                let angles = servos.each_ref().map(|s| s.as_ref().map(ServoModel::angle));
                let (pose, second) = two_leg_poses(legs, *x0, angles);
                self.pose = pose;
                self.second = Some(second);
            }
            Body::Dynamic(body) => {
                let out = body.leg.step(body.command.hip, body.command.knee);
                self.pose = LegPose {
                    angles: JointAngles {
                        hip: out.q[1],
                        knee: out.q[2],
                    },
                    x_b: out.q[0],
                    stance: out.stance,
                };
                body.last = Some(out);
            }
        }
        self.sensors.step(h, &self.calibration, self.pose.x_b);
        self.steps = self.steps.saturating_add(1);
    }

    /// The servos' output angles (rad): on the kinematic plant the servo models' outputs
    /// (the leg's commands), on the dynamic plant the joints' angles (the servo shaft is the
    /// joint).
    pub fn servo_angles(&self) -> JointAngles {
        match &self.body {
            Body::Kinematic { servos, .. } => servos.as_ref().map(ServoModel::angle),
            Body::TwoLegs { servos, .. } => servos[0].as_ref().map(ServoModel::angle),
            Body::Dynamic(_) => self.measured_angles(),
        }
    }

    /// The last angles the (first leg's) servos were commanded (rad, clamped to the
    /// calibrated limits).
    pub fn commanded(&self) -> JointAngles {
        match &self.body {
            Body::Kinematic { servos, .. } => servos.as_ref().map(ServoModel::commanded),
            Body::TwoLegs { servos, .. } => servos[0].as_ref().map(ServoModel::commanded),
            Body::Dynamic(body) => body.command,
        }
    }

    /// How many legs the bench has (1 or 2).
    pub fn leg_count(&self) -> usize {
        if self.second.is_some() { 2 } else { 1 }
    }

    /// A leg's actual pose (`None` for the second leg of a one-leg bench).
    pub fn leg_pose(&self, leg: LegId) -> Option<LegPose> {
        match leg {
            LegId::First => Some(self.pose),
            LegId::Second => self.second,
        }
    }

    /// The last angles a leg's servos were commanded (`None` for a leg the bench lacks).
    pub fn leg_commanded(&self, leg: LegId) -> Option<JointAngles> {
        match (&self.body, leg) {
            (_, LegId::First) => Some(self.commanded()),
            (Body::TwoLegs { servos, .. }, LegId::Second) => {
                Some(servos[1].as_ref().map(ServoModel::commanded))
            }
            _ => None,
        }
    }

    /// The (first) leg's actual pose: joint angles (on the kinematic plant the hip follows
    /// the geometry in stance), body position, contact.
    pub fn pose(&self) -> LegPose {
        self.pose
    }

    /// The true body position `x_b` (m).
    pub fn x_b(&self) -> f64 {
        self.pose.x_b
    }

    /// The leg's actual angles, as a position sensor would report them.
    pub fn measured_angles(&self) -> JointAngles {
        self.pose.angles
    }

    /// One servo's model on the kinematic plant (`None` on the dynamic one, whose servos are
    /// part of [`dynamic_leg`](Self::dynamic_leg)).
    pub fn servo(&self, joint: Joint) -> Option<&ServoModel> {
        match &self.body {
            Body::Kinematic { servos, .. } => Some(&servos[joint]),
            Body::TwoLegs { servos, .. } => Some(&servos[0][joint]),
            Body::Dynamic(_) => None,
        }
    }

    /// Swaps the dynamic plant's bench for `bench`, keeping the carriage's and the leg's
    /// state, the servo commands and the torque (the servos' frame latch starts again): the emulator's trial-to-trial variation
    /// (`cpgwalk emulate --vary-every S`). The kinematic plant has no bench: an error.
    ///
    /// # Errors
    /// [`MockError::Dynamics`] when `bench` cannot be stepped at the mock's step,
    /// [`MockError::Config`] for the kinematic plant.
    pub fn set_dynamics(&mut self, bench: dynamics::Bench) -> Result<(), MockError> {
        let dt = self.config.physics_dt_s;
        let Body::Dynamic(body) = &mut self.body else {
            return Err(MockError::Config {
                field: "plant",
                value: f64::NAN,
                problem: "is the kinematic plant, which has no dynamics bench to vary",
            });
        };
        let mut leg = DynamicLeg::new((), &bench, dt, dynamics::substeps_for(dt))?;
        leg.set_state(body.leg.q(), body.leg.v());
        leg.set_torque_enabled(body.torque.into_array());
        body.leg = leg;
        body.bench = bench;
        Ok(())
    }

    /// The dynamic plant's model (`None` on the kinematic plant).
    pub fn dynamic_leg(&self) -> Option<&DynamicLeg> {
        match &self.body {
            Body::Kinematic { .. } | Body::TwoLegs { .. } => None,
            Body::Dynamic(body) => Some(&body.leg),
        }
    }

    /// The dynamic plant's last step: state, contact forces, servo torques and references
    /// (`None` on the kinematic plant and before the first step).
    pub fn dynamic_step(&self) -> Option<&StepLanes<f64>> {
        match &self.body {
            Body::Kinematic { .. } | Body::TwoLegs { .. } => None,
            Body::Dynamic(body) => body.last.as_ref(),
        }
    }

    /// The dynamic plant's foot contact normal force (N; 0 before the first step), what the
    /// FSRs feel; `None` on the kinematic plant.
    pub fn contact_normal_n(&self) -> Option<f64> {
        match &self.body {
            Body::Kinematic { .. } | Body::TwoLegs { .. } => None,
            Body::Dynamic(body) => Some(body.last.map_or(0.0, |s| s.normal)),
        }
    }

    /// The dynamic plant's foot slip: the speed along the rail of the foot sphere's lowest
    /// point (m/s, `J_t q̇` of `docs/dynamics.md`), zero when the foot sticks; `None` on the
    /// kinematic plant, whose stance foot is pinned.
    pub fn foot_slip_m_s(&self) -> Option<f64> {
        let Body::Dynamic(body) = &self.body else {
            return None;
        };
        let l = &body.bench.links;
        let [_, th2, th3] = body.leg.q();
        let [vx, v2, v3] = body.leg.v();
        let shank = l.l2 * libm::cos(th2 - th3) + l.foot_radius;
        Some(vx + (l.l1 * libm::cos(th2) + shank) * v2 - shank * v3)
    }

    /// Commands one joint directly (rad, clamped to its end stops; non-finite angles are
    /// ignored), as an emulator does after decoding a pulse or a goal position. No limit
    /// check and no quantisation. The first leg's; [`command_leg`](Self::command_leg) for
    /// another.
    pub fn command_joint(&mut self, joint: Joint, angle: f64) {
        self.command_leg(LegId::First, joint, angle);
    }

    /// [`command_joint`](Self::command_joint) of a leg's joint (a leg the bench lacks is
    /// ignored).
    pub fn command_leg(&mut self, leg: LegId, joint: Joint, angle: f64) {
        match (&mut self.body, leg) {
            (Body::Kinematic { servos, .. }, LegId::First) => servos[joint].command(angle),
            (Body::TwoLegs { servos, .. }, leg) => servos[leg.index()][joint].command(angle),
            (Body::Dynamic(body), LegId::First) if angle.is_finite() => {
                let j = self.calibration.joint(joint);
                body.command[joint] = angle.clamp(j.min_rad, j.max_rad);
            }
            _ => {}
        }
    }

    /// Turns one joint's torque on or off (a Firmata attach/detach, Torque Enable): the
    /// first leg's.
    pub fn set_joint_torque(&mut self, joint: Joint, on: bool) {
        self.set_leg_torque(LegId::First, joint, on);
    }

    /// [`set_joint_torque`](Self::set_joint_torque) of a leg's joint (a leg the bench lacks
    /// is ignored).
    pub fn set_leg_torque(&mut self, leg: LegId, joint: Joint, on: bool) {
        match (&mut self.body, leg) {
            (Body::Kinematic { servos, .. }, LegId::First) => servos[joint].set_torque(on),
            (Body::TwoLegs { servos, .. }, leg) => servos[leg.index()][joint].set_torque(on),
            (Body::Dynamic(body), LegId::First) => {
                body.torque[joint] = on;
                body.leg.set_torque_enabled(body.torque.into_array());
            }
            _ => {}
        }
    }

    /// Whether one (first-leg) joint's torque is on.
    pub fn joint_torque(&self, joint: Joint) -> bool {
        self.leg_torque(LegId::First, joint)
    }

    /// Whether a leg's joint's torque is on (`false` for a leg the bench lacks).
    pub fn leg_torque(&self, leg: LegId, joint: Joint) -> bool {
        match (&self.body, leg) {
            (Body::Kinematic { servos, .. }, LegId::First) => servos[joint].torque(),
            (Body::TwoLegs { servos, .. }, leg) => servos[leg.index()][joint].torque(),
            (Body::Dynamic(body), LegId::First) => body.torque[joint],
            _ => false,
        }
    }

    /// Freezes (or releases) the IR reading.
    pub fn set_proximity_stuck(&mut self, stuck: bool) {
        self.sensors.set_proximity_stuck(stuck);
    }

    /// The sensor models.
    pub fn sensor_model(&self) -> &SensorModel {
        &self.sensors
    }

    /// The ADC counts of every sensor now (fresh FSR noise on each call): the IR and the
    /// first leg's FSRs. On the dynamic plant the FSRs feel the contact normal force, on the
    /// kinematic one the body's weight in stance; on two legs see
    /// [`raw_legs`](Self::raw_legs).
    pub fn raw_sensors(&mut self) -> RawSensors {
        self.raw_legs().0
    }

    /// The ADC counts of every sensor of every leg now: the IR and the first leg's FSRs, and
    /// a two-leg bench's second leg's FSRs. On the dynamic plant the FSRs feel its bench's
    /// `contact.fsr_gain` times the contact normal force (0 for a dead sensor,
    /// `benches/damage/dead-fsr.toml`). Each foot in stance carries an equal share of the
    /// body's weight ([`SensorParams::stance_force_n`]).
    pub fn raw_legs(&mut self) -> (RawSensors, Option<[u16; FOOT_SENSORS]>) {
        if let Body::Dynamic(body) = &self.body {
            // What the FSRs feel of the contact force: `contact.fsr_gain` of it (0: dead).
            let normal = body.last.map_or(0.0, |s| s.normal);
            let load = normal * body.bench.contact.fsr_gain;
            return (self.sensors.read_load(&self.calibration, load), None);
        }
        let Some(second) = self.second else {
            return (self.sensors.read(&self.calibration, self.pose.stance), None);
        };
        let stance = [self.pose.stance, second.stance];
        let down = stance.iter().filter(|&&s| s).count().max(1) as f64;
        let weight = self.sensors.params().stance_force_n;
        let loads = stance.map(|s| if s { weight / down } else { 0.0 });
        let (raw, feet) = self.sensors.read_feet(&self.calibration, loads);
        (raw, Some(feet))
    }

    /// The angles a written command becomes on the wire: whole µs for hobby servos, whole
    /// ticks for Dynamixels.
    fn quantise(&self, leg: LegId, joint: Joint, angle: f64) -> Result<f64, AngleError> {
        let cal = &self.calibration;
        Ok(match self.config.kind {
            ServoKind::Hobby => {
                cal.leg_angle_from_pulse(leg, joint, cal.leg_pulse_us(leg, joint, angle)?)
            }
            ServoKind::Dynamixel => {
                cal.leg_angle_from_ticks(leg, joint, cal.leg_ticks(leg, joint, angle)?)
            }
        })
    }

    /// A leg's angles as the wire carries them, every joint checked first.
    fn quantise_leg(&self, leg: LegId, angles: JointAngles) -> Result<JointAngles, AngleError> {
        let mut wire = angles;
        for joint in Joint::ALL {
            wire[joint] = self.quantise(leg, joint, angles[joint])?;
        }
        Ok(wire)
    }

    /// Every leg's safe pose.
    fn safe_poses(&self) -> Legs<JointAngles> {
        Legs {
            first: self.calibration.safe_pose.angles(),
            second: self
                .second
                .map(|_| self.calibration.leg2.safe_pose.angles()),
        }
    }
}

impl ErrorType for MockBench {
    type Error = MockError;
}

impl JointActuator for MockBench {
    /// Checks both (first-leg) angles against the calibrated limits (nothing is sent if
    /// either fails), quantises them as the wire would, and hands them to the servos.
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), MockError> {
        let wire = self.quantise_leg(LegId::First, angles)?;
        for (joint, &angle) in wire.iter() {
            self.command_joint(joint, angle);
        }
        Ok(())
    }

    /// Every leg's angles, all checked before any is handed to the servos.
    fn write_legs(&mut self, refs: Legs<JointAngles>) -> Result<(), MockError> {
        if refs.second.is_some() && self.second.is_none() {
            return Err(MockError::NoSecondLeg);
        }
        let mut wire = refs;
        for (leg, angles) in wire.iter_mut() {
            *angles = self.quantise_leg(leg, *angles)?;
        }
        for (leg, angles) in wire.iter() {
            for (joint, &angle) in angles.iter() {
                self.command_leg(leg, joint, angle);
            }
        }
        Ok(())
    }

    fn enable_torque(&mut self) -> Result<(), MockError> {
        for leg in LegId::ALL {
            for joint in Joint::ALL {
                self.set_leg_torque(leg, joint, true);
            }
        }
        Ok(())
    }

    fn release(&mut self) -> Result<(), MockError> {
        for leg in LegId::ALL {
            for joint in Joint::ALL {
                self.set_leg_torque(leg, joint, false);
            }
        }
        Ok(())
    }

    fn move_to_safe_pose(&mut self) -> Result<(), MockError> {
        self.enable_torque()?;
        self.write_legs(self.safe_poses())
    }
}

impl Sensors for MockBench {
    /// The sensors now (the IR and the first leg). Measured joint angles are reported for
    /// Dynamixel servos only.
    fn read_sample(&mut self) -> Result<SensorSample, MockError> {
        Ok(self.read_legs()?.sample)
    }

    /// Every sensor of every leg now.
    fn read_legs(&mut self) -> Result<BenchSample, MockError> {
        let (raw, second_feet) = self.raw_legs();
        let measured = |pose: LegPose| match self.config.kind {
            ServoKind::Hobby => None,
            ServoKind::Dynamixel => Some(pose.angles),
        };
        let sample = self.calibration.sample(raw, measured(self.pose));
        let second = match (second_feet, self.second) {
            (Some(feet), Some(pose)) => Some(self.calibration.leg_sample(feet, measured(pose))),
            _ => None,
        };
        Ok(BenchSample { sample, second })
    }
}

impl crate::LinkHealth for MockBench {
    /// Physics steps: the mock's sensors are fresh at every step.
    fn fresh_readings(&self) -> u64 {
        self.steps()
    }

    /// Always 0: there is no wire.
    fn garbage(&self) -> u64 {
        0
    }
}
