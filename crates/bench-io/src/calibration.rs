//! The bench calibration: pins and IDs, servo pulse ranges, joint offsets and limits, and the
//! sensor curves — with conversions both ways and validation.
//!
//! A calibration is written as TOML (see the crate README for a complete file). Every field
//! has a documented default, so an empty file is the stock bench: hip servo on pin 9, knee on
//! 10, the Sharp IR on A0, the FSRs on A1 and A2, Dynamixel IDs 1 and 2 at 57600 baud. Unknown
//! fields are rejected, so a typo is an error rather than a silently ignored setting.
//!
//! The file has what every bench shares (`[hip]`, `[knee]`, `[safe_pose]`, `[adc]`,
//! `[proximity]`, `[fsr]`, `[rail]`, `[feedback]`) and one section per protocol (`[firmata]`,
//! `[dynamixel]`, each a [`ProtocolSection`]). [`Calibration::validate_for`] checks the shared
//! part and the section of the bench's [`Protocol`] only, so a Dynamixel bench is never held
//! to hobby-servo pulse ranges; [`Calibration::validate`] checks every section.
//!
//! A two-leg bench's second leg has its own joints and safe pose (`[leg2.hip]`, `[leg2.knee]`,
//! `[leg2.safe_pose]`, defaults as the first leg's) and its own wiring in each section
//! (`[firmata.leg2]`: servos on pins 11 and 12, FSRs on A3 and A4; `[dynamixel.leg2]`: IDs 3
//! and 4, its FSRs on the sensor node's A3 and A4). The first leg's keys mean what they always
//! have. Only [`Calibration::validate_for_legs`] with two legs checks the second leg, so a
//! one-leg file is never refused for it.
//!
//! Conversions go both ways because the host needs *reading → quantity* and the mock bench
//! and board emulators need *quantity → reading*:
//!
//! | quantity | to the wire | from the wire |
//! |---|---|---|
//! | joint angle | [`Calibration::pulse_us`], [`Calibration::ticks`] | [`Calibration::angle_from_pulse`], [`Calibration::angle_from_ticks`] |
//! | IR distance | [`Calibration::proximity_counts`] | [`Calibration::sample`] |
//! | foot force | [`Calibration::fsr_counts`] | [`Calibration::sample`] |

use serde::{Deserialize, Serialize};

use joints::{Joint, JointAngles};

use crate::curves::{Adc, CurveError, FsrCurve, SharpCurve};
use crate::dynamixel;
use crate::firmata;
use crate::legs::{LegId, MAX_LEGS};
use crate::sensors::{FOOT_SENSORS, LegSample, RawSensors, SensorSample};

/// Which way a joint turns relative to its servo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// A positive model angle turns the servo positive (longer pulse, more ticks).
    #[default]
    Normal,
    /// A positive model angle turns the servo negative.
    Reversed,
}

impl Direction {
    /// `+1.0` or `-1.0`.
    pub const fn sign(self) -> f64 {
        match self {
            Self::Normal => 1.0,
            Self::Reversed => -1.0,
        }
    }
}

/// How one joint maps onto its servo, and how far and fast it may move.
///
/// `servo angle = sign(direction) · (model angle − zero_offset_rad)`; the servo angle is 0 at
/// the pulse's `center_us` or the Dynamixel's centre tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointCalibration {
    /// The model angle (rad) at the servo's centre. Default 0.
    pub zero_offset_rad: f64,
    /// Whether the servo turns with or against the model angle. Default `"normal"`.
    pub direction: Direction,
    /// The lowest commandable model angle (rad). Default −1.5 (inside a 180° servo's travel).
    pub min_rad: f64,
    /// The highest commandable model angle (rad). Default 1.5.
    pub max_rad: f64,
    /// The fastest allowed command change (rad/s). Default 8.0, below an SG90's no-load
    /// 10.5 rad/s (0.1 s/60°).
    pub max_rate_rad_s: f64,
}

impl Default for JointCalibration {
    fn default() -> Self {
        Self {
            zero_offset_rad: 0.0,
            direction: Direction::Normal,
            min_rad: -1.5,
            max_rad: 1.5,
            max_rate_rad_s: 8.0,
        }
    }
}

/// A joint angle that cannot be commanded.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AngleError {
    /// The angle is NaN or infinite.
    #[error("{}{joint} angle {angle} is not a finite number", leg.key_prefix())]
    NotFinite {
        /// The leg.
        leg: LegId,
        /// The joint.
        joint: Joint,
        /// The angle (rad).
        angle: f64,
    },
    /// The angle is outside the joint's calibrated limits.
    #[error(
        "{p}{joint} angle {angle} rad is outside its limits {min}..={max} rad; \
         limit the command or widen {p}{joint}.min_rad/max_rad",
        p = leg.key_prefix()
    )]
    OutOfLimits {
        /// The leg.
        leg: LegId,
        /// The joint.
        joint: Joint,
        /// The angle (rad).
        angle: f64,
        /// The joint's `min_rad`.
        min: f64,
        /// The joint's `max_rad`.
        max: f64,
    },
}

impl AngleError {
    /// The same error, of `leg`'s joint.
    pub const fn on_leg(self, leg: LegId) -> Self {
        match self {
            Self::NotFinite { joint, angle, .. } => Self::NotFinite { leg, joint, angle },
            Self::OutOfLimits {
                joint,
                angle,
                min,
                max,
                ..
            } => Self::OutOfLimits {
                leg,
                joint,
                angle,
                min,
                max,
            },
        }
    }
}

impl crate::error::Error for AngleError {
    fn kind(&self) -> crate::ErrorKind {
        crate::ErrorKind::OutOfRange
    }
}

impl JointCalibration {
    /// The servo angle (rad, 0 at the servo's centre) for a model angle.
    pub fn servo_angle(&self, model_rad: f64) -> f64 {
        self.direction.sign() * (model_rad - self.zero_offset_rad)
    }

    /// The model angle for a servo angle (the inverse of [`servo_angle`](Self::servo_angle)).
    pub fn model_angle(&self, servo_rad: f64) -> f64 {
        self.zero_offset_rad + self.direction.sign() * servo_rad
    }

    /// Checks that a model angle is finite and inside `min_rad..=max_rad` (the error names
    /// the first leg's joint; [`AngleError::on_leg`] names another's).
    pub fn check(&self, joint: Joint, angle: f64) -> Result<f64, AngleError> {
        if !angle.is_finite() {
            Err(AngleError::NotFinite {
                leg: LegId::First,
                joint,
                angle,
            })
        } else if angle < self.min_rad || angle > self.max_rad {
            Err(AngleError::OutOfLimits {
                leg: LegId::First,
                joint,
                angle,
                min: self.min_rad,
                max: self.max_rad,
            })
        } else {
            Ok(angle)
        }
    }

    /// The command to send after `previous` when the controller wants `target`, `dt` seconds
    /// later: moved toward `target` by at most `max_rate_rad_s · dt`, then clamped to the
    /// limits. A non-finite `target` holds `previous` (clamped).
    pub fn limit(&self, previous: f64, target: f64, dt: f64) -> f64 {
        let prev = if previous.is_finite() {
            previous
        } else {
            self.zero_offset_rad
        };
        let step = (self.max_rate_rad_s * dt.max(0.0)).max(0.0);
        let next = if target.is_finite() {
            target.clamp(prev - step, prev + step)
        } else {
            prev
        };
        next.clamp(self.min_rad, self.max_rad)
    }
}

/// The pose the leg goes to before it is released: foot lifted clear of the ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafePose {
    /// Hip angle (rad). Default 0 (thigh vertical).
    pub hip_rad: f64,
    /// Knee angle (rad). Default 1.0: with the model's L1 = L2 = 0.10 m the foot then reaches
    /// 0.154 m down, above the ground at h = 0.18 m.
    pub knee_rad: f64,
}

impl Default for SafePose {
    fn default() -> Self {
        Self {
            hip_rad: 0.0,
            knee_rad: 1.0,
        }
    }
}

impl SafePose {
    /// The pose as joint angles.
    pub const fn angles(&self) -> JointAngles {
        JointAngles {
            hip: self.hip_rad,
            knee: self.knee_rad,
        }
    }
}

/// One leg's joints and safe pose. The first leg's are the file's `[hip]`, `[knee]` and
/// `[safe_pose]`; a two-leg bench's second leg's are `[leg2.hip]`, `[leg2.knee]` and
/// `[leg2.safe_pose]` ([`Calibration::leg2`]), with the same defaults. Measure each servo:
/// the second leg's may be mounted mirrored (`direction = "reversed"`) or offset.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LegCalibration {
    /// The hip joint.
    pub hip: JointCalibration,
    /// The knee joint.
    pub knee: JointCalibration,
    /// Where the leg goes before release.
    pub safe_pose: SafePose,
}

impl LegCalibration {
    /// The calibration of one joint.
    pub const fn joint(&self, joint: Joint) -> &JointCalibration {
        match joint {
            Joint::Hip => &self.hip,
            Joint::Knee => &self.knee,
        }
    }
}

/// A hobby servo's pulse range and scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServoPulse {
    /// Shortest pulse (µs), sent in SERVO_CONFIG. Default 544 (Servo library). StandardFirmata
    /// stores it in an int8 as `(544 − min)/4`, so it must be in 36..=1056.
    pub min_us: u16,
    /// Longest pulse (µs), sent in SERVO_CONFIG. Default 2400 (Servo library); must be in
    /// 1892..=2912.
    pub max_us: u16,
    /// The pulse at servo angle 0 (µs). Default 1472, the middle of 544–2400 (the Servo
    /// library's 90°).
    pub center_us: f64,
    /// Pulse change per radian of servo angle (µs/rad). Default 590.78 = 1856 µs / π, the
    /// Servo library's mapping of 0–180° onto 544–2400 µs.
    pub us_per_rad: f64,
}

impl Default for ServoPulse {
    fn default() -> Self {
        Self {
            min_us: firmata::SERVO_DEFAULT_MIN_US,
            max_us: firmata::SERVO_DEFAULT_MAX_US,
            center_us: 1472.0,
            us_per_rad: 1856.0 / core::f64::consts::PI,
        }
    }
}

impl ServoPulse {
    /// The pulse (µs, unrounded) for a servo angle (rad).
    pub fn pulse_us(&self, servo_rad: f64) -> f64 {
        self.center_us + servo_rad * self.us_per_rad
    }

    /// The servo angle (rad) for a pulse (µs).
    pub fn servo_angle(&self, pulse_us: f64) -> f64 {
        (pulse_us - self.center_us) / self.us_per_rad
    }

    /// The pulses a host can actually send: from `max(min_us, 544)` (StandardFirmata reads
    /// smaller values as degrees) to `max_us`.
    pub fn writable_range(&self) -> (u16, u16) {
        (
            self.min_us.max(firmata::SERVO_MICROSECONDS_THRESHOLD),
            self.max_us,
        )
    }
}

/// How the bench is wired to a StandardFirmata board.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FirmataCalibration {
    /// Serial rate. Default 57600 (StandardFirmata).
    pub baud: u32,
    /// The hip servo's pin. Default 9.
    pub hip_pin: u8,
    /// The knee servo's pin. Default 10.
    pub knee_pin: u8,
    /// The Sharp IR sensor's analog channel. Default 0 (A0).
    pub proximity_channel: u8,
    /// The foot FSRs' analog channels. Default `[1, 2]` (A1, A2).
    pub fsr_channels: [u8; FOOT_SENSORS],
    /// Analog sampling interval (ms). Default 2 with one leg: three channels then use 78 % of
    /// 57600 baud (StandardFirmata's own default is 19); 4 with two legs, whose five channels
    /// then use 65 % ([`sampling_interval_ms_for`](Self::sampling_interval_ms_for)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling_interval_ms: Option<u16>,
    /// How long to wait for the board to answer after opening the port (ms). Default 5000:
    /// opening resets an Uno, and the bootloader takes 1–2 s (pyfirmata waits 5 s).
    pub handshake_timeout_ms: u32,
    /// The hip servo's pulses.
    pub hip_servo: ServoPulse,
    /// The knee servo's pulses.
    pub knee_servo: ServoPulse,
    /// A two-leg bench's second leg on the same board (`[firmata.leg2]`).
    pub leg2: FirmataLegWiring,
}

impl Default for FirmataCalibration {
    fn default() -> Self {
        Self {
            baud: firmata::DEFAULT_BAUD,
            hip_pin: 9,
            knee_pin: 10,
            proximity_channel: 0,
            fsr_channels: [1, 2],
            sampling_interval_ms: None,
            handshake_timeout_ms: 5000,
            hip_servo: ServoPulse::default(),
            knee_servo: ServoPulse::default(),
            leg2: FirmataLegWiring::default(),
        }
    }
}

/// One leg's servos and FSRs on a StandardFirmata board. The first leg's are
/// [`FirmataCalibration`]'s own `hip_pin`, `knee_pin`, `fsr_channels`, `hip_servo` and
/// `knee_servo`; a two-leg bench's second leg's are `[firmata.leg2]`'s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FirmataLegWiring {
    /// The hip servo's pin. Default 11 (the second leg's).
    pub hip_pin: u8,
    /// The knee servo's pin. Default 12 (the second leg's).
    pub knee_pin: u8,
    /// The foot FSRs' analog channels. Default `[3, 4]` (A3, A4: the second leg's).
    pub fsr_channels: [u8; FOOT_SENSORS],
    /// The hip servo's pulses.
    pub hip_servo: ServoPulse,
    /// The knee servo's pulses.
    pub knee_servo: ServoPulse,
}

impl Default for FirmataLegWiring {
    fn default() -> Self {
        Self {
            hip_pin: 11,
            knee_pin: 12,
            fsr_channels: [3, 4],
            hip_servo: ServoPulse::default(),
            knee_servo: ServoPulse::default(),
        }
    }
}

impl FirmataLegWiring {
    /// The servo pin of a joint.
    pub const fn pin(&self, joint: Joint) -> u8 {
        match joint {
            Joint::Hip => self.hip_pin,
            Joint::Knee => self.knee_pin,
        }
    }

    /// The pulse calibration of a joint's servo.
    pub const fn servo(&self, joint: Joint) -> &ServoPulse {
        match joint {
            Joint::Hip => &self.hip_servo,
            Joint::Knee => &self.knee_servo,
        }
    }
}

impl FirmataCalibration {
    /// The servo pin of a joint of the first leg.
    pub const fn pin(&self, joint: Joint) -> u8 {
        self.wiring(LegId::First).pin(joint)
    }

    /// The pulse calibration of a joint's servo of the first leg.
    pub const fn servo(&self, joint: Joint) -> ServoPulse {
        *self.wiring(LegId::First).servo(joint)
    }

    /// One leg's servos and FSRs: the first leg's from this section's own keys, the second's
    /// from `[firmata.leg2]`.
    pub const fn wiring(&self, leg: LegId) -> FirmataLegWiring {
        match leg {
            LegId::First => FirmataLegWiring {
                hip_pin: self.hip_pin,
                knee_pin: self.knee_pin,
                fsr_channels: self.fsr_channels,
                hip_servo: self.hip_servo,
                knee_servo: self.knee_servo,
            },
            LegId::Second => self.leg2,
        }
    }

    /// The sampling interval (ms) of a bench of `legs` legs: `sampling_interval_ms`, or by
    /// default 2 ms for one leg and 4 ms for two (five channels at 2 ms would need 7500
    /// bytes/s, more than 57600 baud carries).
    pub const fn sampling_interval_ms_for(&self, legs: usize) -> u16 {
        match self.sampling_interval_ms {
            Some(ms) => ms,
            None if legs >= 2 => 4,
            None => 2,
        }
    }
}

/// How the bench is wired to Dynamixel servos (Protocol 2.0, position mode).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamixelCalibration {
    /// Serial rate; must be one the X series supports. Default 57600 (the servos' factory
    /// rate; ≥ 1 000 000 is needed for a fast loop).
    pub baud: u32,
    /// The hip servo's ID. Default 1.
    pub hip_id: u8,
    /// The knee servo's ID. Default 2.
    pub knee_id: u8,
    /// Ticks added to the centre (2048) for the hip's servo angle 0. Default 0.
    pub hip_tick_offset: i32,
    /// Ticks added to the centre (2048) for the knee's servo angle 0. Default 0.
    pub knee_tick_offset: i32,
    /// How long to wait for a status packet (ms). Default 100.
    pub timeout_ms: u32,
    /// The ID of the sensor node on the same bus (an OpenRB-150 or an Arduino running a
    /// Dynamixel2Arduino slave sketch) that serves the IR and FSR counts; see
    /// [`dynamixel::sensor_node`]. Default 100.
    pub sensor_id: u8,
    /// A two-leg bench's second leg on the same bus (`[dynamixel.leg2]`); its FSRs are the
    /// sensor node's third and fourth ([`dynamixel::sensor_node::SENSORS_TWO_LEGS`]).
    pub leg2: DynamixelLegWiring,
}

impl Default for DynamixelCalibration {
    fn default() -> Self {
        Self {
            baud: dynamixel::DEFAULT_BAUD,
            hip_id: 1,
            knee_id: 2,
            hip_tick_offset: 0,
            knee_tick_offset: 0,
            timeout_ms: 100,
            sensor_id: 100,
            leg2: DynamixelLegWiring::default(),
        }
    }
}

/// One leg's servos on a Dynamixel bus. The first leg's are [`DynamixelCalibration`]'s own
/// `hip_id`, `knee_id` and tick offsets; a two-leg bench's second leg's are
/// `[dynamixel.leg2]`'s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamixelLegWiring {
    /// The hip servo's ID. Default 3 (the second leg's).
    pub hip_id: u8,
    /// The knee servo's ID. Default 4 (the second leg's).
    pub knee_id: u8,
    /// Ticks added to the centre (2048) for the hip's servo angle 0. Default 0.
    pub hip_tick_offset: i32,
    /// Ticks added to the centre (2048) for the knee's servo angle 0. Default 0.
    pub knee_tick_offset: i32,
}

impl Default for DynamixelLegWiring {
    fn default() -> Self {
        Self {
            hip_id: 3,
            knee_id: 4,
            hip_tick_offset: 0,
            knee_tick_offset: 0,
        }
    }
}

impl DynamixelLegWiring {
    /// The ID of a joint's servo.
    pub const fn id(&self, joint: Joint) -> u8 {
        match joint {
            Joint::Hip => self.hip_id,
            Joint::Knee => self.knee_id,
        }
    }

    /// The tick offset of a joint's servo.
    pub const fn tick_offset(&self, joint: Joint) -> i32 {
        match joint {
            Joint::Hip => self.hip_tick_offset,
            Joint::Knee => self.knee_tick_offset,
        }
    }
}

impl DynamixelCalibration {
    /// The ID of a joint's servo of the first leg.
    pub const fn id(&self, joint: Joint) -> u8 {
        self.wiring(LegId::First).id(joint)
    }

    /// The tick offset of a joint's servo of the first leg.
    pub const fn tick_offset(&self, joint: Joint) -> i32 {
        self.wiring(LegId::First).tick_offset(joint)
    }

    /// One leg's servos: the first leg's from this section's own keys, the second's from
    /// `[dynamixel.leg2]`.
    pub const fn wiring(&self, leg: LegId) -> DynamixelLegWiring {
        match leg {
            LegId::First => DynamixelLegWiring {
                hip_id: self.hip_id,
                knee_id: self.knee_id,
                hip_tick_offset: self.hip_tick_offset,
                knee_tick_offset: self.knee_tick_offset,
            },
            LegId::Second => self.leg2,
        }
    }
}

/// Where the IR proximity sensor sits on the rail.
///
/// The sensor is fixed at the rail's far end, at `ir_sensor_x_m` in the model's `x` (the body
/// starts at `x_b = 0` and walks toward `+x`), and looks back along the rail at the body. So
/// the distance it reads is `ir_sensor_x_m − x_b`, and `x_b = ir_sensor_x_m − distance`. With
/// the default 0.70 m the body at the start reads 70 cm, and the Sharp's 10–80 cm range covers
/// `x_b` from −0.10 m to +0.60 m: room for a whole 10 s gait of the paper's kind (evolved
/// walkers cover about 0.55 m). The resolution improves as the body comes closer (about
/// 0.8 cm per LSB at 70 cm, 0.3 at 40 cm, 0.08 at 20 cm); a short walk measured more finely
/// can use a nearer sensor (0.40 m covers −0.40…+0.30 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RailCalibration {
    /// The IR sensor's position along the rail (m, model `x`). Default 0.70.
    pub ir_sensor_x_m: f64,
}

impl Default for RailCalibration {
    fn default() -> Self {
        Self {
            ir_sensor_x_m: 0.70,
        }
    }
}

impl RailCalibration {
    /// The body position (m) for an IR distance reading (m).
    pub fn body_x_m(&self, distance_m: f64) -> f64 {
        self.ir_sensor_x_m - distance_m
    }

    /// The distance (m) the IR sensor sees with the body at `x_b` (m).
    pub fn distance_m(&self, x_b: f64) -> f64 {
        self.ir_sensor_x_m - x_b
    }
}

/// The weight the rail carries on the nominal bench (N): gravity 9.81 m/s² times the
/// carriage's 0.6 kg and the thigh's, knee's, shank's and foot's 0.030, 0.040, 0.020 and
/// 0.010 kg — the same sum, in the same order, as `dynamics::Bench::NOMINAL.weight()`
/// (6.867 N; a test checks the bits).
pub const NOMINAL_BODY_WEIGHT_N: f64 = 9.81 * (0.6 + 0.030 + 0.040 + 0.020 + 0.010);

/// What the sensory feedback into the CPGs needs of the bench: the foot's load is the FSRs'
/// total force as a fraction of the body's weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FeedbackCalibration {
    /// The weight the rail carries (N): carriage, links and foot under gravity; weigh the
    /// bench's moving part. Default [`NOMINAL_BODY_WEIGHT_N`] (6.867 N, the nominal bench's
    /// `dynamics::Bench::weight`). Must be positive and finite.
    pub body_weight_n: f64,
}

impl Default for FeedbackCalibration {
    fn default() -> Self {
        Self {
            body_weight_n: NOMINAL_BODY_WEIGHT_N,
        }
    }
}

impl FeedbackCalibration {
    /// The foot's load as a fraction of the body's weight from the FSR forces (N): the finite
    /// forces summed (NaN, a saturated or invalid FSR, is left out, as for stance) over
    /// [`body_weight_n`](Self::body_weight_n); 0 when no force is finite, or when the result
    /// is not finite (a weight that was not validated).
    pub fn load(&self, forces_n: &[f64]) -> f64 {
        let total: f64 = forces_n.iter().filter(|f| f.is_finite()).sum();
        let load = total / self.body_weight_n;
        if load.is_finite() { load } else { 0.0 }
    }
}

/// The whole bench calibration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Calibration {
    /// The hip joint.
    pub hip: JointCalibration,
    /// The knee joint.
    pub knee: JointCalibration,
    /// Where the leg goes before release.
    pub safe_pose: SafePose,
    /// The ADC the sensors are read through.
    pub adc: Adc,
    /// The Sharp IR sensor's curve.
    pub proximity: SharpCurve,
    /// The FSRs' divider and curve (the same for every FSR).
    pub fsr: FsrCurve,
    /// Where the IR sensor is mounted.
    pub rail: RailCalibration,
    /// The body's weight, for the feedback's foot load.
    pub feedback: FeedbackCalibration,
    /// A two-leg bench's second leg: its joints and safe pose (`[leg2.hip]`, `[leg2.knee]`,
    /// `[leg2.safe_pose]`). Unused, and not validated, on a one-leg bench.
    pub leg2: LegCalibration,
    /// The Firmata wiring.
    pub firmata: FirmataCalibration,
    /// The Dynamixel wiring.
    pub dynamixel: DynamixelCalibration,
}

/// A calibration field with a value that cannot work. Each variant names the field as it is
/// written in the TOML file (`hip.min_rad`, `firmata.hip_servo.max_us`, …).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// A number is NaN or infinite.
    #[error("{field} = {value} is not a finite number; give a finite value")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A number must be strictly positive.
    #[error("{field} = {value} must be greater than 0")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A lower bound is not below its upper bound.
    #[error("{min_field} = {min} must be below {max_field} = {max}; swap or correct them")]
    MinNotBelowMax {
        /// The lower bound's field.
        min_field: &'static str,
        /// Its value.
        min: f64,
        /// The upper bound's field.
        max_field: &'static str,
        /// Its value.
        max: f64,
    },
    /// A value is outside the range the hardware accepts.
    #[error("{field} = {value} is outside {min}..={max}: {reason}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The lowest accepted value.
        min: f64,
        /// The highest accepted value.
        max: f64,
        /// Why the range is what it is.
        reason: &'static str,
    },
    /// Two fields that must differ have the same value.
    #[error("{field} = {value} is also used by {other}; give each its own")]
    Duplicate {
        /// The field.
        field: &'static str,
        /// The field it clashes with.
        other: &'static str,
        /// The shared value.
        value: u32,
    },
    /// A bench of a number of legs other than 1 or 2.
    #[error("a bench has 1 or 2 legs, not {legs}")]
    LegCount {
        /// The number asked for.
        legs: usize,
    },
    /// The TOML text could not be read as a calibration.
    #[cfg(feature = "std")]
    #[error("calibration TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// The calibration could not be written as TOML.
    #[cfg(feature = "std")]
    #[error("writing calibration TOML: {0}")]
    TomlWrite(#[from] toml::ser::Error),
}

impl crate::error::Error for CalibrationError {
    fn kind(&self) -> crate::ErrorKind {
        crate::ErrorKind::OutOfRange
    }
}

type Check = Result<(), CalibrationError>;

fn finite(field: &'static str, value: f64) -> Check {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CalibrationError::NotFinite { field, value })
    }
}

fn positive(field: &'static str, value: f64) -> Check {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(CalibrationError::NotPositive { field, value })
    }
}

fn ordered(min_field: &'static str, min: f64, max_field: &'static str, max: f64) -> Check {
    finite(min_field, min)?;
    finite(max_field, max)?;
    if min < max {
        Ok(())
    } else {
        Err(CalibrationError::MinNotBelowMax {
            min_field,
            min,
            max_field,
            max,
        })
    }
}

fn in_range(field: &'static str, value: f64, min: f64, max: f64, reason: &'static str) -> Check {
    finite(field, value)?;
    if value >= min && value <= max {
        Ok(())
    } else {
        Err(CalibrationError::OutOfRange {
            field,
            value,
            min,
            max,
            reason,
        })
    }
}

fn distinct(fields: &[(&'static str, u32)]) -> Check {
    for (i, &(field, value)) in fields.iter().enumerate() {
        if let Some(&(other, _)) = fields.iter().skip(i + 1).find(|&&(_, v)| v == value) {
            return Err(CalibrationError::Duplicate {
                field,
                other,
                value,
            });
        }
    }
    Ok(())
}

/// Field names per joint, so errors name the TOML path.
struct JointFields {
    zero: &'static str,
    min: &'static str,
    max: &'static str,
    rate: &'static str,
    min_us: &'static str,
    max_us: &'static str,
    center_us: &'static str,
    us_per_rad: &'static str,
    tick_offset: &'static str,
}

const fn fields(leg: LegId, joint: Joint) -> JointFields {
    match (leg, joint) {
        (LegId::First, Joint::Hip) => JointFields {
            zero: "hip.zero_offset_rad",
            min: "hip.min_rad",
            max: "hip.max_rad",
            rate: "hip.max_rate_rad_s",
            min_us: "firmata.hip_servo.min_us",
            max_us: "firmata.hip_servo.max_us",
            center_us: "firmata.hip_servo.center_us",
            us_per_rad: "firmata.hip_servo.us_per_rad",
            tick_offset: "dynamixel.hip_tick_offset",
        },
        (LegId::First, Joint::Knee) => JointFields {
            zero: "knee.zero_offset_rad",
            min: "knee.min_rad",
            max: "knee.max_rad",
            rate: "knee.max_rate_rad_s",
            min_us: "firmata.knee_servo.min_us",
            max_us: "firmata.knee_servo.max_us",
            center_us: "firmata.knee_servo.center_us",
            us_per_rad: "firmata.knee_servo.us_per_rad",
            tick_offset: "dynamixel.knee_tick_offset",
        },
        (LegId::Second, Joint::Hip) => JointFields {
            zero: "leg2.hip.zero_offset_rad",
            min: "leg2.hip.min_rad",
            max: "leg2.hip.max_rad",
            rate: "leg2.hip.max_rate_rad_s",
            min_us: "firmata.leg2.hip_servo.min_us",
            max_us: "firmata.leg2.hip_servo.max_us",
            center_us: "firmata.leg2.hip_servo.center_us",
            us_per_rad: "firmata.leg2.hip_servo.us_per_rad",
            tick_offset: "dynamixel.leg2.hip_tick_offset",
        },
        (LegId::Second, Joint::Knee) => JointFields {
            zero: "leg2.knee.zero_offset_rad",
            min: "leg2.knee.min_rad",
            max: "leg2.knee.max_rad",
            rate: "leg2.knee.max_rate_rad_s",
            min_us: "firmata.leg2.knee_servo.min_us",
            max_us: "firmata.leg2.knee_servo.max_us",
            center_us: "firmata.leg2.knee_servo.center_us",
            us_per_rad: "firmata.leg2.knee_servo.us_per_rad",
            tick_offset: "dynamixel.leg2.knee_tick_offset",
        },
    }
}

/// The safe pose's keys of a leg.
const fn safe_pose_fields(leg: LegId) -> [&'static str; 2] {
    match leg {
        LegId::First => ["safe_pose.hip_rad", "safe_pose.knee_rad"],
        LegId::Second => ["leg2.safe_pose.hip_rad", "leg2.safe_pose.knee_rad"],
    }
}

impl Calibration {
    /// The calibration of one joint (the first leg's; [`leg`](Self::leg) for another).
    pub const fn joint(&self, joint: Joint) -> &JointCalibration {
        match joint {
            Joint::Hip => &self.hip,
            Joint::Knee => &self.knee,
        }
    }

    /// One leg's joints and safe pose: the first leg's from `[hip]`, `[knee]` and
    /// `[safe_pose]`, the second's from `[leg2]`.
    pub const fn leg(&self, leg: LegId) -> LegCalibration {
        match leg {
            LegId::First => LegCalibration {
                hip: self.hip,
                knee: self.knee,
                safe_pose: self.safe_pose,
            },
            LegId::Second => self.leg2,
        }
    }

    /// Checks what every bench shares — the joints, the safe pose, the sensor curves, the
    /// rail — and **both** protocol sections, each against its own hardware. Strict: a
    /// Dynamixel bench whose joint limits no hobby servo could reach fails here; use
    /// [`validate_for`](Self::validate_for) with the bench's protocol instead. One leg: the
    /// second leg's keys are not checked ([`validate_for_legs`](Self::validate_for_legs)).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        self.validate_shared()?;
        for protocol in Protocol::ALL {
            self.validate_section(protocol)?;
        }
        Ok(())
    }

    /// Checks what every bench shares and the section of `protocol` only: a Dynamixel
    /// calibration is never checked against hobby-servo pulses, nor a Firmata one against
    /// Dynamixel ticks. The first problem found is returned, naming its TOML field. One leg:
    /// the second leg's keys are not checked.
    pub fn validate_for(&self, protocol: Protocol) -> Result<(), CalibrationError> {
        self.validate_shared()?;
        self.validate_section(protocol)
    }

    /// [`validate_for`](Self::validate_for) for a bench of `legs` legs (1 or 2): with two,
    /// also the second leg's joints and safe pose (`[leg2]`) and its wiring in `protocol`'s
    /// section (`[firmata.leg2]`, `[dynamixel.leg2]`: its own pins, channels and IDs, none
    /// shared with the first leg's or the sensors').
    pub fn validate_for_legs(
        &self,
        protocol: Protocol,
        legs: usize,
    ) -> Result<(), CalibrationError> {
        if !(1..=MAX_LEGS).contains(&legs) {
            return Err(CalibrationError::LegCount { legs });
        }
        self.validate_for(protocol)?;
        if legs < 2 {
            return Ok(());
        }
        self.validate_leg(LegId::Second)?;
        match protocol {
            Protocol::Firmata => self.firmata.validate_second_leg(self),
            Protocol::Dynamixel => self.dynamixel.validate_second_leg(self),
        }
    }

    /// Checks one protocol's section against the shared part (the one place that lists the
    /// sections).
    fn validate_section(&self, protocol: Protocol) -> Check {
        match protocol {
            Protocol::Firmata => self.firmata.validate(self),
            Protocol::Dynamixel => self.dynamixel.validate(self),
        }
    }

    /// Checks the fields every bench shares, whatever its protocol: joint offsets, limits
    /// and rates, the safe pose, the ADC, the IR and FSR curves, the rail and the body's
    /// weight (the first leg's joints and safe pose).
    pub fn validate_shared(&self) -> Result<(), CalibrationError> {
        self.validate_leg(LegId::First)?;
        self.validate_sensors()?;
        finite("rail.ir_sensor_x_m", self.rail.ir_sensor_x_m)?;
        positive("feedback.body_weight_n", self.feedback.body_weight_n)
    }

    /// One leg's joint offsets, limits and rates, and its safe pose within the limits.
    fn validate_leg(&self, leg: LegId) -> Check {
        let cal = self.leg(leg);
        for joint in Joint::ALL {
            let f = fields(leg, joint);
            let j = cal.joint(joint);
            finite(f.zero, j.zero_offset_rad)?;
            ordered(f.min, j.min_rad, f.max, j.max_rad)?;
            positive(f.rate, j.max_rate_rad_s)?;
        }
        let pose = &cal.safe_pose;
        let [hip_field, knee_field] = safe_pose_fields(leg);
        finite(hip_field, pose.hip_rad)?;
        finite(knee_field, pose.knee_rad)?;
        for (field, joint, angle) in [
            (hip_field, Joint::Hip, pose.hip_rad),
            (knee_field, Joint::Knee, pose.knee_rad),
        ] {
            let j = cal.joint(joint);
            in_range(
                field,
                angle,
                j.min_rad,
                j.max_rad,
                "the safe pose must be within the joint limits",
            )?;
        }
        Ok(())
    }

    fn validate_sensors(&self) -> Check {
        positive("adc.reference_volts", self.adc.reference_volts)?;
        in_range(
            "adc.bits",
            f64::from(self.adc.bits),
            1.0,
            16.0,
            "ADC counts are 16-bit at most",
        )?;
        let p = &self.proximity;
        positive("proximity.coefficient", p.coefficient)?;
        finite("proximity.exponent", p.exponent)?;
        if p.exponent >= 0.0 {
            return Err(CalibrationError::OutOfRange {
                field: "proximity.exponent",
                value: p.exponent,
                min: f64::NEG_INFINITY,
                max: 0.0,
                reason: "the Sharp output falls with distance, so the fit's exponent is negative",
            });
        }
        positive("proximity.min_cm", p.min_cm)?;
        ordered("proximity.min_cm", p.min_cm, "proximity.max_cm", p.max_cm)?;
        let fsr = &self.fsr;
        positive("fsr.supply_volts", fsr.supply_volts)?;
        positive("fsr.divider_ohms", fsr.divider_ohms)?;
        positive("fsr.r_at_1n_ohms", fsr.r_at_1n_ohms)?;
        finite("fsr.exponent", fsr.exponent)?;
        if fsr.exponent >= 0.0 {
            return Err(CalibrationError::OutOfRange {
                field: "fsr.exponent",
                value: fsr.exponent,
                min: f64::NEG_INFINITY,
                max: 0.0,
                reason: "an FSR's resistance falls with force, so the exponent is negative",
            });
        }
        finite("fsr.actuation_n", fsr.actuation_n)?;
        if fsr.actuation_n < 0.0 {
            return Err(CalibrationError::OutOfRange {
                field: "fsr.actuation_n",
                value: fsr.actuation_n,
                min: 0.0,
                max: f64::INFINITY,
                reason: "a force threshold cannot be negative",
            });
        }
        Ok(())
    }

    // ---- Joint angles ↔ servo commands --------------------------------------------------

    /// The hobby-servo pulse (µs, rounded) for a joint angle; fails outside the joint limits.
    pub fn pulse_us(&self, joint: Joint, angle: f64) -> Result<u16, AngleError> {
        self.leg_pulse_us(LegId::First, joint, angle)
    }

    /// [`pulse_us`](Self::pulse_us) of a leg's joint.
    pub fn leg_pulse_us(&self, leg: LegId, joint: Joint, angle: f64) -> Result<u16, AngleError> {
        let cal = self.leg(leg);
        let j = cal.joint(joint);
        let angle = j.check(joint, angle).map_err(|e| e.on_leg(leg))?;
        let wiring = self.firmata.wiring(leg);
        let servo = wiring.servo(joint);
        let (lo, hi) = servo.writable_range();
        let pulse = libm::round(servo.pulse_us(j.servo_angle(angle)));
        Ok(pulse.clamp(f64::from(lo), f64::from(hi)) as u16)
    }

    /// The joint angle a hobby-servo pulse (µs) commands (for an emulator).
    pub fn angle_from_pulse(&self, joint: Joint, pulse_us: u16) -> f64 {
        self.leg_angle_from_pulse(LegId::First, joint, pulse_us)
    }

    /// [`angle_from_pulse`](Self::angle_from_pulse) of a leg's joint.
    pub fn leg_angle_from_pulse(&self, leg: LegId, joint: Joint, pulse_us: u16) -> f64 {
        let servo = self
            .firmata
            .wiring(leg)
            .servo(joint)
            .servo_angle(f64::from(pulse_us));
        self.leg(leg).joint(joint).model_angle(servo)
    }

    fn ticks_unchecked(&self, leg: LegId, joint: Joint, angle: f64) -> i32 {
        let servo = self.leg(leg).joint(joint).servo_angle(angle);
        let offset = self.dynamixel.wiring(leg).tick_offset(joint);
        dynamixel::radians_to_ticks(servo).saturating_add(offset)
    }

    /// The Dynamixel goal position (ticks) for a joint angle; fails outside the joint limits.
    pub fn ticks(&self, joint: Joint, angle: f64) -> Result<i32, AngleError> {
        self.leg_ticks(LegId::First, joint, angle)
    }

    /// [`ticks`](Self::ticks) of a leg's joint.
    pub fn leg_ticks(&self, leg: LegId, joint: Joint, angle: f64) -> Result<i32, AngleError> {
        let angle = self
            .leg(leg)
            .joint(joint)
            .check(joint, angle)
            .map_err(|e| e.on_leg(leg))?;
        Ok(self.ticks_unchecked(leg, joint, angle))
    }

    /// The joint angle a Dynamixel present position (ticks) stands for.
    pub fn angle_from_ticks(&self, joint: Joint, ticks: i32) -> f64 {
        self.leg_angle_from_ticks(LegId::First, joint, ticks)
    }

    /// [`angle_from_ticks`](Self::angle_from_ticks) of a leg's joint.
    pub fn leg_angle_from_ticks(&self, leg: LegId, joint: Joint, ticks: i32) -> f64 {
        let offset = self.dynamixel.wiring(leg).tick_offset(joint);
        let servo = dynamixel::ticks_to_radians(ticks.saturating_sub(offset));
        self.leg(leg).joint(joint).model_angle(servo)
    }

    // ---- Sensors -----------------------------------------------------------------------

    /// How far the body position read by the IR moves for one ADC count either side of
    /// `counts` (m, the larger step): the reading's resolution there, a few mm near the
    /// sensor and centimetres at the far end of its range, where the Sharp's curve is flat.
    /// 0 where a neighbouring count is out of the curve's range.
    pub fn ir_resolution_m(&self, counts: u16) -> f64 {
        let x = |c: u16| self.proximity.distance_m(self.adc.volts(c)).ok();
        let here = x(counts);
        let step = |n: Option<u16>| match (here, n.and_then(x)) {
            (Some(a), Some(b)) if (a - b).is_finite() => libm::fabs(a - b),
            _ => 0.0,
        };
        step(counts.checked_add(1)).max(step(counts.checked_sub(1)))
    }

    /// Converts raw ADC counts into a [`SensorSample`] (the IR and the first leg).
    pub fn sample(&self, raw: RawSensors, joint_angles: Option<JointAngles>) -> SensorSample {
        let proximity_volts = self.adc.volts(raw.proximity_counts);
        let foot = self.leg_sample(raw.foot_counts, joint_angles);
        SensorSample {
            raw,
            proximity_volts,
            foot_volts: foot.foot_volts,
            proximity_m: self.proximity.distance_m(proximity_volts),
            foot_force_n: foot.foot_force_n,
            joint_angles,
        }
    }

    /// Converts a second leg's FSR counts into its [`LegSample`].
    pub fn leg_sample(
        &self,
        foot_counts: [u16; FOOT_SENSORS],
        joint_angles: Option<JointAngles>,
    ) -> LegSample {
        let foot_volts = foot_counts.map(|c| self.adc.volts(c));
        LegSample {
            foot_counts,
            foot_volts,
            foot_force_n: foot_volts.map(|v| self.fsr.force_n(v)),
            joint_angles,
        }
    }

    /// The ADC counts the IR sensor gives at a distance (m), for an emulator.
    pub fn proximity_counts(&self, distance_m: f64) -> Result<u16, CurveError> {
        self.adc.counts(self.proximity.volts(distance_m * 100.0)?)
    }

    /// The ADC counts an FSR gives under a force (N), for an emulator.
    pub fn fsr_counts(&self, force_n: f64) -> Result<u16, CurveError> {
        self.adc.counts(self.fsr.volts(force_n)?)
    }
}

// ---- The protocol sections ---------------------------------------------------------------

/// The servo protocol of a bench: which calibration section applies to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Protocol {
    /// Hobby servos and analog sensors on a StandardFirmata board (`[firmata]`).
    Firmata,
    /// Dynamixel X-series servos and a sensor node on one bus (`[dynamixel]`).
    Dynamixel,
}

impl Protocol {
    /// Every protocol.
    pub const ALL: [Protocol; 2] = [Protocol::Firmata, Protocol::Dynamixel];

    /// The protocol's name, which is also its calibration section's.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Firmata => FirmataCalibration::SECTION,
            Self::Dynamixel => DynamixelCalibration::SECTION,
        }
    }

    /// What a bench of this protocol is, in a line (for command-line help).
    pub const fn description(self) -> &'static str {
        match self {
            Self::Firmata => {
                "StandardFirmata 2.5 on an Arduino: hobby servos, IR and FSRs on analog inputs"
            }
            Self::Dynamixel => {
                "Dynamixel Protocol 2.0: X-series servos and the sensor node on one bus"
            }
        }
    }

    /// The protocol of a [`name`](Self::name), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

impl core::fmt::Display for Protocol {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// One protocol's section of the calibration: its wiring and how joint angles map onto its
/// servos. A new protocol adds a section type implementing this trait, a field of
/// [`Calibration`] and a [`Protocol`] variant.
pub trait ProtocolSection {
    /// The section's table name in the TOML file (`firmata`, `dynamixel`).
    const SECTION: &'static str;

    /// Checks the section on its own and against the shared part of `calibration` (e.g.
    /// that the joint limits map onto commands this hardware accepts), for the first leg.
    /// Errors name the TOML field.
    fn validate(&self, calibration: &Calibration) -> Result<(), CalibrationError>;

    /// Checks a two-leg bench's second leg's wiring (`[SECTION.leg2]`) against the first
    /// leg's and the sensors' (nothing shared) and against its joints (`[leg2]`); called
    /// after [`validate`](Self::validate) succeeded.
    fn validate_second_leg(&self, calibration: &Calibration) -> Result<(), CalibrationError>;
}

/// One leg's servo pulses and the joint limits they must reach, on a Firmata bench.
fn validate_firmata_servos(calibration: &Calibration, leg: LegId) -> Check {
    let wiring = calibration.firmata.wiring(leg);
    let cal = calibration.leg(leg);
    for joint in Joint::ALL {
        let f = fields(leg, joint);
        let j = cal.joint(joint);
        let servo = wiring.servo(joint);
        in_range(
            f.min_us,
            f64::from(servo.min_us),
            36.0,
            1056.0,
            "StandardFirmata stores (544 - min)/4 in an int8",
        )?;
        in_range(
            f.max_us,
            f64::from(servo.max_us),
            1892.0,
            2912.0,
            "StandardFirmata stores (2400 - max)/4 in an int8",
        )?;
        finite(f.center_us, servo.center_us)?;
        positive(f.us_per_rad, servo.us_per_rad)?;
        let (lo, hi) = servo.writable_range();
        let angle_at = |pulse: u16| j.model_angle(servo.servo_angle(f64::from(pulse)));
        for (field, angle) in [(f.min, j.min_rad), (f.max, j.max_rad)] {
            let pulse = servo.pulse_us(j.servo_angle(angle));
            if !(f64::from(lo)..=f64::from(hi)).contains(&pulse) {
                let (a, b) = (angle_at(lo), angle_at(hi));
                return Err(CalibrationError::OutOfRange {
                    field,
                    value: angle,
                    min: a.min(b),
                    max: a.max(b),
                    reason: "on a Firmata bench the joint limit maps outside the servo's \
                             writable pulses (max(min_us, 544)..=max_us)",
                });
            }
        }
    }
    Ok(())
}

fn validate_servo_pins(pins: &[(&'static str, u8)]) -> Check {
    for &(field, pin) in pins {
        in_range(
            field,
            f64::from(pin),
            2.0,
            127.0,
            "pins 0 and 1 are the serial link; Firmata pins are 7-bit",
        )?;
    }
    Ok(())
}

fn validate_analog_channels(channels: &[(&'static str, u8)]) -> Check {
    for &(field, channel) in channels {
        in_range(
            field,
            f64::from(channel),
            0.0,
            15.0,
            "REPORT_ANALOG addresses channels 0-15",
        )?;
    }
    Ok(())
}

impl ProtocolSection for FirmataCalibration {
    const SECTION: &'static str = "firmata";

    /// Pins, channels, the sampling interval, the servo pulse ranges StandardFirmata can
    /// store, and joint limits that map inside the writable pulses.
    fn validate(&self, calibration: &Calibration) -> Result<(), CalibrationError> {
        let fw = self;
        validate_firmata_servos(calibration, LegId::First)?;
        positive("firmata.baud", f64::from(fw.baud))?;
        let pins = [
            ("firmata.hip_pin", fw.hip_pin),
            ("firmata.knee_pin", fw.knee_pin),
        ];
        validate_servo_pins(&pins)?;
        distinct(&pins.map(|(f, p)| (f, u32::from(p))))?;
        let [fsr_a, fsr_b] = fw.fsr_channels;
        let channels = [
            ("firmata.proximity_channel", fw.proximity_channel),
            ("firmata.fsr_channels[0]", fsr_a),
            ("firmata.fsr_channels[1]", fsr_b),
        ];
        validate_analog_channels(&channels)?;
        distinct(&channels.map(|(f, c)| (f, u32::from(c))))?;
        in_range(
            "firmata.sampling_interval_ms",
            f64::from(fw.sampling_interval_ms_for(1)),
            1.0,
            f64::from(firmata::MAX_14BIT),
            "StandardFirmata's minimum is 1 ms and the field is 14-bit",
        )?;
        positive(
            "firmata.handshake_timeout_ms",
            f64::from(fw.handshake_timeout_ms),
        )
    }

    /// The second leg's pins and FSR channels (none shared with the first leg's, the IR's
    /// or each other), its servo pulses, and a sampling interval at which the five analog
    /// channels fit in the link.
    fn validate_second_leg(&self, calibration: &Calibration) -> Result<(), CalibrationError> {
        let fw = self;
        validate_firmata_servos(calibration, LegId::Second)?;
        let pins = [
            ("firmata.hip_pin", fw.hip_pin),
            ("firmata.knee_pin", fw.knee_pin),
            ("firmata.leg2.hip_pin", fw.leg2.hip_pin),
            ("firmata.leg2.knee_pin", fw.leg2.knee_pin),
        ];
        validate_servo_pins(&pins)?;
        distinct(&pins.map(|(f, p)| (f, u32::from(p))))?;
        let [fsr_a, fsr_b] = fw.fsr_channels;
        let [fsr_c, fsr_d] = fw.leg2.fsr_channels;
        let channels = [
            ("firmata.proximity_channel", fw.proximity_channel),
            ("firmata.fsr_channels[0]", fsr_a),
            ("firmata.fsr_channels[1]", fsr_b),
            ("firmata.leg2.fsr_channels[0]", fsr_c),
            ("firmata.leg2.fsr_channels[1]", fsr_d),
        ];
        validate_analog_channels(&channels)?;
        distinct(&channels.map(|(f, c)| (f, u32::from(c))))?;
        // Every interval the board sends one 3-byte ANALOG_MESSAGE per channel; at most 80 %
        // of the link (10 bits a byte) leaves room for its other messages.
        let interval = f64::from(fw.sampling_interval_ms_for(2));
        let bytes_per_ms = 3.0 * channels.len() as f64;
        let room_per_ms = 0.8 * f64::from(fw.baud) / 10.0 / 1000.0;
        let shortest = libm::ceil(bytes_per_ms / room_per_ms);
        in_range(
            "firmata.sampling_interval_ms",
            interval,
            shortest.max(1.0),
            f64::from(firmata::MAX_14BIT),
            "with two legs five analog channels stream 3 bytes each per interval, which must \
             fit in 80 % of firmata.baud: raise the interval to at least the minimum",
        )
    }
}

/// One leg's tick offsets and the joint limits they must reach, on a Dynamixel bench.
fn validate_dynamixel_servos(calibration: &Calibration, leg: LegId) -> Check {
    let wiring = calibration.dynamixel.wiring(leg);
    let cal = calibration.leg(leg);
    for joint in Joint::ALL {
        let f = fields(leg, joint);
        let j = cal.joint(joint);
        let offset = wiring.tick_offset(joint);
        in_range(
            f.tick_offset,
            f64::from(offset),
            -2048.0,
            2047.0,
            "the centre must stay inside 0..=4095",
        )?;
        let angle_at =
            |ticks: i32| j.model_angle(dynamixel::ticks_to_radians(ticks.saturating_sub(offset)));
        for (field, angle) in [(f.min, j.min_rad), (f.max, j.max_rad)] {
            let ticks = dynamixel::radians_to_ticks(j.servo_angle(angle)).saturating_add(offset);
            if !(0..=dynamixel::MAX_POSITION_TICK).contains(&ticks) {
                let (a, b) = (angle_at(0), angle_at(dynamixel::MAX_POSITION_TICK));
                return Err(CalibrationError::OutOfRange {
                    field,
                    value: angle,
                    min: a.min(b),
                    max: a.max(b),
                    reason: "on a Dynamixel bench the joint limit maps outside position \
                             mode's 0..=4095 ticks",
                });
            }
        }
    }
    Ok(())
}

fn validate_ids<const N: usize>(ids: [(&'static str, u8); N]) -> Check {
    for (field, id) in ids {
        in_range(
            field,
            f64::from(id),
            0.0,
            f64::from(dynamixel::MAX_ID),
            "IDs are 0-252 (FE is broadcast)",
        )?;
    }
    distinct(&ids.map(|(f, id)| (f, u32::from(id))))
}

impl ProtocolSection for DynamixelCalibration {
    const SECTION: &'static str = "dynamixel";

    /// The baud rate, IDs, timeout, tick offsets, and joint limits that map inside position
    /// mode's 0..=4095 ticks.
    fn validate(&self, calibration: &Calibration) -> Result<(), CalibrationError> {
        let dx = self;
        validate_dynamixel_servos(calibration, LegId::First)?;
        if dynamixel::baud_code(dx.baud).is_none() {
            return Err(CalibrationError::OutOfRange {
                field: "dynamixel.baud",
                value: f64::from(dx.baud),
                min: 9600.0,
                max: 4_500_000.0,
                reason: "X-series rates are 9600, 57600, 115200, 1M, 2M, 3M, 4M and 4.5M",
            });
        }
        validate_ids([
            ("dynamixel.hip_id", dx.hip_id),
            ("dynamixel.knee_id", dx.knee_id),
            ("dynamixel.sensor_id", dx.sensor_id),
        ])?;
        positive("dynamixel.timeout_ms", f64::from(dx.timeout_ms))
    }

    /// The second leg's IDs (none shared with the first leg's or the sensor node's) and
    /// tick offsets.
    fn validate_second_leg(&self, calibration: &Calibration) -> Result<(), CalibrationError> {
        let dx = self;
        validate_dynamixel_servos(calibration, LegId::Second)?;
        validate_ids([
            ("dynamixel.hip_id", dx.hip_id),
            ("dynamixel.knee_id", dx.knee_id),
            ("dynamixel.leg2.hip_id", dx.leg2.hip_id),
            ("dynamixel.leg2.knee_id", dx.leg2.knee_id),
            ("dynamixel.sensor_id", dx.sensor_id),
        ])
    }
}

#[cfg(feature = "std")]
impl Calibration {
    /// Reads a calibration from TOML text and validates it for every protocol
    /// ([`validate`](Self::validate)); a bench reads its file with
    /// [`from_toml_str_for`](Self::from_toml_str_for).
    pub fn from_toml_str(text: &str) -> Result<Self, CalibrationError> {
        let calibration: Self = toml::from_str(text)?;
        calibration.validate()?;
        Ok(calibration)
    }

    /// Reads a calibration from TOML text and validates what every bench shares and the
    /// section of `protocol` ([`validate_for`](Self::validate_for)).
    pub fn from_toml_str_for(text: &str, protocol: Protocol) -> Result<Self, CalibrationError> {
        let calibration: Self = toml::from_str(text)?;
        calibration.validate_for(protocol)?;
        Ok(calibration)
    }

    /// Reads a calibration from TOML text and validates it for a bench of `protocol` with
    /// `legs` legs ([`validate_for_legs`](Self::validate_for_legs)).
    pub fn from_toml_str_for_legs(
        text: &str,
        protocol: Protocol,
        legs: usize,
    ) -> Result<Self, CalibrationError> {
        let calibration: Self = toml::from_str(text)?;
        calibration.validate_for_legs(protocol, legs)?;
        Ok(calibration)
    }

    /// Writes the calibration as TOML text (every field, defaults included; an unset
    /// `firmata.sampling_interval_ms` is left out, so it keeps meaning "the default for the
    /// bench's legs").
    pub fn to_toml_string(&self) -> Result<std::string::String, CalibrationError> {
        Ok(toml::to_string(self)?)
    }
}
