//! Helpers shared by the test modules.

use ga::{
    AnyStrategy, Bound, CmaEsConfig, Evaluation, GaConfig, GaError, Problem, RunOptions, RunReport,
    StopCriteria, Strategy, StrategyConfig,
};

/// Run options stopping after `generations` generations, on `threads` threads.
pub fn generations(generations: u64, threads: usize) -> RunOptions {
    RunOptions {
        threads,
        stop: StopCriteria {
            max_generations: Some(generations),
            ..StopCriteria::default()
        },
        ..RunOptions::default()
    }
}

/// Run options stopping after `evaluations` evaluations (or `target`).
pub fn budget(evaluations: u64, target: Option<f64>) -> RunOptions {
    RunOptions {
        threads: 1,
        stop: StopCriteria {
            max_generations: None,
            max_evaluations: Some(evaluations),
            target_cost: target,
            ..StopCriteria::default()
        },
        ..RunOptions::default()
    }
}

/// Builds a strategy for `problem` and runs it.
pub fn solve<P: Problem + Sync>(
    config: StrategyConfig,
    problem: &P,
    seed: u64,
    options: &RunOptions,
) -> Result<(AnyStrategy, RunReport), GaError> {
    let mut strategy = config.build(problem.bounds().to_vec(), seed)?;
    let report = strategy.run(problem, options, &mut ())?;
    Ok((strategy, report))
}

/// The GA with defaults and the given population.
pub fn ga(population: usize) -> StrategyConfig {
    StrategyConfig::Ga(GaConfig {
        population,
        ..GaConfig::default()
    })
}

/// The GA with NSGA-II's usual, exploitative operators (SBX `eta = 15`, polynomial
/// `eta = 20`, `1/n` per gene): the setting for smooth benchmark functions, where the
/// defaults' wide steps (tuned against the gait problem's trap) cost final precision.
pub fn ga_precise(population: usize) -> StrategyConfig {
    StrategyConfig::Ga(GaConfig {
        population,
        crossover: ga::Crossover::Sbx { eta: 15.0 },
        mutation: ga::Mutation::Polynomial { eta: 20.0 },
        mutation_probability: None,
        ..GaConfig::default()
    })
}

/// CMA-ES with defaults.
pub fn cmaes() -> StrategyConfig {
    StrategyConfig::CmaEs(CmaEsConfig::default())
}

/// The first difference between two strategies' results (populations, best,
/// statistics without wall time), compared by f64 bits; `None` if identical.
pub fn first_divergence(a: &dyn Strategy, b: &dyn Strategy) -> Option<String> {
    if a.generation() != b.generation() {
        return Some(format!(
            "generation {} vs {}",
            a.generation(),
            b.generation()
        ));
    }
    let (pa, pb) = (a.population(), b.population());
    if pa.len() != pb.len() {
        return Some(format!("population sizes {} vs {}", pa.len(), pb.len()));
    }
    for (i, (x, y)) in pa.iter().zip(pb).enumerate() {
        for (j, (u, v)) in x.genome.iter().zip(&y.genome).enumerate() {
            if u.to_bits() != v.to_bits() {
                return Some(format!("population[{i}].genome[{j}]: {u:e} vs {v:e}"));
            }
        }
        let (e, f) = (x.evaluation, y.evaluation);
        if e.cost.to_bits() != f.cost.to_bits() || e.violation.to_bits() != f.violation.to_bits() {
            return Some(format!("population[{i}].evaluation: {e:?} vs {f:?}"));
        }
    }
    match (a.best(), b.best()) {
        (Some(x), Some(y)) => {
            let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            if bits(&x.genome) != bits(&y.genome)
                || x.evaluation.cost.to_bits() != y.evaluation.cost.to_bits()
            {
                return Some(format!("best: {x:?} vs {y:?}"));
            }
        }
        (None, None) => {}
        (x, y) => return Some(format!("best: {x:?} vs {y:?}")),
    }
    for (s, t) in a.stats().iter().zip(b.stats()) {
        if !s.same_result(t) {
            return Some(format!(
                "stats of generation {}: {s:?} vs {t:?}",
                s.generation
            ));
        }
    }
    None
}

/// A 12-gene stand-in for the gait problem: genes 0–3 are log-scale time
/// constants in `[0.01, 10]` (best at 0.3), genes 4–11 linear in `[-1, 1]`
/// (best at `0.1 * (j - 4)`), under the constraint `Σ x_4..x_11 <= 1`.
pub struct GaitLike {
    bounds: Vec<Bound>,
}

impl GaitLike {
    /// The problem.
    pub fn new() -> Self {
        let mut bounds = vec![Bound::log(0.01, 10.0); 4];
        bounds.extend(std::iter::repeat_n(Bound::linear(-1.0, 1.0), 8));
        Self { bounds }
    }
}

impl Problem for GaitLike {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let logs: f64 = x[..4].iter().map(|t| (t.ln() - 0.3_f64.ln()).powi(2)).sum();
        let lin: f64 = x[4..]
            .iter()
            .enumerate()
            .map(|(j, v)| (v - 0.1 * j as f64).powi(2))
            .sum();
        let total: f64 = x[4..].iter().sum();
        Evaluation::constrained(logs + lin, (total - 1.0).max(0.0))
    }
}
