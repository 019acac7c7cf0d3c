//! Checkpoint and resume: run N generations straight, or run k, serialise to
//! JSON, restore, and run to N; the results must be bit-identical.

use crate::common::*;
use ga::test_problems::Rastrigin;
use ga::{AnyStrategy, CmaEsConfig, Evaluation, Problem, Strategy, StrategyConfig};

fn resume_matches<P: Problem + Sync>(
    config: StrategyConfig,
    problem: &P,
    n: u64,
    k: u64,
) -> AnyStrategy {
    let straight = solve(config.clone(), problem, 99, &generations(n, 2))
        .expect("straight run")
        .0;

    let (first, report) = solve(config, problem, 99, &generations(k, 1)).expect("first part");
    assert_eq!(report.generation, k);
    let json = first.to_json().expect("serialise");
    drop(first);
    let mut resumed = AnyStrategy::from_json(&json).expect("deserialise");
    // max_generations counts over the strategy's life, so this runs N - k more.
    let report = resumed
        .run(problem, &generations(n, 4), &mut ())
        .expect("resumed run");
    assert_eq!(report.generations_run, n - k);

    if let Some(diff) = first_divergence(straight.as_dyn(), resumed.as_dyn()) {
        panic!("resumed run diverges from the straight run: first at {diff}");
    }
    // Serialising again gives the same checkpoint except for wall times.
    let again = AnyStrategy::from_json(&resumed.to_json().expect("serialise")).expect("reload");
    assert!(first_divergence(again.as_dyn(), resumed.as_dyn()).is_none());
    straight
}

/// GA: 30 generations straight vs 11 + checkpoint + 19.
#[test]
fn ga_resume_is_bit_identical() {
    resume_matches(ga(40), &GaitLike::new(), 30, 11);
}

/// CMA-ES: 120 generations vs 47 + checkpoint + 73, on 3-D Rastrigin with a
/// loose `tol_fun` so that IPOP restarts (and λ changes) happen on both sides
/// of the checkpoint.
#[test]
fn cmaes_resume_is_bit_identical_across_restarts() {
    let config = StrategyConfig::CmaEs(CmaEsConfig {
        tol_fun: 1e-3,
        tol_x: 1e-4,
        ..CmaEsConfig::default()
    });
    let straight = resume_matches(config, &Rastrigin::new(3), 120, 47);
    let AnyStrategy::CmaEs(cma) = straight else {
        panic!("not CMA-ES")
    };
    assert!(
        cma.restarts() >= 2,
        "test needs restarts, got {}",
        cma.restarts()
    );
}

/// A checkpoint taken between ask and tell keeps the pending batch: the
/// restored strategy hands out the same genomes and accepts their evaluations.
#[test]
fn checkpoint_between_ask_and_tell() {
    let problem = GaitLike::new();
    for config in [ga(10), cmaes()] {
        let mut s = config.build(problem.bounds().to_vec(), 5).expect("build");
        for _ in 0..3 {
            let batch = s.ask().to_vec();
            let evals: Vec<Evaluation> = batch.iter().map(|g| problem.evaluate(g)).collect();
            s.tell(&evals).expect("tell");
        }
        let batch = s.ask().to_vec();
        let mut restored = AnyStrategy::from_json(&s.to_json().expect("json")).expect("restore");
        assert_eq!(restored.ask(), batch.as_slice());
        let evals: Vec<Evaluation> = batch.iter().map(|g| problem.evaluate(g)).collect();
        s.tell(&evals).expect("tell original");
        restored.tell(&evals).expect("tell restored");
        assert_eq!(s.ask(), restored.ask());
        assert!(first_divergence(s.as_dyn(), restored.as_dyn()).is_none());
    }
}

/// NaN evaluations survive a JSON round trip (written as strings).
#[test]
fn checkpoint_keeps_nan_evaluations() {
    let mut s = ga(4)
        .build(GaitLike::new().bounds().to_vec(), 1)
        .expect("build");
    let n = s.ask().len();
    let evals = vec![Evaluation::new(f64::NAN); n];
    s.tell(&evals).expect("tell");
    let json = s.to_json().expect("json");
    assert!(json.contains("\"NaN\""), "{json}");
    let restored = AnyStrategy::from_json(&json).expect("restore");
    assert!(
        restored
            .population()
            .iter()
            .all(|i| i.evaluation.cost.is_nan())
    );
    assert!(restored.stats()[0].mean_cost.is_nan());
}
