//! `cpgwalk evolve --device`: evolution on the bench. Every evaluation is a **trial**: the
//! candidate gait through the controller `cpgwalk run` uses (`bench_io::controller`), on the
//! same device code (`bench_host::open_device`, `bench_host::drive`), scored from the bench's
//! sensors.
//!
//! One trial, in order (`docs/bench-evolution.md`):
//!
//! 1. **Health check**: a few readings must come fresh, the IR in range, an FSR valid and
//!    the servos' angles (where they report them) finite; else it waits a second and asks
//!    again, and after [`HEALTH_ATTEMPTS`] stops the run with what failed.
//! 2. **The trial**: from the ready (safe) pose the controller ramps in, walks
//!    `--trial-duration`, and ramps back; a fault (watchdog, sensor out of range, link error)
//!    makes the leg safe and scores the trial as failed. Its log is `trials/NNNN.mcap`.
//! 3. **The score** from the walk cycles' records: the IR body estimate relative to where the
//!    walk began, the angles measured where the servos report them (else the commanded
//!    ones), summed as the model sums its samples ([`gait::CostLanes`]), each cycle counted
//!    for the `steps_per_cycle` model steps it spans, so bench and model costs are on one
//!    scale; `distance` is the IR estimate's change over the walk.
//!    The walk stops early, and is scored, when the body is about to leave the IR's window
//!    (`bench_io::EdgeStop`): `trials.csv` says so and when.
//! 4. **The reset** (`--reset auto`): scripted backward (or, after an overshoot, forward)
//!    steps played through the same controller, planned closed loop on the IR reading so
//!    the carriage stays inside the window (`bench_io::reset`), until it is within
//!    `--reset-tolerance` of the run's start; `--reset operator` asks at the terminal.
//! 5. **The record**: one `trials.csv` row (fsynced) and `trials-checkpoint.json` (atomic),
//!    then `gaits.csv` and `best.json`.
//!
//! The search: the optimiser (`--strategy`, the GA by default) asks for a batch, each member
//! is a trial, the batch is told; after every generation the incumbent (the gait with the
//! lowest mean cost over its trials) is trialled again. Bench costs are noisy, so the run
//! reports every gait's mean ± sd over its trials and `best.json` is the lowest mean.
//!
//! Ctrl-C during a trial makes the leg safe and ends the run with the checkpoint of the
//! trials done; the interrupted trial is not counted, and `--resume DIR` runs it again.

use std::fmt::Write as _;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use bench_host::text::{describe, end_text};
use bench_host::{BenchLog, Device, LoopStats, Pacer, SetupClock, SimulatedTime, WallClock, drive};
use bench_io::controller::{Controller, ControllerConfig, CycleRecord, Fault, Pattern};
use bench_io::reset::{
    RESET_ATTEMPTS, Replay, ResetMove, ResetPlan, StepEffect, StepsMove, scripted_steps,
};
use bench_io::{Bench, Calibration, EdgeReached, EdgeStop, Protocol};
use ga::{AnyStrategy, Bound, Evaluation};
use gait::file::{GaitFile, Provenance};
use gait::{Costs, Genome, Objective};
use serde::{Deserialize, Serialize};

use crate::args::{EvolveArgs, ResetMode};
use crate::bench_report::finish_log;
use crate::failure::{Interrupted, bad_input};
use crate::output;

/// The checkpoint's file name in the run directory.
pub const CHECKPOINT_FILE: &str = "trials-checkpoint.json";
/// The checkpoint's layout version.
const CHECKPOINT_FORMAT: u32 = 1;
/// Readings of a health check, 20 ms apart: the IR position is their median.
const HEALTH_READINGS: usize = 25;
/// The longest wait for the carriage to come to rest before a health check fails (s).
const SETTLE_S: f64 = 10.0;
/// Health checks before a trial (a second apart) before the run stops.
pub const HEALTH_ATTEMPTS: u32 = 3;
/// The evaluation a failed trial is told: feasible never, worse than any real violation.
const FAILED: Evaluation = Evaluation::constrained(0.0, 1e6);
/// Trials in all when `--evaluations` is not given.
const DEFAULT_EVALUATIONS: u64 = 100;
/// The most trials a run may have.
const MAX_EVALUATIONS: u64 = 100_000;
/// The default batch for bench evolution (a budget of 50–300 trials).
const DEFAULT_POPULATION: usize = 6;
/// At most this many initial gaits are trialled from a Pareto front.
const MAX_INIT_GAITS: usize = 5;

// ---- The run's state, as the checkpoint holds it ---------------------------------------------

/// What a trial measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Score {
    /// The bench costs (`None` for a failed trial).
    costs: Option<Costs>,
    /// The model's distance for the same gait and duration (m), when it could be simulated.
    sim_distance_m: Option<f64>,
}

/// One gait the run has trialled, with every trial's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Gait {
    genes: Vec<f64>,
    trials: Vec<u64>,
    scores: Vec<Score>,
}

impl Gait {
    /// The mean and sd of the distance over the trials that were scored.
    fn distance_mean_sd(&self) -> (f64, f64) {
        let d: Vec<f64> = self
            .scores
            .iter()
            .filter_map(|s| s.costs.map(|c| c.distance))
            .collect();
        mean_sd(&d)
    }
}

/// What a trial is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Purpose {
    /// One of the `--init` gaits.
    Init,
    /// A member of the optimiser's batch.
    Candidate,
    /// The incumbent again.
    Reevaluation,
}

impl Purpose {
    fn name(self) -> &'static str {
        match self {
            Self::Init => "init",
            Self::Candidate => "candidate",
            Self::Reevaluation => "reevaluation",
        }
    }
}

/// Everything `--resume` needs: written after every trial.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrialsCheckpoint {
    format: u32,
    seed: u64,
    command: Vec<String>,
    /// The gait whose settings, kind of CPG and feedback every candidate shares (JSON).
    base: String,
    /// The calibration every trial ran with (TOML).
    calibration: String,
    protocol: String,
    cost: String,
    rate_hz: f64,
    trial_duration_s: f64,
    evaluations: u64,
    reset: ResetMode,
    reset_tolerance_m: f64,
    /// The search box: the 12 CPG genes.
    bounds: Vec<Bound>,
    /// The optimiser before it was asked for the current batch.
    strategy: AnyStrategy,
    /// The current batch's evaluations so far.
    told: Vec<Evaluation>,
    /// Whether the incumbent's re-evaluation is due before the next batch.
    reevaluation_due: bool,
    /// The `--init` gaits not trialled yet.
    init_pending: Vec<Vec<f64>>,
    gaits: Vec<Gait>,
    /// Trials done (the next trial's index).
    trials: u64,
    /// Where the carriage starts every trial (m, IR), once known.
    home_x_m: Option<f64>,
    /// What the reset's backward steps did so far in this run.
    step_effect: StepEffect,
    /// What the reset's forward steps did so far in this run.
    forward_effect: StepEffect,
    /// Whether the carriage still has to be brought back before the next trial.
    reset_due: bool,
    /// Where the carriage was last seen (m, IR): the end of the last trial's walk.
    last_x_m: Option<f64>,
    /// Where the last trial's walk ended and where its speed would have coasted it
    /// (`EdgeStop::comes_to_rest_at`, braked; m), until the reset sees where it came to rest.
    #[serde(default)]
    walk_end_x_m: Option<f64>,
    /// What the carriage moved after the walks beyond that (m, the last few): the ramp to the
    /// safe pose's own push, which the edge stop allows for.
    #[serde(default)]
    drift_after_m: Vec<f64>,
    /// The optimiser's generations.
    generation: u64,
}

// ---- One trial -------------------------------------------------------------------------------

/// How a controller run on the bench went.
struct Outcome {
    fault: Option<String>,
    interrupted: bool,
    costs: Option<Costs>,
    x_start: Option<f64>,
    x_end: Option<f64>,
    /// Where the walk stopped at the IR window's edge, if it did.
    edge: Option<EdgeReached>,
    /// Where the walk's speed would coast the carriage from its last cycle (m).
    coast_to: Option<f64>,
}

/// What every trial of the run shares.
struct Rig<'a> {
    device_name: &'a str,
    cal: Calibration,
    protocol: Protocol,
    rate_hz: f64,
    interrupts: &'a AtomicU32,
    simulated: bool,
}

/// The pacing of each back-end: simulated time moves the mock bench, the wall clock waits.
trait Clocked: Bench + Sized {
    type Time: Pacer<Self>;
    fn time() -> Self::Time;
}

impl Clocked for bench_io::mock::MockBench {
    type Time = SimulatedTime;
    fn time() -> SimulatedTime {
        SimulatedTime::default()
    }
}

impl<C: bench_io::Clock> Clocked for bench_io::host::HostBench<bench_host::Serial, C> {
    type Time = WallClock;
    fn time() -> WallClock {
        WallClock::start()
    }
}

/// Waits `seconds` on the device's time.
fn wait<D: Clocked>(device: &mut D, seconds: f64) {
    let mut time = D::time();
    let now = time.now_ns();
    time.sleep_until(now + (seconds * 1e9) as u64, device);
}

/// [`HEALTH_READINGS`] readings over 0.5 s: fresh data, the IR in range, an FSR valid, the angles finite
/// where reported. Returns the body's position (m, the median of the IR readings) or what
/// failed.
fn health_check<D: Clocked>(device: &mut D, cal: &Calibration) -> Result<f64, String> {
    let fresh_before = device.fresh_readings();
    let mut xs = Vec::new();
    let mut last_error = String::from("no reading");
    let mut fsr_ok = false;
    for _ in 0..HEALTH_READINGS {
        wait(device, 0.02);
        match device.read_sample() {
            Ok(s) => {
                match s.proximity_m {
                    Ok(d) if d.is_finite() => xs.push(cal.rail.body_x_m(d)),
                    Ok(d) => last_error = format!("the IR distance is {d}"),
                    Err(e) => last_error = format!("the IR sensor: {e}"),
                }
                fsr_ok |= s.foot_force_n.iter().any(Result::is_ok);
                if let Some(a) = s.joint_angles
                    && !(a.hip.is_finite() && a.knee.is_finite())
                {
                    return Err(format!(
                        "the servos report angles hip {} rad, knee {} rad",
                        a.hip, a.knee
                    ));
                }
            }
            Err(e) => last_error = format!("reading the sensors failed: {e}"),
        }
    }
    if device.fresh_readings() == fresh_before {
        return Err(format!("no fresh sensor data in 0.5 s ({last_error})"));
    }
    if !fsr_ok {
        return Err("every foot sensor reads saturated or invalid".into());
    }
    if xs.len() < HEALTH_READINGS / 2 {
        return Err(format!(
            "the IR sensor gave {} valid readings of {HEALTH_READINGS} ({last_error})",
            xs.len()
        ));
    }
    // At rest: the medians of the first and the second half within 1 cm (the readings span
    // 0.5 s, so a carriage coasting faster than about 4 cm/s is still moving).
    let median = |v: &mut [f64]| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let half = xs.len() / 2;
    let (early, late) = xs.split_at_mut(half);
    let moving = (median(early) - median(late)).abs() > 0.01;
    xs.sort_by(f64::total_cmp);
    let x = xs[xs.len() / 2];
    if moving {
        return Err(format!("the carriage is still moving (at {x:.3} m)"));
    }
    Ok(x)
}

/// [`health_check`] until it passes, [`HEALTH_ATTEMPTS`] times a second apart.
fn healthy<D: Clocked>(device: &mut D, bench: &Rig) -> Result<f64> {
    let mut why = String::new();
    for attempt in 0..HEALTH_ATTEMPTS {
        if bench.interrupts.load(Ordering::Relaxed) > 0 {
            return Err(anyhow::Error::new(Interrupted(
                "interrupted (Ctrl-C) before the trial".into(),
            )));
        }
        match health_check(device, &bench.cal) {
            Ok(x) => return Ok(x),
            // A coasting carriage is waited for (up to [`SETTLE_S`]), not a failure.
            Err(e) if e.starts_with("the carriage is still moving") => {
                let mut waited = 0.0;
                loop {
                    match health_check(device, &bench.cal) {
                        Err(e) if e.starts_with("the carriage is still moving") => {}
                        Ok(x) => return Ok(x),
                        Err(_) => break,
                    }
                    waited += 0.5;
                    if waited >= SETTLE_S || bench.interrupts.load(Ordering::Relaxed) > 0 {
                        why = e;
                        break;
                    }
                }
            }
            Err(e) => {
                eprintln!("health check {}: {e}", attempt + 1);
                why = e;
                wait(device, 1.0);
            }
        }
    }
    Err(anyhow!(
        "the bench failed its health check {HEALTH_ATTEMPTS} times ({why}): check the servos' \
         power, the sensors' wiring and the cable to {}, then continue with --resume",
        bench.device_name
    ))
}

/// How far below 0 (or above a joint's bound) a measured angle may read before the trial
/// counts as infeasible (rad): a Dynamixel reads to 0.0015 rad and tracks a reference at 0
/// within a few mrad, so with the kinematic model's tolerance of 0 its noise alone made every
/// trial infeasible (no incumbent, no reevaluation). The kinetic model's stops allow the
/// same ([`dynamics::MAX_STOP_OVERTRAVEL`]). Commanded angles (hobby servos report none)
/// keep the model's tolerance.
const MEASURED_ANGLE_TOLERANCE_RAD: f64 = dynamics::MAX_STOP_OVERTRAVEL;

/// How a trial's walk is scored: the model's J2 weight, constraint tolerance and joint bounds.
#[derive(Debug, Clone, Copy)]
struct Scoring {
    energy_weight: f64,
    tolerance: f64,
    joint_max: Option<gait::JointAngles>,
}

impl Scoring {
    /// A reset session's (its score is not used).
    const RESET: Self = Self {
        energy_weight: 0.0,
        tolerance: 0.0,
        joint_max: None,
    };
}

/// Runs one controller to its end on the device, logging to `log_path`, and scores its walk.
fn drive_scored<D: Clocked, P: Pattern>(
    device: &mut D,
    bench: &Rig,
    mut ctrl: Controller<P>,
    log_path: &Path,
    meta: std::collections::BTreeMap<String, String>,
    scoring: Scoring,
) -> Result<Outcome> {
    let config = *ctrl.config();
    let capacity = (config.walk_cycles as usize + 4096).min(1 << 20);
    let mut log = Some(BenchLog::create(Some(log_path), None, meta, capacity, &[])?);
    let Scoring {
        energy_weight,
        tolerance,
        joint_max,
    } = scoring;
    let mut records: Vec<CycleRecord> = Vec::with_capacity(config.walk_cycles as usize);
    let stats: LoopStats = {
        let mut time = D::time();
        drive(
            device,
            &mut time,
            &mut ctrl,
            &mut log,
            bench.interrupts,
            &mut |r: &CycleRecord| {
                if r.cpg_rad.hip.is_finite() {
                    records.push(*r);
                }
            },
        )
    };
    if stats.release.is_some() {
        // A released leg is made safe by the next power-up's ramp from the safe pose.
        eprintln!("note: the joints were released");
    }
    let summary = ctrl.summary();
    let message = summary.fault.as_ref().map(|f| {
        let mut m = describe(f, bench.device_name, &config, stats.device_error.as_deref());
        m.push_str(end_text(summary.end, stats.release));
        m
    });
    let outcome = match &summary.fault {
        None => "completed",
        Some(Fault::Interrupted) => "interrupted",
        Some(_) => "fault",
    };
    if let Some(l) = log {
        let t_end = summary.cycles.saturating_mul(config.period_ns());
        finish_log(l, t_end, message.as_deref(), outcome, &ctrl, &stats, &[])?;
    }
    let window = config.median_window.max(2);
    let coast_to = match (records.last(), records.len().checked_sub(window)) {
        (Some(last), Some(i)) => records.get(i).map(|first| {
            let v = (last.x_body_m - first.x_body_m) / ((window - 1) as f64 * config.period_s);
            EdgeStop::of(&bench.cal)
                .braked()
                .comes_to_rest_at(last.x_body_m, v)
        }),
        _ => None,
    }
    .filter(|x| x.is_finite());
    // Angles the servos measured (Dynamixel) sit a few mrad either side of a reference at 0:
    // scored on them, the constraints allow what the kinetic model allows its stops.
    let measured = records.iter().any(|r| r.measured_rad.hip.is_finite());
    let tolerance = if measured {
        tolerance.max(MEASURED_ANGLE_TOLERANCE_RAD)
    } else {
        tolerance
    };
    let costs = match (summary.fault, summary.x_walk_start) {
        (None, Some(x0)) => {
            let mut sums = gait::CostLanes::new(0.0, tolerance).with_joint_max(joint_max);
            for r in &records {
                let angle = |m: f64, c: f64| if m.is_finite() { m } else { c };
                sums.add(
                    angle(r.measured_rad.hip, r.cmd_rad.hip),
                    angle(r.measured_rad.knee, r.cmd_rad.knee),
                    if r.x_body_m.is_finite() {
                        r.x_body_m - x0
                    } else {
                        f64::NAN
                    },
                );
            }
            let mut c = sums.costs(0, energy_weight);
            // A walk stopped at the window's edge: the cycles it did not get to count at
            // the position where it stopped (the gait would have walked on), so stopping
            // at the edge is never worse than standing there.
            if let (Some(edge), Some(last)) = (summary.edge, records.last()) {
                let rest = config.walk_cycles.saturating_sub(edge.walk_cycles) as f64;
                let x = last.x_body_m - x0;
                if x.is_finite() {
                    c.j1 -= rest * x;
                    c.j2 -= rest * x;
                }
            }
            let per = f64::from(config.steps_per_cycle);
            c.j1 *= per;
            c.j2 *= per;
            c.energy *= per;
            c.violation *= per;
            c.distance = summary.x_end.map_or(f64::NAN, |x| x - x0);
            let finite = [c.j1, c.j2, c.energy, c.violation, c.distance];
            finite.iter().all(|x| x.is_finite()).then_some(c)
        }
        _ => None,
    };
    Ok(Outcome {
        fault: match summary.fault {
            None => None,
            Some(_) => message,
        },
        interrupted: matches!(summary.fault, Some(Fault::Interrupted)),
        costs,
        x_start: summary.x_walk_start,
        x_end: summary.x_end,
        edge: summary.edge,
        coast_to,
    })
}

// ---- The command -----------------------------------------------------------------------------

/// The run directory's files.
struct Files {
    dir: PathBuf,
}

impl Files {
    fn checkpoint(&self) -> PathBuf {
        self.dir.join(CHECKPOINT_FILE)
    }
    fn trials_csv(&self) -> PathBuf {
        self.dir.join("trials.csv")
    }
    fn trial_log(&self, index: u64) -> PathBuf {
        self.dir.join("trials").join(format!("{index:04}.mcap"))
    }
    /// The log of a reset attempt; a resumed run repeating an interrupted reset gets a new
    /// name (`-2`, `-3`, …) instead of overwriting the interrupted one's log.
    fn reset_log(&self, index: u64, attempt: u32) -> PathBuf {
        output::unused_name(
            &self
                .dir
                .join("trials")
                .join(format!("{index:04}-reset{attempt}.mcap")),
        )
    }
}

fn read_base(path: &Path) -> Result<(GaitFile, Vec<Genome>)> {
    let gait_at = |p: &Path| crate::run::read_gait(p);
    let front = |p: &Path, base: &GaitFile| -> Result<Vec<Genome>> {
        let text = output::read_capped(p, output::MAX_INPUT_BYTES)
            .map_err(|e| bad_input(format!("cannot read {}: {e}", p.display())))?;
        let front = crate::pareto::parse(&text)
            .map_err(|e| bad_input(format!("{}: {e:#}", p.display())))?;
        Ok(front
            .members
            .iter()
            .take(MAX_INIT_GAITS)
            .filter_map(|m| front_genome(&base.genome, &front.layout, &m.genes))
            .collect())
    };
    if path.is_dir() {
        let base = gait_at(&path.join("best.json"))?;
        let mut gaits = vec![base.genome];
        let pareto = path.join("pareto.csv");
        if pareto.exists() {
            gaits.extend(front(&pareto, &base)?);
        }
        return Ok((base, gaits));
    }
    if path.extension().is_some_and(|e| e == "csv") {
        let base = GaitFile::new(Genome::EXAMPLE, gait::Settings::default());
        let gaits = front(path, &base)?;
        if gaits.is_empty() {
            return Err(bad_input(format!("{} holds no gait", path.display())));
        }
        return Ok((
            GaitFile {
                genome: gaits[0],
                ..base
            },
            gaits,
        ));
    }
    let base = gait_at(path)?;
    let gaits = vec![base.genome];
    Ok((base, gaits))
}

/// The box of `radius` (unit space) around `centre`, inside `bounds`.
fn box_around(bounds: &[Bound], centre: &[f64], radius: f64) -> Vec<Bound> {
    bounds
        .iter()
        .zip(centre)
        .map(|(b, &x)| {
            let u = b.to_unit(b.clamp(x));
            let (lo, hi) = ((u - radius).max(0.0), (u + radius).min(1.0));
            Bound {
                min: b.from_unit(lo),
                max: b.from_unit(hi),
                scale: b.scale,
            }
        })
        .collect()
}

fn strategy_for(args: &EvolveArgs, bounds: Vec<Bound>, seed: u64) -> Result<AnyStrategy> {
    // The GA: at 60 trials it beat CMA-ES on the emulated bench (docs/bench-evolution.md).
    let kind = args.strategy.unwrap_or(ga::StrategyKind::Ga);
    let mut config = gait::strategy_config(kind);
    let pop = args.pop.unwrap_or(DEFAULT_POPULATION);
    match &mut config {
        ga::StrategyConfig::Ga(c) => c.population = pop,
        ga::StrategyConfig::CmaEs(c) => {
            c.population = Some(pop);
            c.initial_sigma = 0.3;
        }
        ga::StrategyConfig::Nsga2(_)
        | ga::StrategyConfig::MapElites(_)
        | ga::StrategyConfig::CmaMe(_) => {
            return Err(bad_input(format!(
                "--strategy {}: evolution on the bench minimises one cost (--cost j1 or j2); \
                 use ga or cma_es",
                kind.name()
            )));
        }
    }
    config
        .build(bounds, seed)
        .map_err(|e| bad_input(format!("the optimiser: {e}")))
}

fn strategy_name(s: &AnyStrategy) -> &'static str {
    match s {
        AnyStrategy::Ga(_) => ga::StrategyKind::Ga.name(),
        AnyStrategy::CmaEs(_) => ga::StrategyKind::CmaEs.name(),
        AnyStrategy::Nsga2(_) => ga::StrategyKind::Nsga2.name(),
        AnyStrategy::MapElites(_) => ga::StrategyKind::MapElites.name(),
        AnyStrategy::CmaMe(_) => ga::StrategyKind::CmaMe.name(),
    }
}

/// A front's gait as a start of the bench evolution, which evolves the 12 CPG genes: its CPG
/// genes on the base's feedback (a front's feedback and two-leg genes are not searched on the
/// bench); `None` for a front of another kind of CPG.
fn front_genome(base: &Genome, layout: &gait::GeneLayout, genes: &[f64]) -> Option<Genome> {
    if layout.cpg() != base.cpg {
        return None;
    }
    genome_of(base, genes.get(..12)?)
}

fn genome_of(base: &Genome, genes: &[f64]) -> Option<Genome> {
    let g: [f64; 12] = genes.try_into().ok()?;
    Some(Genome {
        feedback: base.feedback,
        ..Genome::of_kind(base.cpg, g)
    })
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// A gait's bench cost of `objective` per trial (failed trials count as +inf).
fn trial_costs(g: &Gait, objective: Objective) -> Vec<f64> {
    g.scores
        .iter()
        .map(|s| match s.costs {
            Some(c) if c.feasible() => match objective {
                Objective::J1 => c.j1,
                Objective::J2 => c.j2,
            },
            _ => f64::INFINITY,
        })
        .collect()
}

/// The incumbent: the lowest mean cost among the gaits whose every trial was feasible, more
/// trials first on a tie. Where no gait has been feasible on the bench (a compliant servo's
/// measured angles dip below a bound its references keep, so a gait from the kinematic model
/// can violate on every trial), the lowest mean violation among the gaits none of whose trials
/// failed: the constrained ranking the optimiser is told (feasible first, then by violation),
/// so a run still reevaluates and reports its best; `best.json`'s costs show the violation.
fn incumbent(gaits: &[Gait], objective: Objective) -> Option<usize> {
    let by = |key: &dyn Fn(&Gait) -> f64| {
        gaits
            .iter()
            .enumerate()
            .map(|(i, g)| (i, key(g), g.scores.len()))
            .filter(|(_, m, _)| m.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1).then(b.2.cmp(&a.2)))
            .map(|(i, _, _)| i)
    };
    by(&|g| mean_sd(&trial_costs(g, objective)).0).or_else(|| {
        by(&|g| {
            let violations: Vec<f64> = g
                .scores
                .iter()
                .map(|s| s.costs.map_or(f64::INFINITY, |c| c.violation))
                .collect();
            mean_sd(&violations).0
        })
    })
}

fn record_gait(gaits: &mut Vec<Gait>, genes: &[f64], trial: u64, score: Score) {
    match gaits.iter_mut().find(|g| g.genes == genes) {
        Some(g) => {
            g.trials.push(trial);
            g.scores.push(score);
        }
        None => gaits.push(Gait {
            genes: genes.to_vec(),
            trials: vec![trial],
            scores: vec![score],
        }),
    }
}

fn trials_header() -> String {
    let mut h = String::from("trial,purpose,generation");
    for n in gait::GENE_NAMES {
        h.push(',');
        h.push_str(n);
    }
    h.push_str(
        ",cost,j1,j2,energy,violation,distance_m,sim_distance_m,x_start_m,x_end_m,edge_stop,\
         edge_stop_s,failed,fault,wall_s,log",
    );
    h
}

fn csv_text(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// `trials.csv`'s rows: the first `keep` kept (a row written after the last checkpoint is
/// dropped: its trial runs again), the header written when the file is new.
fn open_trials_csv(path: &Path, keep: u64) -> Result<std::fs::File> {
    let text = if path.exists() {
        output::read_capped(path, 1 << 30)
            .with_context(|| format!("cannot read {}", path.display()))?
    } else {
        String::new()
    };
    let mut lines = text.lines();
    let header = trials_header();
    let mut kept = String::new();
    match lines.next() {
        Some(h) if h == header => {}
        Some(_) => {
            return Err(bad_input(format!(
                "{} is not this run's trials.csv (its header differs)",
                path.display()
            )));
        }
        None => {}
    }
    kept.push_str(&header);
    kept.push('\n');
    let rows: Vec<&str> = lines.collect();
    if (rows.len() as u64) < keep {
        return Err(bad_input(format!(
            "{} has {} trials but the checkpoint counts {keep}: the file was cut; restore it \
             or start a new run",
            path.display(),
            rows.len()
        )));
    }
    for r in rows.iter().take(keep as usize) {
        kept.push_str(r);
        kept.push('\n');
    }
    output::write_bytes_atomic(path, kept.as_bytes())?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))
}

fn fmt_f(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// The run's state and the fixed parts of every trial.
struct Session {
    state: TrialsCheckpoint,
    base: GaitFile,
    objective: Objective,
    files: Files,
    csv: std::fs::File,
    batch: Vec<Vec<f64>>,
    strategy: AnyStrategy,
    started: Instant,
    quiet: bool,
}

impl Session {
    fn save(&self) -> Result<()> {
        let json = serde_json::to_string(&self.state).context("serialising the checkpoint")?;
        output::write_bytes_atomic(&self.files.checkpoint(), json.as_bytes())
    }

    /// The next trial: what it is for and its genes (`None`: the budget is spent).
    fn next(&mut self) -> Result<Option<(Purpose, Vec<f64>)>> {
        if self.state.trials >= self.state.evaluations {
            return Ok(None);
        }
        if let Some(g) = self.state.init_pending.first() {
            return Ok(Some((Purpose::Init, g.clone())));
        }
        if self.state.reevaluation_due {
            if let Some(i) = incumbent(&self.state.gaits, self.objective) {
                return Ok(Some((
                    Purpose::Reevaluation,
                    self.state.gaits[i].genes.clone(),
                )));
            }
            self.state.reevaluation_due = false;
        }
        if self.batch.is_empty() {
            self.batch = self.strategy.as_dyn_mut().ask().to_vec();
        }
        Ok(self
            .batch
            .get(self.state.told.len())
            .map(|g| (Purpose::Candidate, g.clone())))
    }

    /// Books a trial's score.
    fn book(&mut self, purpose: Purpose, genes: &[f64], score: Score) -> Result<()> {
        let trial = self.state.trials;
        record_gait(&mut self.state.gaits, genes, trial, score);
        self.state.trials += 1;
        match purpose {
            Purpose::Init => {
                self.state.init_pending.remove(0);
            }
            Purpose::Reevaluation => self.state.reevaluation_due = false,
            Purpose::Candidate => {
                let evaluation = match score.costs {
                    Some(c) => Evaluation::constrained(
                        match self.objective {
                            Objective::J1 => c.j1,
                            Objective::J2 => c.j2,
                        },
                        c.violation,
                    ),
                    None => FAILED,
                };
                self.state.told.push(evaluation);
                if self.state.told.len() == self.batch.len() {
                    self.strategy
                        .as_dyn_mut()
                        .tell(&self.state.told)
                        .map_err(|e| anyhow!("the optimiser: {e}"))?;
                    self.state.told.clear();
                    self.batch.clear();
                    self.state.strategy = self.strategy.clone();
                    self.state.generation += 1;
                    self.state.reevaluation_due = true;
                }
            }
        }
        Ok(())
    }

    fn write_row(&mut self, row: &str) -> Result<()> {
        self.csv.write_all(row.as_bytes())?;
        self.csv.sync_data()?;
        Ok(())
    }

    /// `gaits.csv` and `best.json`.
    fn write_reports(&self) -> Result<()> {
        let mut text = String::from(
            "gait,trials,cost_mean,cost_sd,distance_mean_m,distance_sd_m,sim_distance_m,failed",
        );
        for n in gait::GENE_NAMES {
            text.push(',');
            text.push_str(n);
        }
        text.push('\n');
        for (i, g) in self.state.gaits.iter().enumerate() {
            let (cm, cs) = mean_sd(&trial_costs(g, self.objective));
            let (dm, ds) = g.distance_mean_sd();
            let failed = g.scores.iter().filter(|s| s.costs.is_none()).count();
            let _ = write!(
                text,
                "{i},{},{},{},{},{},{},{failed}",
                g.scores.len(),
                fmt_f(cm),
                fmt_f(cs),
                fmt_f(dm),
                fmt_f(ds),
                fmt_f(
                    g.scores
                        .first()
                        .and_then(|s| s.sim_distance_m)
                        .unwrap_or(f64::NAN)
                ),
            );
            for x in &g.genes {
                let _ = write!(text, ",{x}");
            }
            text.push('\n');
        }
        output::write_bytes_atomic(&self.files.dir.join("gaits.csv"), text.as_bytes())?;

        let Some(best) = incumbent(&self.state.gaits, self.objective) else {
            return Ok(());
        };
        let g = &self.state.gaits[best];
        let Some(genome) = genome_of(&self.base.genome, &g.genes) else {
            return Ok(());
        };
        let measured: Vec<Costs> = g.scores.iter().filter_map(|s| s.costs).collect();
        let n = measured.len().max(1) as f64;
        let mean = |f: fn(&Costs) -> f64| measured.iter().map(f).sum::<f64>() / n;
        let costs = Costs {
            j1: mean(|c| c.j1),
            j2: mean(|c| c.j2),
            energy: mean(|c| c.energy),
            violation: mean(|c| c.violation),
            distance: mean(|c| c.distance),
        };
        let file = GaitFile {
            genome,
            settings: self.base.settings,
            costs: Some(costs),
            provenance: Some(Provenance {
                cpgwalk_version: Some(env!("CARGO_PKG_VERSION").into()),
                seed: Some(self.state.seed),
                generations: Some(self.state.generation),
                evaluations: Some(self.state.trials),
                cost: Some(self.objective.name().into()),
                constraints: Some(true),
                strategy: Some(strategy_name(&self.strategy).into()),
                command: Some(self.state.command.clone()),
                created_unix: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .ok()
                    .map(|d| d.as_secs()),
            }),
        };
        output::write_bytes_atomic(&self.files.dir.join("best.json"), file.to_json().as_bytes())
    }
}

/// `cpgwalk evolve --device …` (or `--resume DIR` of such a run).
pub fn run(args: EvolveArgs) -> Result<()> {
    let interrupts = Arc::new(AtomicU32::new(0));
    {
        let interrupts = Arc::clone(&interrupts);
        let _ = ctrlc::set_handler(move || {
            interrupts.fetch_add(1, Ordering::Relaxed);
        });
    }
    let t = &args.trials;
    let Some(device_name) = t.device.clone() else {
        return Err(bad_input(
            "--resume of a bench run needs --device: the port the bench is on now",
        ));
    };
    let command = output::command_line();
    let (state, files, base) = match &args.resume {
        Some(dir) => {
            let files = Files { dir: dir.clone() };
            let path = files.checkpoint();
            let text = output::read_capped(&path, output::MAX_CHECKPOINT_BYTES)
                .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
            let state: TrialsCheckpoint = serde_json::from_str(&text)
                .map_err(|e| bad_input(format!("checkpoint {}: {e}", path.display())))?;
            if state.format != CHECKPOINT_FORMAT {
                return Err(bad_input(format!(
                    "checkpoint {}: format {} is not supported (this build reads {CHECKPOINT_FORMAT})",
                    path.display(),
                    state.format
                )));
            }
            let mut state = state;
            // The run's own protocol and budget; a flag given again must agree (the
            // protocol is the bench's) or extend the budget.
            if let Some(p) = t.protocol
                && state.protocol != p.name()
            {
                return Err(bad_input(format!(
                    "--protocol {p}: the run was on the {} protocol (its checkpoint says so); \
                     resume it without --protocol, or with --protocol {}",
                    state.protocol, state.protocol
                )));
            }
            if let Some(n) = t.evaluations {
                if n < state.trials || n > MAX_EVALUATIONS {
                    return Err(bad_input(format!(
                        "--evaluations {n}: the run has done {} trials already; give at least \
                         that many, at most {MAX_EVALUATIONS}",
                        state.trials
                    )));
                }
                state.evaluations = n;
            }
            let base = GaitFile::from_json(&state.base)
                .map_err(|e| bad_input(format!("checkpoint {}: base gait: {e}", path.display())))?;
            (state, files, base)
        }
        None => new_run(&args, &device_name, command)?,
    };
    if !base.settings.robot.is_one_leg() {
        return Err(bad_input(format!(
            "evolve --device evolves one-leg gaits on the bench so far: the robot {:?} has two \
             legs (its trials would need a two-leg reset and score); evolve it in simulation \
             (`cpgwalk evolve --robot FILE` without --device) and play the result with \
             `cpgwalk run --robot FILE`",
            base.settings.robot.name().as_str()
        )));
    }
    let protocol = Protocol::from_name(&state.protocol).ok_or_else(|| {
        bad_input(format!(
            "the checkpoint's protocol {:?} is none of firmata, dynamixel",
            state.protocol
        ))
    })?;
    let cal = Calibration::from_toml_str_for(&state.calibration, protocol)
        .map_err(|e| bad_input(format!("the calibration: {e}")))?;
    let objective = Objective::from_name(&state.cost).unwrap_or_default();
    // The bench is brought up, and everything checked, before anything is created in the
    // output directory: a run that cannot start leaves nothing behind.
    state
        .strategy
        .validate_state()
        .map_err(|e| bad_input(format!("checkpoint: the optimiser: {e}")))?;
    let mock = if device_name == "mock" {
        let mut config = bench_io::mock::MockConfig::for_protocol(protocol, state.seed);
        if let Some(p) = &t.mock_bench {
            config = config.with_dynamics(crate::model::load_bench(p)?);
        }
        Some(config)
    } else {
        None
    };
    let armed = Arc::new(AtomicBool::new(true));
    let clock = SetupClock::new(Arc::clone(&interrupts), Arc::clone(&armed));
    let period = Duration::from_secs_f64(1.0 / state.rate_hz);
    let robot = gait::Robot::ONE_LEG;
    let opened = crate::run::open_device(&device_name, protocol, &cal, &robot, mock, period, clock);
    armed.store(false, Ordering::Relaxed);
    let device = match opened {
        Ok(d) => d,
        Err(e) if interrupts.load(Ordering::Relaxed) > 0 => {
            return Err(anyhow::Error::new(Interrupted(format!(
                "interrupted while bringing up the bench ({e:#}); {} trials done: continue with \
                 --resume {}",
                state.trials,
                files.dir.display()
            ))));
        }
        Err(e) => return Err(e),
    };
    let claim = match (&args.resume, args.force) {
        (Some(_), _) => ("--resume", output::Claim::Resume),
        (None, true) => ("--out", output::Claim::Overwrite),
        (None, false) => ("--out", output::Claim::New),
    };
    let _out_lock = output::claim_run_dir(&files.dir, claim.0, claim.1)?;
    std::fs::create_dir_all(files.dir.join("trials"))
        .with_context(|| format!("cannot create {}", files.dir.join("trials").display()))?;
    let csv = open_trials_csv(&files.trials_csv(), state.trials)?;
    let mut session = Session {
        batch: Vec::new(),
        strategy: state.strategy.clone(),
        state,
        base,
        objective,
        files,
        csv,
        started: Instant::now(),
        quiet: args.quiet,
    };
    session.save()?;
    if !session.quiet {
        let _ = output::say!(
            "cpgwalk evolve on the bench: {} on {} ({}), {} of {} trials done, output {}",
            strategy_name(&session.strategy),
            device_name,
            protocol,
            session.state.trials,
            session.state.evaluations,
            session.files.dir.display()
        );
    }

    let bench = Rig {
        device_name: &device_name,
        cal,
        protocol,
        rate_hz: session.state.rate_hz,
        interrupts: &interrupts,
        simulated: matches!(device, Device::Mock(_)),
    };
    let result = match device {
        Device::Mock(mut b) => trials(&mut *b, &bench, &mut session),
        Device::Host(mut b) => trials(&mut *b, &bench, &mut session),
    };
    session.save()?;
    session.write_reports()?;
    summary(&session);
    match result {
        Ok(()) => Ok(()),
        Err(e) => Err(e.context(format!(
            "{} of {} trials done and saved: continue with `cpgwalk evolve --resume {} \
             --device PORT`",
            session.state.trials,
            session.state.evaluations,
            session.files.dir.display()
        ))),
    }
}

/// The fewest control cycles a trial walks (`--trial-duration` at `--rate`).
const MIN_TRIAL_CYCLES: u32 = 10;

fn new_run(
    args: &EvolveArgs,
    device: &str,
    command: Vec<String>,
) -> Result<(TrialsCheckpoint, Files, GaitFile)> {
    let t = &args.trials;
    // At least MIN_TRIAL_CYCLES control cycles (a walk to score; `--rate` itself is checked
    // with the controller below), at most 600 s (docs/limits.md).
    let cycles = if t.rate.is_finite() && t.rate > 0.0 {
        MIN_TRIAL_CYCLES as f64 / t.rate
    } else {
        0.0
    };
    if !(t.trial_duration.is_finite()
        && t.trial_duration > 0.0
        && t.trial_duration >= cycles
        && t.trial_duration <= 600.0)
    {
        return Err(bad_input(format!(
            "--trial-duration {} must be a number of seconds from {} ({MIN_TRIAL_CYCLES} \
             control cycles at --rate {}) to 600",
            dynamics::Shortest(t.trial_duration),
            dynamics::Shortest(cycles),
            t.rate
        )));
    }
    let evaluations = t.evaluations.unwrap_or(DEFAULT_EVALUATIONS);
    if evaluations == 0 || evaluations > MAX_EVALUATIONS {
        return Err(bad_input(format!(
            "--evaluations {evaluations} must be between 1 and {MAX_EVALUATIONS}"
        )));
    }
    if !(t.radius.is_finite() && t.radius > 0.0 && t.radius <= 1.0) {
        return Err(bad_input(format!(
            "--radius {} must be in (0, 1]: half the box's width per gene, in the unit space",
            t.radius
        )));
    }
    if !(t.reset_tolerance.is_finite() && t.reset_tolerance > 0.0 && t.reset_tolerance < 1.0) {
        return Err(bad_input(format!(
            "--reset-tolerance {} must be a distance in metres in (0, 1)",
            t.reset_tolerance
        )));
    }
    let (mut base, inits) = match &t.init {
        Some(p) => read_base(p)?,
        None => (
            GaitFile::new(Genome::EXAMPLE, gait::Settings::default()),
            Vec::new(),
        ),
    };
    crate::model::apply(&args.model, &mut base.settings)?;
    ControllerConfig::new(t.rate, base.settings.dt, t.trial_duration).map_err(|e| {
        bad_input(format!(
            "--rate {} with the gait's dt {} s and --trial-duration {}: {e}",
            t.rate, base.settings.dt, t.trial_duration
        ))
    })?;
    let protocol = t.protocol.unwrap_or(Protocol::Firmata);
    let cal = crate::run::read_calibration(t.calibration.as_deref(), protocol, 1)?;
    // The IR window must hold a walk besides its margins (the start is checked at the first
    // trial, where the carriage is seen).
    let window = bench_io::IrWindow::of(&cal);
    let (lo, hi) = window.inner(EdgeStop::MARGIN_M);
    if hi - lo < bench_io::reset::MIN_WALK_ROOM_M {
        return Err(bad_input(format!(
            "the calibration's IR window is {:.3}…{:.3} m (rail.ir_sensor_x_m and the \
             proximity curve's min_cm, max_cm): less {} m at each end it leaves {:.3} m, too \
             little for a trial (at least {} m)",
            window.min_x_m,
            window.max_x_m,
            EdgeStop::MARGIN_M,
            hi - lo,
            bench_io::reset::MIN_WALK_ROOM_M
        )));
    }
    let seed = args.seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_secs())
    });
    let full = gait::SearchBox::for_cpg(base.genome.cpg);
    let full_bounds: Vec<Bound> = gait::GaitProblem::bounds_of(&full)
        .into_iter()
        .take(12)
        .collect();
    let bounds = if inits.is_empty() {
        full_bounds
    } else {
        box_around(&full_bounds, &base.genome.to_array(), t.radius)
    };
    let strategy = strategy_for(args, bounds.clone(), seed)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(output::utc_timestamp()));
    if dir.join(CHECKPOINT_FILE).exists() && !args.force {
        return Err(bad_input(format!(
            "{} holds a bench run already: continue it with --resume {}, or choose another --out",
            dir.display(),
            dir.display()
        )));
    }
    let state = TrialsCheckpoint {
        format: CHECKPOINT_FORMAT,
        seed,
        command,
        base: base.to_json(),
        calibration: cal
            .to_toml_string()
            .map_err(|e| anyhow!("the calibration: {e}"))?,
        protocol: protocol.name().into(),
        cost: args.cost.unwrap_or_default().name().into(),
        rate_hz: t.rate,
        trial_duration_s: t.trial_duration,
        evaluations,
        reset: t.reset,
        reset_tolerance_m: t.reset_tolerance,
        bounds,
        strategy,
        told: Vec::new(),
        reevaluation_due: false,
        init_pending: inits.iter().map(|g| g.to_array().to_vec()).collect(),
        gaits: Vec::new(),
        trials: 0,
        home_x_m: None,
        step_effect: StepEffect::default(),
        forward_effect: StepEffect::default(),
        reset_due: false,
        last_x_m: None,
        walk_end_x_m: None,
        drift_after_m: Vec::new(),
        generation: 0,
    };
    let _ = device;
    Ok((state, Files { dir }, base))
}

/// The trials, until the budget is spent or something stops the run.
fn trials<D: Clocked>(device: &mut D, bench: &Rig, session: &mut Session) -> Result<()> {
    let settings = session.base.settings;
    let sim_settings = gait::Settings {
        duration: session.state.trial_duration_s,
        ..settings
    };
    let sim = gait::Simulator::new(settings).map_err(|e| bad_input(format!("the gait: {e}")))?;
    let sim_short = gait::Simulator::new(sim_settings).ok();
    let scoring = Scoring {
        energy_weight: settings.energy_weight,
        tolerance: sim.constraint_tolerance(),
        joint_max: settings.robot.joint_max(),
    };
    let config = ControllerConfig::new(
        session.state.rate_hz,
        settings.dt,
        session.state.trial_duration_s,
    )
    .map_err(|e| bad_input(e.to_string()))?;

    loop {
        // The carriage back home first (a resumed run may need it too).
        if session.state.reset_due {
            reset(device, bench, session, &config)?;
            session.state.reset_due = false;
            session.save()?;
        }
        let Some((purpose, genes)) = session.next()? else {
            return Ok(());
        };
        let x_now = healthy(device, bench)?;
        let index = session.state.trials;
        let home = match session.state.home_x_m {
            Some(home) => home,
            None => {
                // The first trial: is there room for it?
                let plan = ResetPlan::new(x_now, session.state.reset_tolerance_m, &bench.cal);
                plan.check_home()
                    .map_err(|e| anyhow!("before the first trial: {e}"))?;
                let room = plan.window.inner(plan.margin_m).1 - x_now;
                let walks = genome_of(&session.base.genome, &genes)
                    .and_then(|g| sim_short.as_ref().and_then(|s| s.score(&g).ok()))
                    .map(|c| c.distance)
                    .filter(|d| d.is_finite());
                if let Some(d) = walks
                    && d > room
                    && !session.quiet
                {
                    println!(
                        "note: the IR window leaves {room:.3} m ahead of the start at \
                         {x_now:.3} m, and the first gait walks {d:.3} m in {} s in the model: \
                         trials that walk so far stop at the window's edge (and are scored up \
                         to there); a sensor further away gives them room",
                        session.state.trial_duration_s
                    );
                }
                session.state.home_x_m = Some(x_now);
                x_now
            }
        };
        let genome = genome_of(&session.base.genome, &genes)
            .ok_or_else(|| anyhow!("a genome of {} genes", genes.len()))?;
        let sim_distance = sim_short
            .as_ref()
            .and_then(|s| s.score(&genome).ok())
            .map(|c| c.distance)
            .filter(|d| d.is_finite());
        let sim_distance_m = sim_distance.unwrap_or(f64::NAN);
        let cpg = sim
            .cpg(&genome)
            .map_err(|e| anyhow!("trial {index}: the candidate's CPGs: {e}"));
        let started = Instant::now();
        let log = session.files.trial_log(index);
        let outcome = match cpg {
            Ok(cpg) => {
                // The push after the walk that earlier trials measured (the mean).
                let drift = &session.state.drift_after_m;
                let drift = drift.iter().sum::<f64>() / drift.len().max(1) as f64;
                let ctrl = Controller::new(bench.cal, config, cpg, &settings.leg)
                    .with_edge_stop(EdgeStop::of(&bench.cal).braked().with_drift_after(drift))
                    .with_approach_in_the_air()
                    .with_brake()
                    .with_lift_before_safe();
                let mut meta = trial_meta(bench, session, index, purpose, &genome);
                meta.insert("home_x_m".into(), home.to_string());
                drive_scored(device, bench, ctrl, &log, meta, scoring)?
            }
            Err(e) => Outcome {
                fault: Some(format!("{e:#}")),
                interrupted: false,
                costs: None,
                x_start: None,
                x_end: None,
                edge: None,
                coast_to: None,
            },
        };
        if outcome.interrupted {
            session.state.reset_due = true;
            return Err(anyhow::Error::new(Interrupted(format!(
                "interrupted (Ctrl-C) during trial {index}, which does not count; the leg was \
                 made safe"
            ))));
        }
        let wall_s = started.elapsed().as_secs_f64();
        let score = Score {
            costs: outcome.costs,
            sim_distance_m: sim_distance,
        };
        let costs = outcome.costs.unwrap_or(Costs {
            j1: f64::NAN,
            j2: f64::NAN,
            energy: f64::NAN,
            violation: f64::NAN,
            distance: f64::NAN,
        });
        let cost = objective_cost(session.objective, outcome.costs).unwrap_or(f64::NAN);
        let mut row = format!("{index},{},{}", purpose.name(), session.state.generation);
        for g in &genes {
            let _ = write!(row, ",{g}");
        }
        let _ = writeln!(
            row,
            ",{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{}",
            fmt_f(cost),
            fmt_f(costs.j1),
            fmt_f(costs.j2),
            fmt_f(costs.energy),
            fmt_f(costs.violation),
            fmt_f(costs.distance),
            fmt_f(sim_distance_m),
            fmt_f(outcome.x_start.unwrap_or(f64::NAN)),
            fmt_f(outcome.x_end.unwrap_or(f64::NAN)),
            u8::from(outcome.edge.is_some()),
            fmt_f(outcome.edge.map_or(f64::NAN, |e| e.walk_s)),
            u8::from(outcome.costs.is_none()),
            csv_text(outcome.fault.as_deref().unwrap_or("")),
            wall_s,
            csv_text(&format!("trials/{index:04}.mcap")),
        );
        session.write_row(&row)?;
        session.book(purpose, &genes, score)?;
        session.state.reset_due = true;
        session.state.last_x_m = outcome.x_end.or(session.state.last_x_m);
        session.state.walk_end_x_m = outcome.coast_to;
        session.save()?;
        session.write_reports()?;
        if !session.quiet {
            // A closed stdout loses the line only: the trials go on.
            let _ = match (&outcome.fault, outcome.costs) {
                (Some(f), _) => output::say!("trial {index} ({}): failed: {f}", purpose.name()),
                (None, Some(c)) => output::say!(
                    "trial {index} ({}): {} {:.3}, distance {:.3} m (model {:.3} m), {:.1} s{}",
                    purpose.name(),
                    session.objective.name(),
                    cost,
                    c.distance,
                    sim_distance_m,
                    wall_s,
                    match outcome.edge {
                        Some(e) => format!(
                            "; stopped at the IR window's edge after {:.2} s, at {:.3} m",
                            e.walk_s, e.x_m
                        ),
                        None => String::new(),
                    }
                ),
                (None, None) => output::say!(
                    "trial {index} ({}): no score (the IR estimate was not valid)",
                    purpose.name()
                ),
            };
        }
        let _ = home;
    }
}

fn objective_cost(objective: Objective, costs: Option<Costs>) -> Option<f64> {
    costs.map(|c| match objective {
        Objective::J1 => c.j1,
        Objective::J2 => c.j2,
    })
}

fn trial_meta(
    bench: &Rig,
    session: &Session,
    index: u64,
    purpose: Purpose,
    genome: &Genome,
) -> std::collections::BTreeMap<String, String> {
    let mut meta = std::collections::BTreeMap::new();
    meta.insert("device".into(), bench.device_name.to_string());
    meta.insert("protocol".into(), bench.protocol.name().into());
    meta.insert("rate_hz".into(), bench.rate_hz.to_string());
    meta.insert(
        "duration_s".into(),
        session.state.trial_duration_s.to_string(),
    );
    meta.insert("trial".into(), index.to_string());
    meta.insert("purpose".into(), purpose.name().into());
    meta.insert(
        "gait".into(),
        GaitFile::new(*genome, session.base.settings).to_json(),
    );
    meta.insert("calibration".into(), session.state.calibration.clone());
    meta.insert(
        "simulated".into(),
        if bench.simulated { "yes" } else { "no" }.into(),
    );
    meta
}

/// Brings the carriage back within the tolerance of home.
fn reset<D: Clocked>(
    device: &mut D,
    bench: &Rig,
    session: &mut Session,
    config: &ControllerConfig,
) -> Result<()> {
    let Some(home) = session.state.home_x_m else {
        return Ok(());
    };
    let tol = session.state.reset_tolerance_m;
    let index = session.state.trials.saturating_sub(1);
    match session.state.reset {
        ResetMode::Operator => loop {
            let x = healthy(device, bench)?;
            if (x - home).abs() <= tol {
                return Ok(());
            }
            eprintln!(
                "reset: the carriage is at {x:.3} m, its start is {home:.3} m (IR): move it back \
                 within {:.0} mm and press Enter (or type `here` and Enter to start from where it is)",
                tol * 1e3
            );
            let mut line = String::new();
            std::io::stdin()
                .lock()
                .read_line(&mut line)
                .context("reading the operator's answer")?;
            if bench.interrupts.load(Ordering::Relaxed) > 0 || line.is_empty() {
                return Err(anyhow::Error::new(Interrupted(
                    "interrupted at the reset".into(),
                )));
            }
            if line.trim() == "here" {
                session.state.home_x_m = Some(x);
                return Ok(());
            }
        },
        ResetMode::Auto => {
            let plan = ResetPlan::new(home, tol, &bench.cal);
            let mut last_seen = session.state.last_x_m;
            // The last session's move, to book once its result is seen.
            let mut pending: Option<(f64, StepsMove)> = None;
            for attempt in 1..=RESET_ATTEMPTS {
                // The carriage at rest, read by the IR; out of its sight (a coast past the
                // window's edge) it is stepped blind towards home from where it was seen.
                let x = match healthy(device, bench) {
                    Ok(x) => Some(x),
                    Err(e) if format!("{e:#}").contains("the IR sensor") => {
                        eprintln!("reset: {e:#}; stepping blind towards the start");
                        None
                    }
                    Err(e) => return Err(e),
                };
                if let Some(x) = x {
                    // Where the last walk's carriage came to rest, beyond its coast.
                    if let Some(coast_to) = session.state.walk_end_x_m.take() {
                        let drift = &mut session.state.drift_after_m;
                        drift.push(x - coast_to);
                        if drift.len() > StepEffect::KEEP {
                            drift.remove(0);
                        }
                    }
                    if let Some((x0, done)) = pending.take() {
                        let effect = if done.forwards {
                            &mut session.state.forward_effect
                        } else {
                            &mut session.state.step_effect
                        };
                        effect.observe(done.units(), x - x0);
                    }
                    last_seen = Some(x);
                    session.state.last_x_m = Some(x);
                }
                pending = None;
                let step = match plan.next(
                    x,
                    last_seen,
                    &session.state.step_effect,
                    &session.state.forward_effect,
                ) {
                    Ok(ResetMove::Home) => return Ok(()),
                    Ok(ResetMove::Steps(step)) => step,
                    Err(e) => return Err(anyhow!("the automatic reset: {e}")),
                };
                let refs = scripted_steps(&session.base.settings.leg, step, bench.rate_hz);
                let cycles = refs.len();
                reset_session(
                    device, bench, session, config, refs, x, step, index, attempt,
                )?;
                if let Some(x) = x {
                    pending = Some((x, step));
                }
                if !session.quiet {
                    let what = if step.forwards { "forward" } else { "backward" };
                    let from = match x {
                        Some(x) => format!("from {x:.3} m"),
                        None => "beyond the IR's range".into(),
                    };
                    // A closed stdout loses the line only: the reset goes on.
                    let _ = output::say!(
                        "reset {attempt}: {:.2} {what} step(s), {cycles} cycles, {from} (start \
                         {home:.3} m)",
                        step.units()
                    );
                }
            }
            let x = healthy(device, bench)?;
            if (x - home).abs() <= tol {
                return Ok(());
            }
            Err(anyhow!(
                "the automatic reset could not bring the carriage back in {RESET_ATTEMPTS} \
                 attempts: it is at {x:.3} m, its start {home:.3} m, the tolerance {:.0} mm; push \
                 it back by hand and --resume (or rerun with --reset operator)",
                tol * 1e3,
            ))
        }
    }
}

/// One reset session: `refs` played through the controller (ramp in, the references, ramp
/// out), logged as the trial's reset `attempt`; its walk stops early where the carriage,
/// starting at `x` (`None`: out of the IR's sight, a blind step, where the IR's range is no
/// fault), is about to leave the IR's window.
#[allow(clippy::too_many_arguments)]
fn reset_session<D: Clocked>(
    device: &mut D,
    bench: &Rig,
    session: &Session,
    config: &ControllerConfig,
    refs: Vec<bench_io::JointAngles>,
    x: Option<f64>,
    step: StepsMove,
    index: u64,
    attempt: u32,
) -> Result<()> {
    let reset_config = ControllerConfig {
        walk_cycles: refs.len() as u64,
        ..*config
    };
    let replay = Replay::new(refs, config.steps_per_cycle);
    let mut ctrl = Controller::new(bench.cal, reset_config, replay, &session.base.settings.leg)
        .with_edge_stop(
            EdgeStop::of(&bench.cal)
                .braked()
                .starting_at(x, step.forwards),
        )
        .with_approach_in_the_air()
        .with_brake()
        .with_lift_before_safe();
    if x.is_none() {
        ctrl = ctrl.without_ir_range_fault();
    }
    let mut meta = std::collections::BTreeMap::new();
    meta.insert("device".into(), bench.device_name.to_string());
    meta.insert("protocol".into(), bench.protocol.name().into());
    meta.insert("rate_hz".into(), bench.rate_hz.to_string());
    meta.insert("reset_after_trial".into(), index.to_string());
    meta.insert("calibration".into(), session.state.calibration.clone());
    let out = drive_scored(
        device,
        bench,
        ctrl,
        &session.files.reset_log(index, attempt),
        meta,
        Scoring::RESET,
    )?;
    if out.interrupted {
        return Err(anyhow::Error::new(Interrupted(
            "interrupted (Ctrl-C) during the reset; the leg was made safe".into(),
        )));
    }
    Ok(())
}

fn summary(session: &Session) {
    if session.quiet {
        return;
    }
    let mut ranked: Vec<(usize, f64, f64, usize)> = session
        .state
        .gaits
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let (m, s) = mean_sd(&trial_costs(g, session.objective));
            (i, m, s, g.scores.len())
        })
        .filter(|r| r.1.is_finite())
        .collect();
    ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
    let _ = output::say!(
        "{} trials in {:.1} s; the best gaits by mean {} (± sd over their trials):",
        session.state.trials,
        session.started.elapsed().as_secs_f64(),
        session.objective.name()
    );
    for (i, m, s, n) in ranked.iter().take(5) {
        let g = &session.state.gaits[*i];
        let (dm, ds) = g.distance_mean_sd();
        let _ = output::say!(
            "  gait {i}: {m:.3} ± {s:.3} over {n} trial(s), distance {dm:.3} ± {ds:.3} m (model {:.3} m)",
            g.scores
                .first()
                .and_then(|s| s.sim_distance_m)
                .unwrap_or(f64::NAN)
        );
    }
}
