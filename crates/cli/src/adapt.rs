//! `cpgwalk adapt`: Intelligent Trial and Error on the bench over a repertoire
//! (`bench_host::adapt`), each trial one of the session `evolve --device` runs
//! (`bench_session.rs`). It leaves in the output directory what `evolve --device` does
//! (`trials.csv`, `trials/NNNN.mcap`, `gaits.csv`, `best.json`, the checkpoint) and
//! `adaptation.csv`: each trial's map point, its prior, the performance and the best so far.
//!
//! Ctrl-C during a trial makes the leg safe and ends the run with the checkpoint of the
//! trials done; `--resume DIR --device PORT` goes on.

use std::time::Instant;

use anyhow::Result;
use bench_host::adapt::{AdaptEnd, AdaptError, Adaptation, Repertoire, performance};
use bench_host::trials::{BenchTrials, TrialsFile};
use ga::IteConfig;

use crate::args::AdaptArgs;
use crate::bench_session::{self, edge_error};
use crate::failure::{Interrupted, bad_input};
use crate::output;

/// Trials in all when `--trials` is not given: the "a dozen".
const DEFAULT_TRIALS: u64 = 12;

/// An adaptation's error for the binary's edge.
fn adapt_error(e: AdaptError) -> anyhow::Error {
    match e {
        AdaptError::Trial(e) => edge_error(e),
        e if e.is_bad_input() => bad_input(e.to_string()),
        e => anyhow::Error::new(e),
    }
}

/// The search's settings from the flags, naming the flag that is out of range.
fn ite_config(args: &AdaptArgs) -> Result<IteConfig> {
    let config = IteConfig {
        length_scale: args.length_scale,
        kappa: args.kappa,
        stop_fraction: args.stop_fraction,
        ..IteConfig::default()
    };
    config
        .validate()
        .map_err(|e| bad_input(format!("--{}", e.to_string().replace('_', "-"))))?;
    Ok(config)
}

/// `cpgwalk adapt …`.
pub fn run(args: AdaptArgs) -> Result<()> {
    let Some(device_name) = args.bench.device.clone() else {
        return Err(bad_input(
            "adapt needs --device: the bench's port (a pty from `cpgwalk emulate`), or mock",
        ));
    };
    let config = ite_config(&args)?;
    if let Some(n) = args.trials
        && (n == 0 || n > ga::MAX_ITE_OBSERVATIONS as u64)
    {
        return Err(bad_input(format!(
            "--trials {n} must be from 1 to {}",
            ga::MAX_ITE_OBSERVATIONS
        )));
    }
    let (file, dir, repertoire) = match (&args.resume, &args.repertoire) {
        (Some(dir), _) => {
            let file = TrialsFile::read(dir).map_err(|e| bad_input(format!("checkpoint {e}")))?;
            if file.driver.is_none() {
                return Err(bad_input(format!(
                    "{}: the checkpoint holds no adaptation: resume a bench evolution with \
                     `cpgwalk evolve --resume`",
                    dir.display()
                )));
            }
            (file, dir.clone(), None)
        }
        (None, Some(rep)) => {
            let repertoire = Repertoire::read(rep).map_err(adapt_error)?;
            let seed = bench_session::seed_or_clock(args.seed);
            let dir = bench_session::new_dir(args.out.as_deref(), args.force, "adapt")?;
            let setup = bench_session::new_setup(
                &args.bench,
                bench_session::DEFAULT_TRIAL_S,
                repertoire.base.clone(),
                args.cost.unwrap_or_default(),
                seed,
                output::command_line(),
                "ite",
            )?;
            let file = TrialsFile::new(&setup).map_err(edge_error)?;
            (file, dir, Some(repertoire))
        }
        (None, None) => return Err(bad_input("adapt needs --repertoire DIR (or --resume DIR)")),
    };
    let claim = bench_session::Claim::of(args.resume.is_some(), args.force);
    let (mut trials, _lock) =
        bench_session::open(&args.bench, &device_name, file, &dir, claim, args.quiet)?;
    let budget = args.trials.unwrap_or(DEFAULT_TRIALS);
    let mut adaptation = match (&repertoire, trials.driver()) {
        (Some(r), _) => Adaptation::new(
            r,
            &mut trials,
            config,
            budget,
            std::thread::available_parallelism().map_or(1, usize::from),
        )
        .map_err(adapt_error)?,
        (None, Some(state)) => {
            let mut a = Adaptation::from_state(state).map_err(adapt_error)?;
            if let Some(n) = args.trials {
                a.set_budget(n);
            }
            a
        }
        (None, None) => unreachable!("a resumed checkpoint with no driver was refused above"),
    };
    trials.set_driver(adaptation.state()).map_err(edge_error)?;
    if !args.quiet {
        let prior = adaptation.search().prior();
        let top = prior.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let _ = output::say!(
            "cpgwalk adapt on {device_name}: {} gaits in the map (best predicted {} {top:.1} \
             as a trial), {} of {} trials done, output {}",
            adaptation.search().len(),
            trials.setup().objective.name(),
            trials.trials().len(),
            adaptation.budget(),
            dir.display()
        );
    }
    let started = Instant::now();
    let objective = trials.setup().objective;
    let quiet = args.quiet;
    let result = adaptation.run(&mut trials, |r, a| {
        if quiet {
            return;
        }
        let _ = bench_session::say_trial(r, objective);
        let best = a.search().best().map_or(f64::NAN, |b| b.performance);
        let _ = output::say!(
            "  performance {:.1}, best {best:.1}",
            performance(r, objective)
        );
    });
    finish(&trials, &adaptation, &dir)?;
    if !quiet {
        bench_session::summary(&trials, started);
    }
    match result {
        Ok(end) => {
            if !quiet {
                let _ = output::say!(
                    "{} after {} trials",
                    match end {
                        AdaptEnd::Reached =>
                            "done: a trial reached the stopping fraction of the best prediction",
                        AdaptEnd::Budget => "the trial budget is spent",
                    },
                    trials.trials().len()
                );
            }
            Ok(())
        }
        Err(e) => {
            let e = adapt_error(e);
            let context = format!(
                "{} trials done and saved: continue with `cpgwalk adapt --resume {} --device \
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

/// Writes the session's files and `adaptation.csv`.
fn finish(trials: &BenchTrials, adaptation: &Adaptation, dir: &std::path::Path) -> Result<()> {
    trials.save().map_err(edge_error)?;
    output::write_bytes_atomic(
        &dir.join("adaptation.csv"),
        adaptation.curve_csv().as_bytes(),
    )
}
