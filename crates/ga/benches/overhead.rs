//! Strategy overhead per generation with a trivial problem (12 genes,
//! population 50; NSGA-II also on ZDT1): everything a generation costs except
//! real evaluations.
//!
//! Times one ask + trivial evaluation + tell from a fixed mid-run state, and
//! the cost of handing a batch of 50 to the evaluation pool.
//!
//! Run with `cargo bench -p cpgwalk-ga --bench overhead`.

use std::hint::black_box;

use criterion::{BatchSize, Criterion};
use ga::test_problems::Zdt;
use ga::{
    Bound, CmaEs, CmaEsConfig, Evaluation, Ga, GaConfig, Nsga2, Nsga2Config, ParallelEvaluator,
    Problem, Strategy,
};

/// Sum of the genes: as cheap as a problem gets.
struct Trivial(Vec<Bound>);

impl Problem for Trivial {
    fn bounds(&self) -> &[Bound] {
        &self.0
    }
    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        Evaluation::new(genome.iter().sum())
    }
}

/// Two cheap conflicting objectives over the same 12 genes, for NSGA-II.
struct TwoObjectives(Trivial);

impl Problem for TwoObjectives {
    fn bounds(&self) -> &[Bound] {
        &self.0.0
    }
    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        let far: f64 = genome[4..].iter().map(|g| (g - 1.0) * (g - 1.0)).sum();
        Evaluation::multi([genome[4], far], 0.0)
    }
}

fn trivial() -> Trivial {
    let mut bounds = vec![Bound::log(0.01, 10.0); 4];
    bounds.extend(std::iter::repeat_n(Bound::linear(-1.0, 1.0), 8));
    Trivial(bounds)
}

fn generation<S: Strategy, P: Problem>(strategy: &mut S, problem: &P, evals: &mut Vec<Evaluation>) {
    let batch = strategy.ask();
    evals.clear();
    evals.extend(batch.iter().map(|g| problem.evaluate(g)));
    black_box(strategy.tell(evals).map(|s| s.best_cost).ok());
}

/// Five generations, so the benchmark measures a typical mid-run state.
fn warm_up<S: Strategy, P: Problem>(
    strategy: &mut S,
    problem: &P,
    evals: &mut Vec<Evaluation>,
    generations: usize,
) {
    for _ in 0..generations {
        generation(strategy, problem, evals);
    }
}

/// Each strategy benchmark clones the warmed-up state per iteration (not
/// timed), so every timed generation starts from the same state.
fn overhead(c: &mut Criterion) {
    let problem = trivial();
    let mut evals = Vec::new();

    let config = GaConfig {
        population: 50,
        ..GaConfig::default()
    };
    let Ok(mut ga) = Ga::new(config, problem.0.clone(), 1) else {
        return;
    };
    warm_up(&mut ga, &problem, &mut evals, 5);
    c.bench_function("ga_generation_pop50_dim12", |b| {
        b.iter_batched_ref(
            || ga.clone(),
            |s| generation(s, &problem, &mut evals),
            BatchSize::SmallInput,
        );
    });

    for (name, lambda) in [
        ("cmaes_generation_lambda50_dim12", Some(50)),
        ("cmaes_generation_lambda11_dim12", None),
    ] {
        let config = CmaEsConfig {
            population: lambda,
            max_restarts: 0,
            ..CmaEsConfig::default()
        };
        let Ok(mut cma) = CmaEs::new(config, problem.0.clone(), 1) else {
            return;
        };
        generation(&mut cma, &problem, &mut evals);
        c.bench_function(name, |b| {
            b.iter(|| generation(&mut cma, &problem, &mut evals))
        });
    }

    // NSGA-II: population 50 on 12 genes after 5 generations, and ZDT1's
    // population 100 on 30 genes after 100 generations (an archive of several
    // hundred solutions to update).
    let two = TwoObjectives(trivial());
    let config = Nsga2Config {
        population: 50,
        reference_point: Some(vec![1.0, 100.0]),
        ..Nsga2Config::default()
    };
    let Ok(mut nsga2) = Nsga2::new(config, problem.0.clone(), 1) else {
        return;
    };
    warm_up(&mut nsga2, &two, &mut evals, 5);
    c.bench_function("nsga2_generation_pop50_dim12", |b| {
        b.iter_batched_ref(
            || nsga2.clone(),
            |s| generation(s, &two, &mut evals),
            BatchSize::SmallInput,
        );
    });
    let zdt = Zdt::zdt1();
    let Ok(mut nsga2) = Nsga2::new(Nsga2Config::default(), zdt.bounds().to_vec(), 1) else {
        return;
    };
    warm_up(&mut nsga2, &zdt, &mut evals, 100);
    c.bench_function("nsga2_generation_pop100_zdt1_after100", |b| {
        b.iter_batched_ref(
            || nsga2.clone(),
            |s| generation(s, &zdt, &mut evals),
            BatchSize::SmallInput,
        );
    });

    let genomes: Vec<Vec<f64>> = (0..50).map(|i| vec![f64::from(i) * 0.01; 12]).collect();
    let mut out = vec![Evaluation::INVALID; 50];
    for threads in [1, 2] {
        let Ok(evaluator) = ParallelEvaluator::new(threads) else {
            return;
        };
        c.bench_function(&format!("evaluate_batch50_threads{threads}"), |b| {
            b.iter(|| black_box(evaluator.evaluate(&problem, &genomes, &mut out)));
        });
    }
}

fn main() {
    let mut criterion = Criterion::default().configure_from_args();
    overhead(&mut criterion);
    criterion.final_summary();
}
