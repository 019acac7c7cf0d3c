//! The mock bench: the model's leg driven by modelled servos, read through modelled sensors,
//! in simulated time.
//!
//! [`MockBench`] implements [`JointActuator`] and [`Sensors`] like the hardware back-ends. A
//! written angle goes through the calibration's quantisation (a hobby servo's whole µs, a
//! Dynamixel's ticks) into a [`ServoModel`] per joint; the servos' output angles are the
//! *commands* of the model's hybrid leg ([`kinematics::Leg`]), so the body moves by the same
//! flight/touchdown/stance/lift-off rule as in `gait`, only with the servos' lag in between.
//! The sensors are computed from the leg ([`SensorModel`]).
//!
//! Time does not pass by itself: the caller moves it with [`MockBench::advance`], and the
//! physics steps at a fixed `physics_dt_s` (1 ms, the CPG's step) inside. So tests, and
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
//! bench.write_angles(JointAngles::new(0.3, 0.8))?;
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

use kinematics::{LegGeometry, LegPose};

pub use sensor_model::{SensorModel, SensorParams};
pub use servo_model::{ServoModel, ServoParams};

use crate::actuator::{Joint, JointActuator, JointAngles};
use crate::calibration::{AngleError, Calibration};
use crate::error::{ErrorKind, ErrorType};
use crate::sensors::{RawSensors, SensorSample, Sensors};

/// Which servos the mock models, which decides how commands are quantised and whether the
/// bench reports measured joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServoKind {
    /// Hobby servos on a Firmata board: whole-µs pulses, no feedback.
    Hobby,
    /// Dynamixel X-series: goal ticks, present position reported.
    Dynamixel,
}

/// How the mock bench is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MockConfig {
    /// The servos' kind.
    pub kind: ServoKind,
    /// The servo model (both joints).
    pub servo: ServoParams,
    /// The sensor models.
    pub sensors: SensorParams,
    /// The leg's geometry (the model's defaults: L1 = L2 = 0.10 m, h = 0.18 m).
    pub leg: LegGeometry,
    /// The physics step (s). Default 0.001.
    pub physics_dt_s: f64,
    /// The joints' angles at power-on (rad); `None` for the calibration's safe pose.
    pub initial_angles: Option<JointAngles>,
    /// The body's position at power-on (m). Default 0.
    pub initial_x_b_m: f64,
    /// The seed of every random number (frame phases, sensor noise).
    pub seed: u64,
}

impl MockConfig {
    /// Hobby servos ([`ServoParams::HOBBY`]) and the default sensors.
    pub fn hobby(seed: u64) -> Self {
        Self {
            kind: ServoKind::Hobby,
            servo: ServoParams::HOBBY,
            sensors: SensorParams::default(),
            leg: LegGeometry::default(),
            physics_dt_s: 0.001,
            initial_angles: None,
            initial_x_b_m: 0.0,
            seed,
        }
    }

    /// Dynamixel servos ([`ServoParams::DYNAMIXEL`]) and the default sensors.
    pub fn dynamixel(seed: u64) -> Self {
        Self {
            kind: ServoKind::Dynamixel,
            servo: ServoParams::DYNAMIXEL,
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
}

impl crate::error::Error for MockError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Angle(_) => ErrorKind::OutOfRange,
            Self::Config { .. } => ErrorKind::Other,
        }
    }
}

/// The in-process bench. See the module docs.
#[derive(Debug, Clone)]
pub struct MockBench {
    calibration: Calibration,
    config: MockConfig,
    servos: [ServoModel; 2],
    leg: kinematics::Leg,
    pose: LegPose,
    sensors: SensorModel,
    /// Simulated time stepped so far (physics steps).
    steps: u64,
    /// Time handed to `advance` but not yet stepped (s).
    carry: f64,
}

fn leg_angles(a: JointAngles) -> kinematics::JointAngles {
    kinematics::JointAngles {
        hip: a.hip,
        knee: a.knee,
    }
}

impl MockBench {
    /// A bench at rest: servos released at `config.initial_angles` (or the safe pose), the
    /// body at `x_b = 0`.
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
        let start = config
            .initial_angles
            .unwrap_or(calibration.safe_pose.angles());
        // Frame phases: one number per servo from the seed (the sensors use seed + 1).
        let phase = |salt: u64| {
            let mixed = config
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(salt);
            (mixed >> 11) as f64 / (1u64 << 53) as f64 * config.servo.frame_s
        };
        let servo = |joint: Joint, salt| {
            let j = calibration.joint(joint);
            ServoModel::new(
                config.servo,
                start.get(joint),
                j.min_rad,
                j.max_rad,
                phase(salt),
            )
        };
        let servos = [servo(Joint::Hip, 1), servo(Joint::Knee, 2)];
        if !config.initial_x_b_m.is_finite() {
            return Err(MockError::Config {
                field: "initial_x_b_m",
                value: config.initial_x_b_m,
                problem: "must be a finite position",
            });
        }
        let mut leg = kinematics::Leg::at(config.leg, config.initial_x_b_m);
        let pose = leg.step(leg_angles(start));
        Ok(Self {
            calibration,
            config,
            servos,
            leg,
            pose,
            sensors: SensorModel::new(config.sensors, config.seed.wrapping_add(1)),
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
        for servo in &mut self.servos {
            servo.step(h);
        }
        self.pose = self.leg.step(leg_angles(self.servo_angles()));
        self.sensors.step(h, &self.calibration, self.pose.x_b);
        self.steps = self.steps.saturating_add(1);
    }

    /// The servos' output angles (rad), the leg's commands.
    pub fn servo_angles(&self) -> JointAngles {
        let [hip, knee] = &self.servos;
        JointAngles::new(hip.angle(), knee.angle())
    }

    /// The leg's actual pose: joint angles (the hip follows the geometry in stance), body
    /// position, contact.
    pub fn pose(&self) -> LegPose {
        self.pose
    }

    /// The true body position `x_b` (m).
    pub fn x_b(&self) -> f64 {
        self.pose.x_b
    }

    /// The leg's actual angles, as a position sensor would report them.
    pub fn measured_angles(&self) -> JointAngles {
        JointAngles::new(self.pose.angles.hip, self.pose.angles.knee)
    }

    /// One servo's model.
    pub fn servo(&self, joint: Joint) -> &ServoModel {
        match joint {
            Joint::Hip => &self.servos[0],
            Joint::Knee => &self.servos[1],
        }
    }

    fn servo_mut(&mut self, joint: Joint) -> &mut ServoModel {
        match joint {
            Joint::Hip => &mut self.servos[0],
            Joint::Knee => &mut self.servos[1],
        }
    }

    /// Commands one joint directly (rad, clamped to its end stops), as an emulator does after
    /// decoding a pulse or a goal position. No limit check and no quantisation.
    pub fn command_joint(&mut self, joint: Joint, angle: f64) {
        self.servo_mut(joint).command(angle);
    }

    /// Turns one joint's torque on or off (a Firmata attach/detach, Torque Enable).
    pub fn set_joint_torque(&mut self, joint: Joint, on: bool) {
        self.servo_mut(joint).set_torque(on);
    }

    /// Freezes (or releases) the IR reading.
    pub fn set_proximity_stuck(&mut self, stuck: bool) {
        self.sensors.set_proximity_stuck(stuck);
    }

    /// The sensor models.
    pub fn sensor_model(&self) -> &SensorModel {
        &self.sensors
    }

    /// The ADC counts of every sensor now (fresh FSR noise on each call).
    pub fn raw_sensors(&mut self) -> RawSensors {
        self.sensors.read(&self.calibration, self.pose.stance)
    }

    /// The angles a written command becomes on the wire: whole µs for hobby servos, whole
    /// ticks for Dynamixels.
    fn quantise(&self, joint: Joint, angle: f64) -> Result<f64, AngleError> {
        let cal = &self.calibration;
        Ok(match self.config.kind {
            ServoKind::Hobby => cal.angle_from_pulse(joint, cal.pulse_us(joint, angle)?),
            ServoKind::Dynamixel => cal.angle_from_ticks(joint, cal.ticks(joint, angle)?),
        })
    }
}

impl ErrorType for MockBench {
    type Error = MockError;
}

impl JointActuator for MockBench {
    /// Checks both angles against the calibrated limits (nothing is sent if either fails),
    /// quantises them as the wire would, and hands them to the servos.
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), MockError> {
        let hip = self.quantise(Joint::Hip, angles.hip)?;
        let knee = self.quantise(Joint::Knee, angles.knee)?;
        self.command_joint(Joint::Hip, hip);
        self.command_joint(Joint::Knee, knee);
        Ok(())
    }

    fn enable_torque(&mut self) -> Result<(), MockError> {
        for joint in Joint::ALL {
            self.set_joint_torque(joint, true);
        }
        Ok(())
    }

    fn release(&mut self) -> Result<(), MockError> {
        for joint in Joint::ALL {
            self.set_joint_torque(joint, false);
        }
        Ok(())
    }

    fn move_to_safe_pose(&mut self) -> Result<(), MockError> {
        self.enable_torque()?;
        self.write_angles(self.calibration.safe_pose.angles())
    }
}

impl Sensors for MockBench {
    /// The sensors now. Measured joint angles are reported for Dynamixel servos only.
    fn read_sample(&mut self) -> Result<SensorSample, MockError> {
        let raw = self.raw_sensors();
        let angles = match self.config.kind {
            ServoKind::Hobby => None,
            ServoKind::Dynamixel => Some(self.measured_angles()),
        };
        Ok(self.calibration.sample(raw, angles))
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
