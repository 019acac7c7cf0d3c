//! `Evaluator`: a batch of genomes scored by the gait simulator on a rayon pool, with the GIL
//! released, for optimisers written in Python (pymoo, pycma, DEAP, ...). Each thread scores
//! its contiguous chunk with the batched SIMD kernel (`gait::Simulator::score_batch`), which
//! gives the scalar simulator's bits.

use std::sync::OnceLock;

use gait::{Costs, EvolveConfig, GaitProblem, Kernel};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::config::{Floats, Search, config_from_json, config_to_json, evolve_config};
use crate::errors::{Kind, config_error, ga_error, gait_error, invalid, raise};
use crate::model::{PySettings, settings_with_robot};
use crate::robot::PyRobot;

/// Scores genomes exactly as the optimiser in `cpgwalk.evolve` (and the CLI) does:
/// `evaluate` goes through `ga::ParallelEvaluator` and `gait::GaitProblem`.
#[pyclass(name = "Evaluator", module = "cpgwalk._cpgwalk", frozen)]
pub struct PyEvaluator {
    config: EvolveConfig,
    problem: GaitProblem,
    evaluator: ga::ParallelEvaluator,
    threads: usize,
    /// The pool for `costs`, made on first use.
    pool: OnceLock<Option<rayon::ThreadPool>>,
}

impl PyEvaluator {
    /// Every row of `genomes` evaluated on the pool, without the GIL.
    fn evaluations(
        &self,
        py: Python<'_>,
        genomes: PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    ) -> PyResult<Vec<ga::Evaluation>> {
        let rows = genome_rows(&genomes, self.problem.layout().len())?;
        drop(genomes);
        let mut out = vec![ga::Evaluation::INVALID; rows.len()];
        let (evaluator, problem) = (&self.evaluator, &self.problem);
        py.detach(|| evaluator.evaluate(problem, &rows, &mut out))
            .map_err(|e| ga_error(&e))?;
        Ok(out)
    }

    /// An evaluator for the problem `config` describes, on `threads` threads, scoring with
    /// `kernel` (`"auto"`, `"scalar"` or a name like `"avx2-x16"`).
    pub fn build(config: EvolveConfig, threads: usize, kernel: &str) -> PyResult<Self> {
        let kernel = Kernel::choice(kernel)
            .map_err(|e| invalid(format!("kernel {kernel:?}: {e}"), Some("kernel")))?;
        config.validate().map_err(|e| config_error(&e))?;
        let problem = config
            .problem()
            .map_err(|e| gait_error(&e))?
            .with_kernel(kernel);
        let evaluator = ga::ParallelEvaluator::new(threads).map_err(|e| ga_error(&e))?;
        Ok(Self {
            config,
            problem,
            evaluator,
            threads,
            pool: OnceLock::new(),
        })
    }

    fn pool(&self) -> PyResult<Option<&rayon::ThreadPool>> {
        if self.pool.get().is_none() {
            let pool = if self.threads > 1 {
                let p = rayon::ThreadPoolBuilder::new()
                    .num_threads(self.threads)
                    .thread_name(|i| format!("cpgwalk-py-eval-{i}"))
                    .build()
                    .map_err(|e| {
                        raise(
                            Kind::State,
                            format!("could not start {} threads: {e}", self.threads),
                            &[],
                        )
                    })?;
                Some(p)
            } else {
                None
            };
            let _ = self.pool.set(pool);
        }
        Ok(self.pool.get().and_then(Option::as_ref))
    }
}

/// The rows of an `(n, n_genes)` array.
pub fn genome_rows(
    genomes: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    n_genes: usize,
) -> PyResult<Vec<Vec<f64>>> {
    let shape = genomes.shape();
    if shape.len() != 2 || shape[1] != n_genes {
        return Err(invalid(
            format!("genomes must be an array of shape (n, {n_genes}), got {shape:?}"),
            None,
        ));
    }
    Ok(genomes
        .as_array()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect())
}

#[pymethods]
impl PyEvaluator {
    /// An evaluator of genomes for `cost` (`"j1"` or `"j2"`), with or without the
    /// constraints `theta2 >= 0`, `theta3 >= 0`, at `settings` (default: the spec's), on a
    /// pool of `threads` threads.
    ///
    /// `kernel` picks how rollouts run: `"auto"` (the fastest batched SIMD kernel this
    /// machine has), `"scalar"` (one genome at a time) or a name such as `"avx2-x16"`; every
    /// choice gives the same bits (a two-leg robot's rollouts run one genome at a time).
    ///
    /// `robot` (default: the settings' robot) is put on the settings as
    /// `settings.replace(robot=robot)` does; the genes between its legs that it evolves are
    /// searched after the CPG and feedback genes (`gene_names`).
    #[new]
    #[pyo3(signature = (
        settings = None, cost = "j1", constraints = true, threads = 1, kernel = "auto",
        *, cpg = "rowat-selverston", feedback = None, robot = None,
    ))]
    #[allow(clippy::too_many_arguments, reason = "Python's keyword arguments")]
    fn new(
        settings: Option<PyRef<'_, PySettings>>,
        cost: &str,
        constraints: bool,
        threads: usize,
        kernel: &str,
        cpg: &str,
        feedback: Option<Vec<String>>,
        robot: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        let feedback = feedback.unwrap_or_default();
        let settings = settings_with_robot(settings.as_deref(), robot.as_deref())?;
        let pop = ga::GaConfig::default().population;
        let search = Search {
            cpg,
            feedback: &feedback,
        };
        Self::build(
            evolve_config(pop, cost, constraints, settings, Some("ga"), search)?,
            threads,
            kernel,
        )
    }

    /// The evaluator for a configuration in JSON (`config_json()` of an `Evaluator` or an
    /// `Optimizer`): how distributed workers rebuild it.
    #[staticmethod]
    #[pyo3(signature = (config, threads = 1, kernel = "auto"))]
    fn from_config_json(config: &str, threads: usize, kernel: &str) -> PyResult<Self> {
        Self::build(config_from_json(config)?, threads, kernel)
    }

    /// The configuration as JSON.
    fn config_json(&self) -> PyResult<String> {
        config_to_json(&self.config)
    }

    /// The cost and constraint violation of each row of `genomes` (shape `(n, len(gene_names))`), as the
    /// optimiser sees them: `cost` is J1 or J2, `violation` is 0 without constraints, and a
    /// genome the simulator cannot run (NaN or non-positive time constant, divergence) has
    /// NaN for both. Runs in parallel without the GIL.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        genomes: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<(Floats<'py>, Floats<'py>)> {
        let out = self.evaluations(py, genomes)?;
        let cost: Vec<f64> = out.iter().map(|e| e.cost).collect();
        let violation: Vec<f64> = out.iter().map(|e| e.violation).collect();
        Ok((
            PyArray1::from_vec(py, cost),
            PyArray1::from_vec(py, violation),
        ))
    }

    /// The objectives and constraint violation of each row of `genomes` (shape `(n, len(gene_names))`),
    /// as the optimiser sees them: `objectives` has shape `(n, 1)` (J1 or J2) or, for an
    /// NSGA-II configuration, `(n, 2)` (J1, energy); NaN rows (and violations) where the
    /// simulator cannot run the genome. What `cpgwalk.evaluate_chunk` returns to an executor.
    fn evaluate_objectives<'py>(
        &self,
        py: Python<'py>,
        genomes: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<(Bound<'py, numpy::PyArray2<f64>>, Floats<'py>)> {
        let out = self.evaluations(py, genomes)?;
        let width = if self.problem.has_energy_objective() {
            2
        } else {
            1
        };
        let mut flat = Vec::with_capacity(out.len() * width);
        for e in &out {
            let values = e.objective_values();
            if values.len() == width {
                flat.extend_from_slice(values);
            } else {
                flat.extend(std::iter::repeat_n(f64::NAN, width));
            }
        }
        let objectives = numpy::ndarray::Array2::from_shape_vec((out.len(), width), flat)
            .map_err(|e| invalid(e.to_string(), None))?;
        let violation: Vec<f64> = out.iter().map(|e| e.violation).collect();
        Ok((
            numpy::PyArray2::from_owned_array(py, objectives),
            PyArray1::from_vec(py, violation),
        ))
    }

    /// The cost, constraint violation and gait descriptors of each row of `genomes` (shape
    /// `(n, len(gene_names))`), for a quality-diversity optimiser such as pyribs: `costs` and
    /// `violations` as `evaluate` returns them, `measures` of shape `(n, len(descriptors))`
    /// with the descriptors (`"duty_factor"`, `"stride_frequency"`, `"step_length"`, and for
    /// two legs `"second_duty_factor"`, `"phase_lag"`) tallied in the same rollout. NaN
    /// where the simulator cannot run the genome (and a phase lag without one). Runs in
    /// parallel without the GIL.
    #[pyo3(signature = (genomes, descriptors = vec!["duty_factor".to_string(), "stride_frequency".to_string()]))]
    fn evaluate_measures<'py>(
        &self,
        py: Python<'py>,
        genomes: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        descriptors: Vec<String>,
    ) -> PyResult<(Floats<'py>, Floats<'py>, Bound<'py, numpy::PyArray2<f64>>)> {
        let chosen = gait::Descriptor::parse_list(&descriptors.join(","))
            .map_err(|e| invalid(format!("descriptors: {e}"), Some("descriptors")))?;
        let one_leg = self.problem.simulator().settings().robot.is_one_leg();
        if let Some(d) = chosen.iter().find(|d| d.needs_two_legs() && one_leg) {
            return Err(invalid(
                format!("descriptors: {d} needs a two-leg robot but this one has one leg"),
                Some("descriptors"),
            ));
        }
        let width = chosen.len();
        let problem = self.problem.clone().with_descriptors(chosen);
        let rows = genome_rows(&genomes, problem.layout().len())?;
        drop(genomes);
        let mut out = vec![ga::Evaluation::INVALID; rows.len()];
        let evaluator = &self.evaluator;
        py.detach(|| evaluator.evaluate(&problem, &rows, &mut out))
            .map_err(|e| ga_error(&e))?;
        let mut flat = Vec::with_capacity(out.len() * width);
        for e in &out {
            let m = e.measures.as_slice();
            if m.len() == width {
                flat.extend_from_slice(m);
            } else {
                flat.extend(std::iter::repeat_n(f64::NAN, width));
            }
        }
        let measures = numpy::ndarray::Array2::from_shape_vec((out.len(), width), flat)
            .map_err(|e| invalid(e.to_string(), None))?;
        Ok((
            PyArray1::from_vec(py, out.iter().map(|e| e.cost).collect()),
            PyArray1::from_vec(py, out.iter().map(|e| e.violation).collect()),
            numpy::PyArray2::from_owned_array(py, measures),
        ))
    }

    /// Every cost of each row of `genomes` (shape `(n, len(gene_names))`): a dict of arrays `j1`, `j2`,
    /// `energy`, `violation` (always the constraint violation) and `distance`; NaN where the
    /// simulator cannot run the genome. Runs in parallel without the GIL.
    fn costs<'py>(
        &self,
        py: Python<'py>,
        genomes: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let rows = genome_rows(&genomes, self.problem.layout().len())?;
        drop(genomes);
        let pool = self.pool()?;
        let problem = &self.problem;
        // One contiguous chunk per thread, each scored as batches; NaN where a row cannot run.
        let results: Vec<Option<Costs>> = py.detach(|| match pool {
            Some(pool) if !rows.is_empty() => {
                let chunk = rows.len().div_ceil(self.threads);
                pool.install(|| {
                    rows.par_chunks(chunk)
                        .map(|c| problem.costs_of(c))
                        .collect::<Vec<_>>()
                        .concat()
                })
            }
            _ => problem.costs_of(&rows),
        });
        let column = |f: fn(&Costs) -> f64| -> Vec<f64> {
            results
                .iter()
                .map(|c| c.as_ref().map_or(f64::NAN, f))
                .collect()
        };
        let d = PyDict::new(py);
        d.set_item("j1", PyArray1::from_vec(py, column(|c| c.j1)))?;
        d.set_item("j2", PyArray1::from_vec(py, column(|c| c.j2)))?;
        d.set_item("energy", PyArray1::from_vec(py, column(|c| c.energy)))?;
        d.set_item("violation", PyArray1::from_vec(py, column(|c| c.violation)))?;
        d.set_item("distance", PyArray1::from_vec(py, column(|c| c.distance)))?;
        Ok(d)
    }

    /// The number of evaluation threads.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// The rollout kernel: `"scalar"` or a batched kernel's name such as `"avx512-x32"`.
    #[getter]
    fn kernel(&self) -> String {
        Kernel::choice_name(self.problem.kernel()).to_string()
    }

    /// The cost minimised (`"j1"` or `"j2"`).
    #[getter]
    fn cost(&self) -> &'static str {
        self.problem.objective().name()
    }

    /// Whether the constraints apply.
    #[getter]
    fn constraints(&self) -> bool {
        self.problem.constraints()
    }

    /// The simulation settings.
    #[getter]
    fn settings(&self) -> PySettings {
        PySettings {
            inner: *self.problem.simulator().settings(),
        }
    }

    /// The names of the genes of a row of `genomes`, in order: the 12 CPG genes, then the
    /// feedback genes searched, then the genes between the legs the robot evolves
    /// (`legs.phase`, `legs.coupling`).
    #[getter]
    fn gene_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        pyo3::types::PyTuple::new(py, self.problem.layout().names().collect::<Vec<_>>())
    }

    /// The search box as `(lower, upper)` arrays of the genes (`gene_names`: the 12 CPG
    /// genes, then the feedback genes searched, then the legs' genes; for optimisers that
    /// need bounds: the time constants are searched on a log scale by cpgwalk's own).
    fn bounds<'py>(&self, py: Python<'py>) -> (Floats<'py>, Floats<'py>) {
        let b = &self.config.search_box;
        let feedback = b.feedback.ranges().map(|(_, r)| r);
        let r: Vec<gait::GeneRange> = b
            .to_array()
            .into_iter()
            .chain(feedback)
            .chain(b.legs.ranges())
            .collect();
        (
            PyArray1::from_vec(py, r.iter().map(|g| g.min).collect()),
            PyArray1::from_vec(py, r.iter().map(|g| g.max).collect()),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Evaluator(cost={:?}, constraints={}, threads={}, kernel={:?})",
            self.cost(),
            if self.constraints() { "True" } else { "False" },
            self.threads,
            self.kernel()
        )
    }
}
