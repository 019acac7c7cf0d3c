//! The bench's control logic, without I/O: [`Controller`].
//!
//! A real-time loop (the CLI's `cpgwalk run`, a test, a microcontroller) owns the port and
//! the clock; every cycle it reads the sensors, hands the reading to [`Controller::step`]
//! with the time and the link's counters, and does what the returned [`Action`] says: write
//! the joint references, release the joints, or stop. The controller owns everything else:
//!
//! - the **phases** ([`Phase`]): *approach* (from the safe pose, foot lifted, the hip swings
//!   forward in the air, the knee straightens until the foot touches down ahead of the hip,
//!   then the leg goes to the CPGs' first command and settles), *walk* (the gait's
//!   [`LegCpg`] integrates `steps_per_cycle` RK4 steps a cycle, closed loop when it has
//!   feedback: see *sensory feedback* below), *safe* (a ramp to the calibration's safe pose,
//!   held until it settles);
//! - the **joint and rate limits**: every reference goes through
//!   [`JointCalibration::limit`](crate::JointCalibration::limit), in every phase, the safe
//!   stop included — no path jumps;
//! - the **body estimate**: `x_b` from the IR distance (`rail.ir_sensor_x_m − d`), median over
//!   a window of about 150 ms, which rejects the Sharp's outliers;
//! - **stance** from the FSRs: the finite forces summed against twice `fsr.actuation_n`
//!   ([`stance_threshold_n`]), known before the CPGs step;
//! - **sensory feedback** into the CPGs, here and nowhere else: when the gait's CPGs have
//!   feedback ([`LegCpg::has_feedback`]) every CPG step of a walk cycle is
//!   [`LegCpg::step_fed`] on this cycle's [`Senses`]: `load` is the finite FSR forces summed
//!   over `feedback.body_weight_n` ([`FeedbackCalibration::load`](crate::FeedbackCalibration::load);
//!   0 when every FSR is invalid), `angles` the measured joint angles where the bench reports
//!   them (Dynamixel), else the references last written (the commanded angles: hobby servos
//!   report nothing), `speed` the body's speed from the IR estimate (its change over the
//!   median window, so about 150 ms late; 0 until the window is full). The senses are read once a cycle and held over its `steps_per_cycle`
//!   steps (the sensor's latency and rate are the cycle's); a failed reading and the steps of
//!   missed deadlines keep the last senses. Without feedback the CPGs step open loop
//!   ([`LegCpg::step`]), as before;
//! - every **watchdog** and the **fault** classification ([`Fault`]): a stop request
//!   (Ctrl-C), a device error ([`Controller::device_failed`]), no fresh sensor data for
//!   `watchdog_periods`, an IR reading out of range for as long, an IR reading stuck for
//!   `stuck_cycles`, more than `garbage_per_second` bytes in a second that break the protocol.
//!
//! How a run ends ([`End`]): at the safe pose after the ramp; or, where the leg cannot be
//! brought there — a device error, the ramp not done within `safe_timeout_cycles`, a second
//! stop request — with the joints released ([`Action::Release`]), never with a jump.
//!
//! **Two legs**: a pattern whose [`output`](Pattern::output) has a second leg (a two-leg
//! gait's [`Cpgs`], stepped together with [`LegCpg::step_pair`], as the simulator's two-leg
//! walker steps them) makes a two-leg controller. Each leg has its own joint and rate limits,
//! approach waypoints, safe pose and ramp ([`Calibration::leg`]), stance from its own FSRs
//! and its own senses (its foot's load, its angles; the body's speed); the phases, the IR
//! body estimate, the watchdogs and the faults are the bench's, one for both legs. The
//! approach moves both legs waypoint by waypoint together, and the safe stop is over when
//! both have settled at their safe poses. The second leg's reading comes with
//! [`Controller::step_legs`]; its references are in the record's [`CycleRecord::second`] and
//! [`Step::references`] (the first leg's stay [`Action::Write`]'s, so one-leg code is
//! unchanged).
//!
//! The controller is `no_std`, allocates nothing (the median window is a fixed array of
//! [`MAX_MEDIAN_WINDOW`]) and never panics, whatever the readings: NaN, garbage counts,
//! errors.

use cpg::{LegCpg, Senses};
use kinematics::LegGeometry;

use joints::{Joint, JointAngles};

use crate::calibration::{Calibration, LegCalibration};
use crate::curves::CurveError;
use crate::error::ErrorKind;
use crate::legs::{LegId, Legs};
use crate::sensors::{FOOT_SENSORS, LegSample, SensorSample};
use crate::window::{EdgeReached, EdgeStop};

/// The start of a walk during which the edge stop ([`Controller::with_edge_stop`]) is not
/// checked (s): the approach leaves the carriage moving (on the mock's kinetic bench it pushes
/// it back 9 cm), and the gait's own motion takes over after it.
pub const EDGE_GRACE_S: f64 = 0.3;
/// The longest a walk's brake ([`Controller::with_brake`]) holds the foot planted waiting for
/// the body to stop (s); then the foot lifts anyway.
pub const BRAKE_TIMEOUT_S: f64 = 2.0;
/// How long the body must read at rest (slower than [`EdgeStop::MIN_SPEED`]) with the foot
/// planted before the brake lets go (s).
pub const BRAKE_STILL_S: f64 = 0.15;

/// The longest median window for the IR body estimate (cycles).
pub const MAX_MEDIAN_WINDOW: usize = 256;

/// The FSR force (N, summed over the foot) at and above which the foot is in stance: twice
/// the sensors' actuation force, so one FSR just touched does not count.
pub fn stance_threshold_n(calibration: &Calibration) -> f64 {
    2.0 * calibration.fsr.actuation_n
}

/// The controller's phase in a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Bringing the leg from the safe pose to the gait's first pose.
    Approach = 0,
    /// The CPGs drive the leg.
    Walk = 1,
    /// Ramping to the safe pose and holding it (the end of the walk, or a fault).
    Safe = 2,
}

impl Phase {
    /// The phase's name in the log.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Approach => "approach",
            Self::Walk => "walk",
            Self::Safe => "safe",
        }
    }

    /// The phase's number in the log (`mode_id`).
    pub const fn id(self) -> u8 {
        self as u8
    }
}

// ---- Configuration ---------------------------------------------------------------------------

/// The controller's fixed settings, in cycles. Build them with [`ControllerConfig::new`],
/// which derives every count from the rate; the fields are public for tests that want other
/// values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// The control period (s).
    pub period_s: f64,
    /// CPG RK4 steps per period (`period_s / dt`).
    pub steps_per_cycle: u32,
    /// Walk cycles (`duration / period_s`).
    pub walk_cycles: u64,
    /// Cycles a pose is held before the next phase (0.3 s).
    pub settle_cycles: u64,
    /// Cycles without fresh sensor data, or with the IR out of range, that trip the
    /// watchdog (default 0.25 s, at least 3).
    pub watchdog_periods: u64,
    /// Cycles of an unchanged IR reading that count as a stuck sensor; 0 turns the check
    /// off (default 1 s).
    pub stuck_cycles: u64,
    /// The IR median window (cycles, 150 ms, clamped to 5..=[`MAX_MEDIAN_WINDOW`]).
    pub median_window: usize,
    /// Cycles the safe ramp may take before the joints are released instead (3 s).
    pub safe_timeout_cycles: u64,
    /// Bytes breaking the protocol in one second that stop the run (64).
    pub garbage_per_second: u64,
}

/// Settings the controller cannot run with.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The rate is not a number in (0, [`ControllerConfig::MAX_RATE_HZ`]].
    #[error("the rate {rate_hz} Hz must be a rate in Hz between 0 and 10000")]
    Rate {
        /// The rate (Hz).
        rate_hz: f64,
    },
    /// The period is not a whole number of the CPGs' steps.
    #[error("the period {period_s} s is not a whole number of the gait's dt = {dt_s} s steps")]
    NotWholeSteps {
        /// The period (s).
        period_s: f64,
        /// The CPGs' step (s).
        dt_s: f64,
    },
    /// The walk's duration is not a positive number of seconds up to
    /// [`ControllerConfig::MAX_DURATION_S`].
    #[error("the duration {duration_s} s must be a positive number of seconds, at most 86400")]
    Duration {
        /// The duration (s).
        duration_s: f64,
    },
    /// The stuck-IR time is negative or not a number.
    #[error("the stuck-IR time {seconds} s must be 0 (off) or a positive number of seconds")]
    StuckAfter {
        /// The time (s).
        seconds: f64,
    },
    /// The watchdog is 0 periods.
    #[error("the watchdog must be at least 1 period")]
    Watchdog,
}

impl ControllerConfig {
    /// The highest control rate (Hz).
    pub const MAX_RATE_HZ: f64 = 10_000.0;
    /// The longest walk (s): a day.
    pub const MAX_DURATION_S: f64 = 86_400.0;

    /// The settings for a loop at `rate_hz` over CPGs that step at `dt_s`, walking for
    /// `duration_s`, with the default watchdogs.
    pub fn new(rate_hz: f64, dt_s: f64, duration_s: f64) -> Result<Self, ConfigError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= Self::MAX_RATE_HZ) {
            return Err(ConfigError::Rate { rate_hz });
        }
        let period_s = 1.0 / rate_hz;
        let steps = libm::round(period_s / dt_s);
        let whole = dt_s.is_finite()
            && dt_s > 0.0
            && steps >= 1.0
            && steps <= f64::from(u32::MAX)
            && libm::fabs((steps * dt_s - period_s) / period_s) <= 1e-9;
        if !whole {
            return Err(ConfigError::NotWholeSteps { period_s, dt_s });
        }
        if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= Self::MAX_DURATION_S) {
            return Err(ConfigError::Duration { duration_s });
        }
        let cycles = |seconds: f64| libm::ceil(seconds / period_s) as u64;
        Ok(Self {
            period_s,
            steps_per_cycle: steps as u32,
            walk_cycles: libm::round(duration_s / period_s) as u64,
            settle_cycles: cycles(0.3),
            watchdog_periods: cycles(0.25).max(3),
            stuck_cycles: cycles(1.0),
            median_window: (libm::round(0.15 / period_s) as usize).clamp(5, MAX_MEDIAN_WINDOW),
            safe_timeout_cycles: (3.0 / period_s) as u64,
            garbage_per_second: 64,
        })
    }

    /// The same settings with the watchdog at `periods` cycles (at least 1).
    pub fn with_watchdog_periods(self, periods: u32) -> Result<Self, ConfigError> {
        if periods == 0 {
            return Err(ConfigError::Watchdog);
        }
        Ok(Self {
            watchdog_periods: u64::from(periods),
            ..self
        })
    }

    /// The same settings with the stuck-IR check after `seconds` (0 turns it off).
    pub fn with_stuck_after(self, seconds: f64) -> Result<Self, ConfigError> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(ConfigError::StuckAfter { seconds });
        }
        Ok(Self {
            stuck_cycles: libm::ceil(seconds / self.period_s) as u64,
            ..self
        })
    }

    /// The period in nanoseconds.
    pub fn period_ns(&self) -> u64 {
        libm::round(self.period_s * 1e9) as u64
    }

    /// The control rate, rounded to whole cycles per second (at least 1).
    pub fn cycles_per_second(&self) -> u64 {
        (libm::round(1.0 / self.period_s) as u64).max(1)
    }
}

// ---- Faults, actions and the cycle's record --------------------------------------------------

/// Which device call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeviceOp {
    /// Writing the first pose and turning torque on.
    Enabling,
    /// Writing joint references.
    Writing,
    /// Reading the sensors.
    Reading,
}

impl DeviceOp {
    /// The call as a phrase: "enabling", "writing to", "reading from" (the device).
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Enabling => "enabling",
            Self::Writing => "writing to",
            Self::Reading => "reading from",
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// A stop was requested (Ctrl-C).
    Interrupted,
    /// A device call failed with an error that is not a timeout.
    Device {
        /// The call.
        op: DeviceOp,
        /// The error's kind.
        kind: ErrorKind,
    },
    /// No fresh sensor data for this many cycles.
    Watchdog {
        /// Cycles since the last fresh reading.
        periods: u64,
    },
    /// The IR distance could not be converted for this many cycles in a row.
    OutOfRange {
        /// Cycles in a row.
        periods: u64,
        /// The last conversion error.
        error: CurveError,
    },
    /// The IR counts have not changed for this many cycles.
    Stuck {
        /// The reading.
        counts: u16,
        /// Cycles unchanged.
        cycles: u64,
    },
    /// Too many bytes broke the protocol within one second.
    Garbage {
        /// Bytes (or frames) since the start of the second.
        count: u64,
    },
}

impl Fault {
    /// Whether the device can still be commanded, so the leg can ramp to the safe pose.
    pub const fn device_usable(&self) -> bool {
        !matches!(self, Self::Device { .. })
    }
}

/// What the loop does after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Write these joint references (rad), already within the joint and rate limits: the
    /// first leg's; a two-leg bench's second leg's are [`Step::references`]'.
    Write(JointAngles),
    /// Release the joints (torque off), report the result with
    /// [`Controller::released`], and stop.
    Release,
    /// Nothing more to do: the run is over.
    Stop,
}

/// Why the controller chose to release the joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReleaseReason {
    /// A device call failed, so the leg cannot be commanded to the safe pose.
    DeviceFault,
    /// The ramp to the safe pose did not end within `safe_timeout_cycles`.
    SafeTimeout,
    /// A second stop request arrived during the safe ramp.
    SecondStop,
}

/// Something the log should say about a cycle (rare: phase changes and releases).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The approach is over; the CPGs drive the leg.
    Walk,
    /// The walk is over; the leg ramps to the safe pose.
    WalkOver,
    /// The walk stopped early, the body about to leave the IR's window
    /// ([`Controller::with_edge_stop`]); the leg ramps to the safe pose.
    EdgeStop,
    /// The joints are about to be released.
    Releasing(ReleaseReason),
}

/// How the run ended, as far as the leg is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum End {
    /// Still running.
    Running,
    /// Stopped before anything moved (a stop request during the set-up).
    NothingMoved,
    /// The leg reached the safe pose and held it.
    SafePose,
    /// The joints were released.
    Released,
    /// The device could be neither brought to the safe pose nor released.
    Unreachable,
}

/// Everything one control cycle logs. `NaN` stands for "none".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRecord {
    /// Nanoseconds since the run started (the cycle's deadline).
    pub t_ns: u64,
    /// The cycle index.
    pub cycle: u64,
    /// The phase.
    pub mode: Phase,
    /// The CPGs' outputs (rad): what the gait asks for; NaN outside the walk.
    pub cpg_rad: JointAngles,
    /// The references, after the joint and rate limits (rad).
    pub cmd_rad: JointAngles,
    /// The measured angles (rad), where the hardware measures them; NaN elsewhere.
    pub measured_rad: JointAngles,
    /// IR counts.
    pub ir_counts: u16,
    /// IR volts.
    pub ir_v: f64,
    /// IR distance (m), NaN when out of the sensor's range.
    pub ir_m: f64,
    /// FSR counts.
    pub fsr_counts: [u16; FOOT_SENSORS],
    /// FSR volts.
    pub fsr_v: [f64; FOOT_SENSORS],
    /// FSR forces (N), NaN when saturated.
    pub fsr_n: [f64; FOOT_SENSORS],
    /// Body position from this cycle's IR reading alone (m).
    pub x_body_raw_m: f64,
    /// Body position, the median over the filter window (m).
    pub x_body_m: f64,
    /// Foot loaded (FSR total at or above [`stance_threshold_n`]).
    pub stance: bool,
    /// Whether this cycle's CPG steps were fed back the senses ([`LegCpg::step_fed`]): a walk
    /// cycle of a gait with feedback.
    pub feedback: bool,
    /// The foot load fed to the CPGs (fraction of the body's weight); NaN when nothing was fed.
    pub fed_load: f64,
    /// The joint angles fed to the CPGs (rad): measured, or the references last written where
    /// the bench measures nothing; NaN when nothing was fed.
    pub fed_rad: JointAngles,
    /// The body speed fed to the CPGs (m/s), from the IR estimate; NaN when nothing was fed.
    pub fed_speed_mps: f64,
    /// How late the loop woke for this cycle (µs); filled in by the loop (NaN otherwise).
    pub wake_latency_us: f64,
    /// How long the previous cycle's work took (µs); filled in by the loop.
    pub work_us: f64,
    /// Deadlines missed so far.
    pub missed: u64,
    /// Whether the sensors were read successfully this cycle.
    pub sensors_ok: bool,
    /// A two-leg bench's second leg (the fields above are the first leg's and the bench's);
    /// `None` on a one-leg bench.
    pub second: Option<LegRecord>,
}

/// One leg's part of a [`CycleRecord`]: a two-leg bench's second leg ([`CycleRecord::second`];
/// [`CycleRecord::legs`] gives every leg's). `NaN` stands for "none".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegRecord {
    /// The CPGs' outputs (rad); NaN outside the walk.
    pub cpg_rad: JointAngles,
    /// The references, after the leg's joint and rate limits (rad).
    pub cmd_rad: JointAngles,
    /// The measured angles (rad), where the hardware measures them; NaN elsewhere.
    pub measured_rad: JointAngles,
    /// FSR counts.
    pub fsr_counts: [u16; FOOT_SENSORS],
    /// FSR volts.
    pub fsr_v: [f64; FOOT_SENSORS],
    /// FSR forces (N), NaN when saturated or not read.
    pub fsr_n: [f64; FOOT_SENSORS],
    /// The foot loaded (its FSR total at or above [`stance_threshold_n`]).
    pub stance: bool,
    /// The foot load fed to the leg's CPGs (fraction of the body's weight); NaN when nothing
    /// was fed.
    pub fed_load: f64,
    /// The joint angles fed to the leg's CPGs (rad); NaN when nothing was fed.
    pub fed_rad: JointAngles,
}

impl LegRecord {
    /// A leg commanded `cmd_rad` and nothing read or fed.
    fn unread(cmd_rad: JointAngles) -> Self {
        Self {
            cpg_rad: JointAngles::from_fn(|_| f64::NAN),
            cmd_rad,
            measured_rad: JointAngles::from_fn(|_| f64::NAN),
            fsr_counts: [0; FOOT_SENSORS],
            fsr_v: [f64::NAN; FOOT_SENSORS],
            fsr_n: [f64::NAN; FOOT_SENSORS],
            stance: false,
            fed_load: f64::NAN,
            fed_rad: JointAngles::from_fn(|_| f64::NAN),
        }
    }
}

impl CycleRecord {
    /// Every leg's part of the record: the first leg's from the record's own fields, and the
    /// second's.
    pub fn legs(&self) -> Legs<LegRecord> {
        Legs {
            first: LegRecord {
                cpg_rad: self.cpg_rad,
                cmd_rad: self.cmd_rad,
                measured_rad: self.measured_rad,
                fsr_counts: self.fsr_counts,
                fsr_v: self.fsr_v,
                fsr_n: self.fsr_n,
                stance: self.stance,
                fed_load: self.fed_load,
                fed_rad: self.fed_rad,
            },
            second: self.second,
        }
    }

    /// One leg's part of the record (`None` for a second leg on a one-leg bench).
    pub fn leg(&self, leg: LegId) -> Option<LegRecord> {
        self.legs().get(leg).copied()
    }

    /// Sets one leg's part of the record.
    fn set_leg(&mut self, leg: LegId, part: LegRecord) {
        match leg {
            LegId::First => {
                self.cpg_rad = part.cpg_rad;
                self.cmd_rad = part.cmd_rad;
                self.measured_rad = part.measured_rad;
                self.fsr_counts = part.fsr_counts;
                self.fsr_v = part.fsr_v;
                self.fsr_n = part.fsr_n;
                self.stance = part.stance;
                self.fed_load = part.fed_load;
                self.fed_rad = part.fed_rad;
            }
            LegId::Second => self.second = Some(part),
        }
    }
}

/// One cycle's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// The cycle's deadline (ns since the run started).
    pub t_ns: u64,
    /// Deadlines the loop skipped before this cycle (it woke that many periods late); the
    /// CPGs run through them so the gait keeps time.
    pub skipped: u64,
    /// This cycle's sensor reading, or the kind of error reading failed with.
    pub sample: Result<SensorSample, ErrorKind>,
    /// [`LinkHealth::fresh_readings`](crate::LinkHealth::fresh_readings) now.
    pub fresh: u64,
    /// [`LinkHealth::garbage`](crate::LinkHealth::garbage) now.
    pub garbage: u64,
    /// Stop requests (Ctrl-C presses) so far.
    pub stop_requests: u32,
}

/// What [`Controller::step`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// What to do now.
    pub action: Action,
    /// The cycle's record (log it when the action is a successful write).
    pub record: CycleRecord,
    /// A phase change or release, for the log.
    pub event: Option<Event>,
}

impl Step {
    /// Every leg's references to write when the action is [`Action::Write`] (the first leg's
    /// are its own, a second leg's the record's), else `None`: what a loop hands
    /// [`JointActuator::write_legs`](crate::JointActuator::write_legs).
    pub fn references(&self) -> Option<Legs<JointAngles>> {
        match self.action {
            Action::Write(first) => Some(Legs {
                first,
                second: self.record.second.map(|l| l.cmd_rad),
            }),
            Action::Release | Action::Stop => None,
        }
    }
}

/// What a finished (or running) controller reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// The fault that stopped the run, if any.
    pub fault: Option<Fault>,
    /// How the leg ended.
    pub end: End,
    /// Cycles stepped.
    pub cycles: u64,
    /// Walk cycles done (skipped deadlines included).
    pub walk_cycles: u64,
    /// Deadlines missed.
    pub missed: u64,
    /// The body estimate when the walk began (m).
    pub x_walk_start: Option<f64>,
    /// The last body estimate (m).
    pub x_end: Option<f64>,
    /// Where the walk stopped early at the IR window's edge, if it did
    /// ([`Controller::with_edge_stop`]): not a fault, the walk is scored up to there.
    pub edge: Option<EdgeReached>,
}

// ---- The IR filter ---------------------------------------------------------------------------

/// A median over the last `window` values, in fixed memory.
#[derive(Debug, Clone)]
struct Median {
    ring: [f64; MAX_MEDIAN_WINDOW],
    scratch: [f64; MAX_MEDIAN_WINDOW],
    window: usize,
    next: usize,
    len: usize,
}

impl Median {
    fn new(window: usize) -> Self {
        Self {
            ring: [0.0; MAX_MEDIAN_WINDOW],
            scratch: [0.0; MAX_MEDIAN_WINDOW],
            window: window.clamp(1, MAX_MEDIAN_WINDOW),
            next: 0,
            len: 0,
        }
    }

    fn push(&mut self, x: f64) -> f64 {
        if let Some(slot) = self.ring.get_mut(self.next) {
            *slot = x;
        }
        self.next = (self.next + 1) % self.window;
        self.len = (self.len + 1).min(self.window);
        let (Some(values), Some(sorted)) =
            (self.ring.get(..self.len), self.scratch.get_mut(..self.len))
        else {
            return f64::NAN;
        };
        sorted.copy_from_slice(values);
        sorted.sort_unstable_by(f64::total_cmp);
        sorted.get(self.len / 2).copied().unwrap_or(f64::NAN)
    }

    /// How many readings of the window are new ones: one more than the changes between
    /// consecutive values (a sensor sampled slower than the loop repeats its reading).
    fn fresh(&self) -> usize {
        let at = |k: usize| {
            self.ring
                .get((self.next + self.window - self.len + k) % self.window)
        };
        1 + (1..self.len).filter(|&k| at(k) != at(k - 1)).count()
    }
}

// ---- The body's speed -------------------------------------------------------------------------

/// The Sharp IR's output noise (V, sd) the edge stop allows for: about 3 counts of a 10-bit
/// ADC at 5 V, a few centimetres of position at the far end of the sensor's range, where its
/// curve is flat (the mock's sensor has the same, `mock::SensorParams::ir_noise_v`).
pub const IR_NOISE_V: f64 = 0.015;

/// How many standard deviations of the speed estimate's noise the edge stop looks past.
pub const EDGE_NOISE_SIGMAS: f64 = 3.0;

/// The body's speed from the filtered IR position, one position a cycle: the change over
/// the last `window` positions over their time span; 0 until `window` finite positions are
/// in (a NaN or unknown speed is never fed to the CPGs).
#[derive(Debug, Clone)]
struct SpeedEstimate {
    ring: [f64; MAX_MEDIAN_WINDOW],
    window: usize,
    next: usize,
    len: usize,
    span_s: f64,
}

impl SpeedEstimate {
    fn new(window: usize, period_s: f64) -> Self {
        let window = window.clamp(2, MAX_MEDIAN_WINDOW);
        Self {
            ring: [f64::NAN; MAX_MEDIAN_WINDOW],
            window,
            next: 0,
            len: 0,
            span_s: (window - 1) as f64 * period_s,
        }
    }

    /// The speed a body at rest reads at most, nearly always (m/s): [`EDGE_NOISE_SIGMAS`]
    /// standard deviations of the estimate, the difference of two medians of `fresh` new
    /// readings each over `span_s`, for a reading at `counts` with the IR's noise
    /// ([`IR_NOISE_V`], or one count where that is finer) through the curve's slope there.
    fn noise_floor(&self, cal: &Calibration, counts: u16, fresh: usize) -> f64 {
        let lsb_v = cal.adc.volts(1) - cal.adc.volts(0);
        let sigma_x = cal.ir_resolution_m(counts) * (IR_NOISE_V / lsb_v).max(1.0);
        // A median's sd is about 1.25 σ/√n; the difference of two, √2 times that.
        let sigma_v = 1.25 * core::f64::consts::SQRT_2 * sigma_x
            / libm::sqrt(fresh.max(1) as f64)
            / self.span_s;
        EDGE_NOISE_SIGMAS * sigma_v
    }

    /// Adds this cycle's position (NaN: not known yet) and returns the speed (m/s).
    fn push(&mut self, x: f64) -> f64 {
        if let Some(slot) = self.ring.get_mut(self.next) {
            *slot = x;
        }
        self.next = (self.next + 1) % self.window;
        self.len = (self.len + 1).min(self.window);
        // Once full, the next slot holds the oldest: `window - 1` cycles before `x`.
        let oldest = match self.ring.get(self.next) {
            Some(&o) if self.len == self.window => o,
            _ => f64::NAN,
        };
        let speed = (x - oldest) / self.span_s;
        if speed.is_finite() { speed } else { 0.0 }
    }
}

// ---- The controller --------------------------------------------------------------------------

fn close(a: JointAngles, b: JointAngles) -> bool {
    Joint::ALL
        .into_iter()
        .all(|j| libm::fabs(a[j] - b[j]) < 1e-9)
}

/// The approach waypoints: from the safe pose swing the hip forward in the air, straighten
/// the knee until the foot touches down ahead of the hip, then go to the CPGs' first
/// command. Each is clamped to the joint limits. The first leg's; [`leg_waypoints`] takes a
/// leg's calibration.
pub fn approach_waypoints(
    calibration: &Calibration,
    leg: &LegGeometry,
    first: JointAngles,
) -> [JointAngles; 4] {
    leg_waypoints(&calibration.leg(LegId::First), leg, first)
}

/// [`approach_waypoints`] of a leg of this calibration (its joint limits and safe pose).
pub fn leg_waypoints(
    calibration: &LegCalibration,
    leg: &LegGeometry,
    first: JointAngles,
) -> [JointAngles; 4] {
    let safe = calibration.safe_pose.angles();
    let ratio = (leg.hip_height - leg.l2) / leg.l1;
    let a = if libm::fabs(ratio) < 1.0 {
        0.9 * libm::acos(ratio)
    } else {
        0.5
    };
    let clamp = |x: JointAngles| {
        JointAngles::from_fn(|j| {
            let limits = calibration.joint(j);
            let angle = if x[j].is_finite() { x[j] } else { safe[j] };
            angle.clamp(limits.min_rad, limits.max_rad)
        })
    };
    [
        clamp(safe),
        clamp(JointAngles::new(a, safe.knee)),
        clamp(JointAngles::new(a, a)),
        clamp(first),
    ]
}

/// The pose a leg at `refs` lifts its foot to before the safe ramp
/// ([`Controller::with_lift_before_safe`]): the hip held, the knee bent to at least the safe
/// pose's knee-to-hip angle (within the joint limits).
pub fn lifted_pose(calibration: &LegCalibration, refs: JointAngles) -> JointAngles {
    let safe = calibration.safe_pose.angles();
    let limits = calibration.joint(Joint::Knee);
    let knee = refs.knee.max(refs.hip + (safe.knee - safe.hip));
    let knee = if knee.is_finite() { knee } else { safe.knee };
    JointAngles::new(refs.hip, knee.clamp(limits.min_rad, limits.max_rad))
}

/// The pose a leg brakes the carriage with ([`Controller::with_brake`]): the hip held at
/// `hip`, the knee bent so the foot reaches the ground (`0.9` of the exact angle, so the foot
/// presses a few millimetres in; the leg straight where it cannot reach), within the joint
/// limits. The foot comes down where it is, so nothing is swept on the ground.
pub fn planted_pose(calibration: &LegCalibration, leg: &LegGeometry, hip: f64) -> JointAngles {
    let safe = calibration.safe_pose.angles();
    let hip = if hip.is_finite() { hip } else { safe.hip };
    let ratio = (leg.hip_height - leg.l1 * libm::cos(hip)) / leg.l2;
    let bend = if libm::fabs(ratio) < 1.0 {
        0.9 * libm::acos(ratio)
    } else {
        0.0
    };
    let clamp = |j: Joint, x: f64| {
        let limits = calibration.joint(j);
        let x = if x.is_finite() { x } else { safe[j] };
        x.clamp(limits.min_rad, limits.max_rad)
    };
    JointAngles::new(clamp(Joint::Hip, hip), clamp(Joint::Knee, hip + bend))
}

/// The approach waypoints in the air ([`Controller::with_approach_in_the_air`]): from the safe
/// pose bend the knee to the lift of `first` ([`lifted_pose`]), swing the hip to `first`'s in
/// the air, then lower the foot to `first`: the foot touches down where the walk begins, so it
/// is never swept on the ground.
pub fn airborne_waypoints(calibration: &LegCalibration, first: JointAngles) -> [JointAngles; 4] {
    let safe = calibration.safe_pose.angles();
    let lift = lifted_pose(calibration, first);
    let limits = calibration.joint(Joint::Hip);
    let hip = if first.hip.is_finite() {
        first.hip
    } else {
        safe.hip
    };
    let lift = JointAngles::new(hip.clamp(limits.min_rad, limits.max_rad), lift.knee);
    let first = JointAngles::from_fn(|j| {
        let limits = calibration.joint(j);
        let angle = if first[j].is_finite() {
            first[j]
        } else {
            safe[j]
        };
        angle.clamp(limits.min_rad, limits.max_rad)
    });
    [safe, JointAngles::new(safe.hip, lift.knee), lift, first]
}

/// What drives the joints in the walk phase: the gait's CPGs ([`LegCpg`] for one leg,
/// [`Cpgs`] for any robot), or another source of references stepped at the CPGs' rate (a
/// scripted trajectory played back, as the bench evolution's automatic reset does). The
/// controller steps it `steps_per_cycle` times a walk cycle and writes its
/// [`output`](Pattern::output), through the same limits and watchdogs. An output with a
/// second leg makes a two-leg controller.
pub trait Pattern {
    /// Every leg's joint references now (rad). The number of legs must not change.
    fn output(&self) -> Legs<JointAngles>;
    /// Whether it wants the senses ([`step_fed`](Pattern::step_fed)) rather than
    /// [`step`](Pattern::step).
    fn has_feedback(&self) -> bool;
    /// One step, open loop.
    fn step(&mut self);
    /// One step, fed each leg's senses.
    fn step_fed(&mut self, senses: &Legs<Senses<f64>>);
}

impl Pattern for LegCpg {
    fn output(&self) -> Legs<JointAngles> {
        Legs::one(LegCpg::output(self))
    }

    fn has_feedback(&self) -> bool {
        LegCpg::has_feedback(self)
    }

    fn step(&mut self) {
        LegCpg::step(self);
    }

    fn step_fed(&mut self, senses: &Legs<Senses<f64>>) {
        LegCpg::step_fed(self, &senses.first);
    }
}

/// Every leg's CPGs of a gait, as `gait::Simulator::robot_cpgs` builds them (the same
/// fields as `gait::RobotCpgs`; this crate does not depend on `gait`): the first leg's and,
/// for a two-leg robot, the second leg's with the synaptic weight `w` between the legs'
/// neurons. Two legs step together with [`LegCpg::step_pair`], exactly as the simulator's
/// two-leg walker steps them; one leg steps as [`LegCpg`] does.
#[derive(Debug, Clone, Copy)]
pub struct Cpgs {
    /// The first (or only) leg's.
    pub first: LegCpg,
    /// The second leg's, and the synaptic weight between the legs' neurons.
    pub second: Option<(LegCpg, f64)>,
}

impl Pattern for Cpgs {
    fn output(&self) -> Legs<JointAngles> {
        Legs {
            first: self.first.output(),
            second: self.second.as_ref().map(|(cpg, _)| cpg.output()),
        }
    }

    fn has_feedback(&self) -> bool {
        self.first.has_feedback()
    }

    fn step(&mut self) {
        match &mut self.second {
            None => self.first.step(),
            Some((second, w)) => LegCpg::step_pair(&mut self.first, second, *w, None),
        }
    }

    fn step_fed(&mut self, senses: &Legs<Senses<f64>>) {
        match &mut self.second {
            None => self.first.step_fed(&senses.first),
            Some((second, w)) => {
                // Without the second leg's senses (never from the controller) it is fed the
                // first's.
                let fed = senses.second.as_ref().unwrap_or(&senses.first);
                LegCpg::step_pair(&mut self.first, second, *w, Some([&senses.first, fed]));
            }
        }
    }
}

/// One leg's part of the controller's state.
#[derive(Debug, Clone, Copy)]
struct LegState {
    /// The leg's joints and safe pose.
    cal: LegCalibration,
    /// The approach's waypoints.
    waypoints: [JointAngles; 4],
    /// The last references commanded.
    refs: JointAngles,
    /// Whether the foot was in stance at the last reading.
    stance: bool,
    /// What the leg's CPGs are fed.
    senses: Senses<f64>,
    /// The pose it brakes the carriage with (set when the walk ends).
    planted: JointAngles,
    /// The leg's geometry (for the brake's pose).
    geometry: LegGeometry,
}

impl LegState {
    fn new(cal: LegCalibration, geometry: &LegGeometry, first: JointAngles) -> Self {
        let safe = cal.safe_pose.angles();
        Self {
            waypoints: leg_waypoints(&cal, geometry, first),
            planted: safe,
            geometry: *geometry,
            cal,
            refs: safe,
            stance: false,
            senses: Senses {
                load: 0.0,
                angles: safe,
                speed: 0.0,
            },
        }
    }
}

/// The bench's control logic for one run; see the [module docs](self). The walk is driven by
/// a [`Pattern`]: the gait's [`LegCpg`] by default.
#[derive(Debug, Clone)]
pub struct Controller<P = LegCpg> {
    cal: Calibration,
    config: ControllerConfig,
    cpg: P,
    legs: Legs<LegState>,
    phase: Phase,
    started: bool,
    end: End,
    fault: Option<Fault>,
    waypoint: usize,
    hold: u64,
    walk_cycle: u64,
    safe_cycles: u64,
    safe_reached: bool,
    median: Median,
    x_est: f64,
    speed: SpeedEstimate,
    /// The speed estimate's noise floor where the body is (m/s, `SpeedEstimate::noise_floor`).
    speed_noise: f64,
    x_walk_start: Option<f64>,
    last_fresh: u64,
    last_fresh_cycle: u64,
    bad_ir: u64,
    last_ir_error: Option<CurveError>,
    last_ir: Option<u16>,
    ir_same_cycles: u64,
    garbage_window_start: u64,
    cycle: u64,
    missed: u64,
    edge_stop: Option<EdgeStop>,
    edge: Option<EdgeReached>,
    lift_first: bool,
    lifted: bool,
    brake: bool,
    braking: bool,
    brake_cycles: u64,
    still_cycles: u64,
    ir_range_fault: bool,
}

impl<P: Pattern> Controller<P> {
    /// A controller for one run of `cpg` (the gait, at its first step) on a bench with this
    /// calibration and the model's leg geometry (for the approach); a pattern with a second
    /// leg makes a two-leg controller (the second leg's calibration is [`Calibration::leg2`]).
    pub fn new(
        calibration: Calibration,
        config: ControllerConfig,
        cpg: P,
        geometry: &LegGeometry,
    ) -> Self {
        let v0 = cpg.output();
        Self {
            legs: v0.map_legs(|leg, first| LegState::new(calibration.leg(leg), geometry, first)),
            cal: calibration,
            median: Median::new(config.median_window),
            config,
            cpg,
            phase: Phase::Approach,
            started: false,
            end: End::Running,
            fault: None,
            waypoint: 0,
            hold: 0,
            walk_cycle: 0,
            safe_cycles: 0,
            safe_reached: false,
            x_est: f64::NAN,
            speed: SpeedEstimate::new(config.median_window, config.period_s),
            speed_noise: 0.0,
            x_walk_start: None,
            last_fresh: 0,
            last_fresh_cycle: 0,
            bad_ir: 0,
            last_ir_error: None,
            last_ir: None,
            ir_same_cycles: 0,
            garbage_window_start: 0,
            cycle: 0,
            missed: 0,
            edge_stop: None,
            edge: None,
            lift_first: false,
            lifted: false,
            brake: false,
            braking: false,
            brake_cycles: 0,
            still_cycles: 0,
            ir_range_fault: true,
        }
    }

    /// The same controller with no fault for an IR reading out of range ([`Fault::OutOfRange`]):
    /// for a move that starts with the body beyond the sensor's window and brings it back (the
    /// automatic reset's blind step). Every other watchdog stays.
    pub fn without_ir_range_fault(mut self) -> Self {
        self.ir_range_fault = false;
        self
    }

    /// The same controller, its ramp to the safe pose lifting each foot first: the knee bends
    /// (the hip held) until the shank is at the safe pose's angle to the thigh (the foot then
    /// clear of the ground at any hip angle, [`lifted_pose`]), and only then does the leg go to
    /// the safe pose. The direct ramp drags a foot still on the ground backwards as the hip
    /// swings to the safe pose: a stroke that, on the mock's kinetic bench, sends the carriage
    /// coasting 0.4 m on (bench evolution, which must keep the carriage in the IR's window,
    /// uses this).
    pub fn with_lift_before_safe(mut self) -> Self {
        self.lift_first = true;
        self
    }

    /// The same controller, braking the carriage at the walk's end: every foot is put down
    /// where it is, the hip held ([`planted_pose`]), and held there until the body reads at rest for
    /// [`BRAKE_STILL_S`] (at most [`BRAKE_TIMEOUT_S`]), and only then does the safe ramp
    /// begin. On a low-friction rail the carriage coasts on after a walk (its time constant
    /// on the mock's nominal bench is 1.2 s); the foot's friction stops it where the walk
    /// ended. Not after a fault or a stop request: those ramp to the safe pose at once.
    pub fn with_brake(mut self) -> Self {
        self.brake = true;
        self
    }

    /// The same controller, its approach in the air ([`airborne_waypoints`]): the foot
    /// touches down at the walk's first command, so the approach does not push the carriage.
    pub fn with_approach_in_the_air(mut self) -> Self {
        for (_, l) in self.legs.iter_mut() {
            let first = l.waypoints[3];
            l.waypoints = airborne_waypoints(&l.cal, first);
        }
        self
    }

    /// The same controller, its walk stopped early when the body is about to leave the IR's
    /// window ([`EdgeStop::leaving`], on the body estimate and its speed): the leg ramps to
    /// the safe pose as at the walk's end, [`Event::EdgeStop`] says so and
    /// [`Summary::edge`] where and when. Not a fault: a trial that walks to the edge is
    /// scored. Checked on walk cycles only, after the first [`EDGE_GRACE_S`].
    pub fn with_edge_stop(mut self, edge: EdgeStop) -> Self {
        self.edge_stop = Some(edge);
        self
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.cal
    }

    /// The gait's CPGs (the walk's pattern).
    pub fn cpg(&self) -> &P {
        &self.cpg
    }

    /// The phase the next cycle starts in.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// How many legs the controller drives (1 or 2).
    pub fn leg_count(&self) -> usize {
        self.legs.count()
    }

    /// The last references commanded (the safe pose before the first cycle): the first
    /// leg's.
    pub fn references(&self) -> JointAngles {
        self.legs.first.refs
    }

    /// Every leg's last references.
    pub fn leg_references(&self) -> Legs<JointAngles> {
        self.legs.map(|l| l.refs)
    }

    /// Whether the (first leg's) foot was in stance at the last reading.
    pub fn stance(&self) -> bool {
        self.legs.first.stance
    }

    /// What the (first leg's) CPGs are fed when they have feedback: the senses of the last
    /// successful reading (before the first: no load, the safe pose).
    pub fn senses(&self) -> Senses<f64> {
        self.legs.first.senses
    }

    /// Every leg's senses.
    pub fn leg_senses(&self) -> Legs<Senses<f64>> {
        self.legs.map(|l| l.senses)
    }

    /// The (first leg's) approach's waypoints.
    pub fn waypoints(&self) -> &[JointAngles; 4] {
        &self.legs.first.waypoints
    }

    /// A leg's approach waypoints (`None` for a second leg the controller does not have).
    pub fn leg_waypoints(&self, leg: LegId) -> Option<&[JointAngles; 4]> {
        self.legs.get(leg).map(|l| &l.waypoints)
    }

    /// The fault that stopped the run, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Whether the run is over (nothing more to write).
    pub fn finished(&self) -> bool {
        self.end != End::Running
    }

    /// The run so far.
    pub fn summary(&self) -> Summary {
        Summary {
            fault: self.fault,
            end: self.end,
            cycles: self.cycle,
            walk_cycles: self.walk_cycle,
            missed: self.missed,
            x_walk_start: self.x_walk_start,
            x_end: self.x_est.is_finite().then_some(self.x_est),
            edge: self.edge,
        }
    }

    /// Starts the run: returns the pose to write before turning torque on (the safe pose),
    /// or `None` — nothing is to move — when a stop was requested already (during the
    /// set-up). `fresh` and `garbage` are the link's counters now. The first leg's pose;
    /// [`power_up_legs`](Self::power_up_legs) gives every leg's.
    pub fn power_up(
        &mut self,
        stop_requests: u32,
        fresh: u64,
        garbage: u64,
    ) -> Option<JointAngles> {
        self.power_up_legs(stop_requests, fresh, garbage)
            .map(|l| l.first)
    }

    /// [`power_up`](Self::power_up), returning every leg's pose (its safe pose).
    pub fn power_up_legs(
        &mut self,
        stop_requests: u32,
        fresh: u64,
        garbage: u64,
    ) -> Option<Legs<JointAngles>> {
        if self.started || self.finished() {
            return None;
        }
        if stop_requests > 0 {
            self.fault = Some(Fault::Interrupted);
            self.end = End::NothingMoved;
            return None;
        }
        self.started = true;
        self.last_fresh = fresh;
        self.garbage_window_start = garbage;
        Some(self.leg_references())
    }

    /// A device call (enabling or writing; a failed read goes into [`Inputs::sample`])
    /// failed with an error of `kind`. The device cannot be trusted to follow a ramp, so the
    /// answer is [`Action::Release`] (or [`Action::Stop`] if the run never started). The
    /// first fault of a run is the one reported.
    pub fn device_failed(&mut self, op: DeviceOp, kind: ErrorKind) -> Action {
        if self.fault.is_none() {
            self.fault = Some(Fault::Device { op, kind });
        }
        if self.finished() {
            Action::Stop
        } else if self.started {
            Action::Release
        } else {
            self.end = End::NothingMoved;
            Action::Stop
        }
    }

    /// Reports whether the release asked for by [`Action::Release`] succeeded.
    pub fn released(&mut self, ok: bool) {
        if self.end == End::Running {
            self.end = if ok { End::Released } else { End::Unreachable };
        }
    }

    fn record(&self, input: &Inputs) -> CycleRecord {
        CycleRecord {
            t_ns: input.t_ns,
            cycle: self.cycle,
            mode: self.phase,
            cpg_rad: JointAngles::from_fn(|_| f64::NAN),
            cmd_rad: self.legs.first.refs,
            measured_rad: JointAngles::from_fn(|_| f64::NAN),
            ir_counts: 0,
            ir_v: f64::NAN,
            ir_m: f64::NAN,
            fsr_counts: [0; FOOT_SENSORS],
            fsr_v: [f64::NAN; FOOT_SENSORS],
            fsr_n: [f64::NAN; FOOT_SENSORS],
            x_body_raw_m: f64::NAN,
            x_body_m: self.x_est,
            stance: false,
            feedback: false,
            fed_load: f64::NAN,
            fed_rad: JointAngles::from_fn(|_| f64::NAN),
            fed_speed_mps: f64::NAN,
            wake_latency_us: f64::NAN,
            work_us: f64::NAN,
            missed: self.missed,
            sensors_ok: false,
            second: self.legs.second.map(|l| LegRecord::unread(l.refs)),
        }
    }

    fn release(&mut self, reason: ReleaseReason, record: CycleRecord) -> Step {
        Step {
            action: Action::Release,
            record,
            event: Some(Event::Releasing(reason)),
        }
    }

    /// Runs one cycle: the skipped deadlines, the reading (filter, stance, watchdogs), the
    /// phase, the target and its limits. Returns what to do and the cycle's record. On a
    /// two-leg controller this is [`step_legs`](Self::step_legs) with the second leg unread
    /// (no load, stance off, its references as its angles).
    pub fn step(&mut self, input: &Inputs) -> Step {
        self.step_legs(input, None)
    }

    /// [`step`](Self::step) with a two-leg bench's second leg's reading, taken with
    /// `input.sample` ([`Sensors::read_legs`](crate::Sensors::read_legs)); ignored by a one-leg
    /// controller.
    pub fn step_legs(&mut self, input: &Inputs, second: Option<&LegSample>) -> Step {
        let mut record = self.record(input);
        if !self.started || self.finished() {
            return Step {
                action: Action::Stop,
                record,
                event: None,
            };
        }
        let config = self.config;

        // 0. The safe ramp: over once the pose is reached and has settled; released when it
        //    takes too long or a second stop is requested.
        if self.phase == Phase::Safe {
            if self.safe_reached && self.safe_cycles > config.settle_cycles {
                self.end = End::SafePose;
                return Step {
                    action: Action::Stop,
                    record,
                    event: None,
                };
            }
            if self.safe_cycles > config.safe_timeout_cycles {
                return self.release(ReleaseReason::SafeTimeout, record);
            }
            if input.stop_requests > 1 {
                if self.fault.is_none() {
                    self.fault = Some(Fault::Interrupted);
                }
                return self.release(ReleaseReason::SecondStop, record);
            }
        }

        // 1. Deadlines missed entirely: the CPGs run through them (fed the last senses).
        if input.skipped > 0 {
            self.missed = self.missed.saturating_add(input.skipped);
            record.missed = self.missed;
            if self.phase == Phase::Walk {
                let n = input
                    .skipped
                    .min(config.walk_cycles.saturating_sub(self.walk_cycle));
                self.step_cpg(n.saturating_mul(u64::from(config.steps_per_cycle)));
                self.walk_cycle = self.walk_cycle.saturating_add(input.skipped);
            }
        }

        // 2. The reading: body estimate, stance, watchdogs.
        self.read(input, second, &mut record);

        // 3. A fault or a stop request ends the gait: ramp to the safe pose.
        if input.stop_requests > 0 && self.fault.is_none() {
            self.fault = Some(Fault::Interrupted);
        }
        if let Some(fault) = self.fault {
            if !fault.device_usable() {
                return self.release(ReleaseReason::DeviceFault, record);
            }
            if self.phase != Phase::Safe {
                self.phase = Phase::Safe;
                self.safe_cycles = 0;
            }
        }

        // 4. The target of this cycle, every leg's.
        let mut event = None;
        let mut target = self.legs.map(|l| l.cal.safe_pose.angles());
        if self.phase == Phase::Approach {
            // Every leg at its waypoint: the next waypoint (the legs move together).
            let i = self.waypoint;
            let wp = self
                .legs
                .map(|l| l.waypoints.get(i).copied().unwrap_or(l.refs));
            let arrived = self
                .legs
                .iter()
                .all(|(leg, l)| wp.get(leg).is_some_and(|&w| close(l.refs, w)));
            if arrived {
                if self.waypoint + 1 < self.legs.first.waypoints.len() {
                    self.waypoint += 1;
                } else {
                    self.hold += 1;
                }
            }
            if self.hold > config.settle_cycles {
                self.phase = Phase::Walk;
                self.x_walk_start = self.x_est.is_finite().then_some(self.x_est);
                event = Some(Event::Walk);
            }
            target = wp;
        }
        if self.phase == Phase::Walk {
            let speed = self.legs.first.senses.speed;
            // Not in the walk's first [`EDGE_GRACE_S`]: the approach's own motion is dying out.
            let grace = libm::ceil(EDGE_GRACE_S / config.period_s) as u64;
            // Towards the low edge the speed counts less its noise floor: there, at the far
            // end of the IR's range, one count is centimetres, and the reading's flicker read
            // as a speed stopped walks that had not moved back at all (the default
            // calibration's start is there). A carriage that does leave that edge is seen
            // leaving (the IR's out-of-range fault stops it), so a late stop costs a failed
            // trial at worst. Towards the high edge the speed counts whole: below the sensor's
            // near end its reading stays pinned, the carriage leaves unseen, and the stop
            // must come in time.
            let moving = if speed < 0.0 {
                (speed + self.speed_noise).min(0.0)
            } else {
                speed
            };
            let at_edge = self.walk_cycle >= grace
                && self
                    .edge_stop
                    .is_some_and(|e| self.x_est.is_finite() && e.leaving(self.x_est, moving));
            if self.walk_cycle >= config.walk_cycles || at_edge {
                self.phase = Phase::Safe;
                self.safe_cycles = 0;
                self.braking = self.brake;
                for (_, l) in self.legs.iter_mut() {
                    l.planted = planted_pose(&l.cal, &l.geometry, l.refs.hip);
                }
                event = Some(Event::WalkOver);
                if at_edge && self.walk_cycle < config.walk_cycles {
                    event = Some(Event::EdgeStop);
                    self.edge = Some(EdgeReached {
                        walk_s: self.walk_cycle as f64 * config.period_s,
                        walk_cycles: self.walk_cycle,
                        x_m: self.x_est,
                        speed_mps: speed,
                    });
                }
                target = self.legs.map(|l| l.cal.safe_pose.angles());
            } else {
                // Sensory feedback: the senses are this cycle's reading's.
                let v = self.cpg.output();
                let fed = self.cpg.has_feedback();
                record.feedback = fed;
                if fed {
                    record.fed_speed_mps = self.legs.first.senses.speed;
                }
                for (leg, l) in self.legs.iter() {
                    let mut part = record.leg(leg).unwrap_or(LegRecord::unread(l.refs));
                    part.cpg_rad = v.get(leg).copied().unwrap_or(part.cpg_rad);
                    if fed {
                        part.fed_load = l.senses.load;
                        part.fed_rad = l.senses.angles;
                    }
                    record.set_leg(leg, part);
                }
                self.step_cpg(u64::from(config.steps_per_cycle));
                self.walk_cycle += 1;
                target = v;
            }
        }
        // The brake: every foot planted under its hip until the body is at rest.
        if self.phase == Phase::Safe && self.braking {
            let speed = self.legs.first.senses.speed;
            let down = self.legs.iter().all(|(_, l)| close(l.refs, l.planted));
            if down && speed.is_finite() && libm::fabs(speed) < EdgeStop::MIN_SPEED {
                self.still_cycles += 1;
            } else {
                self.still_cycles = 0;
            }
            self.brake_cycles += 1;
            let still = libm::ceil(BRAKE_STILL_S / config.period_s) as u64;
            let timeout = libm::ceil(BRAKE_TIMEOUT_S / config.period_s) as u64;
            if self.fault.is_some() || self.still_cycles >= still || self.brake_cycles > timeout {
                self.braking = false;
            } else {
                target = self.legs.map(|l| l.planted);
            }
        }
        // The safe ramp lifting the feet first: every leg to its lifted pose, then the ramp.
        if self.phase == Phase::Safe && !self.braking && self.lift_first && !self.lifted {
            let lifts = self.legs.map(|l| lifted_pose(&l.cal, l.refs));
            let up = self
                .legs
                .iter()
                .all(|(leg, l)| lifts.get(leg).is_some_and(|&p| close(l.refs, p)));
            if up {
                self.lifted = true;
            } else {
                target = lifts;
            }
        }
        record.mode = self.phase;

        // 5. References within each leg's joint and rate limits.
        let mut at_safe = true;
        for (leg, l) in self.legs.iter_mut() {
            let to = target.get(leg).copied().unwrap_or(l.refs);
            let refs = l.refs;
            l.refs =
                JointAngles::from_fn(|j| l.cal.joint(j).limit(refs[j], to[j], config.period_s));
            at_safe &= close(l.refs, l.cal.safe_pose.angles());
            let mut part = record.leg(leg).unwrap_or(LegRecord::unread(l.refs));
            part.cmd_rad = l.refs;
            record.set_leg(leg, part);
        }
        if self.phase == Phase::Safe && !self.braking {
            self.safe_cycles += 1;
            if at_safe {
                self.safe_reached = true;
            }
        }
        self.cycle += 1;
        Step {
            action: Action::Write(self.legs.first.refs),
            record,
            event,
        }
    }

    /// `n` CPG steps: fed the current senses when the CPGs have feedback, else open loop.
    fn step_cpg(&mut self, n: u64) {
        if self.cpg.has_feedback() {
            let senses = self.leg_senses();
            for _ in 0..n {
                self.cpg.step_fed(&senses);
            }
        } else {
            for _ in 0..n {
                self.cpg.step();
            }
        }
    }

    /// One leg's foot and angles of a successful reading: its record, stance and senses
    /// (`None`: the leg was not read).
    fn read_leg(&mut self, leg: LegId, sample: Option<&LegSample>, record: &mut CycleRecord) {
        let threshold = stance_threshold_n(&self.cal);
        let feedback = self.cal.feedback;
        let Some(l) = self.legs.get_mut(leg) else {
            return;
        };
        let mut part = record.leg(leg).unwrap_or(LegRecord::unread(l.refs));
        let measured = sample.and_then(|s| s.joint_angles);
        if let Some(s) = sample {
            if let Some(a) = s.joint_angles {
                part.measured_rad = a;
            }
            part.fsr_counts = s.foot_counts;
            part.fsr_v = s.foot_volts;
            part.fsr_n = s.foot_force_n.map(|f| f.unwrap_or(f64::NAN));
        }
        let total: f64 = part.fsr_n.iter().filter(|f| f.is_finite()).sum();
        l.stance = total >= threshold;
        part.stance = l.stance;
        // The feedback's senses; an angle not measured (or not finite) is the reference
        // last written.
        let refs = l.refs;
        l.senses = Senses {
            load: feedback.load(&part.fsr_n),
            angles: JointAngles::from_fn(|j| match measured {
                Some(a) if a[j].is_finite() => a[j],
                _ => refs[j],
            }),
            speed: l.senses.speed,
        };
        record.set_leg(leg, part);
    }

    /// The reading's part of a cycle.
    fn read(&mut self, input: &Inputs, second: Option<&LegSample>, record: &mut CycleRecord) {
        let config = self.config;
        let checking = self.phase != Phase::Safe;
        match &input.sample {
            Ok(s) => {
                record.sensors_ok = true;
                record.ir_counts = s.raw.proximity_counts;
                record.ir_v = s.proximity_volts;
                self.read_leg(LegId::First, Some(&s.leg()), record);
                self.read_leg(LegId::Second, second, record);
                match s.proximity_m {
                    Ok(d) if d.is_finite() => {
                        self.bad_ir = 0;
                        record.ir_m = d;
                        record.x_body_raw_m = self.cal.rail.body_x_m(d);
                        self.x_est = self.median.push(record.x_body_raw_m);
                        record.x_body_m = self.x_est;
                    }
                    Ok(d) => {
                        self.bad_ir = self.bad_ir.saturating_add(1);
                        self.last_ir_error = Some(CurveError::NotFinite {
                            quantity: "IR distance (m)",
                            value: d,
                        });
                    }
                    Err(e) => {
                        self.bad_ir = self.bad_ir.saturating_add(1);
                        self.last_ir_error = Some(e);
                    }
                }
                let speed = self.speed.push(self.x_est);
                self.speed_noise =
                    self.speed
                        .noise_floor(&self.cal, s.raw.proximity_counts, self.median.fresh());
                for (_, l) in self.legs.iter_mut() {
                    l.senses.speed = speed;
                }
                if self.last_ir == Some(s.raw.proximity_counts) {
                    self.ir_same_cycles = self.ir_same_cycles.saturating_add(1);
                } else {
                    self.ir_same_cycles = 0;
                    self.last_ir = Some(s.raw.proximity_counts);
                }
            }
            Err(kind) => {
                if checking && *kind != ErrorKind::Timeout && self.fault.is_none() {
                    self.fault = Some(Fault::Device {
                        op: DeviceOp::Reading,
                        kind: *kind,
                    });
                }
            }
        }

        // Watchdogs.
        if input.fresh != self.last_fresh {
            self.last_fresh = input.fresh;
            self.last_fresh_cycle = self.cycle;
        }
        if !checking || self.fault.is_some() {
            return;
        }
        let stale = self.cycle.saturating_sub(self.last_fresh_cycle);
        if stale > config.watchdog_periods {
            self.fault = Some(Fault::Watchdog { periods: stale });
        } else if self.ir_range_fault && self.bad_ir > config.watchdog_periods {
            self.fault = Some(Fault::OutOfRange {
                periods: self.bad_ir,
                error: self.last_ir_error.unwrap_or(CurveError::NotFinite {
                    quantity: "IR distance (m)",
                    value: f64::NAN,
                }),
            });
        } else if config.stuck_cycles > 0 && self.ir_same_cycles > config.stuck_cycles {
            self.fault = Some(Fault::Stuck {
                counts: self.last_ir.unwrap_or(0),
                cycles: self.ir_same_cycles,
            });
        }
        if self.cycle.is_multiple_of(config.cycles_per_second()) {
            self.garbage_window_start = input.garbage;
        } else {
            let count = input.garbage.saturating_sub(self.garbage_window_start);
            if count > config.garbage_per_second {
                self.fault = Some(Fault::Garbage { count });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_rejects_a_short_outlier() {
        let mut m = Median::new(9);
        for _ in 0..9 {
            m.push(0.1);
        }
        for _ in 0..4 {
            assert_eq!(m.push(5.0), 0.1);
        }
        assert_eq!(m.push(5.0), 5.0);
    }

    #[test]
    fn the_median_survives_nan_and_any_window() {
        for window in [0, 1, 5, MAX_MEDIAN_WINDOW, usize::MAX] {
            let mut m = Median::new(window);
            for x in [f64::NAN, 1.0, f64::INFINITY, -2.0, f64::NAN] {
                let _ = m.push(x);
            }
        }
    }
}
