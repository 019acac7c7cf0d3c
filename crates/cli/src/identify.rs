//! `cpgwalk identify`: system identification of the kinetic model's bench parameters
//! (`dynamics::Bench`) from the bench's own logs (`cpgwalk run --log`, `bench_log.rs`).
//!
//! Each log is replayed through the one simulator of the bench: a noise-free
//! [`MockBench`] on `Plant::Dynamic(candidate)`, powered up as `run` powers up (the safe
//! pose written, torque on), the carriage where the log's first IR estimate puts it, then per
//! logged cycle `advance` to the cycle's time, read the state, `write_angles(cmd)`: the
//! commanded references held over each control cycle exactly as the bench held them (on the
//! log's own bench the replay gives back its measured angles to the bit). The predicted
//! channels are compared with the logged ones:
//!
//! - **body position**: the predicted `x_b`, sampled and held where the log's IR reading
//!   changed (the Sharp measures every 38 ms and holds its output), through the same running
//!   median as the controller's IR estimate (its window from the log's rate, fed at the
//!   cycles where the log had an IR reading), against the log's `x_body_m`. The median lags a
//!   moving body by half its window (75 ms at 100 Hz) and the hold by half its period; doing
//!   the same to the prediction takes both lags out of the residual, while the prediction is
//!   neither quantised nor noisy, so the cost stays smooth in the parameters. (The raw `ir_m`
//!   instead would put the Sharp's outliers, up to 0.3 V, into a least-squares residual.) The
//!   rail is uniform, so the model is the same wherever the carriage starts: a constant offset
//!   per log (the error of the first IR reading) is removed in closed form (the mean
//!   difference);
//! - **joint angles**, where the log has them (Dynamixel servos report them, hobby servos
//!   do not): predicted against `hip_rad`, `knee_rad`.
//!
//! The cost is the weighted sum of each channel's normalised mean squared residual (pooled over
//! the logs: the squared residuals over the logged channel's squared deviations from its
//! per-log mean, each floored at a resolution, [`X_FLOOR_M`], [`ANGLE_FLOOR_RAD`]), with the
//! weights [`W_BODY`], [`W_HIP`], [`W_KNEE`]. CMA-ES (`ga::CmaEs` through `ga::run`, rayon over
//! candidates, seeded) minimises it over the parameters of `--params` in log-scaled boxes
//! ([`search_box`]), in stages ([`fit`]). The result is `--out` (the `--start` bench, or the
//! logs' protocol's mock plant, with the fitted values substituted) and its report, printed
//! and written as JSON beside it (`BENCH.toml` → `BENCH.report.json`): every channel's RMS
//! residual per log before (the start bench) and after (the fitted one), and the distance
//! walked, predicted and logged, for the fitted logs and the `--holdout` ones.
//! `docs/identify.md` has the rest.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Result;
use bench_io::controller::ControllerConfig;
use bench_io::mock::{MockBench, MockConfig, Plant, SensorParams, ServoKind};
use bench_io::{Calibration, JointActuator, JointAngles, Protocol};
use dynamics::{Bench, BenchRanges};
use ga::{Bound, CmaEs, CmaEsConfig, Evaluation, Problem, RunOptions, StopCriteria};
use serde::Serialize;
use serde_json::Value;

use crate::args::IdentifyArgs;
use crate::failure::bad_input;

/// The weight of the body position's normalised MSE in the cost.
pub const W_BODY: f64 = 1.0;
/// The weight of the hip angle's normalised MSE (where the log measures it). The angles are
/// the precise channel (a Dynamixel reads its angle to 0.0015 rad, 0.5 % of the angles'
/// ~0.3 rad spread, while the IR body estimate is good to a few mm at 40 cm and a few cm at
/// 70 cm, 5–30 % of a short walk's spread), so they weigh more than the body; not as much as
/// their precision alone would say (100× and more), because the body is the channel that
/// sees the rail's and the foot's friction, and the model's own error in the angles on a
/// real bench is far above their resolution. Measured (`docs/identify.md`): 1 lets the IR's
/// noise bias the servo gain by 5 %; 10 and 30 sharpen the gain's valley against the
/// frictions' flat one, and 800 evaluations then end off the noise floor; 3 fits both.
pub const W_HIP: f64 = 3.0;
/// The weight of the knee angle's normalised MSE, as [`W_HIP`].
pub const W_KNEE: f64 = 3.0;
/// The body channel's normaliser is at least this standard deviation (m): the IR's noise at
/// 40–70 cm, so a log where the body barely moves does not make its residual count for ever
/// more.
pub const X_FLOOR_M: f64 = 0.005;
/// The angle channels' normaliser is at least this standard deviation (rad).
pub const ANGLE_FLOOR_RAD: f64 = 0.005;
/// How far a parameter's search box reaches at least, as a factor either way of its start
/// value (log-scaled).
pub const FACTOR: f64 = 4.0;

/// The most logs (fitted and held out together).
pub const MAX_LOGS: usize = 64;
/// The most logged cycles over all logs: each is held in memory (about 100 bytes) and replayed
/// by every evaluation. An hour at 100 Hz is 360 000.
pub const MAX_CYCLES: usize = 1_000_000;
/// The most simulated time over all logs (s): every evaluation replays it all (about 3.4 ms
/// of one core per simulated second in the ci profile), so an hour of logs costs 12 s of one
/// core per evaluation.
pub const MAX_REPLAY_S: f64 = 3_600.0;
/// The longest gap between two logged cycles (s): the loop's watchdog stops a run after
/// 0.25 s without sensor data, so a longer gap is not a bench log.
pub const MAX_GAP_S: f64 = 1.0;
/// The most evaluations `--evaluations` accepts.
pub const MAX_EVALUATIONS: u64 = 1_000_000;
/// The default budget: enough for the default seven parameters from two or three short logs
/// (`docs/identify.md`: six seeds of six at the noise floor), 12–16 s for a 3 s and a 4 s walk
/// and 30 s for three 5 s walks on two cores in the ci profile.
pub const DEFAULT_EVALUATIONS: u64 = 800;
/// The default seed.
pub const DEFAULT_SEED: u64 = 1;

/// A bench parameter `identify` can fit: its dotted name in the bench file, how to read and
/// write it, and the `[randomize]` range it has, if any.
#[derive(Debug)]
struct Param {
    name: &'static str,
    unit: &'static str,
    get: fn(&Bench) -> f64,
    set: fn(&mut Bench, f64),
    range: fn(&BenchRanges) -> Option<[f64; 2]>,
}

/// The servo frame's granularity (s): the model's internal step at the mock's 1 ms physics
/// step, of which a frame must be a whole number.
const FRAME_STEP: f64 = dynamics::CONVERGED_STEP;

/// A frame snapped to a whole number of internal steps (at least one).
fn snap_frame(frame: f64) -> f64 {
    (frame / FRAME_STEP).round().max(1.0) * FRAME_STEP
}

/// Every parameter `--params` may name.
const PARAMS: [Param; 11] = [
    Param {
        name: "servo.kp",
        unit: "N·m/rad",
        get: |b| b.servo.kp,
        set: |b, v| b.servo.kp = v,
        range: |r| Some(r.servo_kp),
    },
    Param {
        name: "servo.torque_limit",
        unit: "N·m",
        get: |b| b.servo.torque_limit,
        set: |b, v| b.servo.torque_limit = v,
        range: |_| None,
    },
    Param {
        name: "servo.no_load_speed",
        unit: "rad/s",
        get: |b| b.servo.no_load_speed,
        set: |b, v| b.servo.no_load_speed = v,
        range: |_| None,
    },
    Param {
        name: "servo.frame",
        unit: "s",
        get: |b| b.servo.frame,
        set: |b, v| b.servo.frame = snap_frame(v),
        range: |r| Some(r.servo_frame),
    },
    Param {
        name: "servo.armature",
        unit: "kg·m²",
        get: |b| b.servo.armature,
        set: |b, v| b.servo.armature = v,
        range: |_| None,
    },
    Param {
        name: "carriage.viscous",
        unit: "N·s/m",
        get: |b| b.carriage.viscous,
        set: |b, v| b.carriage.viscous = v,
        range: |r| Some(r.carriage_viscous),
    },
    Param {
        name: "carriage.coulomb",
        unit: "N",
        get: |b| b.carriage.coulomb,
        set: |b, v| b.carriage.coulomb = v,
        range: |_| None,
    },
    Param {
        name: "carriage.mass",
        unit: "kg",
        get: |b| b.carriage.mass,
        set: |b, v| b.carriage.mass = v,
        range: |r| Some(r.carriage_mass),
    },
    Param {
        name: "contact.friction",
        unit: "",
        get: |b| b.contact.friction,
        set: |b, v| b.contact.friction = v,
        range: |r| Some(r.contact_friction),
    },
    Param {
        name: "contact.stiffness",
        unit: "N/m",
        get: |b| b.contact.stiffness,
        set: |b, v| b.contact.stiffness = v,
        range: |_| None,
    },
    Param {
        name: "contact.damping",
        unit: "s/m",
        get: |b| b.contact.damping,
        set: |b, v| b.contact.damping = v,
        range: |_| None,
    },
];

/// What `identify` fits without `--params`: the servos (gain, stall torque, no-load speed,
/// frame), the rail's friction and the foot's.
pub const DEFAULT_PARAMS: [&str; 7] = [
    "servo.kp",
    "servo.torque_limit",
    "servo.no_load_speed",
    "servo.frame",
    "carriage.viscous",
    "carriage.coulomb",
    "contact.friction",
];

fn param_names() -> String {
    PARAMS.map(|p| p.name).join(", ")
}

/// The parameters `--params` names, in its order; bad input naming the valid ones.
fn parse_params(names: Option<&[String]>) -> Result<Vec<&'static Param>> {
    let names: Vec<&str> = match names {
        Some(list) => list.iter().map(|s| s.trim()).collect(),
        None => DEFAULT_PARAMS.to_vec(),
    };
    if names.is_empty() || names.iter().all(|n| n.is_empty()) {
        return Err(bad_input(format!(
            "--params: give at least one of {}",
            param_names()
        )));
    }
    let mut out: Vec<&'static Param> = Vec::new();
    for name in names {
        let Some(p) = PARAMS.iter().find(|p| p.name == name) else {
            return Err(bad_input(format!(
                "--params: unknown parameter {name:?}; the parameters identify can fit are {}",
                param_names()
            )));
        };
        if out.iter().any(|q| q.name == p.name) {
            return Err(bad_input(format!("--params: {name} is listed twice")));
        }
        out.push(p);
    }
    Ok(out)
}

/// A parameter's search box: the hull of its `[randomize]` range (the start file's table,
/// else `BenchRanges::DEFAULT`; the plausible benches) and `start / FACTOR ..= start ·
/// FACTOR` (a measured bench may lie outside the plausible ones), log-scaled (each parameter
/// is a scale: a gain, a friction, a time). A start value of 0 spans from the nominal value
/// instead. The frame's box starts at one internal step.
fn search_box(p: &Param, start: &Bench, ranges: &BenchRanges) -> Bound {
    let s = (p.get)(start);
    let reference = if s > 0.0 { s } else { (p.get)(&Bench::NOMINAL) };
    let (mut lo, mut hi) = (reference / FACTOR, reference * FACTOR);
    if let Some([a, b]) = (p.range)(ranges) {
        let (a, b) = (a.min(b), a.max(b));
        if a > 0.0 {
            lo = lo.min(a);
        }
        hi = hi.max(b);
    }
    if p.name == "servo.frame" {
        lo = lo.max(FRAME_STEP);
    }
    Bound::log(lo, hi)
}

// ---- Logs ----------------------------------------------------------------------------------

/// One logged control cycle.
#[derive(Debug, Clone, Copy)]
struct Cycle {
    t_ns: u64,
    cmd: JointAngles,
    /// NaN where not measured.
    measured: JointAngles,
    /// The controller's body estimate (NaN before the first IR reading).
    x_body: f64,
    /// Whether the cycle had an IR reading (the controller fed its median then).
    ir: bool,
    /// Whether that reading is a new one: its ADC counts differ from the cycle before's. The
    /// Sharp measures every 38 ms and holds its output in between; the replay samples the
    /// predicted body at these cycles and holds it, as the sensor did.
    ir_new: bool,
    walk: bool,
}

/// A bench log, read and checked.
#[derive(Debug)]
struct Log {
    path: PathBuf,
    cal: Calibration,
    protocol: Protocol,
    plant: String,
    median_window: usize,
    cycles: Vec<Cycle>,
    /// Where the replay puts the carriage: the first IR estimate (0 without one).
    x0: f64,
    /// The logged channels' squared deviations from their means, floored (the normalisers).
    ss: Channels,
    /// The cycles the distance walked is measured between: the controller's settle time (0.3
    /// s) before the walk's first cycle, where the leg holds the gait's first pose, and the
    /// log's last as long, where it holds the safe pose (`None` without a walk).
    ends: Option<[std::ops::Range<usize>; 2]>,
    notes: Vec<String>,
}

/// A number per channel.
#[derive(Debug, Clone, Copy, Default)]
struct Channels {
    x: f64,
    hip: f64,
    knee: f64,
}

fn number(v: &Value, key: &str) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// Squared deviations from the mean of the finite values, floored at `n · floor²`; and `n`.
fn spread(values: impl Iterator<Item = f64>, floor: f64) -> (f64, usize) {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 0);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let ss: f64 = v.iter().map(|x| (x - mean) * (x - mean)).sum();
    (ss.max(n * floor * floor), v.len())
}

/// Reads and checks a bench log; every problem is bad input naming the file.
fn read_log(path: &Path, budget: &mut usize) -> Result<Log> {
    let name = path.display().to_string();
    let bytes = crate::output::read_bytes_capped(path, crate::output::MAX_LOG_BYTES)
        .map_err(|e| bad_input(format!("cannot read the log {name}: {e}")))?;
    let what = |m: String| bad_input(format!("{name}: {m}"));
    // A bench log may end mid-record (a crashed run): read up to its last whole record.
    let mcap = mcap_read::McapLog::open(&bytes, mcap_read::Ending::MayBeCut)
        .map_err(|e| what(e.to_string()))?;
    let mut notes = Vec::new();
    if let Some(at) = mcap.cut_at().filter(|&at| at < bytes.len() as u64) {
        notes.push(format!(
            "the file ends mid-record at byte {at} of {} (a run that stopped uncleanly?); \
             it is read up to there",
            bytes.len()
        ));
    }
    let start = mcap.metadata("cpgwalk.bench").cloned();
    let result = mcap.metadata("cpgwalk.bench_result").cloned();
    let start: BTreeMap<String, String> = start.ok_or_else(|| {
        what(
            "not a bench log: it has no cpgwalk.bench metadata (identify reads the logs of \
             `cpgwalk run --log`)"
                .into(),
        )
    })?;
    let field = |key: &str| {
        start.get(key).ok_or_else(|| {
            what(format!(
                "the bench log's metadata has no {key:?}: a log of another version?"
            ))
        })
    };
    if let Some(legs) = start.get("legs").filter(|l| l.contains(',')) {
        return Err(what(format!(
            "a log of a two-leg robot (legs {legs}): identify fits the kinetic model, which has \
             one leg so far; give it one-leg bench logs"
        )));
    }
    let protocol = Protocol::from_name(field("protocol")?)
        .ok_or_else(|| what(format!("unknown protocol {:?}", start["protocol"])))?;
    let rate_hz: f64 = field("rate_hz")?
        .parse()
        .map_err(|_| what(format!("rate_hz = {:?} is not a number", start["rate_hz"])))?;
    let config = ControllerConfig::new(rate_hz, 1.0 / rate_hz, 1.0)
        .map_err(|e| what(format!("rate_hz: {e}")))?;
    let cal = Calibration::from_toml_str_for(field("calibration")?, protocol)
        .map_err(|e| what(format!("its calibration: {e}")))?;
    let plant = start
        .get("plant")
        .cloned()
        .unwrap_or_else(|| "device".into());
    if let Some(dropped) = result
        .as_ref()
        .and_then(|r| r.get("dropped_samples"))
        .and_then(|d| d.parse::<u64>().ok())
        .filter(|&d| d > 0)
    {
        notes.push(format!(
            "{dropped} cycles were dropped from the log; their commands are held over the gaps"
        ));
    }

    let mut cycles = Vec::new();
    let mut last_counts = None;
    for message in mcap.messages() {
        let message = match message {
            Ok(m) => m,
            Err(e) if cycles.is_empty() => {
                return Err(what(format!("cannot read its messages ({e})")));
            }
            Err(e) => {
                notes.push(format!(
                    "the file is damaged after {} cycles ({e}); the rest is left out",
                    cycles.len()
                ));
                break;
            }
        };
        if message.channel.topic != "/bench/sample" {
            continue;
        }
        let k = cycles.len();
        if *budget == 0 {
            return Err(what(format!(
                "more than {MAX_CYCLES} cycles over all logs: fit a shorter stretch"
            )));
        }
        *budget -= 1;
        let v: Value = serde_json::from_slice(&message.data)
            .map_err(|e| what(format!("cycle {k} is not a JSON sample ({e})")))?;
        let cmd = JointAngles::new(number(&v, "hip_cmd_rad"), number(&v, "knee_cmd_rad"));
        if !(cmd.hip.is_finite() && cmd.knee.is_finite()) {
            return Err(what(format!(
                "cycle {k} has no finite commanded angles (hip_cmd_rad, knee_cmd_rad)"
            )));
        }
        let t_ns = message.log_time;
        if let Some(prev) = cycles.last().map(|c: &Cycle| c.t_ns) {
            if t_ns < prev {
                return Err(what(format!("cycle {k} is earlier than the one before")));
            }
            if (t_ns - prev) as f64 * 1e-9 > MAX_GAP_S {
                return Err(what(format!(
                    "{:.3} s pass between cycles {} and {k}: more than {MAX_GAP_S} s, which no \
                     bench run logs",
                    (t_ns - prev) as f64 * 1e-9,
                    k - 1
                )));
            }
        }
        let ir = number(&v, "ir_m").is_finite();
        let counts = v.get("ir_counts").and_then(Value::as_u64);
        let ir_new = counts.is_none() || counts != last_counts;
        last_counts = counts;
        cycles.push(Cycle {
            t_ns,
            cmd,
            measured: JointAngles::new(number(&v, "hip_rad"), number(&v, "knee_rad")),
            x_body: number(&v, "x_body_m"),
            ir,
            ir_new,
            walk: v.get("mode").and_then(Value::as_str) == Some("walk"),
        });
    }
    if cycles.is_empty() {
        return Err(what(
            "the log has no /bench/sample messages: the run stopped before its first cycle".into(),
        ));
    }
    let x0 = cycles
        .iter()
        .map(|c| c.x_body)
        .find(|x| x.is_finite())
        .unwrap_or(0.0);
    let (x, nx) = spread(cycles.iter().map(|c| c.x_body), X_FLOOR_M);
    let (hip, nh) = spread(cycles.iter().map(|c| c.measured.hip), ANGLE_FLOOR_RAD);
    let (knee, nk) = spread(cycles.iter().map(|c| c.measured.knee), ANGLE_FLOOR_RAD);
    if nx == 0 {
        notes.push("no IR estimate in the whole log: the body position is not compared".into());
    }
    if nh + nk == 0 {
        notes.push("no measured joint angles (hobby servos): only the body is compared".into());
    }
    let settle = usize::try_from(config.settle_cycles).unwrap_or(usize::MAX);
    let ends = cycles.iter().position(|c| c.walk).and_then(|w| {
        let n = cycles.len();
        let ends = [
            w.saturating_sub(settle)..w,
            n.saturating_sub(settle).max(w + 1)..n,
        ];
        let measured = |r: &std::ops::Range<usize>| {
            cycles
                .get(r.clone())
                .is_some_and(|c| c.iter().any(|c| c.x_body.is_finite()))
        };
        ends.iter().all(measured).then_some(ends)
    });
    if ends.is_none() {
        notes.push(
            "no walk, or no IR estimate before or after it: the distance walked is not compared"
                .into(),
        );
    }
    Ok(Log {
        path: path.to_path_buf(),
        cal,
        protocol,
        plant,
        median_window: config.median_window,
        cycles,
        x0,
        ss: Channels { x, hip, knee },
        ends,
        notes,
    })
}

impl Log {
    fn span_s(&self) -> f64 {
        match (self.cycles.first(), self.cycles.last()) {
            (Some(a), Some(b)) => (b.t_ns - a.t_ns) as f64 * 1e-9,
            _ => 0.0,
        }
    }

    /// The logged distance walked: the mean body estimate over the end's cycles minus that
    /// over the start's.
    fn logged_distance(&self) -> Option<f64> {
        let [a, b] = self.ends.as_ref()?;
        let mean = |r: &std::ops::Range<usize>| {
            let x: Vec<f64> = self.cycles[r.clone()]
                .iter()
                .map(|c| c.x_body)
                .filter(|x| x.is_finite())
                .collect();
            x.iter().sum::<f64>() / x.len() as f64
        };
        Some(mean(b) - mean(a))
    }
}

// ---- Replay --------------------------------------------------------------------------------

/// The controller's running median (`bench_io::controller`'s `Median`: the upper median of
/// the last `window` values pushed).
struct Median {
    window: usize,
    ring: Vec<f64>,
    scratch: Vec<f64>,
    next: usize,
}

impl Median {
    fn new(window: usize) -> Self {
        let window = window.max(1);
        Self {
            window,
            ring: Vec::with_capacity(window),
            scratch: Vec::with_capacity(window),
            next: 0,
        }
    }

    fn push(&mut self, x: f64) -> f64 {
        if self.ring.len() < self.window {
            self.ring.push(x);
        } else if let Some(slot) = self.ring.get_mut(self.next) {
            *slot = x;
        }
        self.next = (self.next + 1) % self.window;
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.ring);
        self.scratch.sort_unstable_by(f64::total_cmp);
        self.scratch
            .get(self.scratch.len() / 2)
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// Why a replay failed.
#[derive(Debug)]
enum ReplayError {
    /// The bench cannot be simulated (its validation, its frame).
    Model(String),
    /// A logged command the calibration refuses.
    Command { cycle: usize, error: String },
    /// The model's state went non-finite at this cycle: the bench cannot be replayed (a
    /// diverged replay is no fit, never a perfect one).
    Diverged { cycle: usize },
}

/// One log replayed on one bench: the residuals' sums.
#[derive(Debug, Clone, Copy, Default)]
struct Fit {
    /// Body: cycles compared, the squared residuals about their mean, that mean (the offset).
    nx: usize,
    sse_x: f64,
    offset_x: f64,
    nh: usize,
    sse_hip: f64,
    nk: usize,
    sse_knee: f64,
    /// The predicted distance walked (same cycles as [`Log::logged_distance`]).
    distance: Option<f64>,
}

/// Replays `log`'s commands on `bench`.
fn replay(log: &Log, bench: &Bench) -> Result<Fit, ReplayError> {
    let mut config = MockConfig::for_protocol(log.protocol, 0);
    config.sensors = SensorParams::noiseless();
    config.plant = Plant::Dynamic(*bench);
    config.initial_x_b_m = log.x0;
    let mut mock =
        MockBench::new(log.cal, config).map_err(|e| ReplayError::Model(e.to_string()))?;
    // Power-up, as `run` does it: the safe pose, then torque on.
    mock.write_angles(log.cal.safe_pose.angles())
        .and_then(|()| mock.enable_torque())
        .map_err(|e| ReplayError::Model(e.to_string()))?;
    let mut now = log.cycles.first().map_or(0, |c| c.t_ns);
    let mut median = Median::new(log.median_window);
    let mut x_est = f64::NAN;
    let mut held = log.x0;
    let (mut sum_d, mut sum_d2) = (0.0, 0.0);
    let mut fit = Fit::default();
    // The predicted body estimate summed over the two ends' cycles where the log has one.
    let mut ends = [(0.0, 0usize); 2];
    for (k, c) in log.cycles.iter().enumerate() {
        if c.t_ns > now {
            mock.advance(Duration::from_nanos(c.t_ns - now));
            now = c.t_ns;
        }
        let q = mock.measured_angles();
        if !(q.hip.is_finite() && q.knee.is_finite() && mock.x_b().is_finite()) {
            return Err(ReplayError::Diverged { cycle: k });
        }
        if c.ir_new {
            held = mock.x_b();
        }
        if c.ir {
            x_est = median.push(held);
        }
        if c.x_body.is_finite() {
            let d = x_est - c.x_body;
            sum_d += d;
            sum_d2 += d * d;
            fit.nx += 1;
        }
        if c.measured.hip.is_finite() {
            let r = q.hip - c.measured.hip;
            fit.sse_hip += r * r;
            fit.nh += 1;
        }
        if c.measured.knee.is_finite() {
            let r = q.knee - c.measured.knee;
            fit.sse_knee += r * r;
            fit.nk += 1;
        }
        if let Some(ranges) = &log.ends {
            for (end, range) in ends.iter_mut().zip(ranges) {
                if range.contains(&k) && c.x_body.is_finite() {
                    end.0 += x_est;
                    end.1 += 1;
                }
            }
        }
        mock.write_angles(c.cmd).map_err(|e| ReplayError::Command {
            cycle: k,
            error: e.to_string(),
        })?;
    }
    if fit.nx > 0 {
        let n = fit.nx as f64;
        fit.offset_x = sum_d / n;
        // Σ (d − d̄)² = Σ d² − n d̄², never below 0 by rounding.
        fit.sse_x = (sum_d2 - n * fit.offset_x * fit.offset_x).max(0.0);
    }
    fit.distance = log
        .ends
        .as_ref()
        .map(|_| ends[1].0 / ends[1].1 as f64 - ends[0].0 / ends[0].1 as f64);
    Ok(fit)
}

/// Every log replayed on one bench, and the cost.
struct Score {
    fits: Vec<Fit>,
    cost: f64,
}

/// The cost of `fits` of `logs`: Σ over channels of weight × pooled NMSE (channels without
/// data left out). NaN when a prediction went non-finite.
fn cost(logs: &[Log], fits: &[Fit]) -> f64 {
    let mut sse = Channels::default();
    let mut ss = Channels::default();
    for (log, fit) in logs.iter().zip(fits) {
        sse.x += fit.sse_x;
        sse.hip += fit.sse_hip;
        sse.knee += fit.sse_knee;
        if fit.nx > 0 {
            ss.x += log.ss.x;
        }
        if fit.nh > 0 {
            ss.hip += log.ss.hip;
        }
        if fit.nk > 0 {
            ss.knee += log.ss.knee;
        }
    }
    let term = |w: f64, sse: f64, ss: f64| if ss > 0.0 { w * sse / ss } else { 0.0 };
    term(W_BODY, sse.x, ss.x) + term(W_HIP, sse.hip, ss.hip) + term(W_KNEE, sse.knee, ss.knee)
}

fn score(logs: &[Log], bench: &Bench) -> Result<Score, (usize, ReplayError)> {
    let fits = logs
        .iter()
        .enumerate()
        .map(|(i, log)| replay(log, bench).map_err(|e| (i, e)))
        .collect::<Result<Vec<_>, _>>()?;
    let cost = cost(logs, &fits);
    Ok(Score { fits, cost })
}

/// The fit as a `ga::Problem`: a genome is the fitted parameters' values.
struct Identification<'a> {
    logs: &'a [Log],
    start: Bench,
    params: &'a [&'static Param],
    bounds: Vec<Bound>,
}

impl Identification<'_> {
    fn bench(&self, genome: &[f64]) -> Bench {
        let mut bench = self.start;
        for (p, &v) in self.params.iter().zip(genome) {
            (p.set)(&mut bench, v);
        }
        bench
    }
}

impl Problem for Identification<'_> {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        match score(self.logs, &self.bench(genome)) {
            Ok(s) if s.cost.is_finite() => Evaluation::new(s.cost),
            _ => Evaluation::INVALID,
        }
    }
}

/// How far the zoomed-in CMA-ES stage's boxes reach around the best bench so far, as a factor
/// either way (log-scaled, within the whole boxes).
pub const ZOOM: f64 = 1.5;

/// `bounds` narrowed to `ZOOM` either way around `best`.
fn zoom(bounds: &[Bound], best: &[f64]) -> Vec<Bound> {
    bounds
        .iter()
        .zip(best)
        .map(|(b, &v)| {
            let (lo, hi) = ((v / ZOOM).max(b.min), (v * ZOOM).min(b.max));
            Bound::log(lo.min(hi), hi.max(lo))
        })
        .collect()
}

/// One CMA-ES run (`ga::CmaEs`, its defaults: λ = 4 + ⌊3 ln n⌋, σ0 = 0.3 of the box, IPOP
/// restarts) of at most `budget` evaluations on `problem`: the best genome, its cost, the
/// evaluations made. The last generation's members beyond the budget are not evaluated (they
/// rank last), so a budget smaller than a generation is kept too.
fn search(
    problem: &Identification<'_>,
    seed: u64,
    budget: u64,
    threads: usize,
    observer: &mut dyn ga::Observer,
) -> Result<(Vec<f64>, f64, u64)> {
    let mut strategy = CmaEs::new(CmaEsConfig::default(), problem.bounds.clone(), seed)
        .map_err(|e| anyhow::anyhow!("CMA-ES: {e}"))?;
    let options = RunOptions {
        threads,
        chunk_size: None,
        stop: StopCriteria {
            max_generations: None,
            max_evaluations: Some(budget),
            ..StopCriteria::default()
        },
    };
    let evaluator =
        ga::ParallelEvaluator::new(threads).map_err(|e| anyhow::anyhow!("CMA-ES: {e}"))?;
    let mut made = 0u64;
    let mut failed = None;
    let run = ga::run_with(&mut strategy, &options, observer, |genomes, out| {
        let room = usize::try_from(budget.saturating_sub(made))
            .unwrap_or(usize::MAX)
            .min(genomes.len());
        if let (Some(g), Some(o)) = (genomes.get(..room), out.get_mut(..room))
            && let Err(e) = evaluator.evaluate(problem, g, o)
        {
            failed.get_or_insert(e);
        }
        made += room as u64;
    })
    .map_err(|e| anyhow::anyhow!("CMA-ES: {e}"))?;
    if let Some(e) = failed {
        return Err(anyhow::anyhow!("CMA-ES: {e}"));
    }
    Ok(match run.best {
        Some(best) if best.evaluation.is_valid() => (best.genome, best.evaluation.cost, made),
        _ => (Vec::new(), f64::INFINITY, made),
    })
}

/// What a search may spend, and how.
struct Budget {
    evaluations: u64,
    seed: u64,
    threads: usize,
    quiet: bool,
}

/// How many servo frames [`fit`] tries.
pub const FRAME_SCAN: usize = 16;

/// Which parameters a CMA-ES stage of [`fit`] searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    /// The servos' but the frame, over their whole boxes.
    Servo,
    /// The others (the carriage's, the contact's), over their whole boxes.
    Rest,
    /// Every one, within [`ZOOM`] of the best so far.
    Zoom,
}

impl Group {
    fn has(self, p: &Param) -> bool {
        let servo = p.name.starts_with("servo.");
        match self {
            Self::Servo => servo && p.name != "servo.frame",
            Self::Rest => !servo,
            Self::Zoom => true,
        }
    }
}

/// One stage of the search.
#[derive(Debug, Clone, Copy)]
enum Stage {
    /// CMA-ES over a group with this percentage of the budget (`Zoom`: what is left).
    CmaEs(Group, u64),
    /// The frame scan.
    Frames,
}

/// The stages of [`fit`], in order.
const PLAN: [Stage; 4] = [
    Stage::CmaEs(Group::Servo, 25),
    Stage::Frames,
    Stage::CmaEs(Group::Rest, 25),
    Stage::CmaEs(Group::Zoom, 0),
];

/// The search, from `problem`'s start bench (whose cost is `start_cost`) over its parameters
/// and boxes, in the stages of [`PLAN`], each from the best bench so far:
///
/// 1. CMA-ES over the servos' parameters (but the frame), a quarter of the budget: the joint
///    angles, the most precise channel, depend on them most;
/// 2. [`FRAME_SCAN`] frames spread (log-scaled) over the frame's box: the cost is a comb in the
///    frame (every frame that divides the control period latches each command at once, so
///    they all replay alike, and those in between do not), whose teeth trap a search;
/// 3. CMA-ES over the rest (the carriage's and the foot's), a quarter: the body position
///    depends on them most;
/// 4. CMA-ES over every parameter within [`ZOOM`] of the best so far, the rest of the budget:
///    what the stages traded against each other (the servos' gain against the rail's
///    friction, say). Searching everything at once from the start lands in local minima far
///    more often (`docs/identify.md`).
///
/// Returns the best bench (the start bench unless one is better) and the evaluations made.
fn fit(
    problem: &Identification<'_>,
    start_cost: f64,
    budget: &Budget,
    observer: &mut dyn ga::Observer,
) -> Result<(Bench, u64)> {
    // A start bench the model cannot replay (a NaN cost) is beaten by any valid one.
    let start_cost = if start_cost.is_finite() {
        start_cost
    } else {
        f64::INFINITY
    };
    let (mut best, mut best_cost, mut used) = (problem.start, start_cost, 0u64);
    let note = |text: String| {
        if !budget.quiet {
            eprintln!("  {text}");
        }
    };
    for (i, stage) in PLAN.into_iter().enumerate() {
        match stage {
            Stage::CmaEs(group, percent) => {
                let left = budget.evaluations.saturating_sub(used);
                let n = if group == Group::Zoom {
                    left
                } else {
                    (budget.evaluations * percent).div_ceil(100).min(left)
                };
                let values: Vec<f64> = problem.params.iter().map(|p| (p.get)(&best)).collect();
                let whole = if group == Group::Zoom {
                    zoom(&problem.bounds, &values)
                } else {
                    problem.bounds.clone()
                };
                let (params, bounds): (Vec<&'static Param>, Vec<Bound>) = problem
                    .params
                    .iter()
                    .zip(whole)
                    .filter(|(p, _)| group.has(p))
                    .map(|(p, b)| (*p, b))
                    .unzip();
                if params.is_empty() || n == 0 {
                    continue;
                }
                note(format!(
                    "CMA-ES over {}{}: {n} evaluations",
                    if group == Group::Zoom {
                        "(zoomed in) "
                    } else {
                        ""
                    },
                    params.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
                ));
                let stage = Identification {
                    logs: problem.logs,
                    start: best,
                    params: &params,
                    bounds,
                };
                let (genome, cost, made) = search(
                    &stage,
                    budget.seed.wrapping_add(i as u64),
                    n,
                    budget.threads,
                    observer,
                )?;
                used += made;
                if !genome.is_empty() && cost < best_cost {
                    (best, best_cost) = (stage.bench(&genome), cost);
                }
            }
            Stage::Frames => {
                let Some((frame, b)) = problem
                    .params
                    .iter()
                    .zip(&problem.bounds)
                    .find(|(p, _)| p.name == "servo.frame")
                else {
                    continue;
                };
                let mut genomes: Vec<Vec<f64>> = (0..FRAME_SCAN)
                    .map(|i| vec![snap_frame(b.from_unit(i as f64 / (FRAME_SCAN - 1) as f64))])
                    .collect();
                genomes.dedup();
                // Within the budget: the frames spread over the box, fewer for a small one.
                let left =
                    usize::try_from(budget.evaluations.saturating_sub(used)).unwrap_or(usize::MAX);
                if left < genomes.len() {
                    let all = genomes;
                    genomes = (0..left)
                        .filter_map(|i| all.get(i * all.len() / left).cloned())
                        .collect();
                }
                if genomes.is_empty() {
                    continue;
                }
                note(format!("{} servo frames", genomes.len()));
                let params = [*frame];
                let stage = Identification {
                    logs: problem.logs,
                    start: best,
                    params: &params,
                    bounds: vec![*b],
                };
                let mut out = vec![Evaluation::INVALID; genomes.len()];
                ga::ParallelEvaluator::new(budget.threads)
                    .and_then(|e| e.evaluate(&stage, &genomes, &mut out))
                    .map_err(|e| anyhow::anyhow!("evaluating the frames: {e}"))?;
                used += genomes.len() as u64;
                for (genome, e) in genomes.iter().zip(&out) {
                    if e.is_valid() && e.cost < best_cost {
                        (best, best_cost) = (stage.bench(genome), e.cost);
                    }
                }
            }
        }
    }
    Ok((best, used))
}

// ---- The report ----------------------------------------------------------------------------

/// One log's residuals on one bench (RMS; `None` where the channel has no data).
#[derive(Debug, Serialize)]
struct Residuals {
    x_body_rms_m: Option<f64>,
    x_body_offset_m: Option<f64>,
    hip_rms_rad: Option<f64>,
    knee_rms_rad: Option<f64>,
    predicted_distance_m: Option<f64>,
    distance_error_m: Option<f64>,
}

#[derive(Debug, Serialize)]
struct LogReport {
    log: String,
    protocol: &'static str,
    plant: String,
    cycles: usize,
    duration_s: f64,
    logged_distance_m: Option<f64>,
    start: Residuals,
    fitted: Residuals,
    notes: Vec<String>,
}

#[derive(Debug, Serialize)]
struct ParamReport {
    name: &'static str,
    unit: &'static str,
    start: f64,
    fitted: f64,
    min: f64,
    max: f64,
    /// Fitted within 1 % (in log terms) of an end of its box: widen it (`[randomize]`) or
    /// distrust it.
    at_bound: bool,
}

#[derive(Debug, Serialize)]
struct Weights {
    x_body: f64,
    hip: f64,
    knee: f64,
    x_floor_m: f64,
    angle_floor_rad: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    bench: String,
    start_bench: Option<String>,
    seed: u64,
    threads: usize,
    evaluations: u64,
    wall_time_s: f64,
    weights: Weights,
    cost_start: f64,
    cost_fitted: f64,
    /// Pooled RMS over the fitted logs, per channel.
    pooled_start: Residuals,
    pooled_fitted: Residuals,
    params: Vec<ParamReport>,
    logs: Vec<LogReport>,
    holdout: Vec<LogReport>,
}

fn rms(sse: f64, n: usize) -> Option<f64> {
    (n > 0).then(|| (sse / n as f64).sqrt())
}

fn residuals(log: Option<&Log>, fit: &Fit) -> Residuals {
    let logged = log.and_then(Log::logged_distance);
    Residuals {
        x_body_rms_m: rms(fit.sse_x, fit.nx),
        x_body_offset_m: (fit.nx > 0).then_some(fit.offset_x),
        hip_rms_rad: rms(fit.sse_hip, fit.nh),
        knee_rms_rad: rms(fit.sse_knee, fit.nk),
        predicted_distance_m: fit.distance,
        distance_error_m: fit.distance.zip(logged).map(|(p, l)| p - l),
    }
}

fn pooled(fits: &[Fit]) -> Residuals {
    let mut all = Fit::default();
    for f in fits {
        all.nx += f.nx;
        all.sse_x += f.sse_x;
        all.nh += f.nh;
        all.sse_hip += f.sse_hip;
        all.nk += f.nk;
        all.sse_knee += f.sse_knee;
    }
    Residuals {
        x_body_offset_m: None,
        ..residuals(None, &all)
    }
}

fn log_report(log: &Log, start: &Fit, fitted: &Fit) -> LogReport {
    LogReport {
        log: log.path.display().to_string(),
        protocol: log.protocol.name(),
        plant: log.plant.clone(),
        cycles: log.cycles.len(),
        duration_s: log.span_s(),
        logged_distance_m: log.logged_distance(),
        start: residuals(Some(log), start),
        fitted: residuals(Some(log), fitted),
        notes: log.notes.clone(),
    }
}

fn fmt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |x| format!("{x:.5}"))
}

fn print_log(out: &mut String, r: &LogReport) -> std::fmt::Result {
    writeln!(
        out,
        "  {} ({} cycles, {:.2} s, {} on the {} plant)",
        r.log, r.cycles, r.duration_s, r.protocol, r.plant
    )?;
    writeln!(out, "    {:<24} {:>12} {:>12}", "", "start", "fitted")?;
    for (label, a, b) in [
        (
            "body x rms (m)",
            r.start.x_body_rms_m,
            r.fitted.x_body_rms_m,
        ),
        ("hip rms (rad)", r.start.hip_rms_rad, r.fitted.hip_rms_rad),
        (
            "knee rms (rad)",
            r.start.knee_rms_rad,
            r.fitted.knee_rms_rad,
        ),
        (
            "distance predicted (m)",
            r.start.predicted_distance_m,
            r.fitted.predicted_distance_m,
        ),
        (
            "distance error (m)",
            r.start.distance_error_m,
            r.fitted.distance_error_m,
        ),
    ] {
        writeln!(out, "    {label:<24} {:>12} {:>12}", fmt(a), fmt(b))?;
    }
    writeln!(
        out,
        "    logged distance walked: {} m",
        fmt(r.logged_distance_m)
    )?;
    for note in &r.notes {
        writeln!(out, "    note: {note}")?;
    }
    Ok(())
}

/// The report as the terminal shows it.
fn summary(report: &Report, report_file: &Path) -> Result<String, std::fmt::Error> {
    let mut out = String::new();
    writeln!(
        out,
        "identify: {} evaluations in {:.1} s on {} thread{}: cost {:.5} (start) -> {:.5} \
         (fitted)",
        report.evaluations,
        report.wall_time_s,
        report.threads,
        if report.threads == 1 { "" } else { "s" },
        report.cost_start,
        report.cost_fitted
    )?;
    writeln!(
        out,
        "{:<22} {:>12} {:>12}   search box",
        "parameter", "start", "fitted"
    )?;
    for p in &report.params {
        writeln!(
            out,
            "{:<22} {:>12.6} {:>12.6}   [{:.6}, {:.6}] {}{}",
            p.name,
            p.start,
            p.fitted,
            p.min,
            p.max,
            p.unit,
            if p.at_bound { "  (at its bound)" } else { "" }
        )?;
    }
    writeln!(out, "fitted logs:")?;
    for r in &report.logs {
        print_log(&mut out, r)?;
    }
    if !report.holdout.is_empty() {
        writeln!(out, "held-out logs:")?;
        for r in &report.holdout {
            print_log(&mut out, r)?;
        }
    }
    writeln!(out, "wrote {} and {}", report.bench, report_file.display())?;
    Ok(out)
}

// ---- The command ---------------------------------------------------------------------------

/// `BENCH.toml` → `BENCH.report.json`.
fn report_path(out: &Path) -> PathBuf {
    out.with_extension("report.json")
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The error of a replay on the start bench, as bad input.
fn start_error(logs: &[Log], (i, e): (usize, ReplayError)) -> anyhow::Error {
    let log = logs[i].path.display();
    match e {
        ReplayError::Model(m) => bad_input(format!("the start bench cannot replay {log}: {m}")),
        ReplayError::Diverged { cycle } => bad_input(format!(
            "the start bench cannot replay {log}: the simulation diverged at cycle {cycle} (a \
             non-finite joint angle or carriage position); check its values against the bench \
             rows of docs/limits.md"
        )),
        ReplayError::Command { cycle, error } => bad_input(format!(
            "{log}: cycle {cycle}'s command cannot be replayed: {error}"
        )),
    }
}

/// `cpgwalk identify`.
pub fn run(args: IdentifyArgs) -> Result<()> {
    let params = parse_params(args.params.as_deref())?;
    let threads = crate::evaluate::threads_flag(args.threads)?;
    let evaluations = args.evaluations.unwrap_or(DEFAULT_EVALUATIONS);
    if !(1..=MAX_EVALUATIONS).contains(&evaluations) {
        return Err(bad_input(format!(
            "--evaluations {evaluations}: give 1 to {MAX_EVALUATIONS}"
        )));
    }
    let seed = args.seed.unwrap_or(DEFAULT_SEED);
    if args.log.is_empty() {
        return Err(bad_input("give at least one --log FILE to fit"));
    }
    if args.log.len() + args.holdout.len() > MAX_LOGS {
        return Err(bad_input(format!(
            "{} logs: at most {MAX_LOGS} (fitted and held out together)",
            args.log.len() + args.holdout.len()
        )));
    }
    let report_file = report_path(&args.out);
    for input in args
        .log
        .iter()
        .chain(&args.holdout)
        .chain(args.start.as_ref())
    {
        if same_file(input, &args.out) || same_file(input, &report_file) {
            return Err(bad_input(format!(
                "--out {} would overwrite the input {}",
                args.out.display(),
                input.display()
            )));
        }
    }

    let mut budget = MAX_CYCLES;
    let read = |paths: &[PathBuf], budget: &mut usize| -> Result<Vec<Log>> {
        paths.iter().map(|p| read_log(p, budget)).collect()
    };
    let logs = read(&args.log, &mut budget)?;
    let holdout = read(&args.holdout, &mut budget)?;
    let protocol = logs[0].protocol;
    if let Some(other) = logs.iter().chain(&holdout).find(|l| l.protocol != protocol) {
        return Err(bad_input(format!(
            "the logs are of different benches: {} is {}, {} is {} (fit one bench at a time)",
            logs[0].path.display(),
            protocol.name(),
            other.path.display(),
            other.protocol.name()
        )));
    }
    let replay_s: f64 = logs.iter().chain(&holdout).map(Log::span_s).sum();
    if replay_s > MAX_REPLAY_S {
        return Err(bad_input(format!(
            "the logs span {replay_s:.0} s: at most {MAX_REPLAY_S} s (every evaluation replays \
             them all)"
        )));
    }

    let (start, ranges) = match &args.start {
        Some(path) => crate::model::load_bench_with_ranges(path)?,
        None => {
            let kind = match protocol {
                Protocol::Firmata => ServoKind::Hobby,
                Protocol::Dynamixel => ServoKind::Dynamixel,
            };
            match Plant::dynamic(kind) {
                Plant::Dynamic(bench) => (bench, None),
                Plant::Kinematic(_) => (Bench::NOMINAL, None),
            }
        }
    };
    let box_ranges = ranges.unwrap_or(BenchRanges::DEFAULT);
    let bounds: Vec<Bound> = params
        .iter()
        .map(|p| search_box(p, &start, &box_ranges))
        .collect();
    let problem = Identification {
        logs: &logs,
        start,
        params: &params,
        bounds,
    };

    let started = Instant::now();
    let before = score(&logs, &start).map_err(|e| start_error(&logs, e))?;
    let holdout_before = score(&holdout, &start).map_err(|e| start_error(&holdout, e))?;
    if !args.quiet {
        eprintln!(
            "identify: {} parameter{} from {} log{} ({} cycles), {evaluations} evaluations on \
             {threads} thread{}, seed {seed}; start cost {:.5}",
            params.len(),
            if params.len() == 1 { "" } else { "s" },
            logs.len(),
            if logs.len() == 1 { "" } else { "s" },
            logs.iter().map(|l| l.cycles.len()).sum::<usize>(),
            if threads == 1 { "" } else { "s" },
            before.cost
        );
    }

    let quiet = args.quiet;
    let mut observer = |stats: &ga::GenerationStats, best: Option<&ga::Individual>| {
        if !quiet && stats.generation % 20 == 19 {
            eprintln!(
                "  {} evaluations, best cost {:.5}",
                stats.evaluations,
                best.map_or(f64::NAN, |b| b.evaluation.cost)
            );
        }
        ControlFlow::Continue(())
    };
    let budget = Budget {
        evaluations,
        seed,
        threads,
        quiet,
    };
    let (fitted, used) = fit(&problem, before.cost, &budget, &mut observer)?;
    let after = score(&logs, &fitted).map_err(|e| start_error(&logs, e))?;
    let holdout_after = score(&holdout, &fitted).map_err(|e| start_error(&holdout, e))?;
    let wall = started.elapsed().as_secs_f64();

    let param_reports: Vec<ParamReport> = params
        .iter()
        .zip(&problem.bounds)
        .map(|(p, b)| {
            let v = (p.get)(&fitted);
            let u = b.to_unit(v);
            ParamReport {
                name: p.name,
                unit: p.unit,
                start: (p.get)(&start),
                fitted: v,
                min: b.min,
                max: b.max,
                at_bound: !(0.01..=0.99).contains(&u),
            }
        })
        .collect();
    let report = Report {
        bench: args.out.display().to_string(),
        start_bench: args.start.as_ref().map(|p| p.display().to_string()),
        seed,
        threads,
        evaluations: used,
        wall_time_s: wall,
        weights: Weights {
            x_body: W_BODY,
            hip: W_HIP,
            knee: W_KNEE,
            x_floor_m: X_FLOOR_M,
            angle_floor_rad: ANGLE_FLOOR_RAD,
        },
        cost_start: before.cost,
        cost_fitted: after.cost,
        pooled_start: pooled(&before.fits),
        pooled_fitted: pooled(&after.fits),
        params: param_reports,
        logs: logs
            .iter()
            .zip(before.fits.iter().zip(&after.fits))
            .map(|(l, (a, b))| log_report(l, a, b))
            .collect(),
        holdout: holdout
            .iter()
            .zip(holdout_before.fits.iter().zip(&holdout_after.fits))
            .map(|(l, (a, b))| log_report(l, a, b))
            .collect(),
    };

    // The bench file: the start bench with the fitted values, and the start's `[randomize]`
    // table (so `evaluate --bench` still finds it).
    let mut text = format!(
        "# Fitted by `cpgwalk identify` (seed {seed}, {} evaluations) from {}.\n# Fitted: {}.\n",
        used,
        logs.iter()
            .map(|l| l.path.display().to_string().replace(['\n', '\r'], " "))
            .collect::<Vec<_>>()
            .join(", "),
        params.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
    );
    text.push_str(&fitted.to_toml());
    if let Some(ranges) = ranges {
        #[derive(Serialize)]
        struct Table {
            randomize: BenchRanges,
        }
        text.push('\n');
        text.push_str(&toml::to_string(&Table { randomize: ranges })?);
    }
    crate::output::write_bytes_atomic(&args.out, text.as_bytes())?;
    crate::output::write_atomic(&report_file, |w| {
        serde_json::to_writer_pretty(&mut *w, &report)?;
        w.write_all(b"\n")?;
        Ok(())
    })?;

    let text = summary(&report, &report_file)?;
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_is_the_controllers() {
        let mut m = Median::new(3);
        assert_eq!(m.push(1.0), 1.0);
        // Two values: the upper one.
        assert_eq!(m.push(3.0), 3.0);
        assert_eq!(m.push(2.0), 2.0);
        assert_eq!(m.push(10.0), 3.0);
        assert_eq!(m.push(11.0), 10.0);
    }

    #[test]
    fn params_parse_and_unknown_names_list_the_valid_ones() {
        let p = parse_params(None).unwrap();
        assert_eq!(p.len(), DEFAULT_PARAMS.len());
        let p = parse_params(Some(&["servo.kp".into(), " carriage.coulomb".into()])).unwrap();
        assert_eq!(p[1].name, "carriage.coulomb");
        let e = parse_params(Some(&["servo.gain".into()])).unwrap_err();
        assert!(e.to_string().contains("servo.torque_limit"), "{e}");
        assert!(parse_params(Some(&["servo.kp".into(), "servo.kp".into()])).is_err());
        // Every name reads and writes its own field.
        for p in &PARAMS {
            let mut b = Bench::NOMINAL;
            (p.set)(&mut b, 0.0025);
            assert!(((p.get)(&b) - 0.0025).abs() < 1e-15, "{}", p.name);
            let mut others = b;
            (p.set)(&mut others, (p.get)(&Bench::NOMINAL));
            assert_eq!(others, Bench::NOMINAL, "{}", p.name);
        }
    }

    #[test]
    fn search_boxes_hold_the_ranges_and_a_factor_of_four() {
        let kp = search_box(&PARAMS[0], &Bench::NOMINAL, &BenchRanges::DEFAULT);
        assert_eq!((kp.min, kp.max), (2.5, 40.0));
        let frame = PARAMS.iter().find(|p| p.name == "servo.frame").unwrap();
        let mut dx = Bench::NOMINAL;
        dx.servo.frame = 1e-3;
        let b = search_box(frame, &dx, &BenchRanges::DEFAULT);
        assert_eq!((b.min, b.max), (2.5e-4, 0.020));
        assert_eq!(snap_frame(0.00031), 2.5e-4);
        assert_eq!(snap_frame(1e-9), FRAME_STEP);
    }
}
