//! Evolution on the bench (`evolve --device`, `docs/bench-evolution.md`): an ask/tell optimiser
//! (the GA or CMA-ES) driving a [`BenchTrials`] session.
//!
//! The optimiser asks for a batch, each member is a trial, the batch is told; after every
//! generation the incumbent (the gait with the lowest mean cost over its trials) is trialled
//! again. The `--init` gaits are trialled first. A failed trial is told as infeasible. The
//! search's state rides in the session's checkpoint after every trial
//! ([`BenchTrials::set_driver`]), so a resumed session goes on where it stopped: the trials
//! recorded after the state's last save are booked again first.

use ga::{AnyStrategy, Bound, Evaluation, GaError, StrategyConfig, StrategyKind};
use gait::Objective;
use serde::{Deserialize, Serialize};

use super::{BenchTrials, Purpose, TrialError, TrialRecord, objective_cost};

/// Trials in all when the caller gives no budget.
pub const DEFAULT_EVALUATIONS: u64 = 100;
/// The most trials a search may have.
pub const MAX_EVALUATIONS: u64 = 100_000;
/// The default batch (a budget of 50–300 trials).
pub const DEFAULT_POPULATION: usize = 6;
/// The evaluation a failed trial is told: feasible never, worse than any real violation.
const FAILED: Evaluation = Evaluation::constrained(0.0, 1e6);

/// What can stop a search.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// An optimiser that does not minimise one cost (NSGA-II, quality diversity).
    #[error(
        "{}: evolution on the bench minimises one cost (j1 or j2); use ga or cma_es",
        .0.name()
    )]
    Strategy(StrategyKind),
    /// A setting or a saved state is not usable (a caller's mistake).
    #[error("{0}")]
    Invalid(String),
    /// The optimiser refused what it was told.
    #[error("the optimiser: {0}")]
    Optimiser(GaError),
    /// The trial session stopped.
    #[error(transparent)]
    Trial(#[from] TrialError),
}

/// The optimiser for the bench: `kind` (the GA or CMA-ES, whose first step is 0.3 of the unit
/// box) with a batch of `population`, over `bounds`, seeded.
///
/// # Errors
/// [`SearchError::Strategy`] for an optimiser of several costs or of a map;
/// [`SearchError::Invalid`] for what the optimiser refuses (a batch too small, bad bounds).
pub fn strategy(
    kind: StrategyKind,
    population: usize,
    bounds: Vec<Bound>,
    seed: u64,
) -> Result<AnyStrategy, SearchError> {
    let mut config = gait::strategy_config(kind);
    match &mut config {
        StrategyConfig::Ga(c) => c.population = population,
        StrategyConfig::CmaEs(c) => {
            c.population = Some(population);
            c.initial_sigma = 0.3;
        }
        StrategyConfig::Nsga2(_) | StrategyConfig::MapElites(_) | StrategyConfig::CmaMe(_) => {
            return Err(SearchError::Strategy(kind));
        }
    }
    config
        .build(bounds, seed)
        .map_err(|e| SearchError::Invalid(format!("the optimiser: {e}")))
}

/// The box of `radius` (in the unit space, per gene) around `centre`, inside `bounds`.
pub fn box_around(bounds: &[Bound], centre: &[f64], radius: f64) -> Vec<Bound> {
    bounds
        .iter()
        .zip(centre)
        .map(|(b, &x)| {
            let u = b.to_unit(b.clamp(x));
            let (lo, hi) = ((u - radius).max(0.0), (u + radius).min(1.0));
            Bound {
                min: b.from_unit(lo),
                max: b.from_unit(hi),
                scale: b.scale,
            }
        })
        .collect()
}

/// The search's state, as the session's checkpoint keeps it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    /// Trials in all.
    evaluations: u64,
    /// The search box: the 12 CPG genes.
    bounds: Vec<Bound>,
    /// The optimiser before it was asked for the current batch.
    strategy: AnyStrategy,
    /// The current batch's evaluations so far.
    told: Vec<Evaluation>,
    /// Whether the incumbent's re-evaluation is due before the next batch.
    reevaluation_due: bool,
    /// The initial gaits not trialled yet.
    init_pending: Vec<Vec<f64>>,
    /// The optimiser's generations.
    generation: u64,
    /// The session's trials this state has booked (a trial recorded after the last save of
    /// this state is booked again on resume).
    booked: u64,
}

/// A search as it runs: its saved state, the optimiser asked, the current batch.
#[derive(Debug, Clone)]
pub struct Search {
    state: State,
    strategy: AnyStrategy,
    batch: Vec<Vec<f64>>,
}

impl Search {
    /// A new search by `strategy` (its bounds the 12 CPG genes' box) of `evaluations` trials
    /// in all, the `init` gaits' genes trialled first.
    ///
    /// # Errors
    /// [`SearchError::Invalid`]: a budget of 0 or above [`MAX_EVALUATIONS`], a box or an
    /// initial gait not of 12 genes.
    pub fn new(
        strategy: AnyStrategy,
        bounds: Vec<Bound>,
        evaluations: u64,
        init: Vec<Vec<f64>>,
    ) -> Result<Self, SearchError> {
        if evaluations == 0 || evaluations > MAX_EVALUATIONS {
            return Err(SearchError::Invalid(format!(
                "evaluations {evaluations} must be between 1 and {MAX_EVALUATIONS}"
            )));
        }
        if bounds.len() != 12 || init.iter().any(|g| g.len() != 12) {
            return Err(SearchError::Invalid(
                "the search box and every initial gait are of the 12 CPG genes".into(),
            ));
        }
        Ok(Self::of(State {
            evaluations,
            bounds,
            strategy,
            told: Vec::new(),
            reevaluation_due: false,
            init_pending: init,
            generation: 0,
            booked: 0,
        }))
    }

    fn of(state: State) -> Self {
        Self {
            strategy: state.strategy.clone(),
            state,
            batch: Vec::new(),
        }
    }

    /// The search a session's checkpoint holds ([`BenchTrials::driver`]), checked.
    ///
    /// # Errors
    /// [`SearchError::Invalid`]: no state, not a search's state, or an optimiser's state that
    /// is not consistent.
    pub fn from_state(state: Option<&serde_json::Value>) -> Result<Self, SearchError> {
        let state = state
            .ok_or_else(|| SearchError::Invalid("the checkpoint holds no optimiser".into()))?;
        let state: State = serde_json::from_value(state.clone())
            .map_err(|e| SearchError::Invalid(format!("the optimiser's state: {e}")))?;
        state
            .strategy
            .validate_state()
            .map_err(|e| SearchError::Invalid(format!("the optimiser: {e}")))?;
        Ok(Self::of(state))
    }

    /// The state for the session's checkpoint.
    pub fn state(&self) -> serde_json::Value {
        serde_json::to_value(&self.state).unwrap_or(serde_json::Value::Null)
    }

    /// Trials in all.
    pub fn evaluations(&self) -> u64 {
        self.state.evaluations
    }

    /// Sets the budget (a resumed run's), at most [`MAX_EVALUATIONS`].
    pub fn set_evaluations(&mut self, evaluations: u64) {
        self.state.evaluations = evaluations.min(MAX_EVALUATIONS);
    }

    /// The optimiser's generations so far.
    pub fn generation(&self) -> u64 {
        self.state.generation
    }

    /// The optimiser's name (`ga`, `cma_es`).
    pub fn strategy_name(&self) -> &'static str {
        let kind = match self.strategy {
            AnyStrategy::Ga(_) => StrategyKind::Ga,
            AnyStrategy::CmaEs(_) => StrategyKind::CmaEs,
            AnyStrategy::Nsga2(_) => StrategyKind::Nsga2,
            AnyStrategy::MapElites(_) => StrategyKind::MapElites,
            AnyStrategy::CmaMe(_) => StrategyKind::CmaMe,
        };
        kind.name()
    }

    /// Runs the trials the optimiser asks for until the budget is spent, saving the state
    /// after each; `on_trial` hears of each trial. The trials the session recorded after the
    /// state's last save are booked first.
    ///
    /// # Errors
    /// What stops the session ([`BenchTrials::run`]: the trials so far are saved), or an
    /// optimiser that refuses its batch.
    pub fn run(
        &mut self,
        trials: &mut BenchTrials,
        mut on_trial: impl FnMut(&TrialRecord),
    ) -> Result<(), SearchError> {
        let objective = trials.setup().objective;
        let from = (self.state.booked as usize).min(trials.trials().len());
        for r in &trials.trials()[from..] {
            self.book(r, objective)?;
        }
        while let Some((purpose, genes)) = self.next(trials) {
            let r = trials.run(&genes, purpose, self.state.generation)?.clone();
            self.book(&r, objective)?;
            trials.set_driver(self.state())?;
            on_trial(&r);
        }
        Ok(())
    }

    /// The next trial: what it is for and its genes (`None`: the budget is spent).
    fn next(&mut self, trials: &BenchTrials) -> Option<(Purpose, Vec<f64>)> {
        if trials.trials().len() as u64 >= self.state.evaluations {
            return None;
        }
        if let Some(g) = self.state.init_pending.first() {
            return Some((Purpose::Init, g.clone()));
        }
        if self.state.reevaluation_due {
            if let Some(i) = trials.incumbent() {
                return Some((Purpose::Reevaluation, trials.gaits().all()[i].genes.clone()));
            }
            self.state.reevaluation_due = false;
        }
        if self.batch.is_empty() {
            self.batch = self.strategy.as_dyn_mut().ask().to_vec();
        }
        self.batch
            .get(self.state.told.len())
            .map(|g| (Purpose::Candidate, g.clone()))
    }

    /// Books a trial: the optimiser is told its batch once every member has a score.
    fn book(&mut self, record: &TrialRecord, objective: Objective) -> Result<(), SearchError> {
        self.state.booked = record.index + 1;
        match record.purpose {
            Purpose::Init => {
                if !self.state.init_pending.is_empty() {
                    self.state.init_pending.remove(0);
                }
            }
            Purpose::Reevaluation => self.state.reevaluation_due = false,
            // A transfer's trials: no search asks for them.
            Purpose::Probe | Purpose::Validation => {}
            Purpose::Candidate => {
                if self.batch.is_empty() {
                    self.batch = self.strategy.as_dyn_mut().ask().to_vec();
                }
                let evaluation = match record.costs {
                    Some(c) => Evaluation::constrained(objective_cost(objective, &c), c.violation),
                    None => FAILED,
                };
                self.state.told.push(evaluation);
                if self.state.told.len() >= self.batch.len() {
                    self.strategy
                        .as_dyn_mut()
                        .tell(&self.state.told)
                        .map_err(SearchError::Optimiser)?;
                    self.state.told.clear();
                    self.batch.clear();
                    self.state.strategy = self.strategy.clone();
                    self.state.generation += 1;
                    self.state.reevaluation_due = true;
                }
            }
        }
        Ok(())
    }
}
