//! `cpgwalk evolve --device`: evolution on the bench, an optimiser driving a trial session
//! (`bench_host::trials::BenchTrials`: health check, trial, score, reset, the files;
//! `docs/bench-evolution.md`).
//!
//! The search: the optimiser (`--strategy`, the GA by default) asks for a batch, each member
//! is a trial, the batch is told; after every generation the incumbent (the gait with the
//! lowest mean cost over its trials) is trialled again. Bench costs are noisy, so the run
//! reports every gait's mean ± sd over its trials and `best.json` is the lowest mean. The
//! optimiser's state rides in the session's checkpoint ([`Search`]).
//!
//! Ctrl-C during a trial makes the leg safe and ends the run with the checkpoint of the
//! trials done; the interrupted trial is not counted, and `--resume DIR` runs it again.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use ga::{AnyStrategy, Bound, Evaluation};
use gait::file::GaitFile;
use gait::{Genome, Objective};
use serde::{Deserialize, Serialize};

use crate::args::EvolveArgs;
use crate::bench_session::{self, edge_error};
use crate::failure::bad_input;
use crate::output;
use bench_host::trials::{
    BenchTrials, Purpose, TrialRecord, TrialsFile, genome_of, objective_cost,
};

/// Trials in all when `--evaluations` is not given.
const DEFAULT_EVALUATIONS: u64 = 100;
/// The most trials a run may have.
const MAX_EVALUATIONS: u64 = 100_000;
/// The default batch for bench evolution (a budget of 50–300 trials).
const DEFAULT_POPULATION: usize = 6;
/// At most this many initial gaits are trialled from a Pareto front.
const MAX_INIT_GAITS: usize = 5;
/// The evaluation a failed trial is told: feasible never, worse than any real violation.
const FAILED: Evaluation = Evaluation::constrained(0.0, 1e6);

/// The optimiser's state, kept in the session's checkpoint after every trial.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Search {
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
    /// The `--init` gaits not trialled yet.
    init_pending: Vec<Vec<f64>>,
    /// The optimiser's generations.
    generation: u64,
    /// The session's trials this state has booked (a trial recorded after the last save of
    /// this state is booked again on resume).
    booked: u64,
}

/// The search as it runs: its saved state, the optimiser asked, the current batch.
struct Driver {
    search: Search,
    strategy: AnyStrategy,
    batch: Vec<Vec<f64>>,
}

impl Driver {
    fn new(search: Search) -> Self {
        Self {
            strategy: search.strategy.clone(),
            search,
            batch: Vec::new(),
        }
    }

    /// The next trial: what it is for and its genes (`None`: the budget is spent).
    fn next(&mut self, trials: &BenchTrials) -> Option<(Purpose, Vec<f64>)> {
        if trials.trials().len() as u64 >= self.search.evaluations {
            return None;
        }
        if let Some(g) = self.search.init_pending.first() {
            return Some((Purpose::Init, g.clone()));
        }
        if self.search.reevaluation_due {
            if let Some(i) = trials.incumbent() {
                return Some((Purpose::Reevaluation, trials.gaits().all()[i].genes.clone()));
            }
            self.search.reevaluation_due = false;
        }
        if self.batch.is_empty() {
            self.batch = self.strategy.as_dyn_mut().ask().to_vec();
        }
        self.batch
            .get(self.search.told.len())
            .map(|g| (Purpose::Candidate, g.clone()))
    }

    /// Books a trial: the optimiser is told its batch once every member has a score.
    fn book(&mut self, record: &TrialRecord, objective: Objective) -> Result<()> {
        self.search.booked = record.index + 1;
        match record.purpose {
            Purpose::Init => {
                if !self.search.init_pending.is_empty() {
                    self.search.init_pending.remove(0);
                }
            }
            Purpose::Reevaluation => self.search.reevaluation_due = false,
            Purpose::Candidate => {
                if self.batch.is_empty() {
                    self.batch = self.strategy.as_dyn_mut().ask().to_vec();
                }
                let evaluation = match record.costs {
                    Some(c) => Evaluation::constrained(objective_cost(objective, &c), c.violation),
                    None => FAILED,
                };
                self.search.told.push(evaluation);
                if self.search.told.len() >= self.batch.len() {
                    self.strategy
                        .as_dyn_mut()
                        .tell(&self.search.told)
                        .map_err(|e| anyhow!("the optimiser: {e}"))?;
                    self.search.told.clear();
                    self.batch.clear();
                    self.search.strategy = self.strategy.clone();
                    self.search.generation += 1;
                    self.search.reevaluation_due = true;
                }
            }
        }
        Ok(())
    }
}

/// `cpgwalk evolve --device …` (or `--resume DIR` of such a run).
pub fn run(args: EvolveArgs) -> Result<()> {
    let t = &args.trials;
    let Some(device_name) = t.bench.device.clone() else {
        return Err(bad_input(
            "--resume of a bench run needs --device: the port the bench is on now",
        ));
    };
    let (file, dir) = match &args.resume {
        Some(dir) => (resumed(&args, dir)?, dir.clone()),
        None => new_run(&args, output::command_line())?,
    };
    let setup = file.setup().map_err(edge_error)?;
    if !setup.base.settings.robot.is_one_leg() {
        return Err(bad_input(format!(
            "evolve --device evolves one-leg gaits on the bench so far: the robot {:?} has two \
             legs (its trials would need a two-leg reset and score); evolve it in simulation \
             (`cpgwalk evolve --robot FILE` without --device) and play the result with \
             `cpgwalk run --robot FILE`",
            setup.base.settings.robot.name().as_str()
        )));
    }
    let search: Search = file
        .driver
        .clone()
        .ok_or_else(|| anyhow!("the checkpoint holds no optimiser"))
        .and_then(|v| serde_json::from_value(v).context("the optimiser's state"))
        .map_err(|e| bad_input(format!("checkpoint: {e:#}")))?;
    search
        .strategy
        .validate_state()
        .map_err(|e| bad_input(format!("checkpoint: the optimiser: {e}")))?;
    let protocol = setup.protocol;
    let claim = match (&args.resume, args.force) {
        (Some(_), _) => ("--resume", output::Claim::Resume),
        (None, true) => ("--out", output::Claim::Overwrite),
        (None, false) => ("--out", output::Claim::New),
    };
    let done = file.trials.len();
    let quiet = args.quiet;
    let claim = bench_session::Claim {
        flag: claim.0,
        claim: claim.1,
    };
    let (mut trials, _out_lock) =
        bench_session::open(&t.bench, &device_name, file, &dir, claim, quiet)?;
    let mut driver = Driver::new(search);
    if !quiet {
        let _ = output::say!(
            "cpgwalk evolve on the bench: {} on {} ({}), {} of {} trials done, output {}",
            strategy_name(&driver.strategy),
            device_name,
            protocol,
            done,
            driver.search.evaluations,
            dir.display()
        );
    }
    let started = Instant::now();
    let result = drive_search(&mut trials, &mut driver, quiet);
    trials.save().map_err(edge_error)?;
    if !quiet {
        bench_session::summary(&trials, started);
    }
    result.map_err(|e| {
        e.context(format!(
            "{} of {} trials done and saved: continue with `cpgwalk evolve --resume {} \
             --device PORT`",
            trials.trials().len(),
            driver.search.evaluations,
            dir.display()
        ))
    })
}

/// The trials the optimiser asks for, until the budget is spent or something stops the run.
fn drive_search(trials: &mut BenchTrials, driver: &mut Driver, quiet: bool) -> Result<()> {
    let objective = trials.setup().objective;
    // Trials recorded after the optimiser's state was last saved are booked again.
    for r in &trials.trials()[driver.search.booked as usize..] {
        driver.book(r, objective)?;
    }
    while let Some((purpose, genes)) = driver.next(trials) {
        let r = trials
            .run(&genes, purpose, driver.search.generation)
            .map_err(edge_error)?
            .clone();
        driver.book(&r, objective)?;
        trials
            .set_driver(serde_json::to_value(&driver.search)?)
            .map_err(edge_error)?;
        if !quiet {
            let _ = bench_session::say_trial(&r, objective);
        }
    }
    Ok(())
}

/// The checkpoint of `dir`, with `--protocol` and `--evaluations` given again checked
/// against it.
fn resumed(args: &EvolveArgs, dir: &Path) -> Result<TrialsFile> {
    let t = &args.trials;
    let mut file = TrialsFile::read(dir).map_err(|e| bad_input(format!("checkpoint {e}")))?;
    let setup = file.setup().map_err(edge_error)?;
    // The run's own protocol and budget; a flag given again must agree (the protocol is the
    // bench's) or extend the budget.
    if let Some(p) = t.bench.protocol
        && p != setup.protocol
    {
        return Err(bad_input(format!(
            "--protocol {p}: the run was on the {} protocol (its checkpoint says so); resume it \
             without --protocol, or with --protocol {}",
            setup.protocol, setup.protocol
        )));
    }
    if let Some(n) = t.evaluations {
        let done = file.trials.len() as u64;
        if n < done || n > MAX_EVALUATIONS {
            return Err(bad_input(format!(
                "--evaluations {n}: the run has done {done} trials already; give at least that \
                 many, at most {MAX_EVALUATIONS}"
            )));
        }
        if let Some(v) = file.driver.as_mut().and_then(|d| d.get_mut("evaluations")) {
            *v = n.into();
        }
    }
    Ok(file)
}

fn new_run(args: &EvolveArgs, command: Vec<String>) -> Result<(TrialsFile, PathBuf)> {
    let t = &args.trials;
    let evaluations = t.evaluations.unwrap_or(DEFAULT_EVALUATIONS);
    if evaluations == 0 || evaluations > MAX_EVALUATIONS {
        return Err(bad_input(format!(
            "--evaluations {evaluations} must be between 1 and {MAX_EVALUATIONS}"
        )));
    }
    if !(t.radius.is_finite() && t.radius > 0.0 && t.radius <= 1.0) {
        return Err(bad_input(format!(
            "--radius {} must be in (0, 1]: half the box's width per gene, in the unit space",
            t.radius
        )));
    }
    let (mut base, inits) = match &t.init {
        Some(p) => read_base(p)?,
        None => (
            GaitFile::new(Genome::EXAMPLE, gait::Settings::default()),
            Vec::new(),
        ),
    };
    crate::model::apply(&args.model, &mut base.settings)?;
    let seed = bench_session::seed_or_clock(args.seed);
    let full = gait::SearchBox::for_cpg(base.genome.cpg);
    let full_bounds: Vec<Bound> = gait::GaitProblem::bounds_of(&full)
        .into_iter()
        .take(12)
        .collect();
    let bounds = if inits.is_empty() {
        full_bounds
    } else {
        box_around(&full_bounds, &base.genome.to_array(), t.radius)
    };
    let strategy = strategy_for(args, bounds.clone(), seed)?;
    let dir = bench_session::new_dir(args.out.as_deref(), args.force, "evolve")?;
    let setup = bench_session::new_setup(
        &t.bench,
        base,
        args.cost.unwrap_or_default(),
        seed,
        command,
        strategy_name(&strategy),
    )?;
    let mut file = TrialsFile::new(&setup).map_err(edge_error)?;
    let search = Search {
        evaluations,
        bounds,
        strategy,
        told: Vec::new(),
        reevaluation_due: false,
        init_pending: inits.iter().map(|g| g.to_array().to_vec()).collect(),
        generation: 0,
        booked: 0,
    };
    file.driver = Some(serde_json::to_value(&search)?);
    Ok((file, dir))
}

fn read_base(path: &Path) -> Result<(GaitFile, Vec<Genome>)> {
    let gait_at = |p: &Path| crate::run::read_gait(p);
    let front = |p: &Path, base: &GaitFile| -> Result<Vec<Genome>> {
        let text = output::read_capped(p, output::MAX_INPUT_BYTES)
            .map_err(|e| bad_input(format!("cannot read {}: {e}", p.display())))?;
        let front = crate::pareto::parse(&text)
            .map_err(|e| bad_input(format!("{}: {e:#}", p.display())))?;
        Ok(front
            .members
            .iter()
            .take(MAX_INIT_GAITS)
            .filter_map(|m| front_genome(&base.genome, &front.layout, &m.genes))
            .collect())
    };
    if path.is_dir() {
        let base = gait_at(&path.join("best.json"))?;
        let mut gaits = vec![base.genome];
        let pareto = path.join("pareto.csv");
        if pareto.exists() {
            gaits.extend(front(&pareto, &base)?);
        }
        return Ok((base, gaits));
    }
    if path.extension().is_some_and(|e| e == "csv") {
        let base = GaitFile::new(Genome::EXAMPLE, gait::Settings::default());
        let gaits = front(path, &base)?;
        if gaits.is_empty() {
            return Err(bad_input(format!("{} holds no gait", path.display())));
        }
        return Ok((
            GaitFile {
                genome: gaits[0],
                ..base
            },
            gaits,
        ));
    }
    let base = gait_at(path)?;
    let gaits = vec![base.genome];
    Ok((base, gaits))
}

/// The box of `radius` (unit space) around `centre`, inside `bounds`.
fn box_around(bounds: &[Bound], centre: &[f64], radius: f64) -> Vec<Bound> {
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

fn strategy_for(args: &EvolveArgs, bounds: Vec<Bound>, seed: u64) -> Result<AnyStrategy> {
    // The GA: at 60 trials it beat CMA-ES on the emulated bench (docs/bench-evolution.md).
    let kind = args.strategy.unwrap_or(ga::StrategyKind::Ga);
    let mut config = gait::strategy_config(kind);
    let pop = args.pop.unwrap_or(DEFAULT_POPULATION);
    match &mut config {
        ga::StrategyConfig::Ga(c) => c.population = pop,
        ga::StrategyConfig::CmaEs(c) => {
            c.population = Some(pop);
            c.initial_sigma = 0.3;
        }
        ga::StrategyConfig::Nsga2(_)
        | ga::StrategyConfig::MapElites(_)
        | ga::StrategyConfig::CmaMe(_) => {
            return Err(bad_input(format!(
                "--strategy {}: evolution on the bench minimises one cost (--cost j1 or j2); \
                 use ga or cma_es",
                kind.name()
            )));
        }
    }
    config
        .build(bounds, seed)
        .map_err(|e| bad_input(format!("the optimiser: {e}")))
}

fn strategy_name(s: &AnyStrategy) -> &'static str {
    match s {
        AnyStrategy::Ga(_) => ga::StrategyKind::Ga.name(),
        AnyStrategy::CmaEs(_) => ga::StrategyKind::CmaEs.name(),
        AnyStrategy::Nsga2(_) => ga::StrategyKind::Nsga2.name(),
        AnyStrategy::MapElites(_) => ga::StrategyKind::MapElites.name(),
        AnyStrategy::CmaMe(_) => ga::StrategyKind::CmaMe.name(),
    }
}

/// A front's gait as a start of the bench evolution, which evolves the 12 CPG genes: its CPG
/// genes on the base's feedback (a front's feedback and two-leg genes are not searched on the
/// bench); `None` for a front of another kind of CPG.
fn front_genome(base: &Genome, layout: &gait::GeneLayout, genes: &[f64]) -> Option<Genome> {
    if layout.cpg() != base.cpg {
        return None;
    }
    genome_of(base, genes.get(..12)?)
}
