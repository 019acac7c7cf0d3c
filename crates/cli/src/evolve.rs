//! `cpgwalk evolve`: the main job. Resolves the configuration (defaults ← `--config` ← flags),
//! runs the optimiser on the gait problem in segments of `gait::run::CHECKPOINT_EVERY`
//! generations (what it prints: `evolve_report.rs`), and leaves in the output directory, each
//! written atomically:
//!
//! - `config.toml`: the resolved configuration (rerun it with `--config`);
//! - `checkpoint.json`: everything `--resume` needs (seed, configuration, optimiser state);
//! - `history.csv`: one row of statistics per generation;
//! - `best.json`: the best gait (genome, settings, costs, provenance); for NSGA-II the
//!   front's gait with the lowest J2 at the configured energy weight;
//! - `best.mcap`: the best gait's rollout;
//! - `pareto.csv` (NSGA-II only): every feasible non-dominated gait found, sorted by J1.
//!
//! Ctrl-C finishes the current generation, writes all of these, and exits with 130.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use ga::{AnyStrategy, RunOptions, StopReason};
use gait::file::GaitFile;
use gait::run::TimedProblem;
use gait::{EvolveConfig, RunCheckpoint};

use crate::args::EvolveArgs;
use crate::config::{self, describe_ga_error};
use crate::evolve_report::{self, Run};
use crate::failure::{Interrupted, bad_input};
use crate::{output, pareto, simulate};

/// How the run was set up, after flags and files are resolved.
struct Job {
    run: Run,
    seed: u64,
    command: Vec<String>,
    /// `out`, locked while the run lives.
    _out_lock: output::RunDir,
}

fn resolve(args: EvolveArgs) -> Result<Job> {
    let command = output::command_line();
    let threads = crate::evaluate::threads_flag(args.threads)?;
    let kernel = gait::Kernel::choice(&args.kernel)
        .map_err(|e| bad_input(format!("--kernel {}: {e}", args.kernel)))?;
    let quiet = args.quiet;
    let (out, seed, config, strategy, _out_lock) = match args.resume {
        Some(dir) => resume(dir, args.generations)?,
        None => fresh(args)?,
    };
    let run = Run {
        out,
        config,
        strategy,
        threads,
        kernel,
        quiet,
    };
    Ok(Job {
        run,
        seed,
        command,
        _out_lock,
    })
}

/// What a run set up has: its directory, seed, configuration, optimiser and lock.
type SetUp = (PathBuf, u64, EvolveConfig, AnyStrategy, output::RunDir);

/// `--resume DIR`: the run in its checkpoint, further if `--generations` says so.
fn resume(dir: PathBuf, generations: Option<u64>) -> Result<SetUp> {
    let path = dir.join("checkpoint.json");
    let text = crate::output::read_capped(&path, crate::output::MAX_CHECKPOINT_BYTES)
        .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
    // A checkpoint is input like any other: its configuration is checked as a fresh one
    // would be, and its optimiser must belong to that configuration.
    let run = RunCheckpoint::resume(&text, generations)
        .map_err(|e| bad_input(format!("checkpoint {}: {e}", path.display())))?;
    let lock = output::claim_run_dir(&dir, "--resume", output::Claim::Resume)?;
    Ok((dir, run.seed, run.config, run.strategy, lock))
}

/// A new run: the configuration (defaults ← `--config` ← flags) checked, the output
/// directory claimed and its `config.toml` written.
fn fresh(args: EvolveArgs) -> Result<SetUp> {
    let (mut config, file_names_strategy) = match &args.config {
        Some(path) => config::load(path)?,
        None => (EvolveConfig::default(), false),
    };
    if let Some(c) = args.cost {
        config.cost = c;
    }
    // Unless an optimiser is named (here or in the file), the cost picks it.
    config.name_strategy(args.strategy, file_names_strategy);
    if let Some(p) = args.pop {
        config.set_population(p);
    }
    if let Some(g) = args.generations {
        config.stop.max_generations = Some(g);
    }
    if args.no_constraints {
        config.constraints = false;
    }
    let file_ranges = crate::model::apply_with_ranges(&args.model, &mut config.settings)?;
    if let Some(kind) = &args.cpg {
        let cpg: gait::CpgKind = kind
            .parse()
            .map_err(|e| bad_input(format!("--cpg {kind}: {e}")))?;
        config.search_box = config.search_box.with_cpg(cpg);
    }
    if let Some(laws) = &args.feedback {
        let laws: Vec<&str> = laws.iter().map(String::as_str).collect();
        config.search_box.feedback = gait::FeedbackBox::with_laws(&laws)
            .ok_or_else(|| bad_input(format!("--feedback {}: unknown law", laws.join(","))))?;
    }
    if let Some(n) = args.randomize {
        // Checked before anything is drawn, and named as the user wrote it.
        let max = gait::robust::Randomize::MAX_BENCHES;
        config.randomize.draw_on(n, file_ranges).map_err(|_| {
            bad_input(format!(
                "--randomize {n}: at most {max} randomised benches per genome (each is a full \
                 rollout of every genome in every generation)"
            ))
        })?;
    }
    if let Some(a) = args.aggregate {
        config.randomize.aggregate = a;
    }
    // The robot's controller says which genes lie between its legs.
    config.fit_legs_box(args.model.robot.is_some());
    config::validate(&config).map_err(bad_input)?;
    let seed = args.seed.unwrap_or_else(draw_seed);
    let strategy = config
        .strategy(seed)
        .map_err(|e| bad_input(describe_ga_error(&e)))?;
    let out = args
        .out
        .unwrap_or_else(|| Path::new("runs").join(output::utc_timestamp()));
    let _out_lock = output::claim_run_dir(&out, "--out", output::Claim::fresh(args.force))?;
    output::write_bytes_atomic(
        &out.join("config.toml"),
        config::to_toml(&config)?.as_bytes(),
    )?;
    Ok((out, seed, config, strategy, _out_lock))
}

/// A fresh seed when none is given (recorded in every output file).
pub(crate) fn draw_seed() -> u64 {
    use std::hash::{BuildHasher, RandomState};
    RandomState::new().hash_one(std::time::SystemTime::now()) >> 11
}

fn write_checkpoint(job: &Job) -> Result<()> {
    let state = RunCheckpoint::new(
        job.seed,
        job.command.clone(),
        job.run.config.clone(),
        job.run.strategy.clone(),
    );
    let json = state.to_json().context("serialising the checkpoint")?;
    output::write_bytes_atomic(&job.run.out.join("checkpoint.json"), json.as_bytes())?;
    let history = gait::history_csv(job.run.strategy.as_dyn().stats());
    output::write_bytes_atomic(&job.run.out.join("history.csv"), history.as_bytes())
}

/// Writes `best.json` and `best.mcap` (and, for NSGA-II, `pareto.csv`); returns the best
/// gait file.
fn write_best(job: &Job, problem: &gait::GaitProblem) -> Result<Option<GaitFile>> {
    if let Some(front) = job.run.strategy.front() {
        pareto::write(&job.run.out.join("pareto.csv"), front, problem)?;
    }
    let command = Some(job.command.clone());
    let Some((gait, trace)) = gait::run::best_gait(
        &job.run.config,
        &job.run.strategy,
        problem,
        job.seed,
        command,
    )?
    else {
        return Ok(None);
    };
    output::write_bytes_atomic(&job.run.out.join("best.json"), gait.to_json().as_bytes())?;
    simulate::write_mcap(&job.run.out.join("best.mcap"), &trace, &gait)?;
    Ok(Some(gait))
}

/// A run whose every evaluation so far was non-finite is an error, not a result: exit 1
/// before a checkpoint, a history of NaN or a best gait is written.
fn no_finite_evaluation(job: &Job) -> Result<()> {
    gait::run::check_finite(&job.run.strategy).map_err(|e| {
        anyhow::anyhow!(
            "{e} and nothing was written to {} but config.toml: check the bench \
             (settings.bench or --bench, against the bench rows of docs/limits.md), the \
             randomised ranges (randomize.ranges) and settings.dt",
            job.run.out.display()
        )
    })
}

/// `cpgwalk evolve`.
pub fn run(args: EvolveArgs) -> Result<()> {
    // On the bench: every evaluation a trial (`bench_evolve.rs`).
    let bench_run = args
        .resume
        .as_ref()
        .is_some_and(|d| d.join(bench_host::trials::CHECKPOINT_FILE).exists());
    if args.trials.bench.device.is_some() || bench_run {
        return crate::bench_evolve::run(args);
    }
    let mut job = resolve(args)?;
    let problem = TimedProblem::new(
        job.run
            .config
            .problem()
            .map_err(|e| bad_input(e.to_string()))?
            .with_kernel(job.run.kernel),
    );
    if !job.run.quiet {
        // A closed stdout (`| head`) loses the lines only: the run goes on.
        let _ = output::say!(
            "cpgwalk evolve: {} on {}{}, seed {}, {} thread(s), kernel {}, output {}",
            job.run.config.strategy_name(),
            job.run.config.cost.name(),
            if job.run.config.constraints {
                " with constraints"
            } else {
                ""
            },
            job.seed,
            job.run.threads,
            gait::Kernel::choice_name(job.run.kernel),
            job.run.out.display()
        );
    }
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = Arc::clone(&interrupted);
        // A second handler cannot be installed (e.g. in tests running several jobs in one
        // process); then Ctrl-C keeps its default behaviour.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let mut progress = evolve_report::Progress::new(&job.run, Arc::clone(&interrupted));
    let started = Instant::now();
    let evaluations_before = job.run.strategy.as_dyn().evaluations();
    let limit = job.run.config.stop.max_generations;
    let reason = loop {
        let generation = job.run.strategy.as_dyn().generation();
        let elapsed = started.elapsed().as_secs_f64();
        let stop = gait::run::segment_stop(&job.run.config.stop, generation, elapsed);
        let options = RunOptions {
            threads: job.run.threads,
            chunk_size: None,
            stop,
        };
        let report = ga::run(
            job.run.strategy.as_dyn_mut(),
            &problem,
            &options,
            &mut progress,
        )
        .map_err(|e| anyhow::anyhow!(describe_ga_error(&e)))?;
        no_finite_evaluation(&job)?;
        write_checkpoint(&job)?;
        if gait::run::segment_done(report.reason, report.generation, limit) {
            break report.reason;
        }
    };
    progress.finish();
    let best = write_best(&job, &problem.inner)?;
    let wall = started.elapsed().as_secs_f64();
    // Rollout time summed over threads, as a share of the threads' wall time.
    let rollouts = problem.rollout_seconds();
    let rollout_share = rollouts / (wall * job.run.threads as f64).max(1e-9);
    let evaluations = job.run.strategy.as_dyn().evaluations() - evaluations_before;
    let printed = if job.run.quiet {
        Ok(())
    } else {
        evolve_report::summary(
            &job.run,
            best.as_ref(),
            reason,
            evaluations,
            wall,
            rollout_share,
        )
    };
    if reason == StopReason::Observer && interrupted.load(Ordering::SeqCst) {
        return Err(anyhow::Error::new(Interrupted(format!(
            "interrupted at generation {}; state saved; continue with `cpgwalk evolve --resume {}`",
            job.run.strategy.as_dyn().generation(),
            job.run.out.display()
        ))));
    }
    printed?;
    Ok(())
}
