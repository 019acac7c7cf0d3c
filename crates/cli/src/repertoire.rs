//! `cpgwalk repertoire`: a quality-diversity run on the gait problem with descriptors
//! (`gait::Descriptor`; the rules are `gait::repertoire`'s), in segments of generations, each
//! ending with a progress line and the checkpoint (`gait::RunCheckpoint`, as `evolve` writes
//! it). It leaves in the output directory, each written atomically:
//!
//! - `archive.csv` (`gait::archive_file`): one row per elite: its cell, every gene by name,
//!   J1, violation, distance and each descriptor (floats that parse back to the same bits);
//! - `best.json`: the best elite as a gait file;
//! - `checkpoint.json` and `config.toml`, as `evolve` writes them (`--resume DIR`).
//!
//! Ctrl-C finishes the current generation, writes all of these, and exits with 130.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use ga::{AnyStrategy, GenerationStats, Individual, Observer, RunOptions, StopReason};
use gait::repertoire::{BestElite, RepertoireError, repertoire_config};
use gait::{Descriptor, EvolveConfig, GaitProblem, RunCheckpoint, archive_file};

use crate::args::RepertoireArgs;
use crate::config::{self, describe_ga_error};
use crate::failure::{Interrupted, bad_input};
use crate::output;

/// The archive's file in a repertoire's directory (what `inspect` recognises it by).
pub const ARCHIVE_FILE: &str = archive_file::FILE_NAME;

/// The evaluations of a fresh run without `--evaluations`.
const DEFAULT_EVALUATIONS: u64 = 100_000;

/// A run's state: where it writes, its seed, configuration and optimiser.
struct Job {
    out: PathBuf,
    seed: u64,
    command: Vec<String>,
    config: EvolveConfig,
    strategy: AnyStrategy,
}

/// The configuration a fresh run's flags describe (`gait::repertoire`'s rules).
fn configure(args: &RepertoireArgs, evaluations: u64) -> Result<EvolveConfig> {
    let strategy = || {
        bad_input(format!(
            "--strategy {}: expected cma_me or map_elites",
            args.strategy
        ))
    };
    let kind = ga::StrategyKind::from_name(&args.strategy).ok_or_else(strategy)?;
    let descriptors = Descriptor::parse_list(&args.descriptors)
        .map_err(|e| bad_input(format!("--descriptors {}: {e}", args.descriptors)))?;
    let mut config = match &args.config {
        Some(path) => config::load(path)?.0,
        None => EvolveConfig::default(),
    };
    crate::model::apply(&args.model, &mut config.settings)?;
    if args.model.robot.is_some() || config.search_box.legs.is_empty() {
        config.search_box.legs = gait::LegsBox::for_robot(&config.settings.robot);
    }
    repertoire_config(config, kind, descriptors, args.cells, evaluations).map_err(|e| match e {
        RepertoireError::Strategy(_) => strategy(),
        RepertoireError::Cells { cells, descriptors } => bad_input(format!(
            "--cells {cells}: give at least 1 cell per descriptor and at most {} cells in all \
             ({descriptors} descriptors)",
            ga::MAX_ARCHIVE_CELLS
        )),
        e => bad_input(e.to_string()),
    })
}

fn resolve(args: &RepertoireArgs) -> Result<Job> {
    let command: Vec<String> = std::env::args().collect();
    if args.evaluations == Some(0) {
        return Err(bad_input("--evaluations 0: give at least 1 evaluation"));
    }
    if let Some(dir) = &args.resume {
        let path = dir.join("checkpoint.json");
        let text = output::read_capped(&path, output::MAX_CHECKPOINT_BYTES)
            .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
        let run = gait::repertoire::resume(&text, args.evaluations).map_err(|e| match e {
            RepertoireError::NotRepertoire => bad_input(format!(
                "--resume {}: not a repertoire (use `cpgwalk evolve --resume`)",
                dir.display()
            )),
            e => bad_input(format!("checkpoint {}: {e}", path.display())),
        })?;
        output::prepare_dir(dir)?;
        return Ok(Job {
            out: dir.clone(),
            seed: run.seed,
            command,
            config: run.config,
            strategy: run.strategy,
        });
    }
    let config = configure(args, args.evaluations.unwrap_or(DEFAULT_EVALUATIONS))?;
    let seed = args.seed.unwrap_or_else(crate::evolve::draw_seed);
    let strategy = config
        .strategy(seed)
        .map_err(|e| bad_input(describe_ga_error(&e)))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(output::utc_timestamp()));
    output::prepare_dir(&out)?;
    output::write_bytes_atomic(
        &out.join("config.toml"),
        config::to_toml(&config)?.as_bytes(),
    )?;
    Ok(Job {
        out,
        seed,
        command,
        config,
        strategy,
    })
}

/// Stops the run at Ctrl-C (checked after every generation).
struct Interrupt(Arc<AtomicBool>);

impl Observer for Interrupt {
    fn on_generation(&mut self, _: &GenerationStats, _: Option<&Individual>) -> ControlFlow<()> {
        if self.0.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// `cpgwalk repertoire`.
pub fn run(args: RepertoireArgs) -> Result<()> {
    let threads = crate::evaluate::threads_flag(args.threads)?;
    let kernel = gait::Kernel::choice(&args.kernel)
        .map_err(|e| bad_input(format!("--kernel {}: {e}", args.kernel)))?;
    let mut job = resolve(&args)?;
    let problem = job
        .config
        .problem()
        .map_err(|e| bad_input(e.to_string()))?
        .with_kernel(kernel);
    let names: Vec<&str> = job.config.descriptors.iter().map(|d| d.name()).collect();
    if !args.quiet {
        println!(
            "cpgwalk repertoire: {} over {}, seed {}, {threads} thread(s), output {}",
            job.config.strategy_name(),
            names.join(", "),
            job.seed,
            job.out.display()
        );
    }
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = Arc::clone(&interrupted);
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let mut observer = Interrupt(Arc::clone(&interrupted));
    let started = Instant::now();
    let before = job.strategy.as_dyn().evaluations();
    let reason = loop {
        let generation = job.strategy.as_dyn().generation();
        let stop = gait::repertoire::segment_stop(&job.config.stop, generation);
        let options = RunOptions {
            threads,
            chunk_size: None,
            stop,
        };
        let report = ga::run(job.strategy.as_dyn_mut(), &problem, &options, &mut observer)
            .map_err(|e| anyhow::anyhow!(describe_ga_error(&e)))?;
        write_checkpoint(&job)?;
        if !args.quiet {
            println!("{}", progress_line(&job, before, started));
        }
        let limit = job.config.stop.max_generations;
        if gait::run::segment_done(report.reason, report.generation, limit) {
            break report.reason;
        }
    };
    write_archive(&job.out.join(ARCHIVE_FILE), &job, &problem)?;
    write_best(&job, &problem)?;
    if !args.quiet {
        println!(
            "done in {:.1} s: {}",
            started.elapsed().as_secs_f64(),
            summary(&job.strategy)
        );
        println!("next: cpgwalk inspect {}", job.out.display());
    }
    if reason == StopReason::Observer && interrupted.load(Ordering::SeqCst) {
        return Err(anyhow::Error::new(Interrupted(format!(
            "interrupted after {} evaluations; state saved; continue with `cpgwalk repertoire --resume {}`",
            job.strategy.as_dyn().evaluations(),
            job.out.display()
        ))));
    }
    Ok(())
}

fn write_checkpoint(job: &Job) -> Result<()> {
    let (config, strategy) = (job.config.clone(), job.strategy.clone());
    let state = RunCheckpoint::new(job.seed, job.command.clone(), config, strategy);
    let json = state.to_json().context("serialising the checkpoint")?;
    output::write_bytes_atomic(&job.out.join("checkpoint.json"), json.as_bytes())
}

/// One progress line: evaluations, the archive's figures and the speed.
fn progress_line(job: &Job, before: u64, started: Instant) -> String {
    let s = job.strategy.as_dyn();
    let total = job.config.stop.max_evaluations.unwrap_or(0);
    let rate = (s.evaluations() - before) as f64 / started.elapsed().as_secs_f64().max(1e-9);
    format!(
        "gen {} evals {}/{total} {} ({rate:.0} evaluations/s)",
        s.generation(),
        s.evaluations(),
        summary(&job.strategy)
    )
}

/// Elites, coverage, QD score and the best cost of the strategy's archive.
fn summary(strategy: &AnyStrategy) -> String {
    let Some(archive) = strategy.archive() else {
        return "no archive".into();
    };
    let st = archive.stats();
    format!(
        "elites {} of {} cells, coverage {:.4}, QD score {:.6}, best J1 {:.6}",
        st.elites, st.cells, st.coverage, st.qd_score, st.best_cost
    )
}

/// `archive.csv` (`gait::archive_file`): every elite, by cell.
fn write_archive(path: &Path, job: &Job, problem: &GaitProblem) -> Result<()> {
    let Some(archive) = job.strategy.archive() else {
        return Ok(());
    };
    output::write_atomic(path, |w| {
        Ok(archive_file::write(
            w,
            archive,
            problem,
            &job.config.descriptors,
        )?)
    })
}

/// `best.json`: the archive's best elite as a gait file (`gait::repertoire::best_gait`).
fn write_best(job: &Job, problem: &GaitProblem) -> Result<()> {
    let command = Some(job.command.clone());
    let best = gait::repertoire::best_gait(&job.config, &job.strategy, problem, job.seed, command)
        .context("the archive's best elite")?;
    match best {
        Some(gait) => {
            output::write_bytes_atomic(&job.out.join("best.json"), gait.to_json().as_bytes())
        }
        None => Ok(()),
    }
}

/// `cpgwalk inspect DIR` on a repertoire: its archive's figures and its best gait.
pub fn inspect(dir: &Path) -> Result<()> {
    let path = dir.join("checkpoint.json");
    let text = output::read_capped(&path, output::MAX_CHECKPOINT_BYTES)
        .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
    let bad = |e: gait::ConfigError| bad_input(format!("checkpoint {}: {e}", path.display()));
    let run = RunCheckpoint::from_json(&text)
        .map_err(bad)?
        .validate()
        .map_err(bad)?;
    let names: Vec<&str> = run.config.descriptors.iter().map(|d| d.name()).collect();
    println!("{}: repertoire over {}", dir.display(), names.join(", "));
    let s = run.strategy.as_dyn();
    println!(
        "{} after {} generations, {} evaluations",
        run.config.strategy_name(),
        s.generation(),
        s.evaluations()
    );
    println!("{}", summary(&run.strategy));
    let best = BestElite::of(&run.config, &run.strategy).map_err(|e| bad_input(e.to_string()))?;
    if let Some(best) = best {
        let measures: Vec<String> = best
            .measures
            .iter()
            .map(|(d, v)| format!("{} = {v:.4}", d.name()))
            .collect();
        println!(
            "best: cell {}, J1 = {:.6}, distance = {:.6} m, {}",
            best.cell,
            best.cost,
            best.distance,
            measures.join(", ")
        );
    }
    Ok(())
}
