//! Property tests: operators keep children in the unit cube, the unit-space
//! maps keep genomes inside their bounds, and both strategies only ever ask
//! for genomes inside the bounds, whatever the bounds.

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
        use_cma in any::<bool>(),
    ) {
        let config = if use_cma {
            StrategyConfig::CmaEs(ga::CmaEsConfig { initial_sigma: 2.0, ..Default::default() })
        } else {
            StrategyConfig::Ga(ga::GaConfig {
                population: 8,
                mutation: Mutation::Gaussian { sigma: 1.0 },
                mutation_probability: Some(1.0),
                ..Default::default()
            })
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
                .map(|g| Evaluation::new(g.iter().enumerate().map(|(i, x)| (x * (i as f64 + 1.0)).sin()).sum()))
                .collect();
            s.tell(&evals).map_err(|e| TestCaseError::fail(e.to_string()))?;
        }
    }
}
