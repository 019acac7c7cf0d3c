//! `cpgwalk repertoire`: a quality-diversity run on the gait problem with descriptors
//! (`gait::Descriptor`), in segments of [`SEGMENT`] generations, each ending with a
//! progress line and the checkpoint (`gait::RunCheckpoint`, as `evolve` writes it). It
//! leaves in the output directory, each written atomically:
//!
//! - `archive.csv`: one row per elite: its cell, every gene by name, J1, violation,
//!   distance and each descriptor (floats that parse back to the same bits);
//! - `best.json`: the best elite as a gait file;
//! - `checkpoint.json` and `config.toml`, as `evolve` writes them (`--resume DIR`).
//!
//! Ctrl-C finishes the current generation, writes all of these, and exits with 130.

use std::fmt::Write as _;
use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use ga::{AnyStrategy, GenerationStats, Individual, Observer, RunOptions, StopReason};
use gait::file::{GaitFile, Provenance};
use gait::{Descriptor, EvolveConfig, GaitProblem, RunCheckpoint};

use crate::args::RepertoireArgs;
use crate::config::{self, describe_ga_error};
use crate::failure::{Interrupted, bad_input};
use crate::output;

/// The archive's file in a repertoire's directory (what `inspect` recognises it by).
pub const ARCHIVE_FILE: &str = "archive.csv";

/// Generations between progress lines and checkpoints.
const SEGMENT: u64 = 50;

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

/// The configuration a fresh run's flags describe.
fn configure(args: &RepertoireArgs, evaluations: u64) -> Result<EvolveConfig> {
    let kind = ga::StrategyKind::from_name(&args.strategy)
        .filter(|k| ga::StrategyKind::QUALITY_DIVERSITY.contains(k))
        .ok_or_else(|| {
            bad_input(format!(
                "--strategy {}: expected cma_me or map_elites",
                args.strategy
            ))
        })?;
    let descriptors = Descriptor::parse_list(&args.descriptors)
        .map_err(|e| bad_input(format!("--descriptors {}: {e}", args.descriptors)))?;
    let cells = u32::try_from(descriptors.len())
        .ok()
        .and_then(|d| args.cells.checked_pow(d))
        .filter(|&n| args.cells >= 1 && n <= ga::MAX_ARCHIVE_CELLS);
    if cells.is_none() {
        return Err(bad_input(format!(
            "--cells {}: give at least 1 cell per descriptor and at most {} cells in all \
             ({} descriptors)",
            args.cells,
            ga::MAX_ARCHIVE_CELLS,
            descriptors.len()
        )));
    }
    let mut config = match &args.config {
        Some(path) => config::load(path)?.0,
        None => EvolveConfig::default(),
    };
    crate::model::apply(&args.model, &mut config.settings)?;
    if args.model.robot.is_some() || config.search_box.legs.is_empty() {
        config.search_box.legs = gait::LegsBox::for_robot(&config.settings.robot);
    }
    config.cost = gait::Objective::J1;
    config.strategy = gait::strategy_config(kind);
    let mut config = config.with_descriptors(descriptors, args.cells);
    config.stop = ga::StopCriteria {
        max_generations: Some(evaluations.min(gait::limits::MAX_GENERATIONS)),
        max_evaluations: Some(evaluations),
        ..ga::StopCriteria::default()
    };
    config::validate(&config).map_err(bad_input)?;
    Ok(config)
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
        let bad = |e: gait::ConfigError| bad_input(format!("checkpoint {}: {e}", path.display()));
        let mut state = RunCheckpoint::from_json(&text).map_err(bad)?;
        if let Some(n) = args.evaluations {
            state.config.stop.max_evaluations = Some(n);
            state.config.stop.max_generations = Some(n.min(gait::limits::MAX_GENERATIONS));
        }
        let run = state.validate().map_err(bad)?;
        if run.strategy.archive().is_none() || run.config.descriptors.is_empty() {
            return Err(bad_input(format!(
                "--resume {}: not a repertoire (use `cpgwalk evolve --resume`)",
                dir.display()
            )));
        }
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
        let mut stop = job.config.stop.clone();
        let end = job.strategy.as_dyn().generation() + SEGMENT;
        stop.max_generations = stop.max_generations.map(|l| l.min(end));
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
        let done = match report.reason {
            StopReason::Generations => limit.is_some_and(|l| report.generation >= l),
            _ => true,
        };
        if done {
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
    let state = RunCheckpoint::new(
        job.seed,
        job.command.clone(),
        job.config.clone(),
        job.strategy.clone(),
    );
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

/// `archive.csv`: every elite, by cell.
fn write_archive(path: &Path, job: &Job, problem: &GaitProblem) -> Result<()> {
    let Some(archive) = job.strategy.archive() else {
        return Ok(());
    };
    let mut elites: Vec<&ga::Elite> = archive.elites().iter().collect();
    elites.sort_by_key(|e| e.cell);
    let rows: Vec<Vec<f64>> = elites.iter().map(|e| e.genome.clone()).collect();
    let costs = problem.costs_of(&rows);
    let mut header = vec!["cell".to_string()];
    header.extend(problem.layout().names().map(String::from));
    header.extend(["j1", "violation", "distance"].map(String::from));
    header.extend(job.config.descriptors.iter().map(|d| d.name().to_string()));
    output::write_atomic(path, |w| {
        writeln!(w, "{}", header.join(","))?;
        for (elite, cost) in elites.iter().zip(&costs) {
            let mut line = elite.cell.to_string();
            let e = &elite.evaluation;
            let distance = cost.map_or(f64::NAN, |c| c.distance);
            let values = elite
                .genome
                .iter()
                .chain([&e.cost, &e.violation, &distance]);
            for v in values.chain(e.measures.as_slice()) {
                let _ = write!(line, ",{v}");
            }
            writeln!(w, "{line}")?;
        }
        Ok(())
    })
}

/// `best.json`: the archive's best elite as a gait file.
fn write_best(job: &Job, problem: &GaitProblem) -> Result<()> {
    let Some(best) = job.strategy.archive().and_then(ga::Archive::best) else {
        return Ok(());
    };
    let genome = problem
        .genome(&best.genome)
        .context("the archive holds a genome of the wrong length")?;
    let costs = problem.simulator().score(&genome)?;
    let s = job.strategy.as_dyn();
    let gait = GaitFile {
        genome,
        settings: job.config.settings,
        costs: Some(costs),
        provenance: Some(Provenance {
            cpgwalk_version: Some(env!("CARGO_PKG_VERSION").into()),
            seed: Some(job.seed),
            generations: Some(s.generation()),
            evaluations: Some(s.evaluations()),
            cost: Some(job.config.cost.name().into()),
            constraints: Some(job.config.constraints),
            strategy: Some(job.config.strategy_name().into()),
            command: Some(job.command.clone()),
            created_unix: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .ok()
                .map(|d| d.as_secs()),
        }),
    };
    output::write_bytes_atomic(&job.out.join("best.json"), gait.to_json().as_bytes())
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
    let best = run.strategy.archive().and_then(ga::Archive::best);
    if let Some(best) = best {
        let measures: Vec<String> = names
            .iter()
            .zip(best.evaluation.measures.as_slice())
            .map(|(n, v)| format!("{n} = {v:.4}"))
            .collect();
        let problem = run.config.problem().map_err(|e| bad_input(e.to_string()))?;
        let distance = problem
            .genome(&best.genome)
            .and_then(|g| problem.simulator().score(&g).ok())
            .map_or(f64::NAN, |c| c.distance);
        println!(
            "best: cell {}, J1 = {:.6}, distance = {distance:.6} m, {}",
            best.cell,
            best.evaluation.cost,
            measures.join(", ")
        );
    }
    Ok(())
}
