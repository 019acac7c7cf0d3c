//! System identification of the kinetic model's bench parameters
//! (`dynamics::Bench`) from the bench's own logs (`cpgwalk run --log`,
//! `crates/bench-host/src/schema.rs`); the CLI's `cpgwalk identify` and Python's
//! `cpgwalk.identify` are this crate's glue.
//!
//! Each log is replayed through the one simulator of the bench: a noise-free
//! `bench_io::mock::MockBench` on `Plant::Dynamic(candidate)`, powered up as `run` powers up (the safe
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
//! candidates, seeded) minimises it over the chosen parameters ([`FITTABLE`], [`parse_params`]) in log-scaled boxes
//! ([`Param::search_box`]), in stages ([`fit::PLAN`]). The result ([`identify`], an [`Identified`]) is the start bench (a
//! bench file's, or the logs' protocol's mock plant, [`Logs::default_start`]) with the fitted
//! values substituted, and its [`Report`]: every channel's RMS
//! residual per log before (the start bench) and after (the fitted one), and the distance
//! walked, predicted and logged, for the fitted logs and the `--holdout` ones.
//! `docs/identify.md` has the rest.

use std::path::PathBuf;
use std::time::Instant;

use bench_io::Protocol;
use bench_io::mock::{Plant, ServoKind};
use dynamics::{Bench, BenchRanges};
use ga::Bound;

mod error;
pub mod fit;
mod log;
mod params;
mod replay;
mod report;

pub use error::IdentifyError;
pub use log::Log;
pub use params::{
    DEFAULT_PARAMS, EFFECTS, FACTOR, FITTABLE, FRAME_STEP, Param, param_names, parse_params,
    snap_frame, snap_latency,
};
pub use report::{LogReport, ParamReport, Report, Residuals, Weights};

use crate::fit::{Budget, Identification};
use crate::replay::{ReplayError, score};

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

/// The step either way of the cost's curvature at the fit, as a factor (log-scaled): ±5 %
/// (the frame: at least one internal step, [`FRAME_STEP`]).
pub const CURVATURE_STEP: f64 = 1.05;
/// A parameter is not identifiable from the logs where [`CURVATURE_STEP`] either way changes
/// the cost by at most this fraction of it: the logs hardly constrain it.
pub const FLAT_COST: f64 = 1e-3;

/// The most bytes one log may have (1 GiB): far more than any bench run logs.
pub const MAX_LOG_BYTES: u64 = 1 << 30;

/// What a running identification tells its caller; every method does nothing by default.
pub trait Progress {
    /// The start bench was replayed: its cost, before the search.
    fn start(&mut self, cost: f64) {
        let _ = cost;
    }

    /// A stage of the fit starts (`CMA-ES over servo.kp, ...: 200 evaluations`).
    fn stage(&mut self, text: &str) {
        let _ = text;
    }

    /// A CMA-ES generation ended: its index in the stage, the stage's evaluations so far and
    /// its best cost.
    fn generation(&mut self, generation: u64, evaluations: u64, best_cost: f64) {
        let _ = (generation, evaluations, best_cost);
    }
}

/// A [`Progress`] that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct Quiet;

impl Progress for Quiet {}

/// The logs of one bench, fitted and held out, read and checked together.
#[derive(Debug)]
pub struct Logs {
    /// The logs fitted.
    pub fitted: Vec<Log>,
    /// The logs only predicted (`--holdout`).
    pub holdout: Vec<Log>,
}

impl Logs {
    /// Reads `fitted` and `holdout`.
    ///
    /// # Errors
    /// No log to fit, more than [`MAX_LOGS`], a log that cannot be read or is not a bench log
    /// ([`Log::read`]), more than [`MAX_CYCLES`] cycles or [`MAX_REPLAY_S`] over all, or logs of
    /// different protocols.
    pub fn read(fitted: &[PathBuf], holdout: &[PathBuf]) -> Result<Logs, IdentifyError> {
        if fitted.is_empty() {
            return Err(IdentifyError::NoLogs);
        }
        if fitted.len() + holdout.len() > MAX_LOGS {
            return Err(IdentifyError::TooManyLogs(fitted.len() + holdout.len()));
        }
        let mut budget = MAX_CYCLES;
        let mut read = |paths: &[PathBuf]| -> Result<Vec<Log>, IdentifyError> {
            paths.iter().map(|p| Log::read(p, &mut budget)).collect()
        };
        let logs = Logs {
            fitted: read(fitted)?,
            holdout: read(holdout)?,
        };
        let first = &logs.fitted[0];
        if let Some(other) = logs.all().find(|l| l.protocol() != first.protocol()) {
            return Err(IdentifyError::MixedBenches {
                first_path: first.path().to_path_buf(),
                first: first.protocol().name(),
                other_path: other.path().to_path_buf(),
                other: other.protocol().name(),
            });
        }
        let replay_s: f64 = logs.all().map(Log::span_s).sum();
        if replay_s > MAX_REPLAY_S {
            return Err(IdentifyError::TooLong(replay_s));
        }
        Ok(logs)
    }

    /// Every log, fitted then held out.
    pub fn all(&self) -> impl Iterator<Item = &Log> {
        self.fitted.iter().chain(&self.holdout)
    }

    /// The logs' protocol.
    pub fn protocol(&self) -> Protocol {
        self.fitted[0].protocol()
    }

    /// The start bench without a bench file: the mock's kinetic plant for the logs' protocol
    /// (hobby servos for Firmata, Dynamixels for Dynamixel).
    pub fn default_start(&self) -> Bench {
        let kind = match self.protocol() {
            Protocol::Firmata => ServoKind::Hobby,
            Protocol::Dynamixel => ServoKind::Dynamixel,
        };
        match Plant::dynamic(kind) {
            Plant::Dynamic(bench) => bench,
            Plant::Kinematic(_) => Bench::NOMINAL,
        }
    }
}

/// What to fit and how.
#[derive(Debug, Clone)]
pub struct Fitting {
    /// The parameters fitted ([`parse_params`]).
    pub params: Vec<Param>,
    /// The bench the fit starts from; every other parameter keeps its value.
    pub start: Bench,
    /// The start bench file's `[randomize]` table (`None`: `BenchRanges::DEFAULT` spans the
    /// search boxes, and the fitted bench file has no table).
    pub ranges: Option<BenchRanges>,
    /// The start bench's file, for the report (`None`: [`Logs::default_start`]).
    pub start_name: Option<String>,
    /// The evaluation budget, `1..=MAX_EVALUATIONS`.
    pub evaluations: u64,
    /// The seed of the CMA-ES stages.
    pub seed: u64,
    /// The threads evaluations run on (at least 1).
    pub threads: usize,
}

impl Fitting {
    /// The defaults: [`DEFAULT_PARAMS`] from `start`, [`DEFAULT_EVALUATIONS`],
    /// [`DEFAULT_SEED`], one thread.
    pub fn new(start: Bench) -> Self {
        Self {
            params: parse_params::<&str>(None).unwrap_or_default(),
            start,
            ranges: None,
            start_name: None,
            evaluations: DEFAULT_EVALUATIONS,
            seed: DEFAULT_SEED,
            threads: 1,
        }
    }

    /// Each parameter's search box ([`Param::search_box`]).
    pub fn bounds(&self) -> Vec<Bound> {
        let ranges = self.ranges.unwrap_or(BenchRanges::DEFAULT);
        self.params
            .iter()
            .map(|p| p.search_box(&self.start, &ranges))
            .collect()
    }
}

/// The result of [`identify`].
#[derive(Debug, Clone)]
pub struct Identified {
    /// The start bench with the fitted values.
    pub bench: Bench,
    /// The report (its `bench` is `None`: the caller says where it wrote the bench).
    pub report: Report,
}

impl Identified {
    /// The fitted bench file: a comment naming the fit, the bench, and the start's
    /// `[randomize]` table (so `evaluate --bench` still finds it).
    ///
    /// # Errors
    /// The ranges cannot be written as TOML (they always can).
    pub fn bench_file(&self, logs: &Logs, fitting: &Fitting) -> Result<String, toml::ser::Error> {
        let mut text = format!(
            "# Fitted by `cpgwalk identify` (seed {}, {} evaluations) from {}.\n# Fitted: {}.\n",
            fitting.seed,
            self.report.evaluations,
            logs.fitted
                .iter()
                .map(|l| l.path().display().to_string().replace(['\n', '\r'], " "))
                .collect::<Vec<_>>()
                .join(", "),
            fitting
                .params
                .iter()
                .map(Param::name)
                .collect::<Vec<_>>()
                .join(", ")
        );
        text.push_str(&self.bench.to_toml());
        if let Some(ranges) = fitting.ranges {
            #[derive(serde::Serialize)]
            struct Table {
                randomize: BenchRanges,
            }
            text.push('\n');
            text.push_str(&toml::to_string(&Table { randomize: ranges })?);
        }
        Ok(text)
    }
}

/// Checks an evaluation budget.
///
/// # Errors
/// [`IdentifyError::Evaluations`] outside `1..=MAX_EVALUATIONS`.
pub fn check_evaluations(evaluations: u64) -> Result<u64, IdentifyError> {
    if (1..=MAX_EVALUATIONS).contains(&evaluations) {
        Ok(evaluations)
    } else {
        Err(IdentifyError::Evaluations(evaluations))
    }
}

/// The error of a replay on a bench the caller gave.
fn replay_error(logs: &[Log], (i, e): (usize, ReplayError)) -> IdentifyError {
    let log = logs[i].path().display();
    IdentifyError::Replay(match e {
        ReplayError::Model(m) => format!("the start bench cannot replay {log}: {m}"),
        ReplayError::Diverged { cycle } => format!(
            "the start bench cannot replay {log}: the simulation diverged at cycle {cycle} (a \
             non-finite joint angle or carriage position); check its values against the bench \
             rows of docs/limits.md"
        ),
        ReplayError::Command { cycle, error } => {
            format!("{log}: cycle {cycle}'s command cannot be replayed: {error}")
        }
    })
}

/// A fitted parameter's uncertainty ([`spread`]).
#[derive(Debug, Clone, Copy)]
struct Spread {
    interval: Option<[f64; 2]>,
    identifiable: bool,
}

/// A fitted parameter's uncertainty from the cost's curvature at the fit, in log terms `u =
/// ln v`: the cost at `v` and [`CURVATURE_STEP`] either way gives the second derivative `c''`
/// (a three-point difference, uneven for the snapped frame). Treating the cost as a
/// least-squares one over `samples` compared samples with the residual variance the fit
/// leaves (`cost / samples` per sample), a standard deviation in `u` is
/// `√(2 cost / (samples c''))` and the interval is `v · e^{±σ}` (the parameter alone, the
/// others held: correlated parameters reach further; samples are taken as independent, which
/// they are not quite). Not identifiable where the steps change the cost by at most
/// [`FLAT_COST`] of it; no interval where `c'' <= 0` or a step cannot be replayed.
fn spread(logs: &[Log], bench: &Bench, p: Param, cost: f64, samples: usize) -> Spread {
    let v = p.get(bench);
    let at = |value: f64| {
        let mut b = *bench;
        p.set(&mut b, value);
        let actual = p.get(&b);
        let c = score(logs, &b)
            .ok()
            .map(|s| s.cost)
            .filter(|c| c.is_finite());
        (actual, c)
    };
    let step = |factor: f64| {
        let (actual, c) = at(v * factor);
        if actual == v && p.snaps() {
            at(v + FRAME_STEP * factor.ln().signum())
        } else {
            (actual, c)
        }
    };
    let ((up, c_up), (down, c_down)) = (step(CURVATURE_STEP), step(1.0 / CURVATURE_STEP));
    let (Some(c_up), Some(c_down)) = (c_up, c_down) else {
        return Spread {
            interval: None,
            identifiable: true,
        };
    };
    let change = (c_up - cost).abs().max((c_down - cost).abs());
    let identifiable = change > FLAT_COST * cost;
    let (h_up, h_down) = ((up / v).ln(), (v / down).ln());
    let curvature = if h_up > 0.0 && h_down > 0.0 {
        2.0 * (h_down * (c_up - cost) + h_up * (c_down - cost)) / (h_up * h_down * (h_up + h_down))
    } else {
        f64::NAN
    };
    let interval = (curvature > 0.0 && samples > 0).then(|| {
        let sigma = (2.0 * cost.max(0.0) / (samples as f64 * curvature)).sqrt();
        [v * (-sigma).exp(), v * sigma.exp()]
    });
    Spread {
        interval: interval.filter(|[a, b]| a.is_finite() && b.is_finite()),
        identifiable,
    }
}

/// Fits `fitting`'s parameters to `logs.fitted` (in stages, [`fit::PLAN`]) and reports the residuals of
/// every log on the start and the fitted bench. `progress` hears of each stage and
/// generation, and of the start bench's cost before the search.
///
/// # Errors
/// No parameter, a budget out of range, zero threads, a start bench that cannot replay a log
/// ([`IdentifyError::Replay`]), or the optimiser failing ([`IdentifyError::Search`]).
pub fn identify(
    logs: &Logs,
    fitting: &Fitting,
    progress: &mut dyn Progress,
) -> Result<Identified, IdentifyError> {
    if fitting.params.is_empty() {
        return Err(IdentifyError::NoParams {
            valid: param_names(),
        });
    }
    check_evaluations(fitting.evaluations)?;
    let threads = fitting.threads.max(1);
    let problem = Identification {
        logs: &logs.fitted,
        start: fitting.start,
        params: &fitting.params,
        bounds: fitting.bounds(),
    };
    let started = Instant::now();
    let before = score(&logs.fitted, &fitting.start).map_err(|e| replay_error(&logs.fitted, e))?;
    let holdout_before =
        score(&logs.holdout, &fitting.start).map_err(|e| replay_error(&logs.holdout, e))?;
    progress.start(before.cost);
    let budget = Budget {
        evaluations: fitting.evaluations,
        seed: fitting.seed,
        threads,
    };
    let (fitted, used) = fit::fit(&problem, before.cost, &budget, progress)?;
    let after = score(&logs.fitted, &fitted).map_err(|e| replay_error(&logs.fitted, e))?;
    let holdout_after =
        score(&logs.holdout, &fitted).map_err(|e| replay_error(&logs.holdout, e))?;
    let samples: usize = after.fits.iter().map(|f| f.nx + f.nh + f.nk).sum();
    let spreads: Vec<Spread> = fitting
        .params
        .iter()
        .map(|p| spread(&logs.fitted, &fitted, *p, after.cost, samples))
        .collect();
    let wall = started.elapsed().as_secs_f64();

    let params = fitting
        .params
        .iter()
        .zip(&problem.bounds)
        .zip(&spreads)
        .map(|((p, b), spread)| {
            let v = p.get(&fitted);
            let u = b.to_unit(v);
            ParamReport {
                name: p.name().into(),
                unit: p.unit().into(),
                start: p.get(&fitting.start),
                fitted: v,
                min: b.min,
                max: b.max,
                at_bound: !(0.01..=0.99).contains(&u),
                interval: spread.interval,
                identifiable: spread.identifiable,
            }
        })
        .collect();
    let log_reports = |logs: &[Log], a: &replay::Score, b: &replay::Score| {
        logs.iter()
            .zip(a.fits.iter().zip(&b.fits))
            .map(|(l, (a, b))| report::log_report(l, a, b))
            .collect()
    };
    let report = Report {
        bench: None,
        start_bench: fitting.start_name.clone(),
        seed: fitting.seed,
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
        pooled_start: report::pooled(&before.fits),
        pooled_fitted: report::pooled(&after.fits),
        params,
        logs: log_reports(&logs.fitted, &before, &after),
        holdout: log_reports(&logs.holdout, &holdout_before, &holdout_after),
    };
    Ok(Identified {
        bench: fitted,
        report,
    })
}
