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

/// 2.6596764246058555
// Bits with the gait-tuned defaults (SBX eta 3, polynomial eta 5, 0.25 per gene) and libm.
const GA_GOLDEN_COST: u64 = 0x400547046eecfeb0;
/// [0.2642233409015526, 0.6255911664731342, 0.40486184662755986, 0.23486710486043627, -0.717430228235717, -0.482744847185655, 0.308027413356897, 0.07964811242639147, 0.22415984373366782, -0.11398553020341318, -0.11308565786148073, 0.349610911303027]
const GA_GOLDEN_GENOME: [u64; 12] = [
    0x3fd0e9090400c50f,
    0x3fe404d7c4156532,
    0x3fd9e941a9aa7766,
    0x3fce102013241140,
    0xbfe6f5303cede522,
    0xbfdee54aa4be64dc,
    0x3fd3b6b89ca8eb0c,
    0x3fb463d1960f3a40,
    0x3fccb1450ef4cf38,
    0xbfbd2e27dc70dd80,
    0xbfbcf32e82296580,
    0x3fd660067197c2b0,
];
/// 4.736423313121708
const CMAES_GOLDEN_COST: u64 = 0x4012f218f3f77a94;
/// [0.6737555505411092, 0.4939143698970532, 0.13464918520036248, 0.31693850546107893, -0.42093030918827967, -0.7401677889116435, -0.9642596259796212, 0.03038709130534145, 0.20193979880355473, -0.10664238816814775, 0.284729135247614, 0.09128387411261318]
const CMAES_GOLDEN_GENOME: [u64; 12] = [
    0x3fe58f67cce2523e,
    0x3fdf9c4b046eddd8,
    0x3fc13c2f3b6f2e6b,
    0x3fd448b870f319d4,
    0xbfdaf085adf6f710,
    0xbfe7af745bddb353,
    0xbfeedb3700cdf0f8,
    0x3f9f1dcb2d820e40,
    0x3fc9d929cfcfa090,
    0xbfbb4cea618cae20,
    0x3fd239008d06d6d8,
    0x3fb75e6145f74240,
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
