//! `cpgwalk evolve`: the main job. Resolves the configuration (defaults ← `--config` ← flags),
//! runs the optimiser on the gait problem in segments of [`CHECKPOINT_EVERY`] generations,
//! and leaves in the output directory, each written atomically:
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

use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use ga::{AnyStrategy, GenerationStats, Individual, Observer, RunOptions, StopReason};
use gait::file::{GaitFile, Provenance};
use gait::{EvolveConfig, RunCheckpoint};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::EvolveArgs;
use crate::config::{self, describe_ga_error};
use crate::failure::{Interrupted, bad_input};
use crate::{output, pareto, simulate};

/// Generations between checkpoints.
const CHECKPOINT_EVERY: u64 = 10;

/// How the run was set up, after flags and files are resolved.
struct Job {
    out: PathBuf,
    seed: u64,
    threads: usize,
    command: Vec<String>,
    config: EvolveConfig,
    strategy: AnyStrategy,
    /// The batched kernel rollouts run on (`None`: one genome at a time).
    kernel: Option<gait::Kernel>,
    quiet: bool,
    /// `out`, locked while the run lives.
    _out_lock: output::RunDir,
}

fn resolve(args: EvolveArgs) -> Result<Job> {
    let command = output::command_line();
    let threads = crate::evaluate::threads_flag(args.threads)?;
    let kernel = gait::Kernel::choice(&args.kernel)
        .map_err(|e| bad_input(format!("--kernel {}: {e}", args.kernel)))?;
    if let Some(dir) = args.resume {
        let path = dir.join("checkpoint.json");
        let text = crate::output::read_capped(&path, crate::output::MAX_CHECKPOINT_BYTES)
            .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
        // A checkpoint is input like any other: its configuration is checked as a fresh
        // one would be, and its optimiser must belong to that configuration.
        let bad_checkpoint =
            |e: gait::ConfigError| bad_input(format!("checkpoint {}: {e}", path.display()));
        let mut state = RunCheckpoint::from_json(&text).map_err(bad_checkpoint)?;
        if let Some(g) = args.generations {
            state.config.stop.max_generations = Some(g);
        }
        let gait::ResumedRun {
            seed,
            config,
            strategy,
        } = state.validate().map_err(bad_checkpoint)?;
        let _out_lock = output::claim_run_dir(&dir, "--resume", output::Claim::Resume)?;
        return Ok(Job {
            out: dir,
            seed,
            threads,
            command,
            config,
            strategy,
            kernel,
            quiet: args.quiet,
            _out_lock,
        });
    }
    let (mut config, file_names_strategy) = match &args.config {
        Some(path) => config::load(path)?,
        None => (EvolveConfig::default(), false),
    };
    if let Some(c) = args.cost {
        config.cost = c;
    }
    let strategy = match args.strategy {
        Some(s) => Some(s),
        // Unless an optimiser is named (here or in the file), the cost picks it: NSGA-II for
        // J2 (`Objective::default_strategy`).
        None if !file_names_strategy => Some(config.cost.default_strategy()),
        None => None,
    };
    if let Some(s) = strategy {
        config.strategy = gait::strategy_config(s);
    }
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
        if cpg != config.search_box.cpg {
            config.search_box = gait::SearchBox {
                feedback: config.search_box.feedback,
                ..gait::SearchBox::for_cpg(cpg)
            };
        }
    }
    if let Some(laws) = &args.feedback {
        let laws: Vec<&str> = laws.iter().map(String::as_str).collect();
        config.search_box.feedback = gait::FeedbackBox::with_laws(&laws)
            .ok_or_else(|| bad_input(format!("--feedback {}: unknown law", laws.join(","))))?;
    }
    if let Some(n) = args.randomize {
        // Checked here, before anything is drawn, and named as the user wrote it.
        gait::robust::Randomize::check_benches(n).map_err(|_| {
            bad_input(format!(
                "--randomize {n}: at most {} randomised benches per genome (each is a full \
                 rollout of every genome in every generation)",
                gait::robust::Randomize::MAX_BENCHES
            ))
        })?;
        config.randomize.benches = n;
        if let Some(ranges) = file_ranges {
            config.randomize.ranges = ranges;
        }
    }
    if let Some(a) = args.aggregate {
        config.randomize.aggregate = a;
    }
    if args.model.robot.is_some() || config.search_box.legs.is_empty() {
        // The robot's controller says which genes lie between its legs.
        config.search_box.legs = gait::LegsBox::for_robot(&config.settings.robot);
    }
    config::validate(&config).map_err(bad_input)?;
    let seed = args.seed.unwrap_or_else(draw_seed);
    let strategy = config
        .strategy(seed)
        .map_err(|e| bad_input(describe_ga_error(&e)))?;
    let out = args
        .out
        .unwrap_or_else(|| Path::new("runs").join(output::utc_timestamp()));
    let claim = if args.force {
        output::Claim::Overwrite
    } else {
        output::Claim::New
    };
    let _out_lock = output::claim_run_dir(&out, "--out", claim)?;
    output::write_bytes_atomic(
        &out.join("config.toml"),
        config::to_toml(&config)?.as_bytes(),
    )?;
    Ok(Job {
        out,
        seed,
        threads,
        command,
        config,
        strategy,
        kernel,
        quiet: args.quiet,
        _out_lock,
    })
}

/// A fresh seed when none is given (recorded in every output file).
pub(crate) fn draw_seed() -> u64 {
    use std::hash::{BuildHasher, RandomState};
    RandomState::new().hash_one(std::time::SystemTime::now()) >> 11
}

/// The gait problem, timing the rollouts so the summary can say how much of the job they
/// were (everything else — the optimiser, I/O, logging, progress — is overhead).
struct TimedProblem {
    inner: gait::GaitProblem,
    rollout_nanos: AtomicU64,
}

impl ga::Problem for TimedProblem {
    fn bounds(&self) -> &[ga::Bound] {
        self.inner.bounds()
    }
    fn evaluate(&self, genome: &[f64]) -> ga::Evaluation {
        self.inner.evaluation(genome)
    }
    fn evaluate_batch(&self, genomes: &[Vec<f64>], out: &mut [ga::Evaluation]) {
        let start = Instant::now();
        self.inner.evaluate_batch(genomes, out);
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.rollout_nanos.fetch_add(nanos, Ordering::Relaxed);
    }
}

/// Progress on a terminal (a bar), one line per generation otherwise, or nothing.
struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    total: Option<u64>,
    started: Instant,
    evaluations_at_start: u64,
    interrupted: Arc<AtomicBool>,
}

impl Progress {
    fn new(job: &Job, interrupted: Arc<AtomicBool>) -> Self {
        let total = job.config.stop.max_generations;
        let terminal = std::io::stdout().is_terminal();
        let bar = (!job.quiet && terminal).then(|| {
            let bar = ProgressBar::new(total.unwrap_or(0));
            let style = ProgressStyle::with_template(
                "{spinner} gen {pos}/{len} [{bar:30}] {msg} eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            bar.set_style(style);
            bar.set_position(job.strategy.as_dyn().generation());
            bar
        });
        Self {
            bar,
            lines: !job.quiet && !terminal,
            total,
            started: Instant::now(),
            evaluations_at_start: job.strategy.as_dyn().evaluations(),
            interrupted,
        }
    }

    fn rate(&self, evaluations: u64) -> f64 {
        (evaluations - self.evaluations_at_start) as f64
            / self.started.elapsed().as_secs_f64().max(1e-9)
    }
}

impl Observer for Progress {
    fn on_generation(&mut self, s: &GenerationStats, _: Option<&Individual>) -> ControlFlow<()> {
        let rate = self.rate(s.evaluations);
        if let Some(bar) = &self.bar {
            bar.set_position(s.generation + 1);
            bar.set_message(format!(
                "best {:.2} (viol {:.3}) {:.0} evals/s",
                s.best_cost, s.best_violation, rate
            ));
        } else if self.lines {
            let total = self.total.map_or_else(|| "?".into(), |t| t.to_string());
            let front = match (s.front_size, s.hypervolume) {
                (Some(n), Some(hv)) => format!(" front {n} hypervolume {hv:.6e}"),
                (Some(n), None) => format!(" front {n}"),
                _ => String::new(),
            };
            // A closed stdout stops the lines, not the run.
            self.lines = output::say!(
                "gen {}/{total} best {:.6} viol {:.6} mean {:.6} feasible {:.2} diversity {:.4}{front} evals {} ({:.0}/s)",
                s.generation + 1,
                s.best_cost,
                s.best_violation,
                s.mean_cost,
                s.feasible_fraction,
                s.diversity,
                s.evaluations,
                rate
            )
            .is_ok();
        }
        if self.interrupted.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// `history.csv`: the columns and rows of `gait::HISTORY_COLUMNS`.
fn write_history(path: &Path, stats: &[GenerationStats]) -> Result<()> {
    output::write_atomic(path, |w| {
        writeln!(w, "{}", gait::history_header())?;
        for s in stats {
            writeln!(w, "{}", gait::history_row(s))?;
        }
        Ok(())
    })
}

fn write_checkpoint(job: &Job) -> Result<()> {
    let state = RunCheckpoint::new(
        job.seed,
        job.command.clone(),
        job.config.clone(),
        job.strategy.clone(),
    );
    let json = state.to_json().context("serialising the checkpoint")?;
    output::write_bytes_atomic(&job.out.join("checkpoint.json"), json.as_bytes())?;
    write_history(&job.out.join("history.csv"), job.strategy.as_dyn().stats())
}

/// Writes `best.json` and `best.mcap` (and, for NSGA-II, `pareto.csv`); returns the best
/// gait file.
fn write_best(job: &Job, problem: &gait::GaitProblem) -> Result<Option<GaitFile>> {
    if let Some(front) = job.strategy.front() {
        pareto::write(&job.out.join("pareto.csv"), front, problem)?;
    }
    let strategy = job.strategy.as_dyn();
    let Some(best) = job.config.pick(&job.strategy) else {
        return Ok(None);
    };
    let genome = problem
        .genome(&best.genome)
        .context("the optimiser returned a genome of the wrong length")?;
    let sim = problem.simulator();
    let mut trace = sim.trace_buffer();
    let costs = sim.rollout(&genome, &mut trace)?;
    let gait = GaitFile {
        genome,
        settings: job.config.settings,
        costs: Some(costs),
        provenance: Some(Provenance {
            cpgwalk_version: Some(env!("CARGO_PKG_VERSION").into()),
            seed: Some(job.seed),
            generations: Some(strategy.generation()),
            evaluations: Some(strategy.evaluations()),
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
    output::write_bytes_atomic(&job.out.join("best.json"), gait.to_json().as_bytes())?;
    simulate::write_mcap(&job.out.join("best.mcap"), &trace, &gait)?;
    Ok(Some(gait))
}

/// A run whose every evaluation so far was non-finite (every genome diverged or scored NaN)
/// is an error, not a result: exit 1 before a checkpoint, a history of NaN or a best gait is
/// written.
fn no_finite_evaluation(job: &Job) -> Result<()> {
    let strategy = job.strategy.as_dyn();
    // No evaluation yet (`--generations 0`) is no result either way, not a failure.
    if strategy.evaluations() == 0
        || strategy
            .best()
            .is_some_and(|best| best.evaluation.is_valid())
    {
        return Ok(());
    }
    anyhow::bail!(
        "all {} evaluations were non-finite (every genome's rollout diverged or scored NaN), so \
         there is no result and nothing was written to {} but config.toml: check the bench \
         (settings.bench or --bench, against the bench rows of docs/limits.md), the \
         randomised ranges (randomize.ranges) and settings.dt",
        strategy.evaluations(),
        job.out.display()
    )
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
    let problem = TimedProblem {
        inner: job
            .config
            .problem()
            .map_err(|e| bad_input(e.to_string()))?
            .with_kernel(job.kernel),
        rollout_nanos: AtomicU64::new(0),
    };
    if !job.quiet {
        // A closed stdout (`| head`) loses the lines only: the run goes on.
        let _ = output::say!(
            "cpgwalk evolve: {} on {}{}, seed {}, {} thread(s), kernel {}, output {}",
            job.config.strategy_name(),
            job.config.cost.name(),
            if job.config.constraints {
                " with constraints"
            } else {
                ""
            },
            job.seed,
            job.threads,
            gait::Kernel::choice_name(job.kernel),
            job.out.display()
        );
    }
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = Arc::clone(&interrupted);
        // A second handler cannot be installed (e.g. in tests running several jobs in one
        // process); then Ctrl-C keeps its default behaviour.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let mut progress = Progress::new(&job, Arc::clone(&interrupted));
    let started = Instant::now();
    let evaluations_before = job.strategy.as_dyn().evaluations();
    let limit = job.config.stop.max_generations;
    let reason = loop {
        let generation = job.strategy.as_dyn().generation();
        let mut stop = job.config.stop.clone();
        let segment_end = generation + CHECKPOINT_EVERY;
        stop.max_generations = Some(limit.map_or(segment_end, |l| l.min(segment_end)));
        if let Some(w) = stop.max_wall_time_s.as_mut() {
            *w = (*w - started.elapsed().as_secs_f64()).max(0.0);
        }
        let options = RunOptions {
            threads: job.threads,
            chunk_size: None,
            stop,
        };
        let report = ga::run(job.strategy.as_dyn_mut(), &problem, &options, &mut progress)
            .map_err(|e| anyhow::anyhow!(describe_ga_error(&e)))?;
        no_finite_evaluation(&job)?;
        write_checkpoint(&job)?;
        let done = match report.reason {
            StopReason::Generations => limit.is_some_and(|l| report.generation >= l),
            _ => true,
        };
        if done {
            break report.reason;
        }
    };
    if let Some(bar) = &progress.bar {
        bar.finish_and_clear();
    }
    let best = write_best(&job, &problem.inner)?;
    let wall = started.elapsed().as_secs_f64();
    // Rollout time summed over threads, as a share of the threads' wall time.
    let rollouts = problem.rollout_nanos.load(Ordering::Relaxed) as f64 * 1e-9;
    let rollout_share = rollouts / (wall * job.threads as f64).max(1e-9);
    let evaluations = job.strategy.as_dyn().evaluations() - evaluations_before;
    let printed = if job.quiet {
        Ok(())
    } else {
        summary(
            &job,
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
            job.strategy.as_dyn().generation(),
            job.out.display()
        ))));
    }
    printed?;
    Ok(())
}

/// The run's summary on stdout; a closed stdout is the error.
fn summary(
    job: &Job,
    best: Option<&GaitFile>,
    reason: StopReason,
    evaluations: u64,
    wall: f64,
    rollout_share: f64,
) -> std::io::Result<()> {
    let s = job.strategy.as_dyn();
    output::say!(
        "stopped: {reason:?} after {} generations, {} evaluations",
        s.generation(),
        s.evaluations()
    )?;
    if let Some(c) = best.and_then(|g| g.costs) {
        output::say!(
            "best: J1 = {:.6}  J2 = {:.6}  distance = {:.6} m in {} s  violation = {:.6} ({})",
            c.j1,
            c.j2,
            c.distance,
            job.config.settings.duration,
            c.violation,
            if c.feasible() {
                "feasible"
            } else {
                "infeasible"
            }
        )?;
    }
    if let Some(front) = job.strategy.front() {
        let hv = ga::pareto::hypervolume_2d(&pareto::points(front), gait::PARETO_REFERENCE);
        output::say!(
            "front: {} feasible non-dominated gaits, hypervolume {hv:.6e} against (J1, energy) = ({}, {}); best = lowest J2 at w_E = {}",
            front.len(),
            gait::PARETO_REFERENCE[0],
            gait::PARETO_REFERENCE[1],
            job.config.settings.energy_weight
        )?;
    }
    output::say!(
        "speed: {evaluations} evaluations in {wall:.3} s ({:.0} evaluations/s, {} thread(s), \
         kernel {}); rollouts {:.1} % of the threads' time, {:.3} ms of thread time each",
        evaluations as f64 / wall.max(1e-9),
        job.threads,
        gait::Kernel::choice_name(job.kernel),
        100.0 * rollout_share,
        1e3 * rollout_share * wall * job.threads as f64 / (evaluations.max(1) as f64)
    )?;
    let files: Vec<String> = [
        "best.json",
        "best.mcap",
        "pareto.csv",
        "history.csv",
        "checkpoint.json",
        "config.toml",
    ]
    .iter()
    .map(|name| job.out.join(name))
    .filter(|path| path.exists())
    .map(|path| path.display().to_string())
    .collect();
    output::say!("files: {}", files.join(" "))?;
    if best.is_some() {
        output::say!(
            "next: cpgwalk simulate --params {}/best.json --csv gait.csv",
            job.out.display()
        )?;
    }
    Ok(())
}
