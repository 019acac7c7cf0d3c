//! The evolution job from keyword arguments: an [`EvolveConfig`] built exactly as the CLI
//! builds it (defaults, then the population), and the conversions of `ga` statistics.

use gait::{EvolveConfig, Objective, Settings};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::invalid;

/// The cost named `name` (`"j1"` or `"j2"`).
pub fn objective(name: &str) -> PyResult<Objective> {
    match name {
        "j1" | "J1" => Ok(Objective::J1),
        "j2" | "J2" => Ok(Objective::J2),
        _ => Err(invalid(
            format!(
                "cost = {name:?} is not a cost: use \"j1\" (distance) or \"j2\" (distance and energy)"
            ),
            Some("cost"),
        )),
    }
}

/// The optimiser named `name` (`"ga"`, `"cma_es"` or `"nsga2"`) with the CLI's defaults
/// (for NSGA-II the gait's, [`gait::nsga2_config`]). `None`: the cost picks it, as in the CLI
/// (NSGA-II for J2, the GA for J1).
pub fn strategy_config(name: Option<&str>, cost: Objective) -> PyResult<ga::StrategyConfig> {
    match name {
        Some("ga") => Ok(ga::StrategyConfig::Ga(ga::GaConfig::default())),
        Some("cma_es" | "cmaes") => Ok(ga::StrategyConfig::CmaEs(ga::CmaEsConfig::default())),
        Some("nsga2") => Ok(ga::StrategyConfig::Nsga2(gait::nsga2_config())),
        None => strategy_config(
            Some(if cost == Objective::J2 { "nsga2" } else { "ga" }),
            cost,
        ),
        Some(name) => Err(invalid(
            format!("strategy = {name:?} is not an optimiser: use \"ga\", \"cma_es\" or \"nsga2\""),
            Some("strategy"),
        )),
    }
}

/// The configuration the CLI would run: the defaults, with the cost, constraints, settings,
/// optimiser (`None`: the cost's default) and population given.
pub fn evolve_config(
    pop: usize,
    cost: &str,
    constraints: bool,
    settings: Settings,
    strategy: Option<&str>,
) -> PyResult<EvolveConfig> {
    let cost = objective(cost)?;
    let mut cfg = EvolveConfig {
        cost,
        constraints,
        settings,
        strategy: strategy_config(strategy, cost)?,
        ..EvolveConfig::default()
    };
    cfg.set_population(pop);
    Ok(cfg)
}

/// The configuration as JSON (what the distributed workers rebuild their evaluator from).
pub fn config_to_json(cfg: &EvolveConfig) -> PyResult<String> {
    serde_json::to_string(cfg).map_err(|e| invalid(format!("configuration: {e}"), None))
}

/// A configuration from JSON (the `EvolveConfig` fields; missing ones take their defaults).
pub fn config_from_json(text: &str) -> PyResult<EvolveConfig> {
    serde_json::from_str(text).map_err(|e| invalid(format!("configuration: {e}"), None))
}

/// The names of the `GenerationStats` fields, in declaration order.
pub const STATS_FIELDS: [&str; 13] = [
    "generation",
    "best_cost",
    "best_violation",
    "mean_cost",
    "worst_cost",
    "std_cost",
    "feasible_fraction",
    "invalid",
    "diversity",
    "evaluations",
    "wall_time_s",
    "front_size",
    "hypervolume",
];

/// The float fields of `GenerationStats`, in declaration order.
const FLOAT_FIELDS: [&str; 7] = [
    "best_cost",
    "best_violation",
    "mean_cost",
    "worst_cost",
    "std_cost",
    "feasible_fraction",
    "diversity",
];

fn float_values(s: &ga::GenerationStats) -> [f64; 7] {
    [
        s.best_cost,
        s.best_violation,
        s.mean_cost,
        s.worst_cost,
        s.std_cost,
        s.feasible_fraction,
        s.diversity,
    ]
}

fn saturating_i64(x: u64) -> i64 {
    i64::try_from(x).unwrap_or(i64::MAX)
}

/// One generation's statistics as a dict (every `GenerationStats` field).
pub fn stats_dict<'py>(py: Python<'py>, s: &ga::GenerationStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("generation", s.generation)?;
    for (k, v) in FLOAT_FIELDS.iter().zip(float_values(s)) {
        d.set_item(k, v)?;
    }
    d.set_item("invalid", s.invalid)?;
    d.set_item("evaluations", s.evaluations)?;
    d.set_item("wall_time_s", s.wall_time_s)?;
    d.set_item("front_size", s.front_size)?;
    d.set_item("hypervolume", s.hypervolume)?;
    Ok(d)
}

/// Every generation's statistics as one numpy array per `GenerationStats` field (int64 for
/// the counts, float64 for the rest), in the order of [`STATS_FIELDS`]. NSGA-II's
/// `front_size` and `hypervolume` are float64, NaN where a generation has none (the other
/// optimisers', or no reference point).
pub fn history_dict<'py>(
    py: Python<'py>,
    stats: &[ga::GenerationStats],
) -> PyResult<Bound<'py, PyDict>> {
    let ints = |f: fn(&ga::GenerationStats) -> u64| -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, stats.iter().map(|s| saturating_i64(f(s))).collect())
    };
    let d = PyDict::new(py);
    d.set_item("generation", ints(|s| s.generation))?;
    for (i, k) in FLOAT_FIELDS.iter().enumerate() {
        let v: Vec<f64> = stats.iter().map(|s| float_values(s)[i]).collect();
        d.set_item(k, PyArray1::from_vec(py, v))?;
    }
    d.set_item("invalid", ints(|s| s.invalid as u64))?;
    d.set_item("evaluations", ints(|s| s.evaluations))?;
    let wall: Vec<f64> = stats.iter().map(|s| s.wall_time_s).collect();
    d.set_item("wall_time_s", PyArray1::from_vec(py, wall))?;
    let front: Vec<f64> = stats
        .iter()
        .map(|s| s.front_size.map_or(f64::NAN, |n| n as f64))
        .collect();
    d.set_item("front_size", PyArray1::from_vec(py, front))?;
    let hv: Vec<f64> = stats
        .iter()
        .map(|s| s.hypervolume.unwrap_or(f64::NAN))
        .collect();
    d.set_item("hypervolume", PyArray1::from_vec(py, hv))?;
    Ok(d)
}

/// A 1-D float64 numpy array.
pub type Floats<'py> = Bound<'py, PyArray1<f64>>;

/// Individuals as `(genes (n, 12), costs (n,), violations (n,))`.
pub fn individuals<'py>(
    py: Python<'py>,
    members: &[ga::Individual],
) -> PyResult<(Bound<'py, PyArray2<f64>>, Floats<'py>, Floats<'py>)> {
    let genes: Vec<Vec<f64>> = members.iter().map(|m| m.genome.clone()).collect();
    let genes = if genes.is_empty() {
        PyArray2::zeros(py, [0, gait::GENE_NAMES.len()], false)
    } else {
        PyArray2::from_vec2(py, &genes).map_err(|e| invalid(e.to_string(), None))?
    };
    let costs: Vec<f64> = members.iter().map(|m| m.evaluation.cost).collect();
    let violations: Vec<f64> = members.iter().map(|m| m.evaluation.violation).collect();
    Ok((
        genes,
        PyArray1::from_vec(py, costs),
        PyArray1::from_vec(py, violations),
    ))
}

/// The limits every input is checked against (see `gait::limits`), by name.
pub fn limits(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    use gait::limits as l;
    let d = PyDict::new(py);
    d.set_item("max_steps", l::MAX_STEPS)?;
    d.set_item("min_dt", l::MIN_DT)?;
    d.set_item("max_length", l::MAX_LENGTH)?;
    d.set_item("max_energy_weight", l::MAX_ENERGY_WEIGHT)?;
    d.set_item("max_generations", l::MAX_GENERATIONS)?;
    d.set_item("max_population", ga::MAX_POPULATION)?;
    d.set_item("max_threads", ga::MAX_THREADS)?;
    Ok(d)
}
