//! The crate's error type: every bad configuration, bad bound or misuse of the
//! ask/tell protocol is reported as a [`GaError`] variant, never as a panic.

use thiserror::Error;

/// Everything that can go wrong when configuring or driving a strategy.
///
/// Messages say what was wrong and what would be valid, so they can be shown to
/// a user as they are (for example by the CLI when a TOML file is bad).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GaError {
    /// No bounds were given: the genome would have no genes.
    #[error("the bounds are empty: give at least one gene bound")]
    EmptyBounds,

    /// A bound has a NaN or infinite end.
    #[error(
        "bound of gene {gene} is not finite (min = {min}, max = {max}): both ends must be finite numbers"
    )]
    NonFiniteBound {
        /// Index of the gene.
        gene: usize,
        /// The lower end as given.
        min: f64,
        /// The upper end as given.
        max: f64,
    },

    /// A bound has `min > max`.
    #[error("bound of gene {gene} has min = {min} > max = {max}: min must be <= max")]
    InvertedBound {
        /// Index of the gene.
        gene: usize,
        /// The lower end as given.
        min: f64,
        /// The upper end as given.
        max: f64,
    },

    /// A log-scale bound does not lie strictly above zero.
    #[error(
        "bound of gene {gene} is log-scale but min = {min}: a log-scale bound needs 0 < min <= max"
    )]
    NonPositiveLogBound {
        /// Index of the gene.
        gene: usize,
        /// The lower end as given.
        min: f64,
    },

    /// The population (GA) or offspring count (CMA-ES) is below two.
    #[error("population = {population} is too small: it must be at least 2")]
    PopulationTooSmall {
        /// The population size as given.
        population: usize,
    },

    /// The population (GA) or offspring count (CMA-ES) is above [`MAX_POPULATION`](crate::MAX_POPULATION).
    #[error(
        "population = {population} is too large: at most {max} individuals per generation (each is held in memory and in every checkpoint)"
    )]
    PopulationTooLarge {
        /// The population size as given.
        population: usize,
        /// The limit, [`MAX_POPULATION`](crate::MAX_POPULATION).
        max: usize,
    },

    /// A numeric parameter is NaN, infinite or outside its valid range.
    #[error("{name} = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// The parameter's name as it appears in the configuration.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The valid range, in words.
        expected: &'static str,
    },

    /// The tournament size is zero or larger than the population.
    #[error("tournament size = {size} is invalid: expected 1 <= size <= population ({population})")]
    TournamentSize {
        /// The tournament size as given.
        size: usize,
        /// The population size.
        population: usize,
    },

    /// Elitism would keep the whole population, leaving no room for offspring.
    #[error("elitism = {elitism} is invalid: expected elitism < population ({population})")]
    ElitismTooLarge {
        /// The number of elites as given.
        elitism: usize,
        /// The population size.
        population: usize,
    },

    /// The number of threads for parallel evaluation is zero.
    #[error("threads = 0 is invalid: expected at least 1 thread")]
    ZeroThreads,

    /// More evaluation threads than [`MAX_THREADS`](crate::MAX_THREADS).
    #[error(
        "threads = {threads} is too many: at most {max} (each is an OS thread with its own stack; more than the machine's cores only adds switching)"
    )]
    TooManyThreads {
        /// The number of threads asked for.
        threads: usize,
        /// The limit.
        max: usize,
    },

    /// The evaluation chunk size is zero.
    #[error("chunk_size = 0 is invalid: expected at least 1 genome per chunk")]
    ZeroChunkSize,

    /// rayon could not build the thread pool.
    #[error("could not build a thread pool of {threads} threads: {message}")]
    ThreadPool {
        /// The number of threads asked for.
        threads: usize,
        /// rayon's reason.
        message: String,
    },

    /// No stop criterion is set, so `run` would never return.
    #[error(
        "no stop criterion is set: set at least one of max_generations, max_evaluations, target_cost, stagnation_generations, max_wall_time_s"
    )]
    NoStopCriterion,

    /// The problem's dimension or bounds do not match the strategy's.
    #[error("dimension mismatch: the strategy has {expected} genes but the problem has {got}")]
    DimensionMismatch {
        /// The strategy's number of genes.
        expected: usize,
        /// The problem's number of genes.
        got: usize,
    },

    /// `tell` was given a number of evaluations other than the batch size.
    #[error(
        "tell() got {got} evaluations but the batch handed out by ask() has {expected} genomes"
    )]
    WrongEvaluationCount {
        /// Size of the pending batch.
        expected: usize,
        /// Number of evaluations given.
        got: usize,
    },

    /// `tell` was called with no batch pending.
    #[error("tell() was called with no batch pending: call ask() first")]
    NothingAsked,

    /// A multi-objective evaluation was given more objectives than it can hold.
    #[error("{got} objectives is too many: an evaluation holds at most {max}")]
    TooManyObjectives {
        /// The number of objectives given.
        got: usize,
        /// [`MAX_OBJECTIVES`](crate::MAX_OBJECTIVES).
        max: usize,
    },

    /// An evaluation was given more measures than it can hold.
    #[error("{got} measures is too many: an evaluation holds at most {max}")]
    TooManyMeasures {
        /// The number of measures given.
        got: usize,
        /// [`MAX_MEASURES`](crate::MAX_MEASURES).
        max: usize,
    },

    /// A feasible evaluation told to a quality-diversity strategy has a
    /// different number of measures from its archive's dimensions; the batch
    /// stays pending.
    #[error(
        "evaluation {index} has {got} measures but the archive has {expected} dimensions: fill Evaluation::measures with one value per archive dimension"
    )]
    MeasureCount {
        /// Index of the evaluation in the batch told.
        index: usize,
        /// The archive's number of dimensions.
        expected: usize,
        /// The number of measures it has.
        got: usize,
    },

    /// An archive's settings are inconsistent (a range, a cell count).
    #[error("archive.{field} is invalid: {reason}")]
    InvalidArchive {
        /// The field, as in the configuration.
        field: &'static str,
        /// What is wrong and what would be valid.
        reason: String,
    },

    /// A multi-objective evaluation was given no objective.
    #[error("a multi-objective evaluation needs at least one objective, got none")]
    NoObjectives,

    /// An evaluation told to NSGA-II has a different number of objectives
    /// from the others (or from the reference point); the batch stays pending.
    #[error(
        "evaluation {index} has {got} objectives but {expected} were expected (from earlier evaluations or the reference point)"
    )]
    ObjectiveCount {
        /// Index of the evaluation in the batch told.
        index: usize,
        /// The number of objectives expected.
        expected: usize,
        /// The number of objectives it has.
        got: usize,
    },

    /// The hypervolume reference point does not have two coordinates.
    #[error(
        "reference_point has {got} coordinates: the hypervolume is computed for 2 objectives, so give 2"
    )]
    ReferencePointDimension {
        /// The number of coordinates given.
        got: usize,
    },

    /// An Intelligent Trial and Error search was given a map, a trial or a state it cannot use.
    #[error("intelligent trial and error: {0}")]
    Adaptation(String),

    /// A checkpoint could not be written or read, or is inconsistent.
    #[error("checkpoint error: {0}")]
    Checkpoint(String),
}
