//! `Optimizer`: the CLI's optimiser (GA, CMA-ES or NSGA-II over the default search box)
//! driven by ask/tell from Python, run in-process like `cpgwalk evolve`, and checkpointed to
//! JSON.

use std::ops::ControlFlow;

use ga::Strategy;
use gait::file::{GaitFile, Provenance};
use gait::{EvolveConfig, Genome};
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::config::{Search, config_to_json, evolve_config, history_dict, individuals, stats_dict};
use crate::errors::{Kind, config_error, ga_error, gait_error, invalid, raise};
use crate::evaluator::PyEvaluator;
use crate::file::PyGait;
use crate::model::{PyGenome, PySettings, settings_with_robot};
use crate::robot::PyRobot;

/// One genome and how it scored.
#[pyclass(name = "Individual", module = "cpgwalk._cpgwalk", frozen)]
pub struct PyIndividual {
    /// The genes (the 12 CPG genes, then the feedback genes searched, then the legs' genes:
    /// the optimiser's `gene_names`).
    #[pyo3(get)]
    pub genes: Py<PyArray1<f64>>,
    /// Its cost (J1 or J2).
    #[pyo3(get)]
    pub cost: f64,
    /// Its constraint violation (0 when feasible).
    #[pyo3(get)]
    pub violation: f64,
    /// What the genes are.
    layout: gait::GeneLayout,
}

#[pymethods]
impl PyIndividual {
    /// The genes as a `Genome`.
    #[getter]
    fn genome(&self, py: Python<'_>) -> PyResult<PyGenome> {
        let genes: Vec<f64> = self.genes.bind(py).readonly().as_array().to_vec();
        let inner = Genome::from_genes(&genes, &self.layout).ok_or_else(|| {
            let n = self.layout.len();
            invalid(format!("an individual must have {n} genes"), None)
        })?;
        Ok(PyGenome { inner })
    }

    /// Whether it is valid and satisfies the constraints.
    #[getter]
    fn feasible(&self) -> bool {
        ga::Evaluation::constrained(self.cost, self.violation).is_feasible()
    }

    fn __repr__(&self) -> String {
        format!(
            "Individual(cost={:?}, violation={:?})",
            self.cost, self.violation
        )
    }
}

fn individual(py: Python<'_>, ind: &ga::Individual, layout: gait::GeneLayout) -> PyIndividual {
    PyIndividual {
        genes: PyArray1::from_slice(py, &ind.genome).unbind(),
        cost: ind.evaluation.cost,
        violation: ind.evaluation.violation,
        layout,
    }
}

/// The CLI's optimiser, driven by ask/tell: `ask()` the next batch of genomes, evaluate them
/// anywhere, `tell(costs, violations)`. With the same seed and the same evaluations it
/// follows `cpgwalk evolve` and `cpgwalk.evolve` step for step.
#[pyclass(name = "Optimizer", module = "cpgwalk._cpgwalk")]
pub struct PyOptimizer {
    config: EvolveConfig,
    seed: u64,
    strategy: ga::AnyStrategy,
}

impl PyOptimizer {
    fn problem(&self) -> PyResult<gait::GaitProblem> {
        self.config.problem().map_err(|e| gait_error(&e))
    }

    /// What a genome's genes are here.
    fn layout(&self) -> gait::GeneLayout {
        self.config.search_box.layout()
    }
}

#[pymethods]
impl PyOptimizer {
    /// An optimiser (`strategy` `"ga"`, `"cma_es"` or `"nsga2"`, with the CLI's defaults;
    /// `None`: NSGA-II for `cost="j2"`, the GA for `"j1"`, as the CLI picks) of `pop`
    /// individuals per generation over the default search box, seeded with `seed`, for
    /// `cost` with or without constraints at `settings`. NSGA-II searches J1 against the
    /// energy sum and keeps the front (`front`); its `best` is the front's gait with the
    /// lowest J2 at `settings.energy_weight`. `robot` (default: the settings' robot) is put
    /// on the settings as `settings.replace(robot=robot)` does; the genes between its legs
    /// that it evolves are searched after the CPG and feedback genes (`gene_names`).
    #[new]
    #[pyo3(signature = (
        pop = 50, seed = 0, cost = "j1", constraints = true, settings = None, strategy = None,
        *, cpg = "rowat-selverston", feedback = None, robot = None,
    ))]
    #[allow(clippy::too_many_arguments, reason = "Python's keyword arguments")]
    fn new(
        pop: usize,
        seed: u64,
        cost: &str,
        constraints: bool,
        settings: Option<PyRef<'_, PySettings>>,
        strategy: Option<&str>,
        cpg: &str,
        feedback: Option<Vec<String>>,
        robot: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        let feedback = feedback.unwrap_or_default();
        let settings = settings_with_robot(settings.as_deref(), robot.as_deref())?;
        let search = Search {
            cpg,
            feedback: &feedback,
        };
        let config = evolve_config(pop, cost, constraints, settings, strategy, search)?;
        config.validate().map_err(|e| config_error(&e))?;
        let strategy = config.strategy(seed).map_err(|e| ga_error(&e))?;
        Ok(Self {
            config,
            seed,
            strategy,
        })
    }

    /// The next batch of genomes to evaluate, shape `(n, len(gene_names))`. Asking again before `tell`
    /// returns the same batch. (After the first generation the GA asks for
    /// `pop - elitism` genomes: the elites are not evaluated again.)
    fn ask<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let batch = self.strategy.ask();
        if batch.is_empty() {
            return Ok(PyArray2::zeros(py, [0, self.layout().len()], false));
        }
        PyArray2::from_vec2(py, batch).map_err(|e| invalid(e.to_string(), None))
    }

    /// Takes the costs (and constraint violations, default 0) of the batch from `ask`, in
    /// order, and closes the generation; returns its statistics. NaN marks a genome that
    /// could not be evaluated. NSGA-II needs the second objective too: `costs` are then the
    /// J1 values and `energies` the energy sums (`Evaluator.evaluate_objectives` gives
    /// both); the other optimisers take no `energies`.
    #[pyo3(signature = (costs, violations = None, energies = None))]
    fn tell<'py>(
        &mut self,
        py: Python<'py>,
        costs: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        violations: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        energies: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if costs.ndim() != 1 {
            return Err(invalid(
                format!("costs must be 1-D, got shape {:?}", costs.shape()),
                None,
            ));
        }
        let costs: Vec<f64> = costs.as_array().iter().copied().collect();
        let violations: Vec<f64> = match &violations {
            Some(v) if v.shape() != [costs.len()] => {
                return Err(invalid(
                    format!(
                        "violations must have the shape of costs ({},), got {:?}",
                        costs.len(),
                        v.shape()
                    ),
                    None,
                ));
            }
            Some(v) => v.as_array().iter().copied().collect(),
            None => vec![0.0; costs.len()],
        };
        let energies: Option<Vec<f64>> = match (&energies, self.config.is_pareto()) {
            (Some(e), true) if e.shape() == [costs.len()] => {
                Some(e.as_array().iter().copied().collect())
            }
            (Some(e), true) => {
                return Err(invalid(
                    format!(
                        "energies must have the shape of costs ({},), got {:?}",
                        costs.len(),
                        e.shape()
                    ),
                    Some("energies"),
                ));
            }
            (None, true) => {
                return Err(invalid(
                    "NSGA-II needs both objectives: tell(j1, violations, energies=...)",
                    Some("energies"),
                ));
            }
            (Some(_), false) => {
                return Err(invalid(
                    format!(
                        "energies are NSGA-II's second objective; {} takes costs only",
                        self.config.strategy_name()
                    ),
                    Some("energies"),
                ));
            }
            (None, false) => None,
        };
        let evaluations: Vec<ga::Evaluation> = match &energies {
            // As `GaitProblem` scores: a genome that could not run is INVALID (NaN
            // everywhere), every other one carries (J1, energy).
            Some(energies) => costs
                .iter()
                .zip(&violations)
                .zip(energies)
                .map(|((&c, &v), &e)| {
                    if c.is_nan() && v.is_nan() && e.is_nan() {
                        ga::Evaluation::INVALID
                    } else {
                        ga::Evaluation::multi([c, e], v)
                    }
                })
                .collect(),
            None => costs
                .iter()
                .zip(&violations)
                .map(|(&c, &v)| ga::Evaluation::constrained(c, v))
                .collect(),
        };
        let stats = self.strategy.tell(&evaluations).map_err(|e| ga_error(&e))?;
        stats_dict(py, stats)
    }

    /// Runs generations in-process until `generations` are done in all (ask, evaluate on
    /// `threads` threads without the GIL, tell), exactly as `cpgwalk evolve`. `callback`,
    /// if given, gets each generation's statistics as a dict; a true return value stops the
    /// run. Returns why it stopped (`"generations"`, `"observer"`, ...).
    #[pyo3(signature = (generations, threads = 1, callback = None))]
    fn run(
        &mut self,
        py: Python<'_>,
        generations: u64,
        threads: usize,
        callback: Option<Py<PyAny>>,
    ) -> PyResult<String> {
        let problem = self.problem()?;
        let mut stop = self.config.stop.clone();
        stop.max_generations = Some(generations);
        if generations > gait::limits::MAX_GENERATIONS {
            return Err(config_error(&gait::ConfigError::Generations {
                value: Some(generations),
            }));
        }
        let options = ga::RunOptions {
            threads,
            chunk_size: None,
            stop,
        };
        let mut failure: Option<PyErr> = None;
        let strategy = &mut self.strategy;
        let report = py.detach(|| {
            let mut observer = |stats: &ga::GenerationStats, _: Option<&ga::Individual>| {
                Python::attach(|py| {
                    let step = || -> PyResult<bool> {
                        py.check_signals()?;
                        match &callback {
                            Some(cb) => cb.bind(py).call1((stats_dict(py, stats)?,))?.is_truthy(),
                            None => Ok(false),
                        }
                    };
                    match step() {
                        Ok(false) => ControlFlow::Continue(()),
                        Ok(true) => ControlFlow::Break(()),
                        Err(e) => {
                            failure = Some(e);
                            ControlFlow::Break(())
                        }
                    }
                })
            };
            ga::run(strategy.as_dyn_mut(), &problem, &options, &mut observer)
        });
        if let Some(e) = failure {
            return Err(e);
        }
        let report = report.map_err(|e| ga_error(&e))?;
        let reason = serde_json::to_value(report.reason)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_else(|| format!("{:?}", report.reason));
        Ok(reason)
    }

    /// The best individual so far (`None` before the first `tell`); for NSGA-II the front's
    /// member with the lowest J2 at `settings.energy_weight` (its `cost` is J1).
    #[getter]
    fn best(&self, py: Python<'_>) -> Option<PyIndividual> {
        self.config
            .pick(&self.strategy)
            .map(|b| individual(py, b, self.layout()))
    }

    /// NSGA-II's front: every feasible non-dominated gait told so far, sorted by J1, as a
    /// dict of arrays `genes` `(n, len(gene_names))`, `j1`, `energy` and `violation`; `None` for the
    /// other optimisers.
    #[getter]
    fn front<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(front) = self.strategy.front() else {
            return Ok(None);
        };
        let (genes, j1, violation) = individuals(py, front, self.layout().len())?;
        let energy: Vec<f64> = front
            .iter()
            .map(|i| {
                i.evaluation
                    .objective_values()
                    .get(1)
                    .copied()
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let d = PyDict::new(py);
        d.set_item("genes", genes)?;
        d.set_item("j1", j1)?;
        d.set_item("energy", PyArray1::from_vec(py, energy))?;
        d.set_item("violation", violation)?;
        Ok(Some(d))
    }

    /// The best genome so far as a `Gait` with its settings, its costs (simulated again, as
    /// the CLI writes `best.json`) and the provenance of the run.
    fn best_gait(&self, py: Python<'_>) -> PyResult<PyGait> {
        let best = self.config.pick(&self.strategy).ok_or_else(|| {
            raise(
                Kind::State,
                "no generation has been told yet (or no feasible gait is on the front)",
                &[],
            )
        })?;
        let problem = self.problem()?;
        let genome = problem.genome(&best.genome).ok_or_else(|| {
            let n = problem.layout().len();
            invalid(format!("the best individual does not have {n} genes"), None)
        })?;
        let costs = py
            .detach(|| problem.simulator().score(&genome))
            .map_err(|e| gait_error(&e))?;
        let provenance = Provenance {
            cpgwalk_version: Some(env!("CARGO_PKG_VERSION").to_owned()),
            seed: Some(self.seed),
            generations: Some(self.strategy.generation()),
            evaluations: Some(self.strategy.evaluations()),
            cost: Some(self.config.cost.name().to_owned()),
            constraints: Some(self.config.constraints),
            strategy: Some(self.config.strategy_name().to_owned()),
            command: None,
            created_unix: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .ok()
                .map(|d| d.as_secs()),
        };
        let mut file = GaitFile::new(genome, self.config.settings);
        file.costs = Some(costs);
        file.provenance = Some(provenance);
        Ok(PyGait { inner: file })
    }

    /// The names of the genes of a genome here, in order: the 12 CPG genes, then the feedback
    /// genes searched, then the genes between the legs the robot evolves (`legs.phase`,
    /// `legs.coupling`).
    #[getter]
    fn gene_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.layout().names().collect::<Vec<_>>())
    }

    /// Generations completed.
    #[getter]
    fn generation(&self) -> u64 {
        self.strategy.generation()
    }

    /// Evaluations told so far.
    #[getter]
    fn evaluations(&self) -> u64 {
        self.strategy.evaluations()
    }

    /// Generations since the best so far last improved.
    #[getter]
    fn generations_since_improvement(&self) -> u64 {
        self.strategy.generations_since_improvement()
    }

    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The optimiser's name (`"ga"`, `"cma_es"` or `"nsga2"`).
    #[getter]
    fn strategy(&self) -> &'static str {
        self.config.strategy_name()
    }

    /// The cost minimised (`"j1"` or `"j2"`).
    #[getter]
    fn cost(&self) -> &'static str {
        self.config.cost.name()
    }

    /// Whether the constraints apply.
    #[getter]
    fn constraints(&self) -> bool {
        self.config.constraints
    }

    /// The simulation settings.
    #[getter]
    fn settings(&self) -> PySettings {
        PySettings {
            inner: self.config.settings,
        }
    }

    /// Every completed generation's statistics: one array per `GenerationStats` field
    /// (`generation`, `best_cost`, `best_violation`, `mean_cost`, `worst_cost`, `std_cost`,
    /// `feasible_fraction`, `invalid`, `diversity`, `evaluations`, `wall_time_s`, and
    /// NSGA-II's `front_size`, `hypervolume`: NaN for the others).
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        history_dict(py, self.strategy.stats())
    }

    /// The current population as `(genes (n, len(gene_names)), costs (n,), violations (n,))`.
    fn population<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let (g, c, v) = individuals(py, self.strategy.population(), self.layout().len())?;
        PyTuple::new(py, [g.into_any(), c.into_any(), v.into_any()])
    }

    /// The evaluator of this optimiser's problem (same cost, constraints and settings).
    #[pyo3(signature = (threads = 1))]
    fn evaluator(&self, threads: usize) -> PyResult<PyEvaluator> {
        PyEvaluator::build(self.config.clone(), threads, "auto")
    }

    /// The job's configuration (`gait::EvolveConfig`) as JSON.
    fn config_json(&self) -> PyResult<String> {
        config_to_json(&self.config)
    }

    /// A checkpoint of the whole state as JSON (the layout of the CLI's `checkpoint.json`);
    /// `Optimizer.from_json` continues exactly.
    fn to_json(&self) -> PyResult<String> {
        gait::RunCheckpoint::new(
            self.seed,
            Vec::new(),
            self.config.clone(),
            self.strategy.clone(),
        )
        .to_json()
        .map_err(|e| config_error(&e))
    }

    /// Restores an optimiser from `to_json`'s output or a CLI run's `checkpoint.json`.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let run = gait::RunCheckpoint::from_json(text)
            .and_then(gait::RunCheckpoint::validate)
            .map_err(|e| config_error(&e))?;
        Ok(Self {
            config: run.config,
            seed: run.seed,
            strategy: run.strategy,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Optimizer(strategy={:?}, cost={:?}, seed={}, generation={})",
            self.strategy(),
            self.cost(),
            self.seed,
            self.generation()
        )
    }
}
