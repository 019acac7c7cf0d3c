//! Trials on the bench as a library: [`BenchTrials`], a session any optimiser drives one
//! gait at a time (`evolve --device`'s GA, pycma or pyribs from Python, a notebook).
//!
//! One trial ([`BenchTrials::run`]), in order (`docs/bench-evolution.md`):
//!
//! 1. **The reset** of the last trial, when due: scripted backward (or, after an overshoot,
//!    forward) steps through the same controller, planned closed loop on the IR reading
//!    (`carriage.rs`, `bench_io::reset`), or the operator's.
//! 2. **Health check** (`health.rs`): fresh readings, the IR in range, an FSR valid, the
//!    servos' angles finite where reported, the carriage at rest.
//! 3. **The trial**: from the safe pose the controller ramps in, walks the trial's
//!    duration and ramps back; a fault makes the leg safe and fails the trial. The walk
//!    stops early, and is scored, where the body is about to leave the IR's window. Its log
//!    is `trials/NNNN.mcap`.
//! 4. **The score** (`score.rs`), as the model scores a rollout, on one scale with it.
//! 5. **The record** (`record.rs`): one `trials.csv` row (fsynced), the checkpoint
//!    `trials-checkpoint.json` (atomic), `gaits.csv` and `best.json`.
//!
//! A session reopened from its folder ([`TrialsFile::read`], [`BenchTrials::open`]) goes
//! on after its last trial; [`BenchTrials::replaying`] makes it first hand back its recorded
//! trials to an optimiser that asks for the same gaits again (a script rerun with the same
//! seed), so no trial runs twice. The driver's own state (an optimiser's) rides in the
//! checkpoint ([`BenchTrials::set_driver`]).

mod carriage;
mod error;
mod health;
mod mock_trial;
mod record;
mod score;
pub mod search;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicU32;
use std::time::Instant;

use bench_io::controller::{Controller, ControllerConfig};
use bench_io::reset::ResetPlan;
use bench_io::{Bench, Calibration, EdgeStop, Protocol};
use gait::file::{GaitFile, Provenance};
use gait::{Genome, Objective};
use serde::{Deserialize, Serialize};

pub use carriage::{Carriage, Operator, OperatorReply, ResetMode};
pub use error::{HealthError, TrialError};
pub use health::{HEALTH_ATTEMPTS, HEALTH_READINGS, health_check};
pub use mock_trial::MockTrial;
pub use record::{
    Gait, GaitSummary, Gaits, Purpose, TrialRecord, mean_sd, objective_cost, trials_header,
};
pub use score::{MEASURED_ANGLE_TOLERANCE_RAD, Outcome, Scoring, drive_scored, walk_costs};

use crate::{Device, Pacer, Serial, SimulatedTime, WallClock};

/// The checkpoint's file name in the session's folder.
pub const CHECKPOINT_FILE: &str = "trials-checkpoint.json";
/// The checkpoint's layout version.
pub const CHECKPOINT_FORMAT: u32 = 2;
/// The largest checkpoint read (bytes).
const MAX_CHECKPOINT_BYTES: u64 = 1 << 30;
/// The fewest control cycles a trial walks.
pub const MIN_TRIAL_CYCLES: u32 = 10;
/// The longest trial (s).
pub const MAX_TRIAL_S: f64 = 600.0;

// ---- Time on each back-end -------------------------------------------------------------------

/// A device and its time: simulated time moves the mock bench, the wall clock waits.
pub trait Clocked: Bench + Sized {
    /// The pacing of its loop.
    type Time: Pacer<Self>;
    /// Time 0 now.
    fn time() -> Self::Time;
}

impl Clocked for bench_io::mock::MockBench {
    type Time = SimulatedTime;
    fn time() -> SimulatedTime {
        SimulatedTime::default()
    }
}

impl<C: bench_io::Clock> Clocked for bench_io::host::HostBench<Serial, C> {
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

// ---- What the session tells its user --------------------------------------------------------

/// Something a session says as it goes (the CLI prints it; Python logs it).
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// A health check failed and is tried again.
    HealthRetry {
        /// Which attempt failed (1, 2, …).
        attempt: u32,
        /// What it showed.
        why: HealthError,
    },
    /// The controller released the joints (the next power-up makes the leg safe).
    JointsReleased,
    /// The reset cannot see the carriage and steps blind towards the start.
    ResetBlind {
        /// What the IR showed.
        why: HealthError,
    },
    /// A reset move was played.
    ResetStep {
        /// The reset's attempt (1, 2, …).
        attempt: u32,
        /// Steps played (fractional: a shortened last step).
        units: f64,
        /// Forward, after an overshoot.
        forwards: bool,
        /// Control cycles it took.
        cycles: usize,
        /// Where the carriage was (m, IR; `None`: out of the IR's sight).
        from_m: Option<f64>,
        /// The start (m, IR).
        home_m: f64,
    },
    /// A trial's or a reset's log was closed (what it holds).
    LogClosed {
        /// [`crate::ClosedLog`]'s text.
        text: String,
    },
    /// The first gait walks further in the model than the IR window leaves room for.
    LittleRoom {
        /// Room ahead of the start (m).
        room_m: f64,
        /// The start (m, IR).
        start_m: f64,
        /// How far the gait walks in the model (m).
        walks_m: f64,
        /// The trial's duration (s).
        duration_s: f64,
    },
}

impl Note {
    /// Whether it is a warning (stderr) rather than progress (stdout).
    pub fn is_warning(&self) -> bool {
        matches!(
            self,
            Self::HealthRetry { .. } | Self::JointsReleased | Self::ResetBlind { .. }
        )
    }
}

impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::HealthRetry { attempt, why } => write!(f, "health check {attempt}: {why}"),
            Self::LogClosed { text } => write!(f, "{text}"),
            Self::JointsReleased => write!(f, "note: the joints were released"),
            Self::ResetBlind { why } => {
                write!(f, "reset: {why}; stepping blind towards the start")
            }
            Self::ResetStep {
                attempt,
                units,
                forwards,
                cycles,
                from_m,
                home_m,
            } => {
                let what = if *forwards { "forward" } else { "backward" };
                let from = match from_m {
                    Some(x) => format!("from {x:.3} m"),
                    None => "beyond the IR's range".into(),
                };
                write!(
                    f,
                    "reset {attempt}: {units:.2} {what} step(s), {cycles} cycles, {from} (start \
                     {home_m:.3} m)"
                )
            }
            Self::LittleRoom {
                room_m,
                start_m,
                walks_m,
                duration_s,
            } => write!(
                f,
                "note: the IR window leaves {room_m:.3} m ahead of the start at {start_m:.3} m, \
                 and the first gait walks {walks_m:.3} m in {duration_s} s in the model: trials \
                 that walk so far stop at the window's edge (and are scored up to there); a \
                 sensor further away gives them room"
            ),
        }
    }
}

// ---- The session's set-up ------------------------------------------------------------------

/// What every trial of a session shares on the bench.
pub struct Rig {
    /// The device's name (a port, or `mock`).
    pub device_name: String,
    /// The calibration every trial runs with.
    pub calibration: Calibration,
    /// The wire protocol.
    pub protocol: Protocol,
    /// The control rate (Hz).
    pub rate_hz: f64,
    /// Ctrl-C presses: above 0 the trial in progress makes the leg safe and stops.
    pub interrupts: Arc<AtomicU32>,
    /// Whether the device is the in-process mock (simulated time).
    pub simulated: bool,
}

/// What a new session is: the base gait, the bench and the trial protocol.
#[derive(Debug, Clone)]
pub struct TrialsSetup {
    /// The gait whose settings, kind of CPG and feedback every trialled gait shares.
    pub base: GaitFile,
    /// The calibration every trial runs with.
    pub calibration: Calibration,
    /// The wire protocol.
    pub protocol: Protocol,
    /// The cost the session ranks gaits by.
    pub objective: Objective,
    /// The control rate (Hz).
    pub rate_hz: f64,
    /// Each trial's walk (s).
    pub trial_duration_s: f64,
    /// How the carriage is brought back between trials.
    pub reset: ResetMode,
    /// How close to its start a reset must bring the carriage (m, IR).
    pub reset_tolerance_m: f64,
    /// The driver's seed (provenance; the mock's noise).
    pub seed: u64,
    /// The command line or script that made the session (provenance).
    pub command: Vec<String>,
    /// The optimiser's name (provenance).
    pub strategy: Option<String>,
}

impl TrialsSetup {
    /// The trials' controller configuration.
    ///
    /// # Errors
    /// [`TrialError::Invalid`] naming the value that is out of range.
    pub fn controller_config(&self) -> Result<ControllerConfig, TrialError> {
        let shortest = f64::from(MIN_TRIAL_CYCLES) / self.rate_hz;
        if !(self.trial_duration_s.is_finite()
            && self.trial_duration_s >= shortest
            && self.trial_duration_s <= MAX_TRIAL_S)
        {
            return Err(TrialError::Invalid(format!(
                "trial_duration_s {} must be from {shortest} s ({MIN_TRIAL_CYCLES} control \
                 cycles at {} Hz) to {MAX_TRIAL_S} s",
                self.trial_duration_s, self.rate_hz
            )));
        }
        if !(self.reset_tolerance_m.is_finite()
            && self.reset_tolerance_m > 0.0
            && self.reset_tolerance_m < 1.0)
        {
            return Err(TrialError::Invalid(format!(
                "reset_tolerance_m {} must be a distance in metres in (0, 1)",
                self.reset_tolerance_m
            )));
        }
        if !self.base.settings.robot.is_one_leg() {
            return Err(TrialError::Invalid(
                "trials on the bench are of one-leg gaits so far: the base gait's robot has two \
                 legs"
                    .into(),
            ));
        }
        let window = bench_io::IrWindow::of(&self.calibration);
        let (lo, hi) = window.inner(EdgeStop::MARGIN_M);
        if hi - lo < bench_io::reset::MIN_WALK_ROOM_M {
            return Err(TrialError::Invalid(format!(
                "the calibration's IR window is {:.3}…{:.3} m (rail.ir_sensor_x_m and the \
                 proximity curve's min_cm, max_cm): less {} m at each end it leaves {:.3} m, \
                 too little for a trial (at least {} m)",
                window.min_x_m,
                window.max_x_m,
                EdgeStop::MARGIN_M,
                hi - lo,
                bench_io::reset::MIN_WALK_ROOM_M
            )));
        }
        ControllerConfig::new(self.rate_hz, self.base.settings.dt, self.trial_duration_s).map_err(
            |e| {
                TrialError::Invalid(format!(
                    "rate_hz {} with the gait's dt {} s and trial_duration_s {}: {e}",
                    self.rate_hz, self.base.settings.dt, self.trial_duration_s
                ))
            },
        )
    }
}

/// A session's folder as its checkpoint holds it: the set-up, the carriage, every trial, and
/// the driver's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialsFile {
    format: u32,
    seed: u64,
    command: Vec<String>,
    /// The base gait (JSON).
    base: String,
    /// The calibration (TOML).
    calibration: String,
    protocol: String,
    cost: String,
    rate_hz: f64,
    trial_duration_s: f64,
    reset: ResetMode,
    reset_tolerance_m: f64,
    strategy: Option<String>,
    /// The carriage between trials.
    pub carriage: Carriage,
    /// Every trial, in order.
    pub trials: Vec<TrialRecord>,
    /// The driver's state (an optimiser's), as the driver wrote it.
    pub driver: Option<serde_json::Value>,
}

impl TrialsFile {
    /// A new session's.
    ///
    /// # Errors
    /// The calibration cannot be written as TOML.
    pub fn new(setup: &TrialsSetup) -> Result<Self, TrialError> {
        Ok(Self {
            format: CHECKPOINT_FORMAT,
            seed: setup.seed,
            command: setup.command.clone(),
            base: setup.base.to_json(),
            calibration: setup
                .calibration
                .to_toml_string()
                .map_err(|e| TrialError::Invalid(format!("the calibration: {e}")))?,
            protocol: setup.protocol.name().into(),
            cost: setup.objective.name().into(),
            rate_hz: setup.rate_hz,
            trial_duration_s: setup.trial_duration_s,
            reset: setup.reset,
            reset_tolerance_m: setup.reset_tolerance_m,
            strategy: setup.strategy.clone(),
            carriage: Carriage::default(),
            trials: Vec::new(),
            driver: None,
        })
    }

    /// The checkpoint in `dir`.
    ///
    /// # Errors
    /// It cannot be read, is not a checkpoint of this format, or its trials are not in order.
    pub fn read(dir: &Path) -> Result<Self, TrialError> {
        let path = dir.join(CHECKPOINT_FILE);
        let corrupt = |message: String| TrialError::Corrupt {
            path: path.clone(),
            message,
        };
        let text = crate::files::read_capped(&path, MAX_CHECKPOINT_BYTES).map_err(|source| {
            TrialError::File {
                path: path.clone(),
                source,
            }
        })?;
        let file: Self = serde_json::from_str(&text).map_err(|e| {
            // An older layout says so rather than naming a field.
            match serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .and_then(|v| v.get("format")?.as_u64())
            {
                Some(f) if f != u64::from(CHECKPOINT_FORMAT) => corrupt(format!(
                    "format {f} is not supported (this build reads {CHECKPOINT_FORMAT})"
                )),
                _ => corrupt(e.to_string()),
            }
        })?;
        if file.format != CHECKPOINT_FORMAT {
            return Err(corrupt(format!(
                "format {} is not supported (this build reads {CHECKPOINT_FORMAT})",
                file.format
            )));
        }
        if let Some((i, t)) = file
            .trials
            .iter()
            .enumerate()
            .find(|(i, t)| t.index != *i as u64 || t.genes.len() != 12)
        {
            return Err(corrupt(format!(
                "trial {i} is numbered {} with {} genes (each trial in order, of 12 genes)",
                t.index,
                t.genes.len()
            )));
        }
        Ok(file)
    }

    /// The set-up it holds, checked.
    ///
    /// # Errors
    /// A part of it that does not parse or is out of range.
    pub fn setup(&self) -> Result<TrialsSetup, TrialError> {
        let bad = |what: &str, e: String| TrialError::Invalid(format!("checkpoint: {what}: {e}"));
        let protocol = Protocol::from_name(&self.protocol).ok_or_else(|| {
            bad(
                "protocol",
                format!("{:?} is none of firmata, dynamixel", self.protocol),
            )
        })?;
        let setup = TrialsSetup {
            base: GaitFile::from_json(&self.base).map_err(|e| bad("base gait", e.to_string()))?,
            calibration: Calibration::from_toml_str_for(&self.calibration, protocol)
                .map_err(|e| bad("calibration", e.to_string()))?,
            protocol,
            objective: Objective::from_name(&self.cost)
                .ok_or_else(|| bad("cost", format!("{:?} is none of j1, j2", self.cost)))?,
            rate_hz: self.rate_hz,
            trial_duration_s: self.trial_duration_s,
            reset: self.reset,
            reset_tolerance_m: self.reset_tolerance_m,
            seed: self.seed,
            command: self.command.clone(),
            strategy: self.strategy.clone(),
        };
        setup.controller_config()?;
        Ok(setup)
    }
}

// ---- The session -----------------------------------------------------------------------------

/// A trial session on an opened bench: see the module's docs.
pub struct BenchTrials {
    device: Device,
    core: Core,
}

/// Everything of a session but its device.
struct Core {
    dir: PathBuf,
    setup: TrialsSetup,
    file: TrialsFile,
    gaits: Gaits,
    csv: std::fs::File,
    rig: Rig,
    config: ControllerConfig,
    sim: gait::Simulator,
    sim_trial: Option<gait::Simulator>,
    scoring: Scoring,
    /// The next recorded trial to hand back (replay); at the records' end, trials run.
    cursor: usize,
    note: Box<dyn FnMut(Note) + Send>,
    operator: Option<Box<Operator>>,
}

impl BenchTrials {
    /// A session in `dir` on `device`, from `file` (new, [`TrialsFile::new`], or read,
    /// [`TrialsFile::read`]): it goes on after the file's last trial. `trials.csv` keeps the
    /// rows of the recorded trials (a row written after the last checkpoint is dropped: its
    /// trial runs again); the checkpoint is written before this returns.
    ///
    /// # Errors
    /// The file's set-up is not valid, `trials.csv` is not this session's, a file cannot be
    /// written.
    pub fn open(
        dir: &Path,
        file: TrialsFile,
        device: Device,
        device_name: &str,
        interrupts: Arc<AtomicU32>,
    ) -> Result<Self, TrialError> {
        let setup = file.setup()?;
        let config = setup.controller_config()?;
        let settings = setup.base.settings;
        let sim = gait::Simulator::new(settings)
            .map_err(|e| TrialError::Invalid(format!("the base gait: {e}")))?;
        let sim_trial = gait::Simulator::new(gait::Settings {
            duration: setup.trial_duration_s,
            ..settings
        })
        .ok();
        let scoring = Scoring::of(&settings, &sim);
        let trials_dir = dir.join("trials");
        std::fs::create_dir_all(&trials_dir).map_err(|source| TrialError::File {
            path: trials_dir,
            source,
        })?;
        let csv = open_trials_csv(&dir.join("trials.csv"), file.trials.len() as u64)?;
        let rig = Rig {
            device_name: device_name.into(),
            calibration: setup.calibration,
            protocol: setup.protocol,
            rate_hz: setup.rate_hz,
            interrupts,
            simulated: matches!(device, Device::Mock(_)),
        };
        let core = Core {
            dir: dir.to_path_buf(),
            gaits: Gaits::of(&file.trials),
            cursor: file.trials.len(),
            setup,
            file,
            csv,
            rig,
            config,
            sim,
            sim_trial,
            scoring,
            note: Box::new(|_| {}),
            operator: None,
        };
        core.save()?;
        Ok(Self { device, core })
    }

    /// Hands back the recorded trials first: [`BenchTrials::run`] of the gait a recorded
    /// trial ran returns that trial, in their order, until the records are used up.
    #[must_use]
    pub fn replaying(mut self) -> Self {
        self.core.cursor = 0;
        self
    }

    /// Where the session's notes go (by default nowhere).
    pub fn on_note(&mut self, note: impl FnMut(Note) + Send + 'static) {
        self.core.note = Box::new(note);
    }

    /// Who brings the carriage back in [`ResetMode::Operator`].
    pub fn with_operator(&mut self, operator: Box<Operator>) {
        self.core.operator = Some(operator);
    }

    /// Runs a trial of `genes` (the base gait's 12 CPG genes) and books it; when replaying,
    /// hands back the recorded trial instead. A failed trial (a fault, a gait the CPGs
    /// refuse) is a record with no costs, not an error.
    ///
    /// # Errors
    /// Ctrl-C (the trial does not count and runs again on resume), a failed health check,
    /// a reset that cannot bring the carriage back, genes that are not 12 finite numbers, a
    /// file that cannot be written, [`TrialError::Diverged`] when replaying other genes.
    pub fn run(
        &mut self,
        genes: &[f64],
        purpose: Purpose,
        generation: u64,
    ) -> Result<&TrialRecord, TrialError> {
        if genes.len() != 12 || !genes.iter().all(|g| g.is_finite()) {
            return Err(TrialError::Invalid(format!(
                "a gait is 12 finite CPG genes ({}), got {} values",
                gait::GENE_NAMES.join(", "),
                genes.len()
            )));
        }
        let c = &mut self.core;
        if c.cursor < c.file.trials.len() {
            let index = c.cursor;
            if c.file.trials[index].genes != genes {
                return Err(TrialError::Diverged {
                    index: index as u64,
                });
            }
            c.cursor += 1;
            return Ok(&c.file.trials[index]);
        }
        match &mut self.device {
            Device::Mock(b) => c.trial(&mut **b, genes, purpose, generation)?,
            Device::Host(b) => c.trial(&mut **b, genes, purpose, generation)?,
        }
        c.cursor = c.file.trials.len();
        Ok(c.file.trials.last().expect("a trial was just booked"))
    }

    /// Brings the carriage back now if a reset is due (the next [`BenchTrials::run`] would).
    ///
    /// # Errors
    /// As the reset of [`BenchTrials::run`].
    pub fn reset(&mut self) -> Result<(), TrialError> {
        let c = &mut self.core;
        match &mut self.device {
            Device::Mock(b) => c.reset_if_due(&mut **b),
            Device::Host(b) => c.reset_if_due(&mut **b),
        }
    }

    /// Every trial so far, in order.
    pub fn trials(&self) -> &[TrialRecord] {
        &self.core.file.trials
    }

    /// The gaits trialled (every trial of the same genes one gait).
    pub fn gaits(&self) -> &Gaits {
        &self.core.gaits
    }

    /// The incumbent gait's index in [`BenchTrials::gaits`] ([`Gaits::incumbent`]).
    pub fn incumbent(&self) -> Option<usize> {
        let c = &self.core;
        c.gaits.incumbent(&c.file.trials, c.setup.objective)
    }

    /// The session's set-up.
    pub fn setup(&self) -> &TrialsSetup {
        &self.core.setup
    }

    /// The session's folder.
    pub fn dir(&self) -> &Path {
        &self.core.dir
    }

    /// The driver's state as the checkpoint holds it.
    pub fn driver(&self) -> Option<&serde_json::Value> {
        self.core.file.driver.as_ref()
    }

    /// Keeps the driver's state in the checkpoint, and writes it.
    ///
    /// # Errors
    /// The checkpoint cannot be written.
    pub fn set_driver(&mut self, state: serde_json::Value) -> Result<(), TrialError> {
        self.core.file.driver = Some(state);
        self.core.save()
    }

    /// The model's distance of `genes` over a trial's duration (m), where it simulates.
    pub fn predicted_distance(&self, genes: &[f64]) -> Option<f64> {
        self.core.predicted_distance(genes)
    }

    /// The incumbent as a gait file (`best.json`): its genes on the base gait, its mean bench
    /// costs, the session's provenance.
    pub fn best(&self) -> Option<GaitFile> {
        self.core.best()
    }

    /// The interrupt counter a Ctrl-C handler increments.
    pub fn interrupts(&self) -> &Arc<AtomicU32> {
        &self.core.rig.interrupts
    }

    /// Writes the checkpoint, `gaits.csv` and `best.json` now.
    ///
    /// # Errors
    /// A file cannot be written.
    pub fn save(&self) -> Result<(), TrialError> {
        self.core.save()?;
        self.core.write_reports()
    }
}

/// Runs `gait` on the device as a trial runs it (from the safe pose, the ramp in, a walk of
/// `duration_s` that stops at the IR window's edge, the ramp back), logged to `log` with
/// `meta` as its start metadata, and scores the walk: one gait on the bench without a
/// session (`cpgwalk.bench.run`).
///
/// # Errors
/// A duration or gait the controller refuses, a log that cannot be written.
pub fn run_gait(
    device: &mut Device,
    rig: &Rig,
    gait: &GaitFile,
    duration_s: f64,
    log: &Path,
    meta: BTreeMap<String, String>,
) -> Result<Outcome, TrialError> {
    let settings = gait.settings;
    if !settings.robot.is_one_leg() {
        return Err(TrialError::Invalid(
            "the gait has two legs: run it with `cpgwalk run --robot FILE`".into(),
        ));
    }
    let config = ControllerConfig::new(rig.rate_hz, settings.dt, duration_s).map_err(|e| {
        TrialError::Invalid(format!(
            "duration {duration_s} s at {} Hz with the gait's dt {} s: {e}",
            rig.rate_hz, settings.dt
        ))
    })?;
    let sim = gait::Simulator::new(settings)
        .map_err(|e| TrialError::Invalid(format!("the gait: {e}")))?;
    let cpg = sim
        .cpg(&gait.genome)
        .map_err(|e| TrialError::Invalid(format!("the gait's CPGs: {e}")))?;
    let scoring = Scoring::of(&settings, &sim);
    let ctrl = trial_controller(rig.calibration, config, cpg, &settings.leg, 0.0);
    let mut ignore = |_: Note| {};
    match device {
        Device::Mock(b) => {
            score::drive_scored(&mut **b, rig, ctrl, Some(log), meta, scoring, &mut ignore)
        }
        Device::Host(b) => {
            score::drive_scored(&mut **b, rig, ctrl, Some(log), meta, scoring, &mut ignore)
        }
    }
}

/// A trial's controller: from the safe pose the approach with the foot in the air, the walk
/// stopped (braked) where the body is about to leave the IR window (allowing `drift_after_m`
/// of push after it), the brake, the lift before the safe pose.
pub fn trial_controller<P: bench_io::controller::Pattern>(
    calibration: Calibration,
    config: ControllerConfig,
    pattern: P,
    leg: &gait::LegGeometry,
    drift_after_m: f64,
) -> Controller<P> {
    Controller::new(calibration, config, pattern, leg)
        .with_edge_stop(
            EdgeStop::of(&calibration)
                .braked()
                .with_drift_after(drift_after_m),
        )
        .with_approach_in_the_air()
        .with_brake()
        .with_lift_before_safe()
}

/// The gait of `genes` on `base`'s kind of CPG and feedback.
pub fn genome_of(base: &Genome, genes: &[f64]) -> Option<Genome> {
    let g: [f64; 12] = genes.try_into().ok()?;
    Some(Genome {
        feedback: base.feedback,
        ..Genome::of_kind(base.cpg, g)
    })
}

impl Core {
    fn file_error(path: &Path) -> impl FnOnce(std::io::Error) -> TrialError + '_ {
        move |source| TrialError::File {
            path: path.to_path_buf(),
            source,
        }
    }

    fn save(&self) -> Result<(), TrialError> {
        let path = self.dir.join(CHECKPOINT_FILE);
        let json = serde_json::to_string(&self.file)
            .map_err(|e| TrialError::Invalid(format!("serialising the checkpoint: {e}")))?;
        crate::files::write_bytes_atomic(&path, json.as_bytes()).map_err(Self::file_error(&path))
    }

    fn predicted_distance(&self, genes: &[f64]) -> Option<f64> {
        let genome = genome_of(&self.setup.base.genome, genes)?;
        self.sim_trial
            .as_ref()?
            .score(&genome)
            .ok()
            .map(|c| c.distance)
            .filter(|d| d.is_finite())
    }

    fn best(&self) -> Option<GaitFile> {
        let objective = self.setup.objective;
        let best = self.gaits.incumbent(&self.file.trials, objective)?;
        let genome = genome_of(&self.setup.base.genome, &self.gaits.all()[best].genes)?;
        let summary = self.gaits.summary(best, &self.file.trials, objective);
        Some(GaitFile {
            genome,
            settings: self.setup.base.settings,
            costs: summary.mean_costs,
            provenance: Some(Provenance {
                cpgwalk_version: Some(env!("CARGO_PKG_VERSION").into()),
                seed: Some(self.setup.seed),
                generations: self.file.trials.last().map(|t| t.generation),
                evaluations: Some(self.file.trials.len() as u64),
                cost: Some(objective.name().into()),
                constraints: Some(true),
                strategy: self.setup.strategy.clone(),
                command: Some(self.setup.command.clone()),
                created_unix: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .ok()
                    .map(|d| d.as_secs()),
            }),
        })
    }

    fn write_reports(&self) -> Result<(), TrialError> {
        let gaits = record::gaits_csv(&self.gaits, &self.file.trials, self.setup.objective);
        let path = self.dir.join("gaits.csv");
        crate::files::write_bytes_atomic(&path, gaits.as_bytes())
            .map_err(Self::file_error(&path))?;
        if let Some(best) = self.best() {
            let path = self.dir.join("best.json");
            crate::files::write_bytes_atomic(&path, best.to_json().as_bytes())
                .map_err(Self::file_error(&path))?;
        }
        Ok(())
    }

    /// The logs' metadata every trial and reset shares.
    fn meta(&self) -> BTreeMap<String, String> {
        let mut meta = BTreeMap::new();
        meta.insert("device".into(), self.rig.device_name.clone());
        meta.insert("protocol".into(), self.rig.protocol.name().into());
        meta.insert("rate_hz".into(), self.rig.rate_hz.to_string());
        meta.insert("calibration".into(), self.file.calibration.clone());
        meta
    }

    fn reset_if_due<D: Clocked>(&mut self, device: &mut D) -> Result<(), TrialError> {
        if !self.file.carriage.reset_due {
            return Ok(());
        }
        let meta = self.meta();
        let dir = self.dir.clone();
        let log_path = move |index: u64, attempt: u32| {
            crate::files::unused_name(
                &dir.join("trials")
                    .join(format!("{index:04}-reset{attempt}.mcap")),
            )
        };
        let cx = carriage::ResetContext {
            config: &self.config,
            leg: &self.setup.base.settings.leg,
            tolerance_m: self.setup.reset_tolerance_m,
            mode: self.setup.reset,
            log_path: &log_path,
            meta: &meta,
            after_trial: (self.file.trials.len() as u64).saturating_sub(1),
        };
        carriage::reset(
            device,
            &self.rig,
            &mut self.file.carriage,
            &cx,
            self.operator.as_deref_mut(),
            &mut *self.note,
        )?;
        self.file.carriage.reset_due = false;
        self.save()
    }

    fn trial<D: Clocked>(
        &mut self,
        device: &mut D,
        genes: &[f64],
        purpose: Purpose,
        generation: u64,
    ) -> Result<(), TrialError> {
        self.reset_if_due(device)?;
        let x_now = health::healthy(device, &self.rig, &mut *self.note)?;
        let index = self.file.trials.len() as u64;
        let sim_distance_m = self.predicted_distance(genes);
        let home = match self.file.carriage.home_x_m {
            Some(home) => home,
            None => {
                // The first trial: is there room for it?
                let plan =
                    ResetPlan::new(x_now, self.setup.reset_tolerance_m, &self.rig.calibration);
                plan.check_home().map_err(TrialError::Start)?;
                let room_m = plan.window.inner(plan.margin_m).1 - x_now;
                if let Some(walks_m) = sim_distance_m
                    && walks_m > room_m
                {
                    (self.note)(Note::LittleRoom {
                        room_m,
                        start_m: x_now,
                        walks_m,
                        duration_s: self.setup.trial_duration_s,
                    });
                }
                self.file.carriage.home_x_m = Some(x_now);
                x_now
            }
        };
        let genome = genome_of(&self.setup.base.genome, genes)
            .ok_or_else(|| TrialError::Invalid(format!("a genome of {} genes", genes.len())))?;
        let started = Instant::now();
        let outcome = match self.sim.cpg(&genome) {
            Ok(cpg) => {
                let ctrl = trial_controller(
                    self.rig.calibration,
                    self.config,
                    cpg,
                    &self.setup.base.settings.leg,
                    self.file.carriage.drift_after(),
                );
                let mut meta = self.meta();
                meta.insert("duration_s".into(), self.setup.trial_duration_s.to_string());
                meta.insert("trial".into(), index.to_string());
                meta.insert("purpose".into(), purpose.name().into());
                meta.insert(
                    "gait".into(),
                    GaitFile::new(genome, self.setup.base.settings).to_json(),
                );
                meta.insert(
                    "simulated".into(),
                    if self.rig.simulated { "yes" } else { "no" }.into(),
                );
                meta.insert("home_x_m".into(), home.to_string());
                let log = self.dir.join(record::trial_log_name(index));
                score::drive_scored(
                    device,
                    &self.rig,
                    ctrl,
                    Some(&log),
                    meta,
                    self.scoring,
                    &mut *self.note,
                )?
            }
            Err(e) => Outcome::not_started(format!("trial {index}: the candidate's CPGs: {e}")),
        };
        if outcome.interrupted {
            self.file.carriage.reset_due = true;
            self.save()?;
            return Err(TrialError::Interrupted(format!(
                "during trial {index}, which does not count; the leg was made safe"
            )));
        }
        let record = TrialRecord {
            index,
            purpose,
            generation,
            genes: genes.to_vec(),
            costs: outcome.costs,
            sim_distance_m,
            x_start_m: outcome.x_start,
            x_end_m: outcome.x_end,
            edge_stop_s: outcome.edge.map(|e| e.walk_s),
            fault: outcome.fault,
            wall_s: started.elapsed().as_secs_f64(),
        };
        let row = record::trials_row(&record, self.setup.objective);
        let csv_path = self.dir.join("trials.csv");
        self.csv
            .write_all(row.as_bytes())
            .and_then(|()| self.csv.sync_data())
            .map_err(|source| TrialError::File {
                path: csv_path,
                source,
            })?;
        self.gaits.add(genes, index);
        self.file.trials.push(record);
        let carriage = &mut self.file.carriage;
        carriage.reset_due = true;
        carriage.last_x_m = outcome.x_end.or(carriage.last_x_m);
        carriage.walk_end_x_m = outcome.coast_to;
        self.save()?;
        self.write_reports()
    }
}

/// `trials.csv` with its first `keep` rows kept (a row written after the last checkpoint is
/// dropped: its trial runs again), the header written when the file is new; open to append.
fn open_trials_csv(path: &Path, keep: u64) -> Result<std::fs::File, TrialError> {
    let file_error = |source: std::io::Error| TrialError::File {
        path: path.to_path_buf(),
        source,
    };
    let text = if path.exists() {
        crate::files::read_capped(path, 1 << 30).map_err(file_error)?
    } else {
        String::new()
    };
    let mut lines = text.lines();
    let header = trials_header();
    let corrupt = |message: String| TrialError::Corrupt {
        path: path.to_path_buf(),
        message,
    };
    match lines.next() {
        Some(h) if h == header => {}
        Some(_) => {
            return Err(corrupt(
                "not this session's trials.csv (its header differs)".into(),
            ));
        }
        None => {}
    }
    let rows: Vec<&str> = lines.collect();
    if (rows.len() as u64) < keep {
        return Err(corrupt(format!(
            "{} trials but the checkpoint counts {keep}: the file was cut; restore it or start \
             a new session",
            rows.len()
        )));
    }
    let mut kept = header;
    kept.push('\n');
    for r in rows.iter().take(keep as usize) {
        kept.push_str(r);
        kept.push('\n');
    }
    crate::files::write_bytes_atomic(path, kept.as_bytes()).map_err(file_error)?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(file_error)
}
