//! An evolution run's mechanics apart from any command line: its segments between checkpoints
//! ([`CHECKPOINT_EVERY`], [`segment_stop`], [`segment_done`]), the rule that a run of only
//! non-finite evaluations has no result ([`check_finite`]), the best gait with the run's
//! provenance ([`provenance`], [`best_gait`]: `best.json`'s content), and the gait problem timed
//! ([`TimedProblem`]: how much of the run the rollouts were). The CLI's `evolve` writes the
//! files; Python's `Optimizer` builds the same provenance.

use std::string::{String, ToString};
use std::time::Instant;
use std::vec::Vec;

use core::sync::atomic::{AtomicU64, Ordering};

use crate::GaitError;
use crate::file::{GaitFile, Provenance};
use crate::problem::{EvolveConfig, GaitProblem};
use crate::trace::Trace;

/// Generations between checkpoints.
pub const CHECKPOINT_EVERY: u64 = 10;

/// The stop criteria of the segment that starts at `generation`: the run's `stop`, ending at
/// most [`CHECKPOINT_EVERY`] generations later, with the wall time left after `elapsed_s`.
pub fn segment_stop(stop: &ga::StopCriteria, generation: u64, elapsed_s: f64) -> ga::StopCriteria {
    let mut segment = stop.clone();
    let end = generation + CHECKPOINT_EVERY;
    segment.max_generations = Some(stop.max_generations.map_or(end, |l| l.min(end)));
    if let Some(w) = segment.max_wall_time_s.as_mut() {
        *w = (*w - elapsed_s).max(0.0);
    }
    segment
}

/// Whether a segment that stopped for `reason` at `generation` ends the run whose generation
/// limit is `limit`: any reason but the segment's own generation limit does.
pub fn segment_done(reason: ga::StopReason, generation: u64, limit: Option<u64>) -> bool {
    match reason {
        ga::StopReason::Generations => limit.is_some_and(|l| generation >= l),
        _ => true,
    }
}

/// A run whose every evaluation so far was non-finite (every genome diverged or scored NaN).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "all {evaluations} evaluations were non-finite (every genome's rollout diverged or scored \
     NaN), so there is no result"
)]
pub struct NoFiniteEvaluation {
    /// The evaluations so far.
    pub evaluations: u64,
}

/// Whether the run so far has a result: no evaluation yet (`--generations 0`) is no result
/// either way, not a failure; evaluations of which none was finite are.
///
/// # Errors
/// [`NoFiniteEvaluation`].
pub fn check_finite(strategy: &ga::AnyStrategy) -> Result<(), NoFiniteEvaluation> {
    let s = strategy.as_dyn();
    if s.evaluations() == 0 || s.best().is_some_and(|best| best.evaluation.is_valid()) {
        return Ok(());
    }
    Err(NoFiniteEvaluation {
        evaluations: s.evaluations(),
    })
}

/// The provenance of a gait from the run `config` with `seed`, as `strategy` stands now:
/// this version, the generations and evaluations, the cost, constraints and optimiser, the
/// command line (`None` from Python) and the time.
pub fn provenance(
    seed: u64,
    command: Option<Vec<String>>,
    config: &EvolveConfig,
    strategy: &ga::AnyStrategy,
) -> Provenance {
    let s = strategy.as_dyn();
    Provenance {
        cpgwalk_version: Some(env!("CARGO_PKG_VERSION").to_string()),
        seed: Some(seed),
        generations: Some(s.generation()),
        evaluations: Some(s.evaluations()),
        cost: Some(config.cost.name().to_string()),
        constraints: Some(config.constraints),
        strategy: Some(config.strategy_name().to_string()),
        command,
        created_unix: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .ok()
            .map(|d| d.as_secs()),
    }
}

/// Why the best gait cannot be had.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BestGaitError {
    /// The optimiser's genome does not fit the problem's layout.
    #[error("the optimiser returned a genome of the wrong length ({0} genes)")]
    WrongLength(usize),
    /// Its rollout failed.
    #[error(transparent)]
    Rollout(#[from] GaitError),
}

/// The run's best gait (`config.pick`: the optimiser's best, or NSGA-II's lowest-J2 front
/// member) simulated again on `problem`, with its costs and provenance, and its trace; `None`
/// before any result.
///
/// # Errors
/// A [`BestGaitError`].
pub fn best_gait(
    config: &EvolveConfig,
    strategy: &ga::AnyStrategy,
    problem: &GaitProblem,
    seed: u64,
    command: Option<Vec<String>>,
) -> Result<Option<(GaitFile, Trace)>, BestGaitError> {
    let Some(best) = config.pick(strategy) else {
        return Ok(None);
    };
    let genome = problem
        .genome(&best.genome)
        .ok_or(BestGaitError::WrongLength(best.genome.len()))?;
    let sim = problem.simulator();
    let mut trace = sim.trace_buffer();
    let costs = sim.rollout(&genome, &mut trace)?;
    let gait = GaitFile {
        genome,
        settings: config.settings,
        costs: Some(costs),
        provenance: Some(provenance(seed, command, config, strategy)),
    };
    Ok(Some((gait, trace)))
}

/// The gait problem, timing the batched rollouts so a run can say how much of it they were
/// (everything else — the optimiser, I/O, logging, progress — is overhead).
#[derive(Debug)]
pub struct TimedProblem {
    /// The problem.
    pub inner: GaitProblem,
    rollout_nanos: AtomicU64,
}

impl TimedProblem {
    /// `inner`, timed from now.
    pub fn new(inner: GaitProblem) -> Self {
        Self {
            inner,
            rollout_nanos: AtomicU64::new(0),
        }
    }

    /// The batched rollouts' time so far, summed over threads (s).
    pub fn rollout_seconds(&self) -> f64 {
        self.rollout_nanos.load(Ordering::Relaxed) as f64 * 1e-9
    }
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
