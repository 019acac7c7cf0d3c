//! What `cpgwalk evolve` prints: the progress (a bar on a terminal, one line per generation
//! otherwise, or nothing with `--quiet`), which also passes Ctrl-C on to the optimiser, and
//! the run's summary at the end. Every line goes through `output::say!`, so a closed stdout
//! stops the lines, not the run.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use ga::{AnyStrategy, GenerationStats, Individual, Observer, StopReason};
use gait::EvolveConfig;
use gait::file::GaitFile;
use indicatif::{ProgressBar, ProgressStyle};

use crate::{output, pareto};

/// The run as its lines describe it (and as `evolve.rs` runs it).
pub(crate) struct Run {
    /// The output directory.
    pub out: PathBuf,
    /// The configuration.
    pub config: EvolveConfig,
    /// The optimiser, as it stands.
    pub strategy: AnyStrategy,
    /// The evaluation threads.
    pub threads: usize,
    /// The batched kernel rollouts run on (`None`: one genome at a time).
    pub kernel: Option<gait::Kernel>,
    /// Whether nothing is printed.
    pub quiet: bool,
}

/// Progress on a terminal (a bar), one line per generation otherwise, or nothing.
pub(crate) struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    total: Option<u64>,
    started: Instant,
    evaluations_at_start: u64,
    interrupted: Arc<AtomicBool>,
}

impl Progress {
    pub(crate) fn new(job: &Run, interrupted: Arc<AtomicBool>) -> Self {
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

    /// Clears the bar, if there is one.
    pub(crate) fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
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

/// The run's summary on stdout; a closed stdout is the error.
pub(crate) fn summary(
    job: &Run,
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
