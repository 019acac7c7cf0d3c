//! Convergence on standard problems within stated budgets. Each test runs
//! seeds 0, 1 and 2 and asserts a real tolerance on every seed. CMA-ES runs
//! with its defaults; the GA with NSGA-II's exploitative operators
//! (`ga_precise`), since its defaults are tuned for the gait problem's trap and
//! trade final precision for it (`ga_defaults_*` pins what they reach). Budgets count evaluations; the
//! last generation may overshoot by less than one batch.

use crate::common::*;
use ga::test_problems::*;
use ga::{
    CmaEsConfig, ConstraintHandling, GaConfig, Individual, Problem, RunReport, Strategy,
    StrategyConfig,
};

const SEEDS: [u64; 3] = [0, 1, 2];

/// Runs every seed within `evaluations` (stopping early at `target`) and
/// returns each best individual.
fn best_per_seed<P: Problem + Sync>(
    config: &StrategyConfig,
    problem: &P,
    evaluations: u64,
    target: Option<f64>,
) -> Vec<(u64, Individual, RunReport)> {
    SEEDS
        .iter()
        .map(|&seed| {
            let (s, report) =
                solve(config.clone(), problem, seed, &budget(evaluations, target)).expect("run");
            let best = s.best().cloned().expect("best");
            assert!(
                report.evaluations < evaluations + 1000,
                "budget overshoot: {report:?}"
            );
            (seed, best, report)
        })
        .collect()
}

fn assert_cost_below<P: Problem + Sync>(
    name: &str,
    config: StrategyConfig,
    problem: &P,
    evaluations: u64,
    tolerance: f64,
) {
    for (seed, best, report) in best_per_seed(&config, problem, evaluations, Some(tolerance * 0.5))
    {
        assert!(
            best.evaluation.cost < tolerance,
            "{name}, seed {seed}: best cost {:e} >= {tolerance:e} after {} evaluations",
            best.evaluation.cost,
            report.evaluations
        );
    }
}

/// The GA's defaults on the same budgets: the global basin, coarser. Sphere-10
/// in 20 000 evaluations below 0.5 (from about 80 at random), Rastrigin-5 in
/// 30 000 below 0.2 (still the global basin: other minima cost about 1).
#[test]
fn ga_defaults_find_the_basin() {
    assert_cost_below(
        "GA defaults sphere-10",
        ga(50),
        &Sphere::new(10),
        20_000,
        0.5,
    );
    assert_cost_below(
        "GA defaults rastrigin-5",
        ga(50),
        &Rastrigin::new(5),
        30_000,
        0.2,
    );
}

/// GA, sphere in 10-D, 20 000 evaluations: cost < 1e-3 (seen: <= 3e-5).
#[test]
fn ga_sphere_10d() {
    assert_cost_below(
        "GA sphere-10",
        ga_precise(50),
        &Sphere::new(10),
        20_000,
        1e-3,
    );
}

/// CMA-ES, sphere in 10-D, 10 000 evaluations: cost < 1e-10.
#[test]
fn cmaes_sphere_10d() {
    assert_cost_below("CMA-ES sphere-10", cmaes(), &Sphere::new(10), 10_000, 1e-10);
}

/// GA, Rosenbrock in 5-D on [-5, 10]^5, 50 000 evaluations: cost < 5 (from
/// about 1e5 at random; seen 0.04 to 1.2). A GA finds the valley but crawls
/// along it; CMA-ES is the strategy for this kind of landscape.
#[test]
fn ga_rosenbrock_5d() {
    assert_cost_below(
        "GA rosenbrock-5",
        ga_precise(50),
        &Rosenbrock::new(5),
        50_000,
        5.0,
    );
}

/// CMA-ES, Rosenbrock in 5-D, 20 000 evaluations: cost < 1e-10.
#[test]
fn cmaes_rosenbrock_5d() {
    assert_cost_below(
        "CMA-ES rosenbrock-5",
        cmaes(),
        &Rosenbrock::new(5),
        20_000,
        1e-10,
    );
}

/// GA, Rastrigin in 5-D, 30 000 evaluations: cost < 1e-3, i.e. the global
/// basin (every other local minimum costs about 1 or more).
#[test]
fn ga_rastrigin_5d() {
    assert_cost_below(
        "GA rastrigin-5",
        ga_precise(50),
        &Rastrigin::new(5),
        30_000,
        1e-3,
    );
}

/// CMA-ES with IPOP restarts, Rastrigin in 5-D, 60 000 evaluations: cost < 1e-8.
#[test]
fn cmaes_rastrigin_5d() {
    assert_cost_below(
        "CMA-ES rastrigin-5",
        cmaes(),
        &Rastrigin::new(5),
        60_000,
        1e-8,
    );
}

fn assert_g06(name: &str, config: StrategyConfig, evaluations: u64, cost_tol: f64, x_tol: f64) {
    for (seed, best, report) in best_per_seed(&config, &G06, evaluations, None) {
        let e = best.evaluation;
        assert!(
            e.is_feasible(),
            "{name}, seed {seed}: best is infeasible: {best:?}"
        );
        assert!(
            e.cost >= G06::OPTIMUM - 1e-6,
            "{name}, seed {seed}: below the optimum: {best:?}"
        );
        assert!(
            e.cost - G06::OPTIMUM < cost_tol,
            "{name}, seed {seed}: cost {} is {} above f* after {} evaluations",
            e.cost,
            e.cost - G06::OPTIMUM,
            report.evaluations
        );
        for (x, opt) in best.genome.iter().zip(G06::OPTIMUM_X) {
            assert!(
                (x - opt).abs() < x_tol,
                "{name}, seed {seed}: x = {:?}",
                best.genome
            );
        }
        // The final population holds feasible members too.
        assert!(report.best.is_some());
    }
}

/// GA with Deb's feasibility rules on G06, 50 000 evaluations: feasible and
/// within 2 % of f* = -6961.81388 (seen: within 1.1 %), x within 0.25.
#[test]
fn ga_g06_feasibility_rules() {
    assert_g06("GA G06", ga(50), 50_000, 0.02 * G06::OPTIMUM.abs(), 0.25);
}

/// GA with a static penalty (weight 1e5) on G06, 50 000 evaluations: feasible
/// and within 2 % of f*. (The default weight 1000 is too small for G06: the
/// cost falls faster than 1000 per unit of violation there.)
#[test]
fn ga_g06_penalty() {
    let config = StrategyConfig::Ga(GaConfig {
        constraints: ConstraintHandling::Penalty { weight: 1e5 },
        ..GaConfig::default()
    });
    assert_g06(
        "GA G06 penalty",
        config,
        50_000,
        0.02 * G06::OPTIMUM.abs(),
        0.25,
    );
}

/// CMA-ES with feasibility rules on G06, 10 000 evaluations: feasible, within
/// 1e-4 of f* and 1e-6 of x*.
#[test]
fn cmaes_g06_feasibility_rules() {
    assert_g06("CMA-ES G06", cmaes(), 10_000, 1e-4, 1e-6);
}

/// CMA-ES with a penalty (weight 1e5) on G06, 10 000 evaluations: likewise.
#[test]
fn cmaes_g06_penalty() {
    let config = StrategyConfig::CmaEs(CmaEsConfig {
        constraints: ConstraintHandling::Penalty { weight: 1e5 },
        ..CmaEsConfig::default()
    });
    assert_g06("CMA-ES G06 penalty", config, 10_000, 1e-4, 1e-6);
}

/// Log-scale genes: the GA finds a time constant of 1e-3 in [1e-5, 1e1]
/// (and one of 3 in a linear [0, 10]) to 1 % within 5 000 evaluations.
#[test]
fn ga_log_scale_genes() {
    struct TimeConstants([ga::Bound; 2]);
    impl Problem for TimeConstants {
        fn bounds(&self) -> &[ga::Bound] {
            &self.0
        }
        fn evaluate(&self, x: &[f64]) -> ga::Evaluation {
            ga::Evaluation::new((x[0] / 1e-3).ln().powi(2) + (x[1] - 3.0).powi(2))
        }
    }
    let problem = TimeConstants([ga::Bound::log(1e-5, 10.0), ga::Bound::linear(0.0, 10.0)]);
    for (seed, best, _) in best_per_seed(&ga(30), &problem, 5_000, None) {
        let [tau, x] = [best.genome[0], best.genome[1]];
        assert!((tau / 1e-3 - 1.0).abs() < 0.01, "seed {seed}: tau = {tau}");
        assert!((x - 3.0).abs() < 0.03, "seed {seed}: x = {x}");
    }
}
