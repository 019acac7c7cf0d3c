use ga::Problem;
use gait::{
    Descriptor, Descriptors, EvolveConfig, GaitProblem, Genome, InterLeg, Kernel, MetricsSink,
    Model, Objective, RobotFile, SearchBox, Settings, Simulator,
};
use proptest::prelude::*;

const TWO_LEGS: &str = include_str!("../../../robots/two-legs.toml");

fn genomes(n: usize) -> impl Strategy<Value = Vec<Genome>> {
    proptest::collection::vec(
        proptest::array::uniform12(0.0..=1.0f64).prop_map(|u| SearchBox::default().genome_at(&u)),
        n,
    )
}

/// Every descriptor, as bits (an undefined one as `u64::MAX`).
fn bits(d: &Descriptors) -> [u64; 5] {
    let opt = |v: Option<f64>| v.map_or(u64::MAX, f64::to_bits);
    [
        d.duty_factor.to_bits(),
        d.stride_frequency.to_bits(),
        d.step_length.to_bits(),
        opt(d.second_duty_factor),
        opt(d.phase_lag),
    ]
}

/// The descriptors `MetricsSink` computes over the rollout's samples, as bits.
fn from_metrics(sim: &Simulator, genome: &Genome) -> Option<[u64; 5]> {
    let mut sink = MetricsSink::default();
    sim.rollout(genome, &mut sink).ok()?;
    let m = sink.metrics();
    let second = m.second_leg;
    Some(bits(&Descriptors {
        duty_factor: m.duty_factor,
        stride_frequency: m.stride_frequency,
        step_length: m.mean_step_length,
        second_duty_factor: second.map(|l| l.duty_factor),
        phase_lag: second.and_then(|l| l.phase_lag),
    }))
}

/// The scalar descriptors are `MetricsSink`'s, and its costs `score`'s, to the bit.
fn assert_scalar_is_metrics(sim: &Simulator, gs: &[Genome]) -> Result<(), TestCaseError> {
    for (i, g) in gs.iter().enumerate() {
        match sim.score_described(g) {
            Ok((costs, d)) => {
                prop_assert_eq!(Some(bits(&d)), from_metrics(sim, g), "genome {}", i);
                prop_assert_eq!(costs, sim.score(g).unwrap(), "genome {}", i);
            }
            Err(e) => prop_assert_eq!(Err(e), sim.score(g), "genome {}", i),
        }
    }
    Ok(())
}

/// Batched descriptors and costs are the scalar path's, to the bit, on `kernel`.
fn assert_batch_is_scalar(
    sim: &Simulator,
    kernel: Kernel,
    gs: &[Genome],
) -> Result<(), TestCaseError> {
    let mut out = vec![Ok(gait::Costs::default()); gs.len()];
    let mut ds = vec![Descriptors::default(); gs.len()];
    sim.score_batch_described(kernel, gs, &mut out, &mut ds);
    let mut plain = vec![Ok(gait::Costs::default()); gs.len()];
    sim.score_batch(kernel, gs, &mut plain);
    for (i, g) in gs.iter().enumerate() {
        prop_assert_eq!(&out[i], &plain[i], "{} genome {}: costs", kernel, i);
        match (sim.score_described(g), &out[i]) {
            (Ok((_, d)), Ok(_)) => {
                prop_assert_eq!(bits(&d), bits(&ds[i]), "{} genome {}", kernel, i)
            }
            (a, b) => prop_assert_eq!(a.map(|x| x.0), *b, "{} genome {}", kernel, i),
        }
    }
    Ok(())
}

fn fed(mut g: Genome) -> Genome {
    let law = gait::JointFeedback {
        gate: 0.3,
        load: 0.2,
        ..gait::JointFeedback::NONE
    };
    g.feedback = gait::Feedback {
        joints: gait::Joints {
            hip: law,
            knee: law,
        },
        reset: None,
    };
    g
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// One leg, kinematic and kinetic model, open and closed loop: the descriptors the
    /// rollout tallies are `MetricsSink`'s over its samples, and every kernel's are the
    /// scalar path's.
    #[test]
    fn one_leg_descriptors_are_the_metrics_and_batch_as_scalar(gs in genomes(9)) {
        let mut gs = gs;
        gs[2] = fed(gs[2]);
        for model in [Model::Kinematic, Model::Dynamic] {
            let sim = Simulator::new(Settings { model, duration: 2.0, ..Settings::default() }).unwrap();
            assert_scalar_is_metrics(&sim, &gs)?;
            for kernel in Kernel::all_available() {
                assert_batch_is_scalar(&sim, kernel, &gs)?;
            }
        }
    }
}

fn two_legs(model: Model) -> Settings {
    let file = RobotFile::parse(TWO_LEGS).unwrap();
    Settings {
        robot: file.robot,
        leg: file.geometry.unwrap_or_default(),
        model,
        duration: 3.0,
        ..Settings::default()
    }
}

/// Two legs on both models: per-leg duty factors and the phase lag are the metrics', batched
/// as scalar; legs half a period apart lag by about half a stride.
#[test]
fn two_leg_descriptors_are_the_metrics_and_batch_as_scalar() {
    let gs: Vec<Genome> = (0..9)
        .map(|i| Genome {
            legs: InterLeg {
                phase: 0.1 * i as f64,
                coupling: 0.0,
            },
            ..Genome::EXAMPLE
        })
        .collect();
    for model in [Model::Kinematic, Model::Dynamic] {
        let sim = Simulator::new(two_legs(model)).unwrap();
        assert_scalar_is_metrics(&sim, &gs).unwrap();
        for kernel in Kernel::all_available() {
            assert_batch_is_scalar(&sim, kernel, &gs).unwrap();
        }
        let (_, half) = sim.score_described(&gs[5]).unwrap();
        assert!(half.second_duty_factor.is_some(), "{model:?}");
        if model == Model::Kinematic {
            let lag = half.phase_lag.expect("the legs step");
            assert!((lag - 0.5).abs() < 0.15, "lag {lag}");
        }
    }
}

/// The gait problem with descriptors: every evaluation's measures are the descriptors'
/// values in order, the same bits batched (`evaluate_batch` on the kernel) and one by one
/// (`evaluate`, the scalar path), its costs those without descriptors.
#[test]
fn the_problem_fills_the_measures_on_both_paths() {
    let settings = Settings {
        model: Model::Dynamic,
        duration: 2.0,
        ..Settings::default()
    };
    let names = [
        Descriptor::DutyFactor,
        Descriptor::StrideFrequency,
        Descriptor::StepLength,
    ];
    let plain = GaitProblem::new(settings, &SearchBox::default(), Objective::J1, true).unwrap();
    let problem = plain.clone().with_descriptors(names.to_vec());
    let rows: Vec<Vec<f64>> = (0..21)
        .map(|i| {
            let u = [i as f64 / 21.0; 12];
            SearchBox::default().genome_at(&u).to_array().to_vec()
        })
        .chain([vec![1.0; 3]])
        .collect();
    let mut batched = vec![ga::Evaluation::INVALID; rows.len()];
    problem.evaluate_batch(&rows, &mut batched);
    let mut without = vec![ga::Evaluation::INVALID; rows.len()];
    plain.evaluate_batch(&rows, &mut without);
    let scalar = problem.clone().with_kernel(None);
    let sim = problem.simulator();
    for (i, row) in rows.iter().enumerate() {
        let one = scalar.evaluate(row);
        assert_eq!(
            format!("{one:?}"),
            format!("{:?}", batched[i]),
            "row {i}: scalar and batched"
        );
        assert_eq!(one.cost.to_bits(), without[i].cost.to_bits(), "row {i}");
        if let Some((_, d)) = problem
            .genome(row)
            .and_then(|g| sim.score_described(&g).ok())
        {
            let want: Vec<u64> = names.iter().map(|n| n.value(&d).to_bits()).collect();
            let got: Vec<u64> = one
                .measures
                .as_slice()
                .iter()
                .map(|v| v.to_bits())
                .collect();
            assert_eq!(got, want, "row {i}");
        } else {
            assert!(!one.is_valid(), "row {i}");
        }
    }
}

#[test]
fn descriptors_are_chosen_by_name_with_their_ranges() {
    for d in Descriptor::ALL {
        assert_eq!(Descriptor::from_name(d.name()), Some(d));
        let [lo, hi] = d.range();
        assert!(lo < hi, "{d}");
    }
    assert_eq!(
        Descriptor::parse_list("duty_factor, stride_frequency"),
        Ok(vec![Descriptor::DutyFactor, Descriptor::StrideFrequency])
    );
    for bad in ["", "duty", "duty_factor,duty_factor"] {
        assert!(Descriptor::parse_list(bad).is_err(), "{bad:?}");
    }
    // The QD archive takes the descriptors' ranges; a second-leg descriptor needs two legs.
    let names = vec![Descriptor::DutyFactor, Descriptor::StepLength];
    let mut config = EvolveConfig {
        strategy: gait::strategy_config(ga::StrategyKind::CmaMe),
        ..EvolveConfig::default()
    }
    .with_descriptors(names.clone(), 10);
    let ga::StrategyConfig::CmaMe(c) = &config.strategy else {
        panic!("a CMA-ME config")
    };
    assert_eq!(c.archive.ranges(), [[0.0, 1.0], [0.0, 0.1]]);
    config.validate().unwrap();
    config.descriptors = vec![Descriptor::DutyFactor, Descriptor::PhaseLag];
    let e = config.validate().unwrap_err().to_string();
    assert!(e.contains("phase_lag needs a two-leg robot"), "{e}");
    config.descriptors = vec![Descriptor::DutyFactor];
    let e = config.validate().unwrap_err().to_string();
    assert!(e.contains("2 dimensions but 1 descriptors"), "{e}");
}
