//! Convergence on standard problems within stated budgets.

use crate::common::*;
use ga::test_problems::*;
use ga::{Problem, Strategy, StrategyConfig};

fn explore<P: Problem + Sync>(name: &str, config: StrategyConfig, problem: &P, evals: u64) {
    for seed in 0..8 {
        let (s, r) = solve(config.clone(), problem, seed, &budget(evals, None)).unwrap();
        let b = r.best.unwrap();
        println!(
            "{name} seed {seed}: cost {:e} viol {:e} evals {} gens {} x {:?}",
            b.evaluation.cost,
            b.evaluation.violation,
            r.evaluations,
            s.generation(),
            &b.genome[..2]
        );
    }
}

#[test]
#[ignore]
fn explore_all() {
    explore("ga sphere10", ga(50), &Sphere::new(10), 20_000);
    explore("cma sphere10", cmaes(), &Sphere::new(10), 10_000);
    explore("ga rosen5", ga(50), &Rosenbrock::new(5), 50_000);
    explore("cma rosen5", cmaes(), &Rosenbrock::new(5), 20_000);
    explore("ga rast5", ga(50), &Rastrigin::new(5), 30_000);
    explore("cma rast5", cmaes(), &Rastrigin::new(5), 50_000);
    explore("ga g06", ga(50), &G06, 20_000);
    explore("cma g06", cmaes(), &G06, 10_000);
}
