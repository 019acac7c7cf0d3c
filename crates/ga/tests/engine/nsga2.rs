//! NSGA-II: it reaches the known fronts of ZDT1–ZDT3 and the constrained
//! CONSTR (inverted generational distance against a dense sampling of the
//! true front), the same bits for any thread count, checkpoint → resume equal
//! to an uninterrupted run, the per-generation hypervolume, NaN objectives and
//! the errors.

use crate::common::*;
use ga::pareto::{hypervolume_2d, igd};
use ga::test_problems::{Constr, Zdt};
use ga::{
    AnyStrategy, Bound, Evaluation, GaError, Individual, Nsga2, Nsga2Config, Problem, RunOptions,
    Strategy, StrategyConfig,
};

fn nsga2(population: usize) -> StrategyConfig {
    StrategyConfig::Nsga2(Nsga2Config {
        population,
        ..Nsga2Config::default()
    })
}

fn points(front: &[Individual]) -> Vec<[f64; 2]> {
    front
        .iter()
        .map(|i| match *i.evaluation.objective_values() {
            [a, b] => [a, b],
            _ => panic!("not 2 objectives: {:?}", i.evaluation),
        })
        .collect()
}

fn front_of(s: &AnyStrategy) -> &[Individual] {
    s.front().expect("an NSGA-II")
}

/// The first difference between two fronts (genes, objectives, violation), by bits.
fn front_divergence(a: &[Individual], b: &[Individual]) -> Option<String> {
    if a.len() != b.len() {
        return Some(format!("front sizes {} vs {}", a.len(), b.len()));
    }
    let bits = |i: &Individual| {
        let mut v: Vec<u64> = i.genome.iter().map(|g| g.to_bits()).collect();
        v.extend(i.evaluation.objective_values().iter().map(|f| f.to_bits()));
        v.push(i.evaluation.violation.to_bits());
        v
    };
    a.iter()
        .zip(b)
        .position(|(x, y)| bits(x) != bits(y))
        .map(|k| format!("front[{k}]: {:?} vs {:?}", a[k], b[k]))
}

/// Population 100 × 250 generations (25 000 evaluations, the budget of the
/// literature's NSGA-II results), seed 1: the IGD of the archived front
/// against 1 000 samples of the true front.
fn zdt_igd(problem: &Zdt, seed: u64) -> Igd {
    zdt_igd_with(nsga2(100), problem, seed)
}

fn zdt_igd_with(config: StrategyConfig, problem: &Zdt, seed: u64) -> Igd {
    let (s, report) = solve(config, problem, seed, &generations(250, 2)).expect("run");
    assert_eq!(report.evaluations, 25_000);
    let front = front_of(&s);
    assert!(front.iter().all(|i| i.evaluation.is_feasible()));
    let truth = problem.pareto_front(1000);
    Igd {
        archive: igd(&points(front), &truth),
        population: igd(&first_front(s.population()), &truth),
        size: front.len(),
    }
}

/// IGD of the archived front and of the final population's first front, and
/// the archive's size.
#[derive(Debug)]
struct Igd {
    archive: f64,
    population: f64,
    size: usize,
}

/// The population's feasible non-dominated members, as points.
fn first_front(population: &[Individual]) -> Vec<[f64; 2]> {
    let feasible: Vec<Individual> = population
        .iter()
        .filter(|i| i.evaluation.is_feasible())
        .cloned()
        .collect();
    ga::pareto::non_dominated(&points(&feasible))
}

/// The table of the README: IGD over seeds 1–5 for ZDT1–ZDT3 at population
/// 100 × 250 generations. `cargo test -p cpgwalk-ga --profile ci -- --ignored --nocapture igd_table`.
#[test]
#[ignore = "a measurement, about 5 s"]
fn igd_table() {
    let wide = StrategyConfig::Nsga2(Nsga2Config {
        population: 100,
        crossover: ga::Crossover::Sbx { eta: 3.0 },
        mutation: ga::Mutation::Polynomial { eta: 5.0 },
        mutation_probability: Some(0.25),
        ..Nsga2Config::default()
    });
    for (name, config) in [("defaults", nsga2(100)), ("GA's gait operators", wide)] {
        for problem in [Zdt::zdt1(), Zdt::zdt2(), Zdt::zdt3()] {
            let runs: Vec<Igd> = (1..=5)
                .map(|seed| zdt_igd_with(config.clone(), &problem, seed))
                .collect();
            println!("{name}: {:?}", problem.kind());
            for (seed, r) in (1..).zip(&runs) {
                println!(
                    "  seed {seed}: archive IGD {:.3e} ({} solutions), population IGD {:.3e}",
                    r.archive, r.size, r.population
                );
            }
        }
    }
}

const ARCHIVE_BOUND: f64 = 3e-3;
const POPULATION_BOUND: f64 = 8e-3;
// Bounds: about twice what the default settings measure here (ZDT1 1.9e-3, ZDT2 1.9e-3,
// ZDT3 2.4e-3 with seed 1; seeds 1–5 in the README) and below the literature's NSGA-II
// figure of about 1e-2 for this budget, so a change that loses convergence or spread fails.

/// ZDT1 (convex).
#[test]
fn zdt1_front_is_reached() {
    let r = zdt_igd(&Zdt::zdt1(), 1);
    println!("ZDT1: {r:?}");
    assert!(
        r.archive < ARCHIVE_BOUND && r.population < POPULATION_BOUND,
        "ZDT1: {r:?}"
    );
}

/// ZDT2 (non-convex).
#[test]
fn zdt2_front_is_reached() {
    let r = zdt_igd(&Zdt::zdt2(), 1);
    println!("ZDT2: {r:?}");
    assert!(
        r.archive < ARCHIVE_BOUND && r.population < POPULATION_BOUND,
        "ZDT2: {r:?}"
    );
}

/// ZDT3 (five disconnected pieces).
#[test]
fn zdt3_front_is_reached() {
    let r = zdt_igd(&Zdt::zdt3(), 1);
    println!("ZDT3: {r:?}");
    assert!(
        r.archive < ARCHIVE_BOUND && r.population < POPULATION_BOUND,
        "ZDT3: {r:?}"
    );
}

/// CONSTR: the front's left part lies on a constraint, so constrained
/// dominance has to bring infeasible offspring back; the archive holds only
/// feasible solutions. Population 100 × 100 generations.
#[test]
fn constr_front_is_reached() {
    let (s, _) = solve(nsga2(100), &Constr, 3, &generations(100, 1)).expect("run");
    let front = front_of(&s);
    assert!(front.iter().all(|i| i.evaluation.is_feasible()));
    let pts = points(front);
    let igd = igd(&pts, &Constr::pareto_front(1000));
    println!("CONSTR: IGD {igd:.3e}, {} solutions", pts.len());
    assert!(igd < 2e-2, "CONSTR IGD {igd}");
    // Both parts are covered: the constrained one (f1 < 2/3) and the bound one.
    assert!(pts.iter().any(|p| p[0] < 0.45) && pts.iter().any(|p| p[0] > 0.9));
    // No point beats the true front (it would have to be infeasible).
    for p in &pts {
        let best_f2 = if p[0] <= 2.0 / 3.0 {
            7.0 / p[0] - 9.0
        } else {
            1.0 / p[0]
        };
        assert!(p[1] >= best_f2 - 1e-9, "{p:?} beats the true front");
    }
}

/// [`GaitLike`] with a second objective, the squared size of its linear
/// genes: log-scale genes, a constraint, two objectives, as the gait's
/// (J1, energy) will have.
struct GaitLikeTwo(GaitLike);

impl Problem for GaitLikeTwo {
    fn bounds(&self) -> &[Bound] {
        self.0.bounds()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let e = self.0.evaluate(x);
        let energy: f64 = x[4..].iter().map(|v| v * v).sum();
        Evaluation::multi([e.cost, energy], e.violation)
    }
}

fn assert_thread_independent<P: Problem + Sync>(problem: &P, reference_point: [f64; 2]) {
    let config = StrategyConfig::Nsga2(Nsga2Config {
        population: 40,
        reference_point: Some(reference_point.to_vec()),
        ..Nsga2Config::default()
    });
    let reference = solve(config.clone(), problem, 1234, &generations(40, 1))
        .expect("run")
        .0;
    for (threads, chunk_size) in [(2, None), (4, Some(3)), (3, Some(1))] {
        let options = RunOptions {
            chunk_size,
            ..generations(40, threads)
        };
        let other = solve(config.clone(), problem, 1234, &options)
            .expect("run")
            .0;
        let diff = first_divergence(reference.as_dyn(), other.as_dyn())
            .or_else(|| front_divergence(front_of(&reference), front_of(&other)));
        if let Some(diff) = diff {
            panic!("{threads} threads, chunk {chunk_size:?} diverge from 1 thread: {diff}");
        }
    }
    assert!(reference.stats().iter().all(|s| s.hypervolume.is_some()));
    assert!(!front_of(&reference).is_empty());
}

/// 1, 2 and 4 threads and odd chunkings give the same populations, best,
/// statistics (hypervolume included) and front, by bits: on ZDT1 and on the
/// constrained, partly log-scale GaitLikeTwo.
#[test]
fn nsga2_is_identical_for_1_2_4_threads() {
    assert_thread_independent(&Zdt::zdt1(), [1.1, 1.1]);
    assert_thread_independent(&GaitLikeTwo(GaitLike::new()), [100.0, 8.0]);
}

/// 70 generations straight (2 threads) vs 23 + JSON checkpoint + 47 (1 then 4
/// threads), on ZDT3 and on CONSTR: the same bits, front included.
#[test]
fn nsga2_resume_is_bit_identical() {
    fn check<P: Problem + Sync>(problem: &P, reference: [f64; 2]) {
        let config = StrategyConfig::Nsga2(Nsga2Config {
            population: 30,
            reference_point: Some(reference.to_vec()),
            ..Nsga2Config::default()
        });
        let straight = solve(config.clone(), problem, 99, &generations(70, 2))
            .expect("straight")
            .0;
        let first = solve(config, problem, 99, &generations(23, 1))
            .expect("first part")
            .0;
        let json = first.to_json().expect("serialise");
        let mut resumed = AnyStrategy::from_json(&json).expect("deserialise");
        let report = resumed
            .run(problem, &generations(70, 4), &mut ())
            .expect("resumed");
        assert_eq!(report.generations_run, 47);
        let diff = first_divergence(straight.as_dyn(), resumed.as_dyn())
            .or_else(|| front_divergence(front_of(&straight), front_of(&resumed)));
        if let Some(diff) = diff {
            panic!("resumed run diverges from the straight run: {diff}");
        }
        let again = AnyStrategy::from_json(&resumed.to_json().expect("json")).expect("reload");
        assert!(front_divergence(front_of(&again), front_of(&resumed)).is_none());
    }
    check(&Zdt::zdt3(), [1.0, 1.0]);
    check(&Constr, [1.1, 10.0]);
}

/// A checkpoint between ask and tell keeps the pending batch.
#[test]
fn nsga2_checkpoint_between_ask_and_tell() {
    let problem = Constr;
    let mut s = nsga2(12)
        .build(problem.bounds().to_vec(), 5)
        .expect("build");
    for _ in 0..3 {
        let evals: Vec<Evaluation> = s.ask().iter().map(|g| problem.evaluate(g)).collect();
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
    assert!(front_divergence(front_of(&s), front_of(&restored)).is_none());
}

/// The recorded hypervolume is that of the front, never decreases (the
/// archive only gains dominating points), and the front is mutually
/// non-dominated and sorted by the first objective.
#[test]
fn hypervolume_history_and_front_invariants() {
    let problem = Zdt::new(ga::test_problems::ZdtKind::Zdt1, 10);
    let config = StrategyConfig::Nsga2(Nsga2Config {
        population: 40,
        reference_point: Some(vec![1.1, 1.1]),
        ..Nsga2Config::default()
    });
    let (s, _) = solve(config, &problem, 4, &generations(80, 2)).expect("run");
    let hv: Vec<f64> = s
        .stats()
        .iter()
        .map(|st| st.hypervolume.expect("hv"))
        .collect();
    assert!(hv.windows(2).all(|w| w[1] >= w[0]), "{hv:?}");
    let AnyStrategy::Nsga2(n) = &s else { panic!() };
    let pts = points(n.front());
    assert_eq!(Some(hv[hv.len() - 1]), n.hypervolume([1.1, 1.1]));
    assert_eq!(hv[hv.len() - 1], hypervolume_2d(&pts, [1.1, 1.1]));
    assert_eq!(
        s.stats().last().and_then(|st| st.front_size),
        Some(pts.len())
    );
    assert!(pts.windows(2).all(|w| w[0][0] <= w[1][0]));
    for p in &pts {
        assert!(!pts.iter().any(|q| ga::pareto::dominates(q, p)));
    }
    // The true ZDT1 front (f1 in [0, 1], f2 = 1 - sqrt(f1)) has hypervolume
    // 0.1 + 2/3 + 0.11 against (1.1, 1.1); 80 generations of 40 in 10 genes get
    // within 2 % of it.
    let ideal = 0.21 + 2.0 / 3.0;
    println!("hypervolume {} of {ideal}", hv[hv.len() - 1]);
    assert!(
        hv[hv.len() - 1] > 0.98 * ideal,
        "{} vs {ideal}",
        hv[hv.len() - 1]
    );
}

/// Objectives that are NaN over a region (and an infinite one elsewhere)
/// rank worst: the run goes on, counts them, and keeps them off the front.
#[test]
fn nan_objectives_are_invalid() {
    struct Holes(Zdt);
    impl Problem for Holes {
        fn bounds(&self) -> &[Bound] {
            self.0.bounds()
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            let e = self.0.evaluate(x);
            if x[1] > 0.7 {
                Evaluation::multi([e.cost, f64::NAN], 0.0)
            } else if x[2] > 0.9 {
                Evaluation::multi([f64::INFINITY, 0.0], 0.0)
            } else {
                e
            }
        }
    }
    let problem = Holes(Zdt::new(ga::test_problems::ZdtKind::Zdt1, 5));
    let (s, _) = solve(nsga2(40), &problem, 2, &generations(60, 2)).expect("run");
    assert!(s.stats()[0].invalid > 0);
    let front = front_of(&s);
    assert!(!front.is_empty());
    assert!(front.iter().all(|i| i.evaluation.is_valid()));
    assert!(s.population().iter().all(|i| i.evaluation.is_valid()));
    let igd = igd(&points(front), &problem.0.pareto_front(500));
    assert!(igd < 2e-2, "{igd}");
}

/// All evaluations invalid: no front, no panic, stats say so.
#[test]
fn all_invalid_evaluations() {
    let mut s =
        Nsga2::new(Nsga2Config::default(), vec![Bound::linear(0.0, 1.0); 3], 0).expect("build");
    for _ in 0..3 {
        let n = s.ask().len();
        s.tell(&vec![Evaluation::INVALID; n]).expect("tell");
    }
    assert!(s.front().is_empty());
    assert_eq!(s.objective_count(), None);
    assert_eq!(s.hypervolume([1.0, 1.0]), Some(0.0));
    assert_eq!(s.stats()[2].invalid, 100);
    assert_eq!(s.stats()[2].front_size, Some(0));
}

/// Single-objective evaluations are one objective: NSGA-II then minimises
/// the cost like an elitist GA.
#[test]
fn single_objective_evaluations() {
    let problem = ga::test_problems::Sphere::new(4);
    let (s, report) = solve(nsga2(40), &problem, 3, &generations(100, 1)).expect("run");
    let best = report.best.expect("best");
    assert!(best.evaluation.cost < 1e-3, "{best:?}");
    assert_eq!(front_of(&s).len(), 1);
}

#[test]
fn nsga2_config_errors() {
    let bounds = vec![Bound::linear(0.0, 1.0); 2];
    let build = |c: Nsga2Config| Nsga2::new(c, bounds.clone(), 0).map(|_| ());
    assert_eq!(
        build(Nsga2Config {
            population: 1,
            ..Nsga2Config::default()
        }),
        Err(GaError::PopulationTooSmall { population: 1 })
    );
    assert_eq!(
        build(Nsga2Config {
            reference_point: Some(vec![1.0; 3]),
            ..Nsga2Config::default()
        }),
        Err(GaError::ReferencePointDimension { got: 3 })
    );
    assert!(matches!(
        build(Nsga2Config {
            reference_point: Some(vec![1.0, f64::NAN]),
            ..Nsga2Config::default()
        }),
        Err(GaError::InvalidParameter {
            name: "reference_point",
            ..
        })
    ));
    assert!(matches!(
        build(Nsga2Config {
            crossover_probability: 1.5,
            ..Nsga2Config::default()
        }),
        Err(GaError::InvalidParameter {
            name: "crossover_probability",
            ..
        })
    ));
    assert!(matches!(
        build(Nsga2Config {
            mutation: ga::Mutation::Polynomial { eta: -1.0 },
            ..Nsga2Config::default()
        }),
        Err(GaError::InvalidParameter {
            name: "mutation.eta",
            ..
        })
    ));
    assert!(matches!(
        StrategyConfig::Nsga2(Nsga2Config {
            population: 0,
            ..Nsga2Config::default()
        })
        .build(bounds.clone(), 0),
        Err(GaError::PopulationTooSmall { .. })
    ));
    assert_eq!(
        Evaluation::try_multi(&[1.0; 5], 0.0),
        Err(GaError::TooManyObjectives {
            got: 5,
            max: ga::MAX_OBJECTIVES
        })
    );
    assert_eq!(Evaluation::try_multi(&[], 0.0), Err(GaError::NoObjectives));
    assert_eq!(
        Evaluation::try_multi(&[1.0, 2.0], 0.5),
        Ok(Evaluation::multi([1.0, 2.0], 0.5))
    );
}

/// Evaluations with a different number of objectives are refused with a
/// named error, and the batch stays pending.
#[test]
fn objective_count_mismatch() {
    let mut s = Nsga2::new(
        Nsga2Config {
            population: 4,
            ..Nsga2Config::default()
        },
        vec![Bound::linear(0.0, 1.0); 2],
        0,
    )
    .expect("build");
    s.ask();
    let mut evals = vec![Evaluation::multi([1.0, 2.0], 0.0); 4];
    evals[2] = Evaluation::multi([1.0, 2.0, 3.0], 0.0);
    evals[3] = Evaluation::INVALID; // invalid ones are not counted
    assert_eq!(
        s.tell(&evals).map(|_| ()),
        Err(GaError::ObjectiveCount {
            index: 2,
            expected: 2,
            got: 3
        })
    );
    assert_eq!(s.generation(), 0);
    evals[2] = Evaluation::multi([0.5, 2.0], 0.0);
    s.tell(&evals).expect("tell");
    assert_eq!(s.objective_count(), Some(2));
    s.ask();
    let err = s.tell(&[Evaluation::new(1.0); 4]).map(|_| ());
    assert_eq!(
        err,
        Err(GaError::ObjectiveCount {
            index: 0,
            expected: 2,
            got: 1
        })
    );
    // A reference point needs 2 objectives from the start.
    let config = Nsga2Config {
        population: 2,
        reference_point: Some(vec![1.0, 1.0]),
        ..Nsga2Config::default()
    };
    let mut s = Nsga2::new(config, vec![Bound::linear(0.0, 1.0)], 0).expect("build");
    s.ask();
    assert_eq!(
        s.tell(&[Evaluation::new(1.0); 2]).map(|_| ()),
        Err(GaError::ObjectiveCount {
            index: 0,
            expected: 2,
            got: 1
        })
    );
}

/// TOML: `kind = "nsga2"` with any field left out; unknown fields rejected;
/// the checkpoint writes objectives, and a GA checkpoint has none.
#[test]
fn nsga2_toml_and_json() {
    let config: StrategyConfig =
        toml::from_str("kind = \"nsga2\"\npopulation = 60\nreference_point = [0.0, 10000.0]\n")
            .expect("toml");
    assert_eq!(
        config,
        StrategyConfig::Nsga2(Nsga2Config {
            population: 60,
            reference_point: Some(vec![0.0, 10_000.0]),
            ..Nsga2Config::default()
        })
    );
    assert!(toml::from_str::<StrategyConfig>("kind = \"nsga2\"\nelitism = 2\n").is_err());

    let mut s = nsga2(4)
        .build(vec![Bound::linear(0.0, 1.0); 2], 0)
        .expect("build");
    s.ask();
    s.tell(&[
        Evaluation::multi([1.0, f64::NAN], 0.0),
        Evaluation::multi([1.0, 2.0], 0.0),
        Evaluation::multi([2.0, 1.0], 0.0),
        Evaluation::multi([3.0, 3.0], 1.0),
    ])
    .expect("tell");
    let json = s.to_json().expect("json");
    assert!(
        json.contains("\"nsga2\"") && json.contains("\"objectives\":[1.0,\"NaN\"]"),
        "{json}"
    );
    let back = AnyStrategy::from_json(&json).expect("restore");
    assert_eq!(points(front_of(&back)), vec![[1.0, 2.0], [2.0, 1.0]]);

    let mut g = ga(4)
        .build(vec![Bound::linear(0.0, 1.0); 2], 0)
        .expect("build");
    let n = g.ask().len();
    g.tell(&vec![Evaluation::new(1.0); n]).expect("tell");
    assert!(!g.to_json().expect("json").contains("objectives"));
    assert!(g.front().is_none());
}

/// The GA and CMA-ES accept multi-objective evaluations and minimise the
/// first objective (their `cost`).
#[test]
fn single_objective_strategies_minimise_the_first_objective() {
    let problem = Constr;
    let (_, report) = solve(ga(30), &problem, 1, &generations(60, 1)).expect("run");
    let best = report.best.expect("best");
    // min f1 = x1 subject to the constraints is 7/18.
    assert!(
        best.evaluation.is_feasible() && (best.evaluation.cost - 7.0 / 18.0).abs() < 1e-2,
        "{best:?}"
    );
}

/// FNV-1a over the bits of the front's genes, objectives and violations.
fn front_fingerprint(front: &[Individual]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for i in front {
        let values = i
            .genome
            .iter()
            .chain(i.evaluation.objective_values())
            .chain([&i.evaluation.violation]);
        for v in values {
            for byte in v.to_bits().to_le_bytes() {
                h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// Pins NSGA-II's exact output: defaults except population 20, seed 2024,
/// 10 generations of CONSTR on 2 threads. It changes if the RNG stream, the
/// order of draws, an operator, the sorting, the crowding or the survival
/// change; update it only for a deliberate change of the algorithm (and say
/// so).
#[test]
fn nsga2_golden_run() {
    let (s, _) = solve(nsga2(20), &Constr, 2024, &generations(10, 2)).expect("run");
    let AnyStrategy::Nsga2(n) = &s else { panic!() };
    let hv = n.hypervolume([1.1, 10.0]).expect("2 objectives");
    let got = (n.front().len(), hv.to_bits(), front_fingerprint(n.front()));
    assert_eq!(
        got, NSGA2_GOLDEN,
        "NSGA-II golden run changed: front of {}, hypervolume {hv}, fingerprint {:#x}",
        got.0, got.2
    );
}

/// (front size, hypervolume bits, front fingerprint) of the golden run:
/// 21 solutions, hypervolume 4.991062250474871 against (1.1, 10).
const NSGA2_GOLDEN: (usize, u64, u64) = (21, 0x4013_f6d9_05c8_5be3, 0x7636_a30d_7a9c_26f2);

/// The warm-up: its generations keep the best members by the first objective (Deb's
/// rules), NSGA-II's ranking takes over after it, the front archive collects throughout,
/// a resume across the switch gives the same bits, and a warm-up of 0 is plain NSGA-II.
#[test]
fn warmup_ranks_by_the_first_objective_then_nsga2_takes_over() {
    let problem = Constr;
    let config = |warmup: u64| {
        StrategyConfig::Nsga2(Nsga2Config {
            population: 20,
            reference_point: Some(vec![1.1, 10.0]),
            warmup_generations: warmup,
            ..Nsga2Config::default()
        })
    };
    let mut s = config(5)
        .build(problem.bounds().to_vec(), 3)
        .expect("build");
    for generation in 0..12 {
        let batch = s.ask().to_vec();
        let parents: Vec<Individual> = s.as_dyn().population().to_vec();
        let evals: Vec<Evaluation> = batch.iter().map(|g| problem.evaluate(g)).collect();
        s.tell(&evals).expect("tell");
        if generation < 5 {
            // Survivors: the 20 best of parents + offspring by Deb's rules on objective 0.
            let mut merged: Vec<Evaluation> = parents.iter().map(|i| i.evaluation).collect();
            merged.extend(&evals);
            let order = ga::ConstraintHandling::Feasibility.ranking(&merged);
            let expected: Vec<u64> = order[..20]
                .iter()
                .map(|&i| merged[i].cost.to_bits())
                .collect();
            let got: Vec<u64> = s
                .as_dyn()
                .population()
                .iter()
                .map(|i| i.evaluation.cost.to_bits())
                .collect();
            assert_eq!(got, expected, "generation {generation}");
        }
    }
    assert!(!front_of(&s).is_empty());
    // A checkpoint inside the warm-up resumes to the same bits past it.
    let straight = solve(config(5), &problem, 8, &generations(12, 1))
        .expect("straight")
        .0;
    let first = solve(config(5), &problem, 8, &generations(3, 2))
        .expect("first")
        .0;
    let mut resumed = AnyStrategy::from_json(&first.to_json().expect("json")).expect("resume");
    resumed
        .run(&problem, &generations(12, 2), &mut ())
        .expect("resumed");
    let diff = first_divergence(straight.as_dyn(), resumed.as_dyn())
        .or_else(|| front_divergence(front_of(&straight), front_of(&resumed)));
    assert!(diff.is_none(), "{diff:?}");
    // The warm-up changes the run; 0 is NSGA-II from the start (and stays out of the JSON).
    let plain = solve(config(0), &problem, 8, &generations(12, 1))
        .expect("plain")
        .0;
    assert!(first_divergence(straight.as_dyn(), plain.as_dyn()).is_some());
    assert!(!plain.to_json().expect("json").contains("warmup"));
    assert!(
        straight
            .to_json()
            .expect("json")
            .contains("\"warmup_generations\":5")
    );
}
