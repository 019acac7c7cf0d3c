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

use anyhow::Result;
use ga::{AnyStrategy, Bound};
use gait::Genome;
use gait::file::GaitFile;

use crate::args::EvolveArgs;
use crate::bench_session::{self, edge_error};
use crate::failure::bad_input;
use crate::output;
use bench_host::trials::search::{self, Search, SearchError};
use bench_host::trials::{TrialsFile, genome_of};

/// At most this many initial gaits are trialled from a Pareto front.
const MAX_INIT_GAITS: usize = 5;

/// `cpgwalk evolve --device …` (or `--resume DIR` of such a run).
pub fn run(args: EvolveArgs) -> Result<()> {
    let t = &args.trials;
    let Some(device_name) = t.bench.device.clone() else {
        return Err(bad_input(
            "--resume of a bench run needs --device: the port the bench is on now",
        ));
    };
    let (mut file, dir) = match &args.resume {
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
    let mut search = Search::from_state(file.driver.as_ref())
        .map_err(|e| bad_input(format!("checkpoint: {e}")))?;
    if args.resume.is_some()
        && let Some(n) = t.evaluations
    {
        search.set_evaluations(n);
        file.driver = Some(search.state());
    }
    let protocol = setup.protocol;
    let done = file.trials.len();
    let quiet = args.quiet;
    let claim = bench_session::Claim::of(args.resume.is_some(), args.force);
    let (mut trials, _out_lock) =
        bench_session::open(&t.bench, &device_name, file, &dir, claim, quiet)?;
    if !quiet {
        let _ = output::say!(
            "cpgwalk evolve on the bench: {} on {} ({}), {} of {} trials done, output {}",
            search.strategy_name(),
            device_name,
            protocol,
            done,
            search.evaluations(),
            dir.display()
        );
    }
    let started = Instant::now();
    let objective = trials.setup().objective;
    let result = search.run(&mut trials, |r| {
        if !quiet {
            let _ = bench_session::say_trial(r, objective);
        }
    });
    trials.save().map_err(edge_error)?;
    if !quiet {
        bench_session::summary(&trials, started);
    }
    result.map_err(search_error).map_err(|e| {
        e.context(format!(
            "{} of {} trials done and saved: continue with `cpgwalk evolve --resume {} \
             --device PORT`",
            trials.trials().len(),
            search.evaluations(),
            dir.display()
        ))
    })
}

/// A search's error for the binary's edge: bad input exits 2, Ctrl-C 130.
fn search_error(e: SearchError) -> anyhow::Error {
    match e {
        SearchError::Trial(e) => edge_error(e),
        SearchError::Strategy(_) | SearchError::Invalid(_) => bad_input(e.to_string()),
        SearchError::Optimiser(_) => anyhow::Error::new(e),
    }
}

/// The checkpoint of `dir`, with `--protocol` and `--evaluations` given again checked
/// against it.
fn resumed(args: &EvolveArgs, dir: &Path) -> Result<TrialsFile> {
    let t = &args.trials;
    let file = TrialsFile::read(dir).map_err(|e| bad_input(format!("checkpoint {e}")))?;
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
        if n < done || n > search::MAX_EVALUATIONS {
            return Err(bad_input(format!(
                "--evaluations {n}: the run has done {done} trials already; give at least that \
                 many, at most {}",
                search::MAX_EVALUATIONS
            )));
        }
    }
    Ok(file)
}

fn new_run(args: &EvolveArgs, command: Vec<String>) -> Result<(TrialsFile, PathBuf)> {
    let t = &args.trials;
    let evaluations = t.evaluations.unwrap_or(search::DEFAULT_EVALUATIONS);
    if evaluations == 0 || evaluations > search::MAX_EVALUATIONS {
        return Err(bad_input(format!(
            "--evaluations {evaluations} must be between 1 and {}",
            search::MAX_EVALUATIONS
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
        search::box_around(&full_bounds, &base.genome.to_array(), t.radius)
    };
    let strategy = strategy_for(args, bounds.clone(), seed)?;
    let init = inits.iter().map(|g| g.to_array().to_vec()).collect();
    let search = Search::new(strategy, bounds, evaluations, init).map_err(search_error)?;
    let dir = bench_session::new_dir(args.out.as_deref(), args.force, "evolve")?;
    let setup = bench_session::new_setup(
        &t.bench,
        bench_session::DEFAULT_TRIAL_S,
        base,
        args.cost.unwrap_or_default(),
        seed,
        command,
        search.strategy_name(),
    )?;
    let mut file = TrialsFile::new(&setup).map_err(edge_error)?;
    file.driver = Some(search.state());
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

fn strategy_for(args: &EvolveArgs, bounds: Vec<Bound>, seed: u64) -> Result<AnyStrategy> {
    // The GA: at 60 trials it beat CMA-ES on the emulated bench (docs/bench-evolution.md).
    let kind = args.strategy.unwrap_or(ga::StrategyKind::Ga);
    let pop = args.pop.unwrap_or(search::DEFAULT_POPULATION);
    search::strategy(kind, pop, bounds, seed).map_err(|e| match e {
        SearchError::Strategy(kind) => bad_input(format!(
            "--strategy {}: evolution on the bench minimises one cost (--cost j1 or j2); use \
             ga or cma_es",
            kind.name()
        )),
        e => search_error(e),
    })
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
