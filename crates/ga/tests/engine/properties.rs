//! Property tests: operators keep children in the unit cube, the unit-space
//! maps keep genomes inside their bounds, every strategy only ever asks for
//! genomes inside the bounds, whatever the bounds; non-dominated sorting
//! gives proper fronts and the 2-D hypervolume is exact.

use ga::{Bound, Crossover, Evaluation, Mutation, Scale, Strategy as _, StrategyConfig};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn unit_vec(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(0.0..=1.0_f64, n)
}

fn crossover() -> impl Strategy<Value = Crossover> {
    prop_oneof![
        (0.0..100.0_f64).prop_map(|eta| Crossover::Sbx { eta }),
        (0.0..3.0_f64).prop_map(|alpha| Crossover::Blx { alpha }),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..100.0_f64).prop_map(|eta| Mutation::Polynomial { eta }),
        (1e-6..5.0_f64).prop_map(|sigma| Mutation::Gaussian { sigma }),
    ]
}

fn bound() -> impl Strategy<Value = Bound> {
    prop_oneof![
        (-1e6..1e6_f64, 0.0..1e6_f64).prop_map(|(min, w)| Bound::linear(min, min + w)),
        (1e-9..1e3_f64, 1.0..1e6_f64).prop_map(|(min, f)| Bound::log(min, min * f)),
    ]
}

fn inside(b: &Bound, x: f64) -> bool {
    x >= b.min && x <= b.max
}

proptest! {
    #[test]
    fn operators_keep_children_in_unit_cube(
        (p1, p2) in (1usize..16).prop_flat_map(|n| (unit_vec(n), unit_vec(n))),
        cross in crossover(),
        mutate in mutation(),
        rate in 0.0..=1.0_f64,
        seed in any::<u64>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut c1, mut c2) = (vec![0.0; p1.len()], vec![0.0; p1.len()]);
        cross.apply(&p1, &p2, &mut c1, &mut c2, &mut rng);
        mutate.apply(&mut c1, rate, &mut rng);
        mutate.apply(&mut c2, rate, &mut rng);
        for v in c1.iter().chain(&c2) {
            prop_assert!((0.0..=1.0).contains(v), "child gene {v} outside [0, 1]");
        }
    }

    #[test]
    fn unit_maps_stay_inside_bounds(b in bound(), u in -2.0..3.0_f64) {
        let x = b.from_unit(u);
        prop_assert!(inside(&b, x), "{x} outside {b:?}");
        let back = b.to_unit(x);
        if (0.0..=1.0).contains(&u) && b.scale == Scale::Linear {
            prop_assert!((back - u).abs() < 1e-6, "{u} -> {x} -> {back}");
        }
        prop_assert!(inside(&b, b.from_unit(back)));
    }

    #[test]
    fn strategies_ask_inside_bounds(
        bounds in proptest::collection::vec(bound(), 1..6),
        seed in any::<u64>(),
        kind in 0..5_u8,
    ) {
        let config = match kind {
            0 => StrategyConfig::CmaEs(ga::CmaEsConfig { initial_sigma: 2.0, ..Default::default() }),
            1 => StrategyConfig::Ga(ga::GaConfig {
                population: 8,
                mutation: Mutation::Gaussian { sigma: 1.0 },
                mutation_probability: Some(1.0),
                ..Default::default()
            }),
            2 => StrategyConfig::Nsga2(ga::Nsga2Config {
                population: 8,
                mutation: Mutation::Gaussian { sigma: 1.0 },
                mutation_probability: Some(1.0),
                ..Default::default()
            }),
            3 => StrategyConfig::MapElites(ga::MapElitesConfig {
                batch_size: 8,
                variation: ga::Variation::Gaussian { sigma: 1.0 },
                ..Default::default()
            }),
            _ => StrategyConfig::CmaMe(ga::CmaMeConfig {
                emitters: 2,
                initial_sigma: 2.0,
                ..Default::default()
            }),
        };
        let mut s = config.build(bounds.clone(), seed).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for generation in 0..4 {
            let batch = s.ask().to_vec();
            for genome in &batch {
                prop_assert_eq!(genome.len(), bounds.len());
                for (b, &x) in bounds.iter().zip(genome) {
                    prop_assert!(inside(b, x), "gen {}: {} outside {:?}", generation, x, b);
                }
            }
            // A deterministic but rugged cost.
            let evals: Vec<Evaluation> = batch
                .iter()
                .map(|g| {
                    let f: f64 = g.iter().enumerate().map(|(i, x)| (x * (i as f64 + 1.0)).sin()).sum();
                    Evaluation::multi([f, g[0].cos()], 0.0).with_measures([f, g[0].cos()])
                })
                .collect();
            s.tell(&evals).map_err(|e| TestCaseError::fail(e.to_string()))?;
        }
    }
}

/// Evaluations on a small integer grid (so ties and duplicates happen), some
/// infeasible, some invalid.
fn evaluations() -> impl Strategy<Value = Vec<Evaluation>> {
    let one = prop_oneof![
        8 => (0..6_u8, 0..6_u8, prop_oneof![3 => Just(0_u8), 1 => 1..4_u8]).prop_map(|(a, b, v)| {
            Evaluation::multi([f64::from(a), f64::from(b)], f64::from(v))
        }),
        1 => Just(Evaluation::INVALID),
        1 => (0..6_u8).prop_map(|a| Evaluation::multi([f64::from(a), f64::NAN], 0.0)),
    ];
    proptest::collection::vec(one, 0..40)
}

proptest! {
    #[test]
    fn non_dominated_sort_gives_proper_fronts(e in evaluations()) {
        use ga::pareto::{constrained_dominates, crowding_distance, non_dominated_sort};
        let fronts = non_dominated_sort(&e);
        let mut seen: Vec<usize> = fronts.iter().flatten().copied().collect();
        seen.sort_unstable();
        prop_assert_eq!(seen, (0..e.len()).collect::<Vec<_>>());
        for (k, front) in fronts.iter().enumerate() {
            prop_assert!(!front.is_empty());
            prop_assert!(front.windows(2).all(|w| w[0] < w[1]));
            for &i in front {
                // Nothing in this or a later front dominates it...
                for later in &fronts[k..] {
                    prop_assert!(!later.iter().any(|&j| constrained_dominates(&e[j], &e[i])));
                }
                // ...and something in the previous front does.
                if k > 0 {
                    prop_assert!(fronts[k - 1].iter().any(|&j| constrained_dominates(&e[j], &e[i])));
                }
            }
            let d = crowding_distance(&e, front);
            prop_assert!(d.iter().all(|v| *v >= 0.0));
        }
    }

    #[test]
    fn hypervolume_is_exact_on_a_grid(
        pts in proptest::collection::vec((0..12_u8, 0..12_u8), 0..30),
    ) {
        use ga::pareto::{hypervolume_2d, non_dominated};
        let points: Vec<[f64; 2]> = pts.iter().map(|&(a, b)| [f64::from(a), f64::from(b)]).collect();
        let reference = [10.0, 10.0];
        // Count the unit cells [i, i+1] x [j, j+1] inside the reference box that some point dominates.
        let mut cells = 0_u32;
        for i in 0..10_u8 {
            for j in 0..10_u8 {
                if pts.iter().any(|&(a, b)| a <= i && b <= j) {
                    cells += 1;
                }
            }
        }
        let hv = hypervolume_2d(&points, reference);
        prop_assert_eq!(hv, f64::from(cells));
        prop_assert_eq!(hypervolume_2d(&non_dominated(&points), reference), hv);
    }
}
