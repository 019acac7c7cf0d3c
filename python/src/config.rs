//! The evolution job from keyword arguments: an [`EvolveConfig`] built exactly as the CLI
//! builds it (defaults, then the population), and the conversions of `ga` statistics.

use gait::{EvolveConfig, Objective, Settings};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::invalid;

/// `names` as `"a", "b" or "c"`, for messages.
fn listed(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => quoted.concat(),
    }
}

/// The cost named `name` (`gait::Objective`'s names and aliases, as the CLI's `--cost`).
pub fn objective(name: &str) -> PyResult<Objective> {
    Objective::from_name(name).ok_or_else(|| {
        let names = Objective::ALL.map(Objective::name);
        invalid(
            format!("cost = {name:?} is not a cost: use {}", listed(&names)),
            Some("cost"),
        )
    })
}

/// The optimiser named `name` (`ga::StrategyKind`'s names and aliases, as the CLI's
/// `--strategy`) with the CLI's defaults ([`gait::strategy_config`]). `None`: the cost picks
/// it, as in the CLI ([`Objective::default_strategy`]: NSGA-II for J2, the GA for J1).
pub fn strategy_config(name: Option<&str>, cost: Objective) -> PyResult<ga::StrategyConfig> {
    let kind = match name {
        None => cost.default_strategy(),
        Some(name) => ga::StrategyKind::from_name(name).ok_or_else(|| {
            let names = ga::StrategyKind::ALL.map(ga::StrategyKind::name);
            invalid(
                format!(
                    "strategy = {name:?} is not an optimiser: use {}",
                    listed(&names)
                ),
                Some("strategy"),
            )
        })?,
    };
    Ok(gait::strategy_config(kind))
}

/// What is searched: the kind of CPG (`cpgwalk evolve --cpg`) and the feedback laws whose
/// gains are searched (`--feedback`), both over their default ranges.
#[derive(Debug, Clone, Copy)]
pub struct Search<'a> {
    /// The kind of CPG's name.
    pub cpg: &'a str,
    /// The feedback laws (of `gait::FEEDBACK_LAWS`); none: open loop.
    pub feedback: &'a [String],
}

impl Search<'_> {
    /// The search box, as the CLI's `--cpg` and `--feedback` make it.
    pub fn search_box(&self) -> PyResult<gait::SearchBox> {
        let cpg = crate::model::cpg_kind(self.cpg)?;
        let laws: Vec<&str> = self.feedback.iter().map(String::as_str).collect();
        let feedback = gait::FeedbackBox::with_laws(&laws).ok_or_else(|| {
            invalid(
                format!(
                    "feedback = {laws:?}: the laws are {}",
                    listed(&gait::FEEDBACK_LAWS)
                ),
                Some("feedback"),
            )
        })?;
        Ok(gait::SearchBox {
            feedback,
            ..gait::SearchBox::for_cpg(cpg)
        })
    }
}

/// The configuration the CLI would run: the defaults, with the cost, constraints, settings,
/// optimiser (`None`: the cost's default), population and search given, and the genes
/// between the legs the settings' robot evolves (`gait::LegsBox::for_robot`, as the CLI's
/// `--robot` sets them).
pub fn evolve_config(
    pop: usize,
    cost: &str,
    constraints: bool,
    settings: Settings,
    strategy: Option<&str>,
    search: Search<'_>,
) -> PyResult<EvolveConfig> {
    let cost = objective(cost)?;
    let mut cfg = EvolveConfig {
        cost,
        constraints,
        settings,
        strategy: strategy_config(strategy, cost)?,
        search_box: search.search_box()?,
        ..EvolveConfig::default()
    };
    cfg.search_box.legs = gait::LegsBox::for_robot(&cfg.settings.robot);
    cfg.set_population(pop);
    Ok(cfg)
}

/// The configuration as JSON (what the distributed workers rebuild their evaluator from).
pub fn config_to_json(cfg: &EvolveConfig) -> PyResult<String> {
    serde_json::to_string(cfg).map_err(|e| invalid(format!("configuration: {e}"), None))
}

/// A configuration from JSON (the `EvolveConfig` fields; missing ones take their defaults,
/// and without `search_box.legs` the robot's genes between its legs are searched, as the CLI
/// does for a configuration file).
pub fn config_from_json(text: &str) -> PyResult<EvolveConfig> {
    let mut cfg: EvolveConfig =
        serde_json::from_str(text).map_err(|e| invalid(format!("configuration: {e}"), None))?;
    if cfg.search_box.legs.is_empty() {
        cfg.search_box.legs = gait::LegsBox::for_robot(&cfg.settings.robot);
    }
    Ok(cfg)
}

/// A float column of `gait::HISTORY_COLUMNS` (NaN for a name that is not one).
fn float_value(s: &ga::GenerationStats, name: &str) -> f64 {
    match name {
        "best_cost" => s.best_cost,
        "best_violation" => s.best_violation,
        "mean_cost" => s.mean_cost,
        "worst_cost" => s.worst_cost,
        "std_cost" => s.std_cost,
        "feasible_fraction" => s.feasible_fraction,
        "diversity" => s.diversity,
        "wall_time_s" => s.wall_time_s,
        _ => f64::NAN,
    }
}

fn saturating_i64(x: u64) -> i64 {
    i64::try_from(x).unwrap_or(i64::MAX)
}

/// One generation's statistics as a dict keyed by `gait::HISTORY_COLUMNS`, in its order
/// (NSGA-II's `front_size` and `hypervolume` are `None` for the other optimisers).
pub fn stats_dict<'py>(py: Python<'py>, s: &ga::GenerationStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for name in gait::HISTORY_COLUMNS {
        match name {
            "generation" => d.set_item(name, s.generation)?,
            "invalid" => d.set_item(name, s.invalid)?,
            "evaluations" => d.set_item(name, s.evaluations)?,
            "front_size" => d.set_item(name, s.front_size)?,
            "hypervolume" => d.set_item(name, s.hypervolume)?,
            _ => d.set_item(name, float_value(s, name))?,
        }
    }
    Ok(d)
}

/// Every generation's statistics as one numpy array per column of `gait::HISTORY_COLUMNS`,
/// in its order (int64 for the counts, float64 for the rest). NSGA-II's `front_size` and
/// `hypervolume` are float64, NaN where a generation has none (the other optimisers', or no
/// reference point).
pub fn history_dict<'py>(
    py: Python<'py>,
    stats: &[ga::GenerationStats],
) -> PyResult<Bound<'py, PyDict>> {
    let ints = |f: fn(&ga::GenerationStats) -> u64| {
        PyArray1::from_vec(py, stats.iter().map(|s| saturating_i64(f(s))).collect()).into_any()
    };
    let floats = |f: &dyn Fn(&ga::GenerationStats) -> f64| {
        PyArray1::from_vec(py, stats.iter().map(f).collect()).into_any()
    };
    let d = PyDict::new(py);
    for name in gait::HISTORY_COLUMNS {
        let column = match name {
            "generation" => ints(|s| s.generation),
            "invalid" => ints(|s| s.invalid as u64),
            "evaluations" => ints(|s| s.evaluations),
            "front_size" => floats(&|s| s.front_size.map_or(f64::NAN, |n| n as f64)),
            "hypervolume" => floats(&|s| s.hypervolume.unwrap_or(f64::NAN)),
            _ => floats(&|s| float_value(s, name)),
        };
        d.set_item(name, column)?;
    }
    Ok(d)
}

/// A 1-D float64 numpy array.
pub type Floats<'py> = Bound<'py, PyArray1<f64>>;

/// Individuals of `n_genes` genes as `(genes (n, n_genes), costs (n,), violations (n,))`.
pub fn individuals<'py>(
    py: Python<'py>,
    members: &[ga::Individual],
    n_genes: usize,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Floats<'py>, Floats<'py>)> {
    let genes: Vec<Vec<f64>> = members.iter().map(|m| m.genome.clone()).collect();
    let genes = if genes.is_empty() {
        PyArray2::zeros(py, [0, n_genes], false)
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
