//! [`run`]: the convenience loop over ask/tell that evaluates with a rayon
//! pool, notifies an observer and checks the stop criteria.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::stop::Progress;
use crate::{
    Evaluation, GaError, Individual, Observer, ParallelEvaluator, Problem, StopCriteria,
    StopReason, Strategy,
};

/// How [`run`] evaluates and when it stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunOptions {
    /// Evaluation threads, `>= 1` (default 1). Results are bit-identical
    /// whatever the count.
    pub threads: usize,
    /// Genomes per rayon task; `None` (default) cuts each batch into
    /// `threads` contiguous chunks.
    pub chunk_size: Option<usize>,
    /// When to stop (default: after 100 generations).
    pub stop: StopCriteria,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            threads: 1,
            chunk_size: None,
            stop: StopCriteria::default(),
        }
    }
}

/// What [`run`] did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// Why it stopped.
    pub reason: StopReason,
    /// Generations run by this call.
    pub generations_run: u64,
    /// The strategy's generation count at the end.
    pub generation: u64,
    /// The strategy's evaluation count at the end.
    pub evaluations: u64,
    /// The best individual so far.
    pub best: Option<Individual>,
}

/// Runs `strategy` on `problem`: ask, evaluate in parallel, tell, notify
/// `observer`, until a criterion of `options.stop` holds (checked before
/// every generation, so a strategy already past a limit returns at once).
///
/// # Errors
/// [`GaError::NoStopCriterion`] and the other errors of
/// [`StopCriteria::validate`]; [`GaError::DimensionMismatch`] if the problem's
/// dimension differs from the strategy's; [`GaError::ZeroThreads`],
/// [`GaError::ZeroChunkSize`] or [`GaError::ThreadPool`] for the pool.
pub fn run<S, P>(
    strategy: &mut S,
    problem: &P,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunReport, GaError>
where
    S: Strategy + ?Sized,
    P: Problem + Sync + ?Sized,
{
    options.stop.validate()?;
    let expected = strategy.bounds().len();
    for got in [problem.dimension(), problem.bounds().len()] {
        if got != expected {
            return Err(GaError::DimensionMismatch { expected, got });
        }
    }
    let mut evaluator = ParallelEvaluator::new(options.threads)?;
    if let Some(chunk) = options.chunk_size {
        evaluator = evaluator.with_chunk_size(chunk)?;
    }
    run_with(strategy, options, observer, |genomes, out| {
        evaluator.evaluate_same_len(problem, genomes, out);
    })
}

/// The loop of [`run`] with a caller-supplied batch evaluator instead of a
/// [`Problem`] and a pool: `evaluate(genomes, out)` must fill `out[i]` for
/// `genomes[i]` (`out` comes filled with [`Evaluation::INVALID`]).
///
/// For evaluators that are not `Sync` or live elsewhere (a Python callable,
/// the physical bench): `options.threads` and `options.chunk_size` are not
/// used. To abort from inside, leave NaNs and have the observer break.
///
/// # Errors
/// [`GaError::NoStopCriterion`] and the other errors of
/// [`StopCriteria::validate`].
pub fn run_with<S, F>(
    strategy: &mut S,
    options: &RunOptions,
    observer: &mut dyn Observer,
    mut evaluate: F,
) -> Result<RunReport, GaError>
where
    S: Strategy + ?Sized,
    F: FnMut(&[Vec<f64>], &mut [Evaluation]),
{
    options.stop.validate()?;
    let start = Instant::now();
    let mut evaluations = Vec::new();
    let mut generations_run = 0;
    let reason = loop {
        let progress = Progress {
            generation: strategy.generation(),
            evaluations: strategy.evaluations(),
            best_feasible_cost: strategy
                .best()
                .filter(|b| b.evaluation.is_feasible())
                .map(|b| b.evaluation.cost),
            generations_since_improvement: strategy.generations_since_improvement(),
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        if let Some(reason) = options.stop.check(&progress) {
            break reason;
        }
        let genomes = strategy.ask();
        evaluations.clear();
        evaluations.resize(genomes.len(), Evaluation::INVALID);
        evaluate(genomes, &mut evaluations);
        let stats = strategy.tell(&evaluations)?.clone();
        generations_run += 1;
        if observer.on_generation(&stats, strategy.best()).is_break() {
            break StopReason::Observer;
        }
    };
    let report = RunReport {
        reason,
        generations_run,
        generation: strategy.generation(),
        evaluations: strategy.evaluations(),
        best: strategy.best().cloned(),
    };
    observer.on_finish(&report);
    Ok(report)
}
