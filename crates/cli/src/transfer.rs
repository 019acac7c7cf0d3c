//! `cpgwalk transfer`: the sim-to-real loop (`bench_host::transfer`) on the trial session
//! `evolve --device` runs (`bench_session.rs`). It leaves in the output directory what
//! `evolve --device` does (`trials.csv`, `trials/NNNN.mcap`, `gaits.csv`, the checkpoint) and
//! `best.json` (the gait that walked furthest, on the identified bench at the trials'
//! duration) and `report.json` (`bench_host::transfer::TransferReport`).
//!
//! Ctrl-C during a trial makes the leg safe and ends the run with the checkpoint of the
//! trials done; `--resume DIR --device PORT` goes on.

use std::time::Instant;

use anyhow::Result;
use bench_host::transfer::{Transfer, TransferConfig, TransferError, TransferNote, TransferReport};
use bench_host::trials::{BenchTrials, TrialsFile};
use gait::file::GaitFile;

use crate::args::TransferArgs;
use crate::bench_session::{self, edge_error};
use crate::failure::{Interrupted, bad_input};
use crate::output;

/// A trial's walk when `--trial-duration` is not given (s): issue 29's "at most 3 s".
const DEFAULT_TRIAL_S: f64 = 3.0;

/// A transfer's error for the binary's edge.
fn transfer_error(e: TransferError) -> anyhow::Error {
    match e {
        TransferError::Trial(e) => edge_error(e),
        e if e.is_bad_input() => bad_input(e.to_string()),
        e => anyhow::Error::new(e),
    }
}

/// The transfer's settings from the flags.
fn config(args: &TransferArgs, seed: u64) -> Result<TransferConfig> {
    let config = TransferConfig {
        trials: args.trials,
        probes: args.probes,
        candidates: args.candidates,
        repeats: args.repeats,
        benches: args.benches,
        sigmas: args.sigmas,
        population: args.pop,
        generations: args.generations,
        identify_evaluations: args.identify_evaluations,
        keep_target: args.keep_target,
        seed,
    };
    config.validate().map_err(|e| {
        let text = e.to_string();
        let flag = match text.split_whitespace().next() {
            Some("population") => "pop".to_string(),
            Some(field) => field.replace('_', "-"),
            None => String::new(),
        };
        bad_input(format!("--{flag}{}", &text[text.find(' ').unwrap_or(0)..]))
    })?;
    Ok(config)
}

/// The session's base gait: the kinetic model on the start bench, a trial's duration.
fn base_gait(args: &TransferArgs, trial_s: f64) -> Result<GaitFile> {
    let protocol = args.bench.protocol.unwrap_or(bench_io::Protocol::Firmata);
    let bench = match &args.start_bench {
        Some(path) => crate::model::load_bench(path)?,
        None => {
            let kind = match protocol {
                bench_io::Protocol::Firmata => bench_io::mock::ServoKind::Hobby,
                bench_io::Protocol::Dynamixel => bench_io::mock::ServoKind::Dynamixel,
            };
            match bench_io::mock::Plant::dynamic(kind) {
                bench_io::mock::Plant::Dynamic(b) => b,
                bench_io::mock::Plant::Kinematic(_) => dynamics::Bench::NOMINAL,
            }
        }
    };
    let settings = gait::Settings {
        model: gait::Model::Dynamic,
        bench: Some(bench),
        duration: trial_s,
        ..gait::Settings::default()
    };
    Ok(GaitFile::new(gait::Genome::EXAMPLE, settings))
}

/// `cpgwalk transfer …`.
pub fn run(args: TransferArgs) -> Result<()> {
    let Some(device_name) = args.bench.device.clone() else {
        return Err(bad_input(
            "transfer needs --device: the bench's port (a pty from `cpgwalk emulate` or \
             `python -m cpgwalk.mujoco_bench`), or mock",
        ));
    };
    let threads = match args.threads {
        Some(0) => return Err(bad_input("--threads 0: at least one thread")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let (file, dir, config) = match &args.resume {
        Some(dir) => {
            let file = TrialsFile::read(dir).map_err(|e| bad_input(format!("checkpoint {e}")))?;
            let Some(state) = file.driver.clone() else {
                return Err(bad_input(format!(
                    "{}: the checkpoint holds no transfer: resume a bench evolution with \
                     `cpgwalk evolve --resume`",
                    dir.display()
                )));
            };
            let mut config: TransferConfig = serde_json::from_value(state).map_err(|e| {
                bad_input(format!(
                    "{}: the checkpoint's driver is not a transfer ({e}): resume it with the \
                     command that made it",
                    dir.display()
                ))
            })?;
            config.trials = config.trials.max(args.trials);
            (file, dir.clone(), config)
        }
        None => {
            let seed = bench_session::seed_or_clock(args.seed);
            let config = config(&args, seed)?;
            let trial_s = args.bench.trial_duration.unwrap_or(DEFAULT_TRIAL_S);
            let base = base_gait(&args, trial_s)?;
            let dir = bench_session::new_dir(args.out.as_deref(), args.force, "transfer")?;
            let setup = bench_session::new_setup(
                &args.bench,
                DEFAULT_TRIAL_S,
                base,
                args.cost.unwrap_or_default(),
                seed,
                output::command_line(),
                "transfer",
            )?;
            let file = TrialsFile::new(&setup).map_err(edge_error)?;
            (file, dir, config)
        }
    };
    let claim = bench_session::Claim::of(args.resume.is_some(), args.force);
    let (trials, _lock) =
        bench_session::open(&args.bench, &device_name, file, &dir, claim, args.quiet)?;
    let mut trials = trials.replaying();
    let mut transfer = Transfer::new(config, &trials, threads).map_err(transfer_error)?;
    let state = serde_json::to_value(transfer.config())?;
    trials.set_driver(state).map_err(edge_error)?;
    if !args.quiet {
        let _ = output::say!(
            "cpgwalk transfer on {device_name}: {} of {} trials done, trials of {} s, output {}",
            trials.trials().len(),
            transfer.config().trials,
            trials.setup().trial_duration_s,
            dir.display()
        );
    }
    let started = Instant::now();
    let objective = trials.setup().objective;
    let quiet = args.quiet;
    let result = transfer.run(&mut trials, &mut |n| {
        if quiet {
            return;
        }
        let _ = match n {
            TransferNote::Stage(text) => output::say!("{text}"),
            TransferNote::Trial(r) => bench_session::say_trial(&r, objective),
        };
    });
    let report = match &result {
        Ok(report) => report.clone(),
        Err(_) => transfer.report(&trials),
    };
    finish(&trials, &transfer, &report, &dir)?;
    if !quiet {
        bench_session::summary(&trials, started);
        say_result(&report);
    }
    match result {
        Ok(_) => Ok(()),
        Err(e) => {
            let e = transfer_error(e);
            let context = format!(
                "{} trials done and saved: continue with `cpgwalk transfer --resume {} --device \
                 PORT`",
                trials.trials().len(),
                dir.display()
            );
            if e.downcast_ref::<Interrupted>().is_some() {
                return Err(anyhow::Error::new(Interrupted(format!("{e:#}; {context}"))));
            }
            Err(e.context(context))
        }
    }
}

/// The result's lines: the gait before and after, kept fraction and held-out error.
fn say_result(report: &TransferReport) {
    let line = |what: &str, g: &bench_host::transfer::GaitReport| {
        let _ = output::say!(
            "{what}: {} walked {:.3} ± {:.3} m over {} trial(s), predicted {:.3} m (kept {:.0} \
             %; a mock trial of it predicts {:.3} m)",
            g.source,
            g.measured_mean_m.unwrap_or(f64::NAN),
            g.measured_sd_m.unwrap_or(f64::NAN),
            g.trials.len(),
            g.predicted_m.unwrap_or(f64::NAN),
            g.kept.unwrap_or(f64::NAN) * 100.0,
            g.predicted_trial_m.unwrap_or(f64::NAN)
        );
    };
    if let Some(p) = &report.best_probe {
        line("before (evolved on the start bench)", p);
    }
    if let Some(b) = &report.best {
        line("after", b);
    }
    if let Some(e) = report.rounds.last().and_then(|r| r.heldout_error) {
        let _ = output::say!(
            "held-out prediction error of the last round: {:.1} %",
            e * 100.0
        );
    }
}

/// Writes the session's files, `best.json` and `report.json`.
fn finish(
    trials: &BenchTrials,
    transfer: &Transfer,
    report: &TransferReport,
    dir: &std::path::Path,
) -> Result<()> {
    trials.save().map_err(edge_error)?;
    if let Some(best) = transfer.best_file(trials, report) {
        output::write_bytes_atomic(&dir.join("best.json"), best.to_json().as_bytes())?;
    }
    let json = serde_json::to_string_pretty(report)?;
    output::write_bytes_atomic(&dir.join("report.json"), json.as_bytes())
}
