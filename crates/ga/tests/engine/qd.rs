//! Quality diversity: archive invariants (proptest), grid clipping and CVT
//! centroids, MAP-Elites and CMA-ME identical on 1, 2 and 4 threads,
//! checkpoint/resume bit-identical, infeasible genomes kept out, and both
//! beating a random search of the same budget on pyribs's projected sphere.

use crate::common::*;
use ga::test_problems::ProjectedSphere;
use ga::{
    AnyStrategy, Archive, ArchiveConfig, ArchiveStats, CmaMeConfig, Evaluation, GaError,
    InsertStatus, MapElitesConfig, Problem, RunOptions, StopCriteria, Strategy as _,
    StrategyConfig,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn grid(ranges: Vec<[f64; 2]>, cells: Vec<usize>, qd_offset: f64) -> ArchiveConfig {
    ArchiveConfig::Grid {
        ranges,
        cells,
        qd_offset,
    }
}

fn cvt(ranges: Vec<[f64; 2]>, cells: usize, seed: u64, qd_offset: f64) -> ArchiveConfig {
    ArchiveConfig::Cvt {
        ranges,
        cells,
        samples: None,
        iterations: ga::default_cvt_iterations(),
        seed,
        qd_offset,
    }
}

/// The 10-gene projected sphere's archive: `cells × cells` over its measure
/// box, QD offset its worst cost.
fn sphere_grid(p: &ProjectedSphere, cells: usize) -> ArchiveConfig {
    grid(p.measure_ranges(), vec![cells, cells], p.worst_cost())
}

fn map_elites(archive: ArchiveConfig) -> StrategyConfig {
    StrategyConfig::MapElites(MapElitesConfig {
        archive,
        ..MapElitesConfig::default()
    })
}

/// CMA-MAE: `CmaMeConfig`'s defaults.
fn cma_mae(archive: ArchiveConfig) -> StrategyConfig {
    StrategyConfig::CmaMe(CmaMeConfig {
        archive,
        ..CmaMeConfig::default()
    })
}

/// CMA-ME: learning rate 1.
fn cma_me(archive: ArchiveConfig) -> StrategyConfig {
    cma_me_with(archive, CmaMeConfig::default().initial_sigma, 1.0)
}

/// Every elite's cell and the bits of its genome, cost and threshold.
fn archive_bits(a: &Archive) -> Vec<(usize, Vec<u64>, u64, u64)> {
    a.elites()
        .iter()
        .map(|e| {
            (
                e.cell,
                e.genome.iter().map(|g| g.to_bits()).collect(),
                e.evaluation.cost.to_bits(),
                e.threshold.to_bits(),
            )
        })
        .collect()
}

fn archive_of(s: &AnyStrategy) -> &Archive {
    s.archive().expect("a QD strategy has an archive")
}

/// Cell → elite cost, for comparing an archive before and after an insert.
fn costs(a: &Archive) -> Vec<Option<f64>> {
    (0..a.cells())
        .map(|c| a.elite(c).map(|e| e.evaluation.cost))
        .collect()
}

/// An insert: two measures (some out of the range), a cost, a violation (a
/// quarter infeasible) and sometimes an invalid cost.
fn offer() -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (
        -0.5..1.5_f64,
        -0.5..1.5_f64,
        prop_oneof![9 => -10.0..10.0_f64, 1 => Just(f64::NAN)],
        prop_oneof![3 => Just(0.0), 1 => 0.01..5.0_f64],
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Inserting never raises a cell's elite cost nor empties a cell, keeps
    /// coverage in [0, 1], never lowers the QD score, leaves the archive
    /// unchanged for an infeasible or invalid evaluation, keeps every elite
    /// feasible, in the cell of its measures, at or below its threshold
    /// (unless the threshold is still the offset it started at);
    /// for grid and CVT archives and CMA-MAE learning rates.
    #[test]
    fn inserts_only_improve_the_archive(
        offers in proptest::collection::vec(offer(), 1..80),
        use_cvt in any::<bool>(),
        learning_rate in prop_oneof![Just(1.0), 0.001..1.0_f64],
    ) {
        let ranges = vec![[0.0, 1.0], [0.0, 1.0]];
        let config = if use_cvt {
            cvt(ranges, 16, 3, 5.0)
        } else {
            grid(ranges, vec![4, 5], 5.0)
        };
        let mut archive = Archive::new(config).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for (i, &(m0, m1, cost, violation)) in offers.iter().enumerate() {
            let before = costs(&archive);
            let (qd_before, len_before) = (archive.qd_score(), archive.len());
            let genome = [i as f64];
            let evaluation = Evaluation::constrained(cost, violation).with_measures([m0, m1]);
            let insertion = archive.insert_with_learning_rate(&genome, evaluation, learning_rate);
            let after = costs(&archive);
            for (b, a) in before.iter().zip(&after) {
                if let Some(b) = b {
                    prop_assert!(a.is_some_and(|a| a <= *b), "{b} -> {a:?}");
                }
            }
            if !evaluation.is_feasible() {
                prop_assert_eq!(&before, &after);
                prop_assert_eq!(insertion.status, InsertStatus::NotAdded);
                prop_assert!(!insertion.stored);
            }
            let cell = archive.cell_of(&[m0, m1]);
            if insertion.stored {
                prop_assert_eq!(archive.elite(cell).map(|e| e.genome.clone()), Some(genome.to_vec()));
            }
            prop_assert!((0.0..=1.0).contains(&archive.coverage()));
            prop_assert!(archive.qd_score() >= qd_before, "{} < {qd_before}", archive.qd_score());
            prop_assert!(archive.len() >= len_before && archive.len() <= archive.cells());
            for e in archive.elites() {
                prop_assert!(e.evaluation.is_feasible());
                prop_assert_eq!(archive.cell_of(e.evaluation.measures.as_slice()), e.cell);
                prop_assert!(e.threshold >= e.evaluation.cost || e.threshold == 5.0);
            }
        }
    }
}

/// Out-of-range measures land in the edge cells (pyribs clips), the upper
/// end of a range belongs to the last interval, cells are row-major.
#[test]
fn grid_clips_to_the_edge_cells() {
    let archive =
        Archive::new(grid(vec![[0.0, 1.0], [-2.0, 2.0]], vec![10, 4], 0.0)).expect("archive");
    assert_eq!(archive.cells(), 40);
    assert_eq!(archive.cell_of(&[-5.0, 7.0]), 3);
    assert_eq!(archive.cell_of(&[1.0, 2.0]), 39);
    assert_eq!(archive.cell_of(&[9.0, -9.0]), 36);
    assert_eq!(archive.cell_of(&[0.25, -0.5]), 2 * 4 + 1);
    assert_eq!(archive.cell_of(&[0.0, -2.0]), 0);
}

/// Of `cells × 400` uniform points of `ranges`, how many fall in each cell.
fn cell_counts(a: &Archive, ranges: &[[f64; 2]]) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut counts = vec![0; a.cells()];
    for _ in 0..a.cells() * 400 {
        let point: Vec<f64> = ranges
            .iter()
            .map(|&[lo, hi]| rng.random_range(lo..hi))
            .collect();
        counts[a.cell_of(&point)] += 1;
    }
    counts
}

/// The same seed gives the same centroids, another seed others; they lie
/// in the box and each is its own cell; and Lloyd's iterations make the
/// cells of about equal size, as a centroidal Voronoi tessellation's are:
/// every one of 20 cells gets between half and 1.5 times its share of fresh
/// uniform points, and the spread is smaller than with the initial,
/// uniformly drawn centroids (0 iterations).
#[test]
fn cvt_centroids_are_seeded_and_even() {
    let ranges = vec![[0.0, 10.0], [-1.0, 1.0]];
    let a = Archive::new(cvt(ranges.clone(), 20, 7, 0.0)).expect("cvt");
    let b = Archive::new(cvt(ranges.clone(), 20, 7, 0.0)).expect("cvt");
    let c = Archive::new(cvt(ranges.clone(), 20, 8, 0.0)).expect("cvt");
    assert_eq!(a.centroids(), b.centroids());
    assert_ne!(a.centroids(), c.centroids());
    for (i, centroid) in a.centroids().iter().enumerate() {
        assert!((0.0..=10.0).contains(&centroid[0]) && (-1.0..=1.0).contains(&centroid[1]));
        assert_eq!(a.cell_of(centroid), i);
    }
    let counts = cell_counts(&a, &ranges);
    assert!(
        counts.iter().all(|&n| (200..=600).contains(&n)),
        "{counts:?}"
    );
    let unrefined = Archive::new(ArchiveConfig::Cvt {
        ranges: ranges.clone(),
        cells: 20,
        samples: None,
        iterations: 0,
        seed: 7,
        qd_offset: 0.0,
    })
    .expect("cvt");
    let spread = |c: &[usize]| c.iter().max().unwrap_or(&0) - c.iter().min().unwrap_or(&0);
    let raw = cell_counts(&unrefined, &ranges);
    assert!(spread(&counts) < spread(&raw), "{counts:?} vs {raw:?}");
}

/// Bad archive settings are errors naming the field.
#[test]
fn bad_archives() {
    let field = |config: ArchiveConfig| match Archive::new(config) {
        Err(GaError::InvalidArchive { field, .. }) => field,
        other => panic!("expected InvalidArchive, got {other:?}"),
    };
    assert_eq!(field(grid(vec![[1.0, 0.0]], vec![5], 0.0)), "ranges");
    assert_eq!(field(grid(vec![[0.0, f64::NAN]], vec![5], 0.0)), "ranges");
    assert_eq!(field(grid(vec![], vec![], 0.0)), "ranges");
    assert_eq!(field(grid(vec![[0.0, 1.0]; 9], vec![2; 9], 0.0)), "ranges");
    assert_eq!(field(grid(vec![[0.0, 1.0]], vec![0], 0.0)), "cells");
    assert_eq!(field(grid(vec![[0.0, 1.0]; 2], vec![5], 0.0)), "cells");
    assert_eq!(
        field(grid(vec![[0.0, 1.0]; 2], vec![1000, 1000], 0.0)),
        "cells"
    );
    assert_eq!(
        field(grid(vec![[0.0, 1.0]], vec![3], f64::INFINITY)),
        "qd_offset"
    );
    let few_samples = ArchiveConfig::Cvt {
        ranges: vec![[0.0, 1.0]],
        cells: 10,
        samples: Some(5),
        iterations: 10,
        seed: 0,
        qd_offset: 0.0,
    };
    assert_eq!(field(few_samples), "samples");
    let toml = "kind = \"map_elites\"\nbatch_size = 20\n[archive]\nkind = \"cvt\"\nranges = [[0.0, 1.0], [0.0, 2.0]]\ncells = 50\n";
    let config: StrategyConfig = toml::from_str(toml).expect("map_elites toml");
    let StrategyConfig::MapElites(c) = &config else {
        panic!("{config:?}")
    };
    assert_eq!(c.batch_size, 20);
    assert_eq!(c.archive.cell_count(), 50);
    assert!(toml::from_str::<StrategyConfig>("kind = \"cma_me\"\nemiters = 3").is_err());
}

/// A feasible evaluation without the archive's measures is an error naming
/// it; the batch stays pending, and telling it right then works.
#[test]
fn missing_measures_are_an_error() {
    let p = ProjectedSphere::new(4);
    for config in [map_elites(sphere_grid(&p, 5)), cma_mae(sphere_grid(&p, 5))] {
        let mut s = config.build(p.bounds().to_vec(), 1).expect("build");
        let batch = s.ask().to_vec();
        let mut evals: Vec<Evaluation> = batch.iter().map(|g| p.evaluate(g)).collect();
        let good = evals.clone();
        evals[2] = Evaluation::new(1.0);
        evals[3] = Evaluation::constrained(1.0, 2.0); // infeasible: measures not needed
        assert_eq!(
            s.tell(&evals).map(|_| ()),
            Err(GaError::MeasureCount {
                index: 2,
                expected: 2,
                got: 0
            })
        );
        assert_eq!(s.ask(), batch.as_slice());
        s.tell(&good).expect("tell");
        assert!(!archive_of(&s).is_empty());
    }
}

/// Evaluations-budget run options on `threads` threads.
fn evaluations(budget: u64, threads: usize) -> RunOptions {
    RunOptions {
        threads,
        stop: StopCriteria {
            max_generations: None,
            max_evaluations: Some(budget),
            ..StopCriteria::default()
        },
        ..RunOptions::default()
    }
}

/// MAP-Elites, CMA-MAE and CMA-ME (on a CVT archive) on the constrained
/// projected sphere: 1, 2 and 4 threads (and odd chunks) give the same
/// archives bit for bit, the same batches, best and statistics.
#[test]
fn qd_is_identical_for_1_2_4_threads() {
    let p = ProjectedSphere::new(6).with_constraint();
    for config in [
        map_elites(sphere_grid(&p, 12)),
        cma_mae(sphere_grid(&p, 12)),
        cma_me(cvt(p.measure_ranges(), 60, 1, p.worst_cost())),
    ] {
        let reference = solve(config.clone(), &p, 77, &generations(25, 1))
            .expect("reference")
            .0;
        for (threads, chunk_size) in [(2, None), (4, None), (4, Some(3))] {
            let options = RunOptions {
                chunk_size,
                ..generations(25, threads)
            };
            let other = solve(config.clone(), &p, 77, &options).expect("run").0;
            if let Some(diff) = first_divergence(reference.as_dyn(), other.as_dyn()) {
                panic!("{threads} threads diverge: {diff}");
            }
            assert_eq!(
                archive_bits(archive_of(&reference)),
                archive_bits(archive_of(&other))
            );
            assert_eq!(reference.qd_history(), other.qd_history());
        }
        assert!(archive_of(&reference).len() > 10);
    }
}

/// N generations straight vs k, checkpoint to JSON, restore, N − k more:
/// bit-identical archives, emitters (restarts on both sides) and statistics.
#[test]
fn qd_resume_is_bit_identical() {
    let p = ProjectedSphere::new(6).with_constraint();
    let cvt_map = map_elites(cvt(p.measure_ranges(), 40, 2, p.worst_cost()));
    for config in [
        map_elites(sphere_grid(&p, 10)),
        cvt_map,
        cma_me(sphere_grid(&p, 10)),
        cma_mae(sphere_grid(&p, 10)),
    ] {
        let (n, k) = (40, 17);
        let straight = solve(config.clone(), &p, 5, &generations(n, 2))
            .expect("straight")
            .0;
        let first = solve(config, &p, 5, &generations(k, 1)).expect("first").0;
        let json = first.to_json().expect("serialise");
        let mut resumed = AnyStrategy::from_json(&json).expect("restore");
        resumed
            .run(&p, &generations(n, 4), &mut ())
            .expect("resumed");
        if let Some(diff) = first_divergence(straight.as_dyn(), resumed.as_dyn()) {
            panic!("resumed run diverges: {diff}");
        }
        assert_eq!(
            archive_bits(archive_of(&straight)),
            archive_bits(archive_of(&resumed))
        );
        assert_eq!(straight.qd_history(), resumed.qd_history());
        if let AnyStrategy::CmaMe(s) = &straight
            && s.config().learning_rate == 1.0
        {
            assert!(s.restarts() > 0, "the test needs emitter restarts");
        }
    }
}

/// A checkpoint whose archive holds two elites in one cell, or an elite
/// outside its cell, is refused.
#[test]
fn corrupt_archive_checkpoints_are_refused() {
    let p = ProjectedSphere::new(4);
    let (s, _) = solve(map_elites(sphere_grid(&p, 3)), &p, 1, &generations(3, 1)).expect("run");
    let mut value: serde_json::Value =
        serde_json::from_str(&s.to_json().expect("json")).expect("parse");
    let elites = &mut value["strategy"]["map_elites"]["state"]["archive"]["elites"];
    let first = elites[0].clone();
    elites.as_array_mut().expect("elites").push(first);
    let duplicate = serde_json::to_string(&value).expect("json");
    assert!(matches!(
        AnyStrategy::from_json(&duplicate),
        Err(GaError::Checkpoint(_))
    ));
    let mut value: serde_json::Value =
        serde_json::from_str(&s.to_json().expect("json")).expect("parse");
    let elite = &mut value["strategy"]["map_elites"]["state"]["archive"]["elites"][0];
    let cell = elite["cell"].as_u64().expect("cell");
    elite["cell"] = ((cell + 1) % 9).into();
    let moved = serde_json::to_string(&value).expect("json");
    assert!(AnyStrategy::from_json(&moved).is_err());
}

/// The archive a uniform random search of `budget` genomes fills.
fn random_search(
    p: &ProjectedSphere,
    archive: &ArchiveConfig,
    budget: u64,
    seed: u64,
) -> ArchiveStats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = Archive::new(archive.clone()).expect("archive");
    for _ in 0..budget {
        let g: Vec<f64> = p
            .bounds()
            .iter()
            .map(|b| rng.random_range(b.min..=b.max))
            .collect();
        let e = p.evaluate(&g);
        a.insert(&g, e);
    }
    a.stats()
}

/// On the 10-gene projected sphere (30 × 30 grid, 10 000 evaluations, 3
/// seeds), MAP-Elites, CMA-ME and CMA-MAE fill more cells and reach a higher QD
/// score than a random search of the same budget, on every seed, and no
/// infeasible genome (first gene above 4) enters their archives.
#[test]
fn qd_beats_random_search() {
    let p = ProjectedSphere::new(10).with_constraint();
    let archive = sphere_grid(&p, 30);
    let budget = 10_000;
    for seed in [1, 2, 3] {
        let random = random_search(&p, &archive, budget, seed);
        for config in [
            map_elites(archive.clone()),
            cma_me(archive.clone()),
            cma_mae(archive.clone()),
        ] {
            let (s, report) =
                solve(config.clone(), &p, seed, &evaluations(budget, 2)).expect("run");
            assert!(report.evaluations >= budget);
            let a = archive_of(&s);
            let qd = a.stats();
            assert!(
                qd.coverage > random.coverage && qd.qd_score > random.qd_score,
                "{:?} seed {seed}: {qd:?} vs random {random:?}",
                config.kind()
            );
            assert!(a.elites().iter().all(|e| e.genome[0] <= 4.0));
            let history = s.qd_history().expect("history");
            assert_eq!(history.last().map(|h| h.archive), Some(qd));
            assert!(
                history
                    .windows(2)
                    .all(|w| w[1].archive.qd_score >= w[0].archive.qd_score)
            );
        }
    }
}

/// An infeasible-only problem: nothing enters, MAP-Elites keeps sampling
/// uniformly and CMA-ME keeps restarting, and both still run.
#[test]
fn infeasible_genomes_never_enter() {
    struct Infeasible;
    impl Problem for Infeasible {
        fn bounds(&self) -> &[ga::Bound] {
            const B: [ga::Bound; 3] = [ga::Bound::linear(0.0, 1.0); 3];
            &B
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            Evaluation::constrained(x[0], 1.0 + x[1]).with_measures([x[0], x[1]])
        }
    }
    for config in [
        map_elites(ArchiveConfig::default()),
        cma_me(ArchiveConfig::default()),
        cma_mae(ArchiveConfig::default()),
    ] {
        let (s, _) = solve(config, &Infeasible, 3, &generations(10, 2)).expect("run");
        assert!(archive_of(&s).is_empty());
        assert_eq!(archive_of(&s).qd_score(), 0.0);
        assert!(archive_of(&s).best().is_none());
        assert!(s.best().is_some_and(|b| !b.evaluation.is_feasible()));
    }
}

/// The crate README's table: mean coverage, normalised QD score (QD score
/// over `cells × worst cost`, pyribs's `norm_qd_score` scaled to [0, 1]) and
/// best cost over seeds 1–5 of a 50 × 50 grid on the projected sphere, per
/// strategy setting, against a random search of the same budget. Run with
/// `cargo test -p cpgwalk-ga --profile ci -- --ignored --nocapture qd_table`
/// (a few minutes); it checks that every setting beats random search.
#[test]
#[ignore = "a few minutes: prints the README's quality-diversity table"]
fn qd_table() {
    type Settings = (&'static str, fn(ArchiveConfig) -> StrategyConfig);
    let settings: [Settings; 9] = [
        ("map_elites, iso+line 0.01 / 0.2", map_elites),
        ("map_elites, gaussian 0.1", |archive| {
            StrategyConfig::MapElites(MapElitesConfig {
                archive,
                variation: ga::Variation::Gaussian { sigma: 0.1 },
                ..MapElitesConfig::default()
            })
        }),
        ("cma_me, sigma 0.1", cma_me),
        ("cma_me, sigma 0.2", |archive| {
            cma_me_with(archive, 0.2, 1.0)
        }),
        ("cma_me, sigma 0.3", |archive| {
            cma_me_with(archive, 0.3, 1.0)
        }),
        ("cma_mae, rate 0.01", |archive| {
            cma_me_with(archive, 0.1, 0.01)
        }),
        ("cma_mae, rate 0.1", |archive| {
            cma_me_with(archive, 0.1, 0.1)
        }),
        ("cma_mae, rate 0.3", |archive| {
            cma_me_with(archive, 0.1, 0.3)
        }),
        ("cma_mae, rate 0.5", |archive| {
            cma_me_with(archive, 0.1, 0.5)
        }),
    ];
    let seeds = [1, 2, 3, 4, 5];
    println!("| genes, evaluations | setting | coverage | normalised QD score | best cost |");
    println!("| --- | --- | --- | --- | --- |");
    for (genes, budget) in [(10, 20_000), (12, 10_000), (12, 50_000), (20, 100_000)] {
        let p = ProjectedSphere::new(genes);
        let archive = sphere_grid(&p, 50);
        let norm = p.worst_cost() * 2500.0;
        let row = |name: &str, stats: &[ArchiveStats]| {
            let mean = |f: fn(&ArchiveStats) -> f64| stats.iter().map(f).sum::<f64>() / 5.0;
            println!(
                "| {genes}, {budget} | {name} | {:.3} | {:.3} | {:.2} |",
                mean(|s| s.coverage),
                mean(|s| s.qd_score) / norm,
                mean(|s| s.best_cost)
            );
        };
        let random: Vec<ArchiveStats> = seeds
            .iter()
            .map(|&seed| random_search(&p, &archive, budget, seed))
            .collect();
        row("random search", &random);
        for (name, build) in settings {
            let stats: Vec<ArchiveStats> = seeds
                .iter()
                .map(|&seed| {
                    let (s, _) = solve(build(archive.clone()), &p, seed, &evaluations(budget, 2))
                        .expect("run");
                    archive_of(&s).stats()
                })
                .collect();
            row(name, &stats);
            for (s, r) in stats.iter().zip(&random) {
                assert!(s.qd_score > r.qd_score, "{name}: {s:?} vs {r:?}");
            }
        }
    }
}

fn cma_me_with(archive: ArchiveConfig, initial_sigma: f64, learning_rate: f64) -> StrategyConfig {
    StrategyConfig::CmaMe(CmaMeConfig {
        archive,
        initial_sigma,
        learning_rate,
        ..CmaMeConfig::default()
    })
}
