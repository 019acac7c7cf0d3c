//! `cpgwalk._cpgwalk`: the Python extension module of cpgwalk, built by maturin from the
//! same crates as the CLI (`gait`, `ga`), so Python runs the one simulator and the same
//! optimisers. The public, documented API is the `cpgwalk` package that re-exports it.
//!
//! - [`model`]: `Genome`, `Settings`, `Costs`, `Metrics`, `LegMetrics`.
//! - [`robot`]: `Robot` (one leg or two, from a robot file).
//! - [`trace`]: `simulate` and `Trace`.
//! - [`file`](mod@file): `Gait`, `load_gait`, `save_gait` (the gait file via `gait::file`).
//! - [`evaluator`]: `Evaluator` (batches on a rayon pool, GIL released).
//! - [`optimizer`]: `Optimizer` (ask/tell, in-process runs, checkpoints).
//! - [`bench`](mod@bench): `bench_run` and `BenchTrials`, the bench from Python (`cpgwalk.bench`).
//! - [`errors`]: the exception classes.

pub mod bench;
pub mod config;
pub mod dynamics;
pub mod errors;
pub mod evaluator;
pub mod file;
pub mod identify;
pub mod model;
pub mod optimizer;
pub mod robot;
pub mod trace;

use pyo3::prelude::*;
use pyo3::types::PyTuple;

#[pymodule]
fn _cpgwalk(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    errors::register(m)?;
    dynamics::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GENE_NAMES", PyTuple::new(py, gait::GENE_NAMES)?)?;
    m.add("CPG_KINDS", PyTuple::new(py, gait::CpgKind::NAMES)?)?;
    let cpg_genes = pyo3::types::PyDict::new(py);
    for kind in gait::CpgKind::ALL {
        cpg_genes.set_item(kind.name(), PyTuple::new(py, gait::cpg_gene_names(kind))?)?;
    }
    m.add("CPG_GENE_NAMES", cpg_genes)?;
    m.add("FEEDBACK_LAWS", PyTuple::new(py, gait::FEEDBACK_LAWS)?)?;
    m.add("COLUMNS", PyTuple::new(py, trace::columns())?)?;
    m.add(
        "DYNAMIC_COLUMNS",
        PyTuple::new(py, trace::dynamic_columns())?,
    )?;
    m.add(
        "SECOND_LEG_COLUMNS",
        PyTuple::new(py, trace::second_leg_columns())?,
    )?;
    m.add("LEG_GENE_NAMES", PyTuple::new(py, gait::LEG_GENE_NAMES)?)?;
    m.add("HISTORY_COLUMNS", PyTuple::new(py, gait::HISTORY_COLUMNS)?)?;
    m.add("STATS_FIELDS", PyTuple::new(py, gait::HISTORY_COLUMNS)?)?;
    m.add(
        "COST_NAMES",
        PyTuple::new(py, gait::Objective::ALL.map(gait::Objective::name))?,
    )?;
    m.add(
        "STRATEGY_NAMES",
        PyTuple::new(py, ga::StrategyKind::ALL.map(ga::StrategyKind::name))?,
    )?;
    m.add("LIMITS", config::limits(py)?)?;
    m.add_class::<model::PyGenome>()?;
    m.add_class::<model::PySettings>()?;
    m.add_class::<model::PyCosts>()?;
    m.add_class::<model::PyMetrics>()?;
    m.add_class::<model::PyLegMetrics>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<trace::PyTrace>()?;
    m.add_class::<file::PyGait>()?;
    m.add_class::<evaluator::PyEvaluator>()?;
    m.add_class::<optimizer::PyOptimizer>()?;
    m.add_class::<optimizer::PyIndividual>()?;
    m.add_function(wrap_pyfunction!(trace::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(file::load_gait, m)?)?;
    m.add_function(wrap_pyfunction!(file::save_gait, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(bench::run, m)?)?;
    m.add_class::<bench::PyBenchTrials>()?;
    Ok(())
}
