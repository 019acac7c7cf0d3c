//! The [`Strategy`] trait shared by the GA, CMA-ES, NSGA-II, MAP-Elites and
//! CMA-ME, the
//! [`StrategyConfig`] that picks one, and [`AnyStrategy`], any of them behind
//! one type (for the CLI, Python and checkpoints).

use serde::{Deserialize, Serialize};

use crate::{
    Archive, Bound, CmaEs, CmaEsConfig, CmaMe, CmaMeConfig, Evaluation, Ga, GaConfig, GaError,
    GenerationStats, Individual, MapElites, MapElitesConfig, Nsga2, Nsga2Config, Observer, Problem,
    QdGeneration, RunOptions, RunReport,
};

/// An optimiser driven by ask/tell.
///
/// One generation is: [`ask`](Strategy::ask) for a batch of genomes, evaluate
/// them anywhere (in-process, Python, a cluster, the physical bench), then
/// [`tell`](Strategy::tell) their evaluations in the same order.
/// [`run`](Strategy::run) does this loop with a rayon pool.
///
/// All randomness comes from the strategy's own seeded RNG and is drawn in
/// `ask`, so results depend only on the seed and the evaluations told.
pub trait Strategy {
    /// The gene bounds the strategy searches.
    fn bounds(&self) -> &[Bound];

    /// The next batch of genomes to evaluate, each inside the bounds.
    ///
    /// Calling `ask` again before `tell` returns the same batch (nothing is
    /// drawn twice), so an outside evaluator that lost a batch can ask again.
    fn ask(&mut self) -> &[Vec<f64>];

    /// Takes the evaluations of the batch from [`ask`](Strategy::ask), in
    /// order, and closes the generation, returning its statistics.
    ///
    /// # Errors
    /// [`GaError::NothingAsked`] if no batch is pending, or
    /// [`GaError::WrongEvaluationCount`] if `evaluations.len()` differs from
    /// the batch size (the batch stays pending).
    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError>;

    /// The best individual told so far, `None` before the first `tell`.
    fn best(&self) -> Option<&Individual>;

    /// Generations completed (number of successful `tell`s).
    fn generation(&self) -> u64;

    /// Evaluations told so far.
    fn evaluations(&self) -> u64;

    /// Statistics of every completed generation, oldest first.
    fn stats(&self) -> &[GenerationStats];

    /// The current population: the GA's evaluated population, the last
    /// batch CMA-ES, MAP-Elites or CMA-ME sampled, or NSGA-II's parents
    /// (best first), with evaluations. Empty before the first `tell`.
    fn population(&self) -> &[Individual];

    /// Generations since the best so far last improved.
    fn generations_since_improvement(&self) -> u64;

    /// Runs ask → evaluate (rayon pool) → tell → observe until a stop
    /// criterion is met. See [`run`](crate::run).
    ///
    /// # Errors
    /// As [`run`](crate::run).
    fn run<P: Problem + Sync + ?Sized>(
        &mut self,
        problem: &P,
        options: &RunOptions,
        observer: &mut dyn Observer,
    ) -> Result<RunReport, GaError>
    where
        Self: Sized,
    {
        crate::run(self, problem, options, observer)
    }
}

/// Which strategy to use and its settings.
///
/// Serialised with a `kind` tag, so in TOML one setting switches strategy:
///
/// ```toml
/// kind = "cma_es"     # or "ga", "nsga2", "map_elites", "cma_me"
/// initial_sigma = 0.3 # any field left out takes its default
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StrategyConfig {
    /// The real-coded genetic algorithm.
    Ga(GaConfig),
    /// CMA-ES with optional IPOP restarts.
    CmaEs(CmaEsConfig),
    /// NSGA-II, for several objectives ([`Evaluation::multi`]).
    Nsga2(Nsga2Config),
    /// MAP-Elites, a map of good genomes over measures
    /// ([`Evaluation::with_measures`]).
    MapElites(MapElitesConfig),
    /// CMA-MAE (CMA-ME with `learning_rate = 1`), a map of good genomes
    /// over measures, searched by CMA-ES emitters.
    CmaMe(CmaMeConfig),
}

impl Default for StrategyConfig {
    /// The GA with its defaults.
    fn default() -> Self {
        Self::Ga(GaConfig::default())
    }
}

/// The optimisers by name: the `kind` of a [`StrategyConfig`] (TOML, checkpoints), the
/// CLI's `--strategy` and Python's `strategy=`, all from this one list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StrategyKind {
    /// The real-coded genetic algorithm.
    Ga,
    /// CMA-ES with IPOP restarts.
    CmaEs,
    /// NSGA-II, for several objectives.
    Nsga2,
    /// MAP-Elites, for a map of genomes over measures.
    MapElites,
    /// CMA-MAE / CMA-ME, for a map of genomes over measures.
    CmaMe,
}

impl StrategyKind {
    /// The optimisers of one best genome (or one front), which need no
    /// measures, in the order they are listed to users.
    pub const ALL: [Self; 3] = [Self::Ga, Self::CmaEs, Self::Nsga2];

    /// The quality-diversity optimisers, whose problems must fill
    /// [`Evaluation::measures`]. Kept out of [`ALL`](Self::ALL) so that
    /// callers listing `ALL` offer only what runs on a problem without
    /// measures; [`from_name`](Self::from_name) knows them.
    pub const QUALITY_DIVERSITY: [Self; 2] = [Self::MapElites, Self::CmaMe];

    /// Its name: `"ga"`, `"cma_es"`, `"nsga2"`, `"map_elites"`, `"cma_me"` (the
    /// `kind` tag of [`StrategyConfig`]).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ga => "ga",
            Self::CmaEs => "cma_es",
            Self::Nsga2 => "nsga2",
            Self::MapElites => "map_elites",
            Self::CmaMe => "cma_me",
        }
    }

    /// Other spellings accepted for it (`"cma-es"`, `"cmaes"`, `"map-elites"`,
    /// `"cma-me"`, `"cma_mae"`, `"cma-mae"`).
    #[must_use]
    pub const fn aliases(self) -> &'static [&'static str] {
        match self {
            Self::CmaEs => &["cma-es", "cmaes"],
            Self::MapElites => &["map-elites"],
            Self::CmaMe => &["cma-me", "cma_mae", "cma-mae"],
            Self::Ga | Self::Nsga2 => &[],
        }
    }

    /// One line on what it is.
    #[must_use]
    pub const fn description(self) -> &'static str {
        match self {
            Self::Ga => "the real-coded genetic algorithm",
            Self::CmaEs => "CMA-ES with IPOP restarts",
            Self::Nsga2 => "NSGA-II, for several objectives",
            Self::MapElites => "MAP-Elites, a map of good genomes over measures",
            Self::CmaMe => {
                "CMA-MAE (CMA-ME at learning_rate = 1), a map of good genomes over measures, by CMA-ES emitters"
            }
        }
    }

    /// The optimiser called `name` (its [`name`](Self::name) or an [alias](Self::aliases)),
    /// of [`ALL`](Self::ALL) or [`QUALITY_DIVERSITY`](Self::QUALITY_DIVERSITY).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .chain(Self::QUALITY_DIVERSITY)
            .find(|k| k.name() == name || k.aliases().contains(&name))
    }
}

impl StrategyConfig {
    /// Which optimiser it configures.
    #[must_use]
    pub const fn kind(&self) -> StrategyKind {
        match self {
            Self::Ga(_) => StrategyKind::Ga,
            Self::CmaEs(_) => StrategyKind::CmaEs,
            Self::Nsga2(_) => StrategyKind::Nsga2,
            Self::MapElites(_) => StrategyKind::MapElites,
            Self::CmaMe(_) => StrategyKind::CmaMe,
        }
    }

    /// Checks the settings (without bounds).
    ///
    /// # Errors
    /// As [`GaConfig::validate`], [`CmaEsConfig::validate`],
    /// [`Nsga2Config::validate`], [`MapElitesConfig::validate`] or
    /// [`CmaMeConfig::validate`].
    pub fn validate(&self) -> Result<(), GaError> {
        match self {
            Self::Ga(c) => c.validate(),
            Self::CmaEs(c) => c.validate(),
            Self::Nsga2(c) => c.validate(),
            Self::MapElites(c) => c.validate(),
            Self::CmaMe(c) => c.validate(),
        }
    }

    /// Builds the chosen strategy over `bounds`, seeded with `seed`.
    ///
    /// # Errors
    /// As [`Ga::new`], [`CmaEs::new`], [`Nsga2::new`], [`MapElites::new`] or
    /// [`CmaMe::new`].
    pub fn build(&self, bounds: Vec<Bound>, seed: u64) -> Result<AnyStrategy, GaError> {
        Ok(match self {
            Self::Ga(c) => AnyStrategy::Ga(Ga::new(c.clone(), bounds, seed)?),
            Self::CmaEs(c) => AnyStrategy::CmaEs(CmaEs::new(c.clone(), bounds, seed)?),
            Self::Nsga2(c) => AnyStrategy::Nsga2(Nsga2::new(c.clone(), bounds, seed)?),
            Self::MapElites(c) => AnyStrategy::MapElites(MapElites::new(c.clone(), bounds, seed)?),
            Self::CmaMe(c) => AnyStrategy::CmaMe(CmaMe::new(c.clone(), bounds, seed)?),
        })
    }
}

/// Any strategy, serialisable as a whole (a checkpoint).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnyStrategy {
    /// A genetic algorithm.
    Ga(Ga),
    /// A CMA-ES.
    CmaEs(CmaEs),
    /// An NSGA-II (its front: [`AnyStrategy::front`]).
    Nsga2(Nsga2),
    /// A MAP-Elites (its archive: [`AnyStrategy::archive`]).
    MapElites(MapElites),
    /// A CMA-ME (its archive: [`AnyStrategy::archive`]).
    CmaMe(CmaMe),
}

impl AnyStrategy {
    /// The strategy as a trait object.
    #[must_use]
    pub fn as_dyn(&self) -> &dyn Strategy {
        match self {
            Self::Ga(s) => s,
            Self::CmaEs(s) => s,
            Self::Nsga2(s) => s,
            Self::MapElites(s) => s,
            Self::CmaMe(s) => s,
        }
    }

    /// The strategy as a mutable trait object.
    pub fn as_dyn_mut(&mut self) -> &mut dyn Strategy {
        match self {
            Self::Ga(s) => s,
            Self::CmaEs(s) => s,
            Self::Nsga2(s) => s,
            Self::MapElites(s) => s,
            Self::CmaMe(s) => s,
        }
    }

    /// NSGA-II's archive of feasible non-dominated solutions
    /// ([`Nsga2::front`]); `None` for the single-objective strategies.
    #[must_use]
    pub fn front(&self) -> Option<&[Individual]> {
        match self {
            Self::Nsga2(s) => Some(s.front()),
            Self::Ga(_) | Self::CmaEs(_) | Self::MapElites(_) | Self::CmaMe(_) => None,
        }
    }

    /// The quality-diversity strategies' map of elites ([`MapElites::archive`],
    /// [`CmaMe::archive`]); `None` for the others.
    #[must_use]
    pub fn archive(&self) -> Option<&Archive> {
        match self {
            Self::MapElites(s) => Some(s.archive()),
            Self::CmaMe(s) => Some(s.archive()),
            Self::Ga(_) | Self::CmaEs(_) | Self::Nsga2(_) => None,
        }
    }

    /// The quality-diversity strategies' archive after every generation
    /// ([`MapElites::qd_history`], [`CmaMe::qd_history`]); `None` for the
    /// others.
    #[must_use]
    pub fn qd_history(&self) -> Option<&[QdGeneration]> {
        match self {
            Self::MapElites(s) => Some(s.qd_history()),
            Self::CmaMe(s) => Some(s.qd_history()),
            Self::Ga(_) | Self::CmaEs(_) | Self::Nsga2(_) => None,
        }
    }

    /// Serialises the whole state to a JSON checkpoint (see [`Checkpoint`]).
    ///
    /// # Errors
    /// [`GaError::Checkpoint`] if serialisation fails.
    pub fn to_json(&self) -> Result<String, GaError> {
        let checkpoint = CheckpointRef {
            format: CHECKPOINT_FORMAT,
            strategy: self,
        };
        serde_json::to_string(&checkpoint).map_err(|e| GaError::Checkpoint(e.to_string()))
    }

    /// Restores a strategy from [`to_json`](AnyStrategy::to_json) output; it
    /// continues exactly as the original would have.
    ///
    /// # Errors
    /// [`GaError::Checkpoint`] if the JSON is malformed, of another format
    /// version, or inconsistent; or the configuration errors of the strategy.
    pub fn from_json(json: &str) -> Result<Self, GaError> {
        let checkpoint: Checkpoint =
            serde_json::from_str(json).map_err(|e| GaError::Checkpoint(e.to_string()))?;
        checkpoint.into_strategy()
    }

    /// Checks a deserialised state for consistency.
    ///
    /// # Errors
    /// As [`Ga::validate_state`], [`CmaEs::validate_state`],
    /// [`Nsga2::validate_state`], [`MapElites::validate_state`] or
    /// [`CmaMe::validate_state`].
    pub fn validate_state(&self) -> Result<(), GaError> {
        match self {
            Self::Ga(s) => s.validate_state(),
            Self::CmaEs(s) => s.validate_state(),
            Self::Nsga2(s) => s.validate_state(),
            Self::MapElites(s) => s.validate_state(),
            Self::CmaMe(s) => s.validate_state(),
        }
    }
}

/// Version of the checkpoint layout written by [`AnyStrategy::to_json`].
pub const CHECKPOINT_FORMAT: u32 = 1;

/// A checkpoint: a format version and the whole strategy state.
///
/// JSON floats round-trip bit-exactly (this crate enables serde_json's
/// `float_roundtrip`); NaN and infinities are written as strings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Layout version, [`CHECKPOINT_FORMAT`] when written by this crate.
    pub format: u32,
    /// The strategy state.
    pub strategy: AnyStrategy,
}

impl Checkpoint {
    /// Checks the format version and the state, and returns the strategy.
    ///
    /// # Errors
    /// [`GaError::Checkpoint`] for another format version or an inconsistent
    /// state.
    pub fn into_strategy(self) -> Result<AnyStrategy, GaError> {
        if self.format != CHECKPOINT_FORMAT {
            return Err(GaError::Checkpoint(format!(
                "checkpoint format {} is not supported: this build reads format {CHECKPOINT_FORMAT}",
                self.format
            )));
        }
        self.strategy.validate_state()?;
        Ok(self.strategy)
    }
}

#[derive(Serialize)]
struct CheckpointRef<'a> {
    format: u32,
    strategy: &'a AnyStrategy,
}

macro_rules! delegate {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            AnyStrategy::Ga($s) => $e,
            AnyStrategy::CmaEs($s) => $e,
            AnyStrategy::Nsga2($s) => $e,
            AnyStrategy::MapElites($s) => $e,
            AnyStrategy::CmaMe($s) => $e,
        }
    };
}

impl Strategy for AnyStrategy {
    fn bounds(&self) -> &[Bound] {
        delegate!(self, s => s.bounds())
    }
    fn ask(&mut self) -> &[Vec<f64>] {
        delegate!(self, s => s.ask())
    }
    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError> {
        delegate!(self, s => s.tell(evaluations))
    }
    fn best(&self) -> Option<&Individual> {
        delegate!(self, s => s.best())
    }
    fn generation(&self) -> u64 {
        delegate!(self, s => s.generation())
    }
    fn evaluations(&self) -> u64 {
        delegate!(self, s => s.evaluations())
    }
    fn stats(&self) -> &[GenerationStats] {
        delegate!(self, s => s.stats())
    }
    fn population(&self) -> &[Individual] {
        delegate!(self, s => s.population())
    }
    fn generations_since_improvement(&self) -> u64 {
        delegate!(self, s => s.generations_since_improvement())
    }
}

/// What every [`Strategy::tell`] checks first: a batch is pending (`asked`) and `evaluations`
/// has one entry per genome of it (`pending`).
///
/// # Errors
/// [`GaError::NothingAsked`] or [`GaError::WrongEvaluationCount`].
pub(crate) fn check_told(
    asked: bool,
    pending: usize,
    evaluations: &[Evaluation],
) -> Result<(), GaError> {
    if !asked {
        return Err(GaError::NothingAsked);
    }
    if evaluations.len() != pending {
        return Err(GaError::WrongEvaluationCount {
            expected: pending,
            got: evaluations.len(),
        });
    }
    Ok(())
}
