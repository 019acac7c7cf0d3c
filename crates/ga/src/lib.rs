//! Evolution engine of cpgwalk: a real-coded genetic algorithm, CMA-ES,
//! NSGA-II and the quality-diversity MAP-Elites and CMA-ME behind one ask/tell
//! [`Strategy`] trait, for bounded genomes such as the 12 gait parameters of a
//! Central Pattern Generator.
//!
//! - A [`Problem`] gives [`Bound`]s (linear or log-scale per gene) and
//!   evaluates a genome to an [`Evaluation`]: a cost to minimise and a
//!   constraint violation.
//! - [`Ga`] (tournament selection, SBX or BLX-α crossover, polynomial or
//!   Gaussian mutation, elitism) and [`CmaEs`] (with IPOP restarts) both work
//!   in the unit-scaled space, with log genes transformed.
//! - [`Nsga2`] searches several objectives at once ([`Evaluation::multi`]):
//!   non-dominated sorting, crowding distance, Deb's constrained dominance,
//!   the GA's operators; it keeps the feasible non-dominated front found
//!   ([`Nsga2::front`]) and its hypervolume ([`pareto`] has the tools).
//! - [`MapElites`] and [`CmaMe`] (CMA-MAE, or CMA-ME at learning rate 1) fill
//!   an [`Archive`], a grid or CVT map over the genome's measures
//!   ([`Evaluation::with_measures`]), with the best feasible genome of each
//!   cell ([`AnyStrategy::archive`]): many different good solutions rather
//!   than one.
//! - [`Ite`] (Intelligent Trial and Error) searches such a map on the robot: a Gaussian
//!   process with the map's simulated performance as its prior mean picks the next trial.
//! - Constraints: Deb's feasibility rules or a weighted penalty
//!   ([`ConstraintHandling`]).
//! - [`run`] evaluates each batch on a rayon pool of exactly the requested
//!   number of threads, one contiguous chunk per task
//!   ([`Problem::evaluate_batch`]); results are bit-identical for a seed
//!   whatever the thread count, because all randomness is drawn in `ask` from
//!   one seeded ChaCha8 RNG.
//! - Outside evaluators (Python, a cluster, the physical bench) drive the same
//!   strategies with [`Strategy::ask`] and [`Strategy::tell`], or hand
//!   [`run_with`] a batch-evaluating closure.
//! - Every generation's [`GenerationStats`] goes to an [`Observer`]; a run
//!   stops on [`StopCriteria`] and says why ([`StopReason`]).
//! - The whole state serialises ([`AnyStrategy::to_json`]); a resumed run
//!   continues bit-identically.
//!
//! # Example
//!
//! ```
//! use ga::{Bound, Evaluation, GaConfig, Problem, RunOptions, StopCriteria, Strategy, StrategyConfig};
//!
//! /// Minimise (x - 3)² + (ln τ)² with τ a time constant on a log scale.
//! struct Demo {
//!     bounds: [Bound; 2],
//! }
//!
//! impl Problem for Demo {
//!     fn bounds(&self) -> &[Bound] {
//!         &self.bounds
//!     }
//!     fn evaluate(&self, g: &[f64]) -> Evaluation {
//!         Evaluation::new((g[0] - 3.0).powi(2) + g[1].ln().powi(2))
//!     }
//! }
//!
//! let problem = Demo { bounds: [Bound::linear(-10.0, 10.0), Bound::log(0.01, 100.0)] };
//! let config = StrategyConfig::Ga(GaConfig { population: 30, ..GaConfig::default() });
//! let mut strategy = config.build(problem.bounds().to_vec(), 42)?;
//! let options = RunOptions {
//!     threads: 2,
//!     stop: StopCriteria { max_generations: Some(60), ..StopCriteria::default() },
//!     ..RunOptions::default()
//! };
//! let report = strategy.run(&problem, &options, &mut ())?;
//! let best = report.best.ok_or("no result")?;
//! assert!(best.evaluation.cost < 1e-3, "{best:?}");
//!
//! // Checkpoint and resume: the restored strategy continues exactly.
//! let json = strategy.to_json()?;
//! let restored = ga::AnyStrategy::from_json(&json)?;
//! assert_eq!(restored.generation(), strategy.generation());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod archive;
mod bounds;
mod cma_me;
mod cmaes;
mod constraints;
mod error;
mod evaluate;
mod float_serde;
mod ga;
mod ite;
mod map_elites;
mod nsga2;
mod observer;
mod operators;
pub mod pareto;
mod problem;
mod qd;
mod record;
mod run;
mod selection;
mod stats;
mod stop;
mod strategy;
pub mod test_problems;

pub use archive::{
    Archive, ArchiveConfig, ArchiveStats, Elite, InsertStatus, Insertion, MAX_ARCHIVE_CELLS,
    MAX_CVT_SAMPLES, default_cvt_iterations,
};
pub use bounds::{Bound, Scale, validate_bounds};
pub use cma_me::{CmaMe, CmaMeConfig};
pub use cmaes::{CmaEs, CmaEsConfig};
pub use constraints::{ConstraintHandling, default_penalty_weight};
pub use error::GaError;
pub use evaluate::ParallelEvaluator;
pub use ga::{Ga, GaConfig};
pub use ite::{Ite, IteConfig, MAX_ITE_OBSERVATIONS, MAX_ITE_POINTS, Observation, Posterior};
pub use map_elites::{MapElites, MapElitesConfig, Variation};
pub use nsga2::{Nsga2, Nsga2Config};
pub use observer::Observer;
pub use operators::{
    Crossover, Mutation, default_blx_alpha, default_gaussian_sigma, default_polynomial_eta,
    default_sbx_eta,
};
pub use problem::{
    Evaluation, Individual, MAX_MEASURES, MAX_OBJECTIVES, Measures, Objectives, Problem,
};
pub use qd::QdGeneration;
pub use run::{RunOptions, RunReport, run, run_with};
pub use selection::{Selection, default_tournament_size};
pub use stats::GenerationStats;
pub use stop::{StopCriteria, StopReason};
pub use strategy::{
    AnyStrategy, CHECKPOINT_FORMAT, Checkpoint, Strategy, StrategyConfig, StrategyKind,
};

/// The largest population (GA) or offspring count λ (CMA-ES, restarts included) a
/// configuration or a checkpoint may ask for: 100 000.
///
/// Why: every individual of a generation is held in memory (the GA keeps parents and
/// children, a few hundred bytes each) and written into every checkpoint, so a population
/// of 10¹² would abort on its allocation instead of failing as bad input. 100 000 is 2 000
/// times the paper's largest population and a 30 MB checkpoint; beyond it, evaluate
/// across machines with an outside evaluator ([`Strategy::ask`]/[`Strategy::tell`]).
pub const MAX_POPULATION: usize = 100_000;

/// The most evaluation threads a [`ParallelEvaluator`] (and so [`run`]) starts: 1 024.
///
/// Why: each is an OS thread with its own stack, started up front; asking for 100 000 makes
/// the pool's start-up take minutes instead of failing as bad input.
pub const MAX_THREADS: usize = 1024;
