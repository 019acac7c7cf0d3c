//! A repertoire run (`cpgwalk repertoire`: a quality-diversity map of gaits over descriptors)
//! apart from the command line: the rules its configuration is built by
//! ([`repertoire_config`]), its segments between checkpoints ([`segment_stop`]), its
//! checkpoint resumed ([`resume`]), and its best elite as a gait
//! file ([`best_gait`]) and as figures ([`BestElite`]). Its archive's file is
//! [`crate::archive_file`].

use std::string::String;
use std::vec::Vec;

use crate::file::GaitFile;
use crate::problem::{EvolveConfig, GaitProblem};
use crate::run::{BestGaitError, provenance};
use crate::{ConfigError, Descriptor, GaitError, Objective, ResumedRun, RunCheckpoint};

/// Generations between a repertoire run's progress lines and checkpoints.
pub const SEGMENT: u64 = 50;

/// The stop criteria of the segment that starts at `generation`: the run's `stop`, ending at
/// most [`SEGMENT`] generations later (whether it ends the run: `run::segment_done`).
pub fn segment_stop(stop: &ga::StopCriteria, generation: u64) -> ga::StopCriteria {
    let mut segment = stop.clone();
    segment.max_generations = stop.max_generations.map(|l| l.min(generation + SEGMENT));
    segment
}

/// Why a repertoire's configuration cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RepertoireError {
    /// The optimiser does not keep a map.
    #[error("{0}: expected cma_me or map_elites")]
    Strategy(&'static str),
    /// The cells per descriptor give no map, or more cells than an archive may have.
    #[error(
        "{cells} cells per descriptor: give at least 1 and at most {} cells in all \
         ({descriptors} descriptors)",
        ga::MAX_ARCHIVE_CELLS
    )]
    Cells {
        /// Cells per descriptor.
        cells: usize,
        /// Descriptors.
        descriptors: usize,
    },
    /// The checkpoint is not a repertoire's (an evolution's).
    #[error("not a repertoire")]
    NotRepertoire,
    /// The configuration or the checkpoint is not valid.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// `base` (a configuration file's, or the default) made a repertoire's: the quality-diversity
/// optimiser `kind`, a map of `cells` per descriptor over `descriptors`, the cost J1, and a
/// budget of `evaluations`; validated.
///
/// # Errors
/// A [`RepertoireError`]: an optimiser without a map, too few or too many cells, a
/// configuration out of its limits.
pub fn repertoire_config(
    base: EvolveConfig,
    kind: ga::StrategyKind,
    descriptors: Vec<Descriptor>,
    cells: usize,
    evaluations: u64,
) -> Result<EvolveConfig, RepertoireError> {
    if !ga::StrategyKind::QUALITY_DIVERSITY.contains(&kind) {
        return Err(RepertoireError::Strategy(kind.name()));
    }
    let count = descriptors.len();
    let in_all = u32::try_from(count)
        .ok()
        .and_then(|d| cells.checked_pow(d))
        .filter(|&n| cells >= 1 && n <= ga::MAX_ARCHIVE_CELLS);
    if in_all.is_none() {
        return Err(RepertoireError::Cells {
            cells,
            descriptors: count,
        });
    }
    let mut config = EvolveConfig {
        cost: Objective::J1,
        strategy: crate::strategy_config(kind),
        ..base
    }
    .with_descriptors(descriptors, cells);
    config.stop = ga::StopCriteria {
        max_generations: Some(evaluations.min(crate::limits::MAX_GENERATIONS)),
        max_evaluations: Some(evaluations),
        ..ga::StopCriteria::default()
    };
    config.validate()?;
    Ok(config)
}

/// The repertoire run a checkpoint's JSON resumes, its budget set to `evaluations` if given
/// (a run continued further), validated.
///
/// # Errors
/// A checkpoint that is not valid, or not a repertoire's.
pub fn resume(text: &str, evaluations: Option<u64>) -> Result<ResumedRun, RepertoireError> {
    let mut state = RunCheckpoint::from_json(text)?;
    if let Some(n) = evaluations {
        state.config.stop.max_evaluations = Some(n);
        state.config.stop.max_generations = Some(n.min(crate::limits::MAX_GENERATIONS));
    }
    let run = state.validate()?;
    if run.strategy.archive().is_none() || run.config.descriptors.is_empty() {
        return Err(RepertoireError::NotRepertoire);
    }
    Ok(run)
}

/// `best.json` of a repertoire: the archive's best elite simulated again on `problem`, with
/// its costs and the run's provenance; `None` while the archive is empty.
///
/// # Errors
/// A [`BestGaitError`].
pub fn best_gait(
    config: &EvolveConfig,
    strategy: &ga::AnyStrategy,
    problem: &GaitProblem,
    seed: u64,
    command: Option<Vec<String>>,
) -> Result<Option<GaitFile>, BestGaitError> {
    let Some(best) = strategy.archive().and_then(ga::Archive::best) else {
        return Ok(None);
    };
    let genome = problem
        .genome(&best.genome)
        .ok_or(BestGaitError::WrongLength(best.genome.len()))?;
    let costs = problem.simulator().score(&genome)?;
    Ok(Some(GaitFile {
        genome,
        settings: config.settings,
        costs: Some(costs),
        provenance: Some(provenance(seed, command, config, strategy)),
    }))
}

/// The best elite's figures, as `cpgwalk inspect` shows them.
#[derive(Debug, Clone, PartialEq)]
pub struct BestElite {
    /// Its cell.
    pub cell: usize,
    /// Its cost (J1).
    pub cost: f64,
    /// The distance it walks, simulated again (m; `NaN` where it cannot be).
    pub distance: f64,
    /// Each descriptor and its value.
    pub measures: Vec<(Descriptor, f64)>,
}

impl BestElite {
    /// The best elite of the repertoire `config` and `strategy` hold; `None` while its
    /// archive is empty.
    ///
    /// # Errors
    /// A configuration whose problem cannot be built.
    pub fn of(
        config: &EvolveConfig,
        strategy: &ga::AnyStrategy,
    ) -> Result<Option<Self>, GaitError> {
        let Some(best) = strategy.archive().and_then(ga::Archive::best) else {
            return Ok(None);
        };
        let problem = config.problem()?;
        let distance = problem
            .genome(&best.genome)
            .and_then(|g| problem.simulator().score(&g).ok())
            .map_or(f64::NAN, |c| c.distance);
        Ok(Some(Self {
            cell: best.cell,
            cost: best.evaluation.cost,
            distance,
            measures: config
                .descriptors
                .iter()
                .copied()
                .zip(best.evaluation.measures.as_slice().iter().copied())
                .collect(),
        }))
    }
}
