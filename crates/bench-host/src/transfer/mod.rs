//! The sim-to-real loop in one resumable run (`cpgwalk transfer`, `docs/transfer.md`): probe
//! trials → identification → evolution on the identified bench, randomised as far as the fit
//! is uncertain → validation trials → the gait that walked furthest, with the bench it was
//! predicted on.
//!
//! Every step but the trials is deterministic for the run's seed (the GA and the staged
//! CMA-ES give the same bits whatever the thread count), so a run is resumed by running it
//! again on a session that replays its recorded trials first
//! ([`BenchTrials::replaying`](crate::trials::BenchTrials::replaying)): the same fits and
//! evolutions ask for the same gaits, the recorded trials answer them, and the run goes on
//! with the first trial it had not run.
//!
//! The predictions and the trials are on one footing: a trial's walk is predicted over the
//! time it walked (to the IR window's edge where it stopped there), from the same trial
//! duration the gaits were evolved for.

mod problem;
mod report;

use std::path::PathBuf;

use dynamics::{Bench, BenchRanges};
use gait::file::GaitFile;
use gait::robust::Randomize;
use gait::{EvolveConfig, Model, Settings};
use serde::{Deserialize, Serialize};

pub use report::{GaitReport, RoundReport, TransferReport, TrialReport};

use crate::trials::{BenchTrials, MockTrial, Purpose, TrialError, TrialRecord, genome_of};

/// The most trials a transfer may take.
pub const MAX_TRIALS: u64 = 1000;
/// How many of an evolution's best gaits (by the model's rollouts) mock trials judge at most
/// (its whole final population at the default 50).
pub const SCREENED: usize = 64;
/// The most trial logs one fit replays: the first [`MAX_FIT_LOGS`]` / 2` (the probes') and
/// the latest. Every evaluation of the fit replays every log, so a fit of all 30 trials'
/// logs would cost 8 times one of the probes'.
pub const MAX_FIT_LOGS: usize = 8;
/// The most gaits evolved per stage (each an evolution).
pub const MAX_GAITS: usize = 16;

/// How a transfer runs: its budgets and its seed. Kept in the session's checkpoint, so a
/// resumed run is the same run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferConfig {
    /// Trials in all (probes and validations).
    pub trials: u64,
    /// Gaits evolved on the start bench and trialled as probes (also the "before" gaits).
    pub probes: usize,
    /// Gaits evolved on each identified bench and validated.
    pub candidates: usize,
    /// Trials of each probe and candidate.
    pub repeats: usize,
    /// Randomised benches each candidate is scored on while it evolves (0: the identified
    /// bench only).
    pub benches: usize,
    /// The randomisation's half-width, in the fit's one-standard-deviation intervals.
    pub sigmas: f64,
    /// The GA's population.
    pub population: usize,
    /// The GA's generations.
    pub generations: u64,
    /// Each identification's evaluation budget.
    pub identify_evaluations: u64,
    /// Stop once a validated gait keeps this fraction of its prediction and walks at least
    /// as far as every probe (`None`: only the trial budget stops it, so later rounds may find
    /// a faster gait than the first that keeps its promise).
    pub keep_target: Option<f64>,
    /// The seed of the evolutions and the fits.
    pub seed: u64,
}

impl Default for TransferConfig {
    fn default() -> Self {
        Self {
            trials: 30,
            probes: 2,
            candidates: 2,
            repeats: 2,
            benches: 8,
            sigmas: 2.0,
            population: 50,
            generations: 100,
            identify_evaluations: identify::DEFAULT_EVALUATIONS,
            keep_target: None,
            seed: 1,
        }
    }
}

impl TransferConfig {
    /// Checks every value, naming the first out of range.
    ///
    /// # Errors
    /// [`TransferError::Invalid`].
    pub fn validate(&self) -> Result<(), TransferError> {
        let bad = |field: &str, why: String| Err(TransferError::Invalid(format!("{field} {why}")));
        if !(1..=MAX_TRIALS).contains(&self.trials) {
            return bad(
                "trials",
                format!("{} must be from 1 to {MAX_TRIALS}", self.trials),
            );
        }
        for (field, n) in [("probes", self.probes), ("candidates", self.candidates)] {
            if !(1..=MAX_GAITS).contains(&n) {
                return bad(field, format!("{n} must be from 1 to {MAX_GAITS}"));
            }
        }
        if !(1..=10).contains(&self.repeats) {
            return bad("repeats", format!("{} must be from 1 to 10", self.repeats));
        }
        Randomize::check_benches(self.benches)
            .map_err(|e| TransferError::Invalid(format!("benches {}: {e}", self.benches)))?;
        if !(self.sigmas.is_finite() && self.sigmas > 0.0 && self.sigmas <= 10.0) {
            return bad("sigmas", format!("{} must be in (0, 10]", self.sigmas));
        }
        if !(2..=ga::MAX_POPULATION).contains(&self.population) {
            return bad(
                "population",
                format!(
                    "{} must be from 2 to {}",
                    self.population,
                    ga::MAX_POPULATION
                ),
            );
        }
        if !(1..=gait::limits::MAX_GENERATIONS).contains(&self.generations) {
            return bad(
                "generations",
                format!(
                    "{} must be from 1 to {}",
                    self.generations,
                    gait::limits::MAX_GENERATIONS
                ),
            );
        }
        identify::check_evaluations(self.identify_evaluations)
            .map_err(|e| TransferError::Invalid(format!("identify_evaluations: {e}")))?;
        if let Some(k) = self.keep_target
            && !(k.is_finite() && k > 0.0)
        {
            return bad("keep_target", format!("{k} must be a positive fraction"));
        }
        Ok(())
    }
}

/// Why a transfer stopped.
#[derive(Debug, thiserror::Error)]
pub enum TransferError {
    /// A setting out of range.
    #[error("{0}")]
    Invalid(String),
    /// A trial, the session or its files.
    #[error(transparent)]
    Trial(#[from] TrialError),
    /// The identification.
    #[error("identifying the bench from the trials' logs: {0}")]
    Identify(#[from] identify::IdentifyError),
    /// An evolution.
    #[error("evolving on the {bench} bench: {message}")]
    Evolve {
        /// Which bench (`start`, `identified`).
        bench: &'static str,
        /// What went wrong.
        message: String,
    },
    /// Too few trials were scored to identify the bench.
    #[error(
        "no probe trial was scored (every one failed: see trials.csv), so there is nothing to \
         identify the bench from"
    )]
    NoProbe,
}

impl TransferError {
    /// Whether it is the user's input (exit 2 at the CLI).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Invalid(_) => true,
            Self::Trial(e) => e.is_bad_input(),
            Self::Identify(e) => e.is_bad_input(),
            Self::Evolve { .. } | Self::NoProbe => false,
        }
    }
}

/// What a running transfer says.
#[derive(Debug, Clone)]
pub enum TransferNote {
    /// A stage begins (in words).
    Stage(String),
    /// A trial was run (or handed back from the records).
    Trial(TrialRecord),
}

/// One evolved gait and where it came from.
#[derive(Debug, Clone)]
struct Evolved {
    genes: Vec<f64>,
    /// `start seed 1`, `round 2 seed 5`.
    source: String,
    /// The round it was evolved in (0: on the start bench).
    round: u64,
}

/// One round's fit.
#[derive(Debug, Clone)]
struct Round {
    bench: Bench,
    ranges: BenchRanges,
    fit: identify::Report,
    /// The trials its fit used.
    fitted_trials: Vec<u64>,
}

/// A transfer: run it on a session with [`Transfer::run`].
#[derive(Debug)]
pub struct Transfer {
    config: TransferConfig,
    start: Bench,
    threads: usize,
    gaits: Vec<Evolved>,
    rounds: Vec<Round>,
    /// The trials this run has had, run or handed back by a replaying session: the fits use
    /// these only, so a resumed run fits what the first run fitted.
    done: usize,
}

impl Transfer {
    /// A transfer from the session's start bench (its base gait's) on `threads` threads (the
    /// results do not depend on it).
    ///
    /// # Errors
    /// [`TransferError::Invalid`] for a setting out of range or a base gait that is not on
    /// the kinetic model.
    pub fn new(
        config: TransferConfig,
        trials: &BenchTrials,
        threads: usize,
    ) -> Result<Self, TransferError> {
        config.validate()?;
        let settings = trials.setup().base.settings;
        if settings.model != Model::Dynamic {
            return Err(TransferError::Invalid(
                "the base gait must be on the kinetic model (`model = \"dynamic\"`): the \
                 transfer identifies and evolves on its bench"
                    .into(),
            ));
        }
        Ok(Self {
            config,
            start: settings.bench.unwrap_or(Bench::NOMINAL),
            threads: threads.max(1),
            gaits: Vec::new(),
            rounds: Vec::new(),
            done: 0,
        })
    }

    /// The configuration, as the checkpoint keeps it.
    pub fn config(&self) -> &TransferConfig {
        &self.config
    }

    /// Runs the transfer on `trials` to its end (the trial budget, or a validated gait at
    /// the keep target), telling `note` of each stage and trial. Resumed on a session that
    /// replays its records, the recorded trials answer first.
    ///
    /// # Errors
    /// A [`TransferError`]; the trials done stay in the session.
    pub fn run(
        &mut self,
        trials: &mut BenchTrials,
        note: &mut dyn FnMut(TransferNote),
    ) -> Result<TransferReport, TransferError> {
        let c = self.config.clone();
        // Round 0: the probes, evolved on the start bench, each trialled `repeats` times.
        if self.gaits.is_empty() {
            note(TransferNote::Stage(format!(
                "evolving {} probe gait(s) on the start bench ({} generations of {})",
                c.probes, c.generations, c.population
            )));
            for i in 0..c.probes {
                let seed = c.seed + i as u64;
                let genes = self.evolve(trials, &self.start, None, seed, "start")?;
                self.add_gait(genes, format!("start seed {seed}"), 0);
            }
        }
        let probes: Vec<Vec<f64>> = self
            .gaits
            .iter()
            .filter(|g| g.round == 0)
            .map(|g| g.genes.clone())
            .collect();
        for genes in &probes {
            self.trial_gait(trials, genes, Purpose::Probe, 0, note)?;
        }
        let mut round = 0;
        while self.left() > 0 {
            round += 1;
            let before = self.done;
            let fitted_trials = fit_logs(&trials.trials()[..self.done]);
            if fitted_trials.is_empty() {
                return Err(TransferError::NoProbe);
            }
            note(TransferNote::Stage(format!(
                "round {round}: identifying the bench from {} trial log(s)",
                fitted_trials.len()
            )));
            let fit = self.identify(trials, &fitted_trials)?;
            let ranges = ranges_of(&fit.bench, &fit.report, c.sigmas);
            note(TransferNote::Stage(format!(
                "round {round}: fit cost {:.4} → {:.4}; evolving {} gait(s) on the identified \
                 bench over {} randomised benches",
                fit.report.cost_start, fit.report.cost_fitted, c.candidates, c.benches
            )));
            self.rounds.push(Round {
                bench: fit.bench,
                ranges,
                fit: fit.report,
                fitted_trials,
            });
            for i in 0..c.candidates {
                let seed = c.seed + 1000 * round + i as u64;
                let genes = self.evolve(trials, &fit.bench, Some(ranges), seed, "identified")?;
                if self.gaits.iter().any(|g| g.genes == genes) {
                    continue;
                }
                self.add_gait(genes.clone(), format!("round {round} seed {seed}"), round);
                self.trial_gait(trials, &genes, Purpose::Validation, round, note)?;
            }
            if self.done == before {
                note(TransferNote::Stage(format!(
                    "round {round}: every gait evolved was trialled already: done"
                )));
                break;
            }
            let Some(target) = c.keep_target else {
                continue;
            };
            let report = self.report(trials);
            if report
                .rounds
                .last()
                .is_some_and(|r| r.best_kept.is_some_and(|k| k >= target) && r.beats_probes)
            {
                note(TransferNote::Stage(format!(
                    "round {round}: a validated gait keeps at least {:.0} % of its prediction \
                     and walks as far as every probe: done",
                    target * 100.0
                )));
                break;
            }
        }
        Ok(self.report(trials))
    }

    /// The gait file of the transfer's result: the gait that walked furthest on the bench, on
    /// the last identified bench at the trials' duration (`None` before any trial scored).
    pub fn best_file(&self, trials: &BenchTrials, report: &TransferReport) -> Option<GaitFile> {
        let best = report.best.as_ref()?;
        let genome = genome_of(&trials.setup().base.genome, &best.genes)?;
        let settings = self.settings(trials, self.final_bench());
        let sim = gait::Simulator::new(settings).ok()?;
        let costs = sim.score(&genome).ok();
        let mut provenance = trials.setup().base.provenance.clone().unwrap_or_default();
        provenance.seed = Some(self.config.seed);
        Some(GaitFile {
            genome,
            settings,
            costs,
            provenance: Some(provenance),
        })
    }

    /// The bench the result is predicted on: the last fit, else the start bench.
    pub fn final_bench(&self) -> Bench {
        self.rounds.last().map_or(self.start, |r| r.bench)
    }

    fn add_gait(&mut self, genes: Vec<f64>, source: String, round: u64) {
        if !self.gaits.iter().any(|g| g.genes == genes) {
            self.gaits.push(Evolved {
                genes,
                source,
                round,
            });
        }
    }

    /// Trials left in the budget.
    fn left(&self) -> u64 {
        self.config.trials.saturating_sub(self.done as u64)
    }

    /// Trials `genes` up to `repeats` times (fewer where the budget ends).
    fn trial_gait(
        &mut self,
        trials: &mut BenchTrials,
        genes: &[f64],
        purpose: Purpose,
        round: u64,
        note: &mut dyn FnMut(TransferNote),
    ) -> Result<(), TransferError> {
        for _ in 0..self.config.repeats {
            if self.left() == 0 {
                break;
            }
            let record = trials.run(genes, purpose, round)?.clone();
            self.done += 1;
            note(TransferNote::Trial(record));
        }
        Ok(())
    }

    /// The settings of a gait on `bench` over the trials' duration.
    fn settings(&self, trials: &BenchTrials, bench: Bench) -> Settings {
        Settings {
            model: Model::Dynamic,
            bench: Some(bench),
            duration: trials.setup().trial_duration_s,
            ..trials.setup().base.settings
        }
    }

    /// The best gait of an evolution seeded `seed`: on the start bench (`ranges` `None`) the
    /// model's rollouts, as `cpgwalk evolve --model dynamic` evolves (the gaits a user has
    /// before the transfer); on an identified bench mock trials on it and on `benches − 1`
    /// draws from `ranges` around it ([`problem::TrialProblem`]).
    fn evolve(
        &self,
        trials: &BenchTrials,
        bench: &Bench,
        ranges: Option<BenchRanges>,
        seed: u64,
        which: &'static str,
    ) -> Result<Vec<f64>, TransferError> {
        let fail = |message: String| TransferError::Evolve {
            bench: which,
            message,
        };
        let mut config = EvolveConfig {
            cost: trials.setup().objective,
            settings: self.settings(trials, *bench),
            ..EvolveConfig::default()
        };
        config.name_strategy(Some(ga::StrategyKind::Ga), true);
        config.set_population(self.config.population);
        config.stop.max_generations = Some(self.config.generations);
        config.validate().map_err(|e| fail(e.to_string()))?;
        let mut strategy = config
            .strategy(seed)
            .map_err(|e| fail(gait::describe_ga_error(&e)))?;
        let options = ga::RunOptions {
            threads: self.threads,
            chunk_size: None,
            stop: config.stop.clone(),
        };
        let Some(ranges) = ranges else {
            let problem = config.problem().map_err(|e| fail(e.to_string()))?;
            ga::run(strategy.as_dyn_mut(), &problem, &options, &mut ())
                .map_err(|e| fail(gait::describe_ga_error(&e)))?;
            let best = config
                .pick(&strategy)
                .filter(|b| b.evaluation.is_feasible())
                .ok_or_else(|| {
                    fail(
                        "no feasible gait was found (every one breaks theta2 > 0, theta3 > 0)"
                            .into(),
                    )
                })?;
            return Ok(best.genome.clone());
        };
        // The model's rollouts on the identified bench and its draws find gaits fast; mock
        // trials then judge the best of them on the trial's footing.
        if self.config.benches > 0 {
            config
                .randomize
                .draw_on(self.config.benches, Some(ranges))
                .map_err(|e| fail(e.to_string()))?;
        }
        let problem = config.problem().map_err(|e| fail(e.to_string()))?;
        ga::run(strategy.as_dyn_mut(), &problem, &options, &mut ())
            .map_err(|e| fail(gait::describe_ga_error(&e)))?;
        let mut pool: Vec<&ga::Individual> = strategy
            .as_dyn()
            .population()
            .iter()
            .chain(strategy.as_dyn().best())
            .filter(|i| i.evaluation.is_feasible())
            .collect();
        pool.sort_by(|a, b| a.evaluation.cost.total_cmp(&b.evaluation.cost));
        pool.dedup_by(|a, b| a.genome == b.genome);
        pool.truncate(SCREENED);
        if pool.is_empty() {
            return Err(fail(
                "no feasible gait was found (every one breaks theta2 > 0, theta3 > 0)".into(),
            ));
        }
        let mut setup = trials.setup().clone();
        setup.base.settings = config.settings;
        let trial = MockTrial::new(&setup).map_err(|e| fail(e.to_string()))?;
        trial.check(*bench).map_err(|e| fail(e.to_string()))?;
        let mut benches = vec![*bench];
        benches.extend(
            gait::robust::draw_benches(bench, &ranges, seed, self.config.benches.saturating_sub(1))
                .map_err(|(i, e)| fail(format!("randomised bench {i}: {e}")))?,
        );
        let judge = problem::TrialProblem {
            trial: &trial,
            benches,
            objective: config.cost,
            bounds: gait::GaitProblem::bounds_of(&config.search_box),
        };
        let genomes: Vec<Vec<f64>> = pool.iter().map(|i| i.genome.clone()).collect();
        let mut judged = vec![ga::Evaluation::INVALID; genomes.len()];
        ga::ParallelEvaluator::new(self.threads)
            .and_then(|e| e.evaluate(&judge, &genomes, &mut judged))
            .map_err(|e| fail(gait::describe_ga_error(&e)))?;
        // The feasible gait of least cost; where the trial's scoring finds none feasible (a
        // command a hair below 0 counts there, where the model's rollout checks the actual
        // angles), the one that violates least.
        let rank = |e: &ga::Evaluation| {
            if e.is_feasible() {
                (0.0, e.cost)
            } else {
                (1.0 + e.violation, e.cost)
            }
        };
        let best = genomes
            .iter()
            .zip(&judged)
            .filter(|(_, e)| e.cost.is_finite() && e.violation.is_finite())
            .min_by(|a, b| {
                let (ra, rb) = (rank(a.1), rank(b.1));
                ra.0.total_cmp(&rb.0).then(ra.1.total_cmp(&rb.1))
            })
            .map(|(g, _)| g.clone())
            .ok_or_else(|| {
                fail(format!(
                    "none of the model's {} best gaits completed a mock trial",
                    genomes.len()
                ))
            })?;
        Ok(best)
    }

    /// The bench identified from the logs of `fitted` trials, from the start bench.
    fn identify(
        &self,
        trials: &BenchTrials,
        fitted: &[u64],
    ) -> Result<identify::Identified, TransferError> {
        let paths: Vec<PathBuf> = fitted
            .iter()
            .map(|&i| trials.dir().join(trials.trials()[i as usize].log_name()))
            .collect();
        let logs = identify::Logs::read(&paths, &[])?;
        let mut fitting = identify::Fitting::new(self.start);
        fitting.evaluations = self.config.identify_evaluations;
        fitting.seed = self.config.seed;
        fitting.threads = self.threads;
        Ok(identify::identify(&logs, &fitting, &mut identify::Quiet)?)
    }

    /// The transfer so far, as `report.json` holds it.
    pub fn report(&self, trials: &BenchTrials) -> TransferReport {
        report::build(self, trials)
    }

    /// The model's distance of `genes` on `bench` over `walked_s` (m).
    fn predict(&self, trials: &BenchTrials, genes: &[f64], bench: Bench, walked_s: f64) -> f64 {
        let settings = self.settings(trials, bench);
        let dt = settings.dt;
        let steps = (walked_s / dt).round().max(1.0);
        let settings = Settings {
            duration: steps * dt,
            ..settings
        };
        let Some(genome) = genome_of(&trials.setup().base.genome, genes) else {
            return f64::NAN;
        };
        gait::Simulator::new(settings)
            .ok()
            .and_then(|sim| sim.score(&genome).ok())
            .map_or(f64::NAN, |c| c.distance)
    }
}

/// The records whose walk was scored.
fn scored(records: &[TrialRecord]) -> impl Iterator<Item = &TrialRecord> {
    records.iter().filter(|r| r.costs.is_some())
}

/// The trials a fit replays: every scored one, or where there are more than
/// [`MAX_FIT_LOGS`], the first half of that many (the probes) and the latest.
fn fit_logs(records: &[TrialRecord]) -> Vec<u64> {
    let all: Vec<u64> = scored(records).map(|r| r.index).collect();
    if all.len() <= MAX_FIT_LOGS {
        return all;
    }
    let half = MAX_FIT_LOGS / 2;
    let mut picked = all[..half].to_vec();
    picked.extend_from_slice(&all[all.len() - (MAX_FIT_LOGS - half)..]);
    picked
}

/// How far an unfitted randomised parameter varies either way (a fraction of its value).
pub const UNFITTED_SPREAD: f64 = 0.2;

/// The randomisation of an evolution on `bench`, fitted as `fit` says: each randomised
/// parameter the fit identified spans its interval widened to `sigmas` standard deviations
/// (log-scaled, as the interval is), one it could not identify its default range, one it did
/// not fit ±[`UNFITTED_SPREAD`] of its value, the servo frame fixed at the bench's (the
/// protocol sets it); every range clipped to the parameter's limits and holding the fitted
/// value.
pub fn ranges_of(bench: &Bench, fit: &identify::Report, sigmas: f64) -> BenchRanges {
    let mut ranges = BenchRanges::DEFAULT;
    for (param, r) in BenchRanges::params() {
        let v = (param.get)(bench);
        let fitted = fit.params.iter().find(|p| p.name == param.name);
        let [lo, hi] = match fitted {
            _ if param.name == "servo.frame" => [v, v],
            Some(p) if p.identifiable => match p.interval {
                Some([a, b]) if a > 0.0 && b > 0.0 && v > 0.0 => {
                    let (down, up) = ((a / v).ln().min(0.0), (b / v).ln().max(0.0));
                    [v * (sigmas * down).exp(), v * (sigmas * up).exp()]
                }
                _ => [v, v],
            },
            Some(_) => (r.range)(&BenchRanges::DEFAULT),
            None => [v * (1.0 - UNFITTED_SPREAD), v * (1.0 + UNFITTED_SPREAD)],
        };
        let (lo, hi) = (lo.min(v), hi.max(v));
        let clip = |x: f64| {
            let x = x.clamp(param.min, param.max);
            if param.admits(x) { x } else { v }
        };
        set_range(&mut ranges, r.field, [clip(lo), clip(hi)]);
    }
    ranges
}

/// Sets the range of the randomised parameter `field` (as `Randomized::field` names it).
fn set_range(ranges: &mut BenchRanges, field: &str, range: [f64; 2]) {
    match field {
        "servo_kp" => ranges.servo_kp = range,
        "contact_friction" => ranges.contact_friction = range,
        "carriage_viscous" => ranges.carriage_viscous = range,
        "carriage_mass" => ranges.carriage_mass = range,
        "servo_frame" => ranges.servo_frame = range,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(index: u64, scored: bool) -> TrialRecord {
        TrialRecord {
            index,
            purpose: Purpose::Validation,
            generation: 1,
            genes: vec![0.0; 12],
            costs: scored.then(gait::Costs::default),
            sim_distance_m: None,
            x_start_m: None,
            x_end_m: None,
            edge_stop_s: None,
            fault: None,
            wall_s: 0.0,
        }
    }

    #[test]
    fn a_fit_replays_the_first_and_the_latest_scored_logs() {
        let few: Vec<TrialRecord> = (0..6).map(|i| record(i, i != 2)).collect();
        assert_eq!(fit_logs(&few), vec![0, 1, 3, 4, 5]);
        let many: Vec<TrialRecord> = (0..20).map(|i| record(i, i != 1)).collect();
        assert_eq!(fit_logs(&many), vec![0, 2, 3, 4, 16, 17, 18, 19]);
    }

    #[test]
    fn the_defaults_are_valid_and_each_bad_value_is_named() {
        TransferConfig::default().validate().unwrap();
        type Break = fn(&mut TransferConfig);
        let cases: [(&str, Break); 6] = [
            ("trials", |c| c.trials = 0),
            ("probes", |c| c.probes = 0),
            ("repeats", |c| c.repeats = 11),
            ("sigmas", |c| c.sigmas = f64::NAN),
            ("population", |c| c.population = 1),
            ("keep_target", |c| c.keep_target = Some(-1.0)),
        ];
        for (field, break_it) in cases {
            let mut c = TransferConfig::default();
            break_it(&mut c);
            let e = c.validate().unwrap_err().to_string();
            assert!(e.starts_with(field), "{field}: {e}");
        }
    }
}
