//! What `evolve --device` and `adapt` share about a trial session
//! (`bench_host::trials::BenchTrials`): its set-up from the flags, bringing the bench up,
//! the operator's reset at the terminal, and the lines each trial and the end print.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use bench_host::SetupClock;
use bench_host::trials::{
    BenchTrials, CHECKPOINT_FILE, MIN_TRIAL_CYCLES, OperatorReply, TrialError, TrialRecord,
    TrialsFile, TrialsSetup, objective_cost,
};
use bench_io::Protocol;
use gait::Objective;
use gait::file::GaitFile;

use crate::args::{BenchArgs, ResetMode};
use crate::failure::{Interrupted, bad_input};
use crate::output;

/// A session's error for the binary's edge: bad input exits 2, Ctrl-C 130.
pub fn edge_error(e: TrialError) -> anyhow::Error {
    match e {
        TrialError::Interrupted(_) => anyhow::Error::new(Interrupted(e.to_string())),
        e if e.is_bad_input() => bad_input(e.to_string()),
        e => anyhow::Error::new(e),
    }
}

/// A trial's walk when `--trial-duration` is not given (s): `evolve --device`'s and `adapt`'s.
pub const DEFAULT_TRIAL_S: f64 = 5.0;

/// A new session's set-up from the flags (a trial of `default_trial_s` where
/// `--trial-duration` is not given), checked, naming the flags.
pub fn new_setup(
    b: &BenchArgs,
    default_trial_s: f64,
    base: GaitFile,
    objective: Objective,
    seed: u64,
    command: Vec<String>,
    strategy: &str,
) -> Result<TrialsSetup> {
    let trial_duration = b.trial_duration.unwrap_or(default_trial_s);
    // At least MIN_TRIAL_CYCLES control cycles (a walk to score; `--rate` itself is checked
    // with the controller below), at most 600 s (docs/limits.md).
    let cycles = if b.rate.is_finite() && b.rate > 0.0 {
        f64::from(MIN_TRIAL_CYCLES) / b.rate
    } else {
        0.0
    };
    if !(trial_duration.is_finite()
        && trial_duration > 0.0
        && trial_duration >= cycles
        && trial_duration <= bench_host::trials::MAX_TRIAL_S)
    {
        return Err(bad_input(format!(
            "--trial-duration {} must be a number of seconds from {} ({MIN_TRIAL_CYCLES} \
             control cycles at --rate {}) to 600",
            dynamics::Shortest(trial_duration),
            dynamics::Shortest(cycles),
            b.rate
        )));
    }
    if !(b.reset_tolerance.is_finite() && b.reset_tolerance > 0.0 && b.reset_tolerance < 1.0) {
        return Err(bad_input(format!(
            "--reset-tolerance {} must be a distance in metres in (0, 1)",
            b.reset_tolerance
        )));
    }
    bench_io::controller::ControllerConfig::new(b.rate, base.settings.dt, trial_duration).map_err(
        |e| {
            bad_input(format!(
                "--rate {} with the gait's dt {} s and --trial-duration {}: {e}",
                b.rate, base.settings.dt, trial_duration
            ))
        },
    )?;
    let protocol = b.protocol.unwrap_or(Protocol::Firmata);
    let calibration = crate::run::read_calibration(b.calibration.as_deref(), protocol, 1)?;
    let setup = TrialsSetup {
        base,
        calibration,
        protocol,
        objective,
        rate_hz: b.rate,
        trial_duration_s: trial_duration,
        reset: match b.reset {
            ResetMode::Auto => bench_host::trials::ResetMode::Auto,
            ResetMode::Operator => bench_host::trials::ResetMode::Operator,
        },
        reset_tolerance_m: b.reset_tolerance,
        seed,
        command,
        strategy: Some(strategy.into()),
    };
    // The IR window must hold a walk besides its margins, and the rest be in range.
    setup.controller_config().map_err(edge_error)?;
    Ok(setup)
}

/// The output folder of a new session: `--out`, or `runs/<UTC timestamp>`; one holding a
/// session already is refused unless `force`.
pub fn new_dir(out: Option<&Path>, force: bool, command: &str) -> Result<PathBuf> {
    let dir = out.map_or_else(
        || PathBuf::from("runs").join(output::utc_timestamp()),
        Path::to_path_buf,
    );
    if dir.join(CHECKPOINT_FILE).exists() && !force {
        return Err(bad_input(format!(
            "{} holds a bench run already: continue it with `cpgwalk {command} --resume {}`, \
             or choose another --out",
            dir.display(),
            dir.display()
        )));
    }
    Ok(dir)
}

/// The RNG seed: the flag's, or one from the clock.
pub fn seed_or_clock(seed: Option<u64>) -> u64 {
    seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_secs())
    })
}

/// How `open` claims the output folder.
pub struct Claim {
    /// The flag that named the folder.
    pub flag: &'static str,
    /// New, over an earlier run, or continued.
    pub claim: output::Claim,
}

impl Claim {
    /// The claim of a run continued (`--resume`), or new in `--out` (over an earlier run with
    /// `--force`).
    pub fn of(resume: bool, force: bool) -> Self {
        let (flag, claim) = match (resume, force) {
            (true, _) => ("--resume", output::Claim::Resume),
            (false, true) => ("--out", output::Claim::Overwrite),
            (false, false) => ("--out", output::Claim::New),
        };
        Self { flag, claim }
    }
}

/// Brings the bench up (everything checked before anything is created in `dir`, so a run
/// that cannot start leaves nothing behind), claims `dir` and opens the session on `file`.
/// The lock on `dir` lasts as long as the returned guard.
pub fn open(
    b: &BenchArgs,
    device_name: &str,
    file: TrialsFile,
    dir: &Path,
    claim: Claim,
    quiet: bool,
) -> Result<(BenchTrials, output::RunDir)> {
    let interrupts = Arc::new(AtomicU32::new(0));
    {
        let interrupts = Arc::clone(&interrupts);
        let _ = ctrlc::set_handler(move || {
            interrupts.fetch_add(1, Ordering::Relaxed);
        });
    }
    let setup = file.setup().map_err(edge_error)?;
    let mock = if device_name == "mock" {
        let mut config = bench_io::mock::MockConfig::for_protocol(setup.protocol, setup.seed);
        if let Some(p) = &b.mock_bench {
            config = config.with_dynamics(crate::model::load_bench(p)?);
        }
        Some(config)
    } else {
        None
    };
    let armed = Arc::new(AtomicBool::new(true));
    let clock = SetupClock::new(Arc::clone(&interrupts), Arc::clone(&armed));
    let period = Duration::from_secs_f64(1.0 / setup.rate_hz);
    let opened = crate::run::open_device(
        device_name,
        setup.protocol,
        &setup.calibration,
        &gait::Robot::ONE_LEG,
        mock,
        period,
        clock,
    );
    armed.store(false, Ordering::Relaxed);
    let done = file.trials.len();
    let device = match opened {
        Ok(d) => d,
        Err(e) if interrupts.load(Ordering::Relaxed) > 0 => {
            return Err(anyhow::Error::new(Interrupted(format!(
                "interrupted while bringing up the bench ({e:#}); {done} trials done: continue \
                 with --resume {}",
                dir.display()
            ))));
        }
        Err(e) => return Err(e),
    };
    let lock = output::claim_run_dir(dir, claim.flag, claim.claim)?;
    let mut trials = BenchTrials::open(dir, file, device, device_name, Arc::clone(&interrupts))
        .map_err(edge_error)?;
    trials.on_note(move |n| {
        if n.is_warning() {
            eprintln!("{n}");
        } else if !quiet {
            // A closed stdout loses the line only: the trials go on.
            let _ = output::say!("{n}");
        }
    });
    trials.with_operator(operator(interrupts));
    Ok((trials, lock))
}

/// The operator's reset at the terminal: Enter when the carriage is back, `here` to start
/// from where it is.
fn operator(interrupts: Arc<AtomicU32>) -> Box<bench_host::trials::Operator> {
    Box::new(move |x, home, tol| {
        eprintln!(
            "reset: the carriage is at {x:.3} m, its start is {home:.3} m (IR): move it back \
             within {:.0} mm and press Enter (or type `here` and Enter to start from where it is)",
            tol * 1e3
        );
        let mut line = String::new();
        let read = std::io::stdin().lock().read_line(&mut line);
        if read.is_err() || interrupts.load(Ordering::Relaxed) > 0 || line.is_empty() {
            OperatorReply::Stop
        } else if line.trim() == "here" {
            OperatorReply::StartHere
        } else {
            OperatorReply::Done
        }
    })
}

/// A trial's line.
pub fn say_trial(r: &TrialRecord, objective: Objective) -> std::io::Result<()> {
    let (index, purpose) = (r.index, r.purpose.name());
    let model = r.sim_distance_m.unwrap_or(f64::NAN);
    match (&r.fault, r.costs) {
        (Some(f), _) => output::say!("trial {index} ({purpose}): failed: {f}"),
        (None, Some(c)) => output::say!(
            "trial {index} ({purpose}): {} {:.3}, distance {:.3} m (model {model:.3} m), {:.1} s{}",
            objective.name(),
            objective_cost(objective, &c),
            c.distance,
            r.wall_s,
            match (r.edge_stop_s, r.x_end_m) {
                (Some(s), Some(x)) =>
                    format!("; stopped at the IR window's edge after {s:.2} s, at {x:.3} m"),
                (Some(s), None) => format!("; stopped at the IR window's edge after {s:.2} s"),
                _ => String::new(),
            }
        ),
        (None, None) => {
            output::say!("trial {index} ({purpose}): no score (the IR estimate was not valid)")
        }
    }
}

/// The best gaits by mean cost, at the end.
pub fn summary(trials: &BenchTrials, started: Instant) {
    let objective = trials.setup().objective;
    let records = trials.trials();
    let gaits = trials.gaits();
    let mut ranked: Vec<(usize, bench_host::trials::GaitSummary)> = (0..gaits.all().len())
        .map(|i| (i, gaits.summary(i, records, objective)))
        .filter(|(_, s)| s.cost_mean.is_finite())
        .collect();
    ranked.sort_by(|a, b| a.1.cost_mean.total_cmp(&b.1.cost_mean));
    let _ = output::say!(
        "{} trials in {:.1} s; the best gaits by mean {} (± sd over their trials):",
        records.len(),
        started.elapsed().as_secs_f64(),
        objective.name()
    );
    for (i, s) in ranked.iter().take(5) {
        let _ = output::say!(
            "  gait {i}: {:.3} ± {:.3} over {} trial(s), distance {:.3} ± {:.3} m (model {:.3} m)",
            s.cost_mean,
            s.cost_sd,
            s.trials,
            s.distance_mean_m,
            s.distance_sd_m,
            s.sim_distance_m.unwrap_or(f64::NAN)
        );
    }
}
