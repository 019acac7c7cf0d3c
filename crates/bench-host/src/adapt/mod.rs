//! Adaptation on the bench: Intelligent Trial and Error (`ga::Ite`) over a repertoire of gaits
//! evolved in simulation (`cpgwalk repertoire`), each trial one of [`BenchTrials`]' (the
//! health check, reset, log, score and files of `evolve --device`).
//!
//! The prior is what the model predicts for each elite **as a trial**: the same trial (approach,
//! walk, the edge stop that brakes a walk about to leave the IR window, score) on the mock bench
//! in simulated time, which runs the repertoire's own model ([`prior`]). The model's rollout
//! would not do: a kick-and-glide gait that glides 0.7 m in the model is braked at its first
//! kick in a 0.55 m window, and scores as standing still.
//!
//! Performance is the negated cost of the session's objective (higher is better); a failed
//! trial counts as standing still (0), and the constraint is left out ([`performance`]). The search's state rides in the
//! session's checkpoint ([`BenchTrials::set_driver`]), so `--resume` goes on where it stopped.

mod repertoire;

use std::path::PathBuf;

use ga::{Ite, IteConfig};
use gait::Objective;
use serde::{Deserialize, Serialize};

pub use gait::archive_file::Elite;
pub use repertoire::Repertoire;

use crate::trials::{
    BenchTrials, MockTrial, Purpose, TrialError, TrialRecord, TrialsSetup, objective_cost,
};

/// The kernel's length scale for a repertoire's map (in the unit descriptor box): the best of
/// `docs/repertoire.md`'s adaptation study on a 20 × 20 map of two descriptors, where Cully et
/// al.'s 0.4 (for a 6-D map of 13 000 cells) spreads one disappointing trial over most of the
/// map and stops the search early.
pub const MAP_LENGTH_SCALE: f64 = 0.05;

/// The search's settings for a repertoire's map: Cully et al.'s but the length scale
/// ([`MAP_LENGTH_SCALE`]).
pub fn map_config() -> IteConfig {
    IteConfig {
        length_scale: MAP_LENGTH_SCALE,
        ..IteConfig::default()
    }
}

/// The performance a failed trial counts as: a leg that stood still.
pub const FAILED_PERFORMANCE: f64 = 0.0;

/// What can stop an adaptation.
#[derive(Debug, thiserror::Error)]
pub enum AdaptError {
    /// A repertoire file could not be read.
    #[error("cannot read {path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A repertoire file is not what a repertoire run writes.
    #[error("{path}: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong, and how to fix it.
        message: String,
    },
    /// A setting, the search's state or the map is not usable.
    #[error("{0}")]
    Invalid(String),
    /// The trial session stopped.
    #[error(transparent)]
    Trial(#[from] TrialError),
}

impl AdaptError {
    /// Whether the caller gave something invalid (exit 2 at a binary's edge).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::File { .. } | Self::Corrupt { .. } | Self::Invalid(_) => true,
            Self::Trial(e) => e.is_bad_input(),
        }
    }
}

/// Why an adaptation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AdaptEnd {
    /// A trial reached the stopping fraction of the best prediction.
    Reached,
    /// The trial budget was spent.
    Budget,
}

/// An adaptation's state, as the session's checkpoint keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adaptation {
    /// The search over the map.
    ite: Ite,
    /// Every point's genes (the elite's).
    genes: Vec<Vec<f64>>,
    /// Every point's cell in the archive.
    cells: Vec<usize>,
    /// The session's trials the adaptation may run in all.
    budget: u64,
    /// The session's trials this state has booked.
    booked: u64,
}

impl Adaptation {
    /// A new adaptation of `repertoire` on the session `trials` (whose base gait has the
    /// repertoire's settings), of at most `budget` trials in the session, its prior
    /// ([`prior`]) computed on `threads` threads.
    ///
    /// # Errors
    /// A repertoire the search cannot use, an invalid setting.
    pub fn new(
        repertoire: &Repertoire,
        trials: &mut BenchTrials,
        config: IteConfig,
        budget: u64,
        threads: usize,
    ) -> Result<Self, AdaptError> {
        if budget == 0 || budget > ga::MAX_ITE_OBSERVATIONS as u64 {
            return Err(AdaptError::Invalid(format!(
                "trials {budget}: from 1 to {}",
                ga::MAX_ITE_OBSERVATIONS
            )));
        }
        let prior = prior(repertoire, trials.setup(), threads)?;
        let ite = Ite::new(repertoire.unit_points(), prior, config)
            .map_err(|e| AdaptError::Invalid(format!("the repertoire's map: {e}")))?;
        Ok(Self {
            ite,
            genes: repertoire.elites.iter().map(|e| e.genes.clone()).collect(),
            cells: repertoire.elites.iter().map(|e| e.cell).collect(),
            budget,
            booked: trials.trials().len() as u64,
        })
    }

    /// The state a checkpoint held, checked.
    ///
    /// # Errors
    /// It is not an adaptation's state, or not a consistent one.
    pub fn from_state(state: &serde_json::Value) -> Result<Self, AdaptError> {
        let a: Self = serde_json::from_value(state.clone())
            .map_err(|e| AdaptError::Invalid(format!("the checkpoint's adaptation state: {e}")))?;
        a.ite
            .validate()
            .map_err(|e| AdaptError::Invalid(format!("the checkpoint's adaptation state: {e}")))?;
        if a.genes.len() != a.ite.len()
            || a.cells.len() != a.ite.len()
            || a.genes.iter().any(|g| g.len() != 12)
        {
            return Err(AdaptError::Invalid(
                "the checkpoint's adaptation state: one elite of 12 genes per point".into(),
            ));
        }
        Ok(a)
    }

    /// The state for the checkpoint.
    pub fn state(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The search over the map (its prior, posterior and trials).
    pub fn search(&self) -> &Ite {
        &self.ite
    }

    /// The archive cell of each point.
    pub fn cells(&self) -> &[usize] {
        &self.cells
    }

    /// The trial budget.
    pub fn budget(&self) -> u64 {
        self.budget
    }

    /// Sets a new budget (a resumed run's `--trials`).
    pub fn set_budget(&mut self, budget: u64) {
        self.budget = budget.min(ga::MAX_ITE_OBSERVATIONS as u64);
    }

    /// The adaptation's trials as CSV (`adaptation.csv`): each trial's index in the session,
    /// the map's point and archive cell it tried, the point's prior, the performance measured
    /// and the best so far.
    pub fn curve_csv(&self) -> String {
        let mut text = String::from("trial,point,cell,prior,performance,best\n");
        let mut best = f64::NEG_INFINITY;
        let first = self.booked - self.ite.observations().len() as u64;
        for (k, o) in self.ite.observations().iter().enumerate() {
            best = best.max(o.performance);
            text.push_str(&format!(
                "{},{},{},{},{},{}\n",
                first + k as u64,
                o.point,
                self.cells[o.point],
                self.ite.prior()[o.point],
                o.performance,
                best
            ));
        }
        text
    }

    /// Books the session's trials recorded after this state was last saved (a resume).
    pub fn catch_up(&mut self, trials: &BenchTrials, objective: Objective) {
        let records = trials.trials();
        for r in &records[self.booked.min(records.len() as u64) as usize..] {
            self.book(r, objective);
        }
    }

    /// Books one trial: the point whose genes it ran is told its performance.
    fn book(&mut self, record: &TrialRecord, objective: Objective) {
        self.booked = record.index + 1;
        if let Some(point) = self.genes.iter().position(|g| *g == record.genes) {
            // Cannot fail: the point is the map's and the performance finite.
            let _ = self.ite.tell(point, performance(record, objective));
        }
    }

    /// Why the adaptation is over, if it is.
    pub fn end(&self, trials: &BenchTrials) -> Option<AdaptEnd> {
        if self.ite.done() {
            Some(AdaptEnd::Reached)
        } else if trials.trials().len() as u64 >= self.budget {
            Some(AdaptEnd::Budget)
        } else {
            None
        }
    }

    /// Runs trials until a trial reaches the stopping fraction or the budget is spent,
    /// saving the state after each; `on_trial` hears of each trial.
    ///
    /// # Errors
    /// What stops the session ([`BenchTrials::run`]): the trials so far are saved.
    pub fn run(
        &mut self,
        trials: &mut BenchTrials,
        mut on_trial: impl FnMut(&TrialRecord, &Self),
    ) -> Result<AdaptEnd, AdaptError> {
        let objective = trials.setup().objective;
        self.catch_up(trials, objective);
        loop {
            if let Some(end) = self.end(trials) {
                trials.set_driver(self.state())?;
                return Ok(end);
            }
            let point = self.ite.next();
            let generation = self.ite.observations().len() as u64;
            let record = trials
                .run(&self.genes[point], Purpose::Candidate, generation)?
                .clone();
            self.book(&record, objective);
            trials.set_driver(self.state())?;
            on_trial(&record, self);
        }
    }
}

/// A trial's performance: its negated cost, or [`FAILED_PERFORMANCE`] when it failed.
///
/// The constraint is not part of it: every elite is feasible in the model (on its actual
/// joint angles, which the kinetic model's stops keep above 0), while a bench whose servos
/// report no angle (Firmata) is scored on the commanded ones, which a kinetic gait takes
/// below 0 into the stops harmlessly. The trials' records keep the violation.
pub fn performance(record: &TrialRecord, objective: Objective) -> f64 {
    record
        .costs
        .map_or(FAILED_PERFORMANCE, |c| -objective_cost(objective, &c))
}

/// Each elite's predicted performance on the bench: a trial of it as `setup`'s trials run
/// (the same controller, approach, edge stop, duration and score), on the mock bench in
/// simulated time with the repertoire's own model (its settings' bench), from the mock's
/// start. An elite that fails there predicts [`FAILED_PERFORMANCE`]. The
/// elites are shared among `threads` threads; the result does not depend on how many.
///
/// # Errors
/// A set-up the controller or the mock refuses.
pub fn prior(
    repertoire: &Repertoire,
    setup: &TrialsSetup,
    threads: usize,
) -> Result<Vec<f64>, AdaptError> {
    let trial = MockTrial::new(setup).map_err(|e| match e {
        TrialError::Invalid(m) => AdaptError::Invalid(format!("the repertoire's settings: {m}")),
        e => AdaptError::Trial(e),
    })?;
    let bench = setup.base.settings.bench.unwrap_or_default();
    // Fail early, naming the cause, rather than once per elite.
    trial
        .check(bench)
        .map_err(|e| AdaptError::Invalid(format!("the prior's {e}")))?;
    let objective = setup.objective;
    let one = |genes: &[f64]| -> f64 {
        trial
            .costs(genes, bench)
            .map_or(FAILED_PERFORMANCE, |c| -objective_cost(objective, &c))
    };
    let elites = &repertoire.elites;
    let chunk = elites.len().div_ceil(threads.clamp(1, 64));
    let mut prior = vec![FAILED_PERFORMANCE; elites.len()];
    std::thread::scope(|scope| {
        for (out, part) in prior.chunks_mut(chunk).zip(elites.chunks(chunk)) {
            let one = &one;
            scope.spawn(move || {
                for (p, e) in out.iter_mut().zip(part) {
                    *p = one(&e.genes);
                }
            });
        }
    });
    Ok(prior)
}
