//! Same seed, any thread count or chunking: bit-identical results. And golden
//! values pinning one reference run of each strategy.

use crate::common::*;
use ga::{RunOptions, Strategy, StrategyConfig};

fn assert_thread_independent(config: StrategyConfig, generations_run: u64) {
    let problem = GaitLike::new();
    let reference = solve(
        config.clone(),
        &problem,
        1234,
        &generations(generations_run, 1),
    )
    .expect("reference run")
    .0;
    let variants = [(2, None), (4, None), (4, Some(3)), (3, Some(1))];
    for (threads, chunk_size) in variants {
        let options = RunOptions {
            chunk_size,
            ..generations(generations_run, threads)
        };
        let (other, _) = solve(config.clone(), &problem, 1234, &options).expect("run");
        if let Some(diff) = first_divergence(reference.as_dyn(), other.as_dyn()) {
            panic!(
                "{threads} threads, chunk {chunk_size:?} diverge from 1 thread: first at {diff}"
            );
        }
    }
    assert_eq!(reference.generation(), generations_run);
}

/// GA, 40 generations of 50 on the 12-gene GaitLike problem: 1, 2, 4 threads
/// (and odd chunkings) give the same populations, best genome and statistics.
#[test]
fn ga_is_identical_for_1_2_4_threads() {
    assert_thread_independent(ga(50), 40);
}

/// CMA-ES, 60 generations, likewise.
#[test]
fn cmaes_is_identical_for_1_2_4_threads() {
    assert_thread_independent(cmaes(), 60);
}

/// A different seed gives a different run (the seed is really used).
#[test]
fn different_seeds_differ() {
    let problem = GaitLike::new();
    let a = solve(ga(20), &problem, 1, &generations(3, 1))
        .expect("run")
        .0;
    let b = solve(ga(20), &problem, 2, &generations(3, 1))
        .expect("run")
        .0;
    assert!(first_divergence(a.as_dyn(), b.as_dyn()).is_some());
}

fn golden(config: StrategyConfig) -> (u64, Vec<u64>) {
    let problem = GaitLike::new();
    let (_, report) = solve(config, &problem, 2024, &generations(10, 2)).expect("run");
    let best = report.best.expect("a best individual");
    (
        best.evaluation.cost.to_bits(),
        best.genome.iter().map(|g| g.to_bits()).collect(),
    )
}

/// Pins the GA's exact output: defaults except population 20, seed 2024,
/// 10 generations of GaitLike on 2 threads. It changes if the RNG stream, the
/// order of draws, an operator, the ranking or the unit-space maps change;
/// update it only for a deliberate change of the algorithm (and say so).
#[test]
fn ga_golden_run() {
    let (cost, genome) = golden(ga(20));
    let expected_cost = GA_GOLDEN_COST;
    let expected_genome = GA_GOLDEN_GENOME;
    assert_eq!(
        (cost, genome.as_slice()),
        (expected_cost, expected_genome.as_slice()),
        "GA golden run changed: cost {}, genome {:?}",
        f64::from_bits(cost),
        genome
            .iter()
            .map(|b| f64::from_bits(*b))
            .collect::<Vec<_>>()
    );
}

/// Pins CMA-ES likewise: defaults, seed 2024, 10 generations of GaitLike.
#[test]
fn cmaes_golden_run() {
    let (cost, genome) = golden(cmaes());
    assert_eq!(
        (cost, genome.as_slice()),
        (CMAES_GOLDEN_COST, CMAES_GOLDEN_GENOME.as_slice()),
        "CMA-ES golden run changed: cost {}, genome {:?}",
        f64::from_bits(cost),
        genome
            .iter()
            .map(|b| f64::from_bits(*b))
            .collect::<Vec<_>>()
    );
}

/// 3.219687445322919
const GA_GOLDEN_COST: u64 = 0x4009c1eb7dc807a1;
/// [0.7367287467193112, 0.2843724897947176, 0.4637874730186261, 0.22918561686201483, -0.21206243456287877, -0.3788472692410434, 0.3003209584140152, -0.105004615521615, -0.0899302632527138, -0.12176657644944866, 0.1743259823472887, -0.24401939547964446]
const GA_GOLDEN_GENOME: [u64; 12] = [
    0x3fe793482a25d71d,
    0x3fd23328abe339d9,
    0x3fddaeb1a73a34f2,
    0x3fcd55f44c91667a,
    0xbfcb24dca2942fa8,
    0xbfd83f089de46d94,
    0x3fd3387565ac42b4,
    0xbfbae1951d9829f8,
    0xbfb705ab739750c8,
    0xbfbf2c182798a4e0,
    0x3fc65050548328a8,
    0xbfcf3c070d965ea4,
];
/// 2.973993624984232
const CMAES_GOLDEN_COST: u64 = 0x4007cabd2b6e8ee1;
/// [0.2894348658919047, 0.18588835061117814, 0.6706105109574707, 0.37029857356281265, -0.1094881682937825, -0.7466529930030525, -0.18526100479856378, 0.11726376404150907, -0.12876424469921488, 0.24517539836036462, 0.5353589545057005, -0.19044463315501514]
const CMAES_GOLDEN_GENOME: [u64; 12] = [
    0x3fd28619d0d4fbee,
    0x3fc7cb30814a8bd0,
    0x3fe575a42c9d5166,
    0x3fd7b2f8c9cd4b75,
    0xbfbc076aa61ee8d0,
    0xbfe7e494d14d137a,
    0xbfc7b6a1f26abe3c,
    0x3fbe04ff7f906ba0,
    0xbfc07b58c5f04a5c,
    0x3fcf61e84edeeab8,
    0x3fe121a91a2720a6,
    0xbfc8607d5f8cbca8,
];

/// `run_with` and a stateful, non-`Sync` evaluator (as the physical bench or
/// a Python callable would be) give the same run as `run` with a pool.
#[test]
fn run_with_outside_evaluator_matches_run() {
    use ga::{Evaluation, Problem};
    use std::cell::Cell;

    let problem = GaitLike::new();
    let pooled = solve(ga(30), &problem, 8, &generations(12, 2))
        .expect("run")
        .0;

    let calls = Cell::new(0_usize);
    let mut outside = ga(30).build(problem.bounds().to_vec(), 8).expect("build");
    let report = ga::run_with(
        &mut outside,
        &generations(12, 1),
        &mut (),
        |genomes, out: &mut [Evaluation]| {
            calls.set(calls.get() + 1);
            for (g, o) in genomes.iter().zip(out.iter_mut()) {
                *o = problem.evaluate(g);
            }
        },
    )
    .expect("run_with");
    assert_eq!((report.generation, calls.get()), (12, 12));
    if let Some(diff) = first_divergence(pooled.as_dyn(), outside.as_dyn()) {
        panic!("run_with diverges from run: first at {diff}");
    }
}
