use gait::{
    Bench, GaitError, Genome, Kernel, Model, SearchBox, Settings, Simulator, Trace, columns,
};
use proptest::prelude::*;

fn dynamic(duration: f64) -> Simulator {
    Simulator::new(Settings {
        duration,
        ..Settings::for_model(Model::Dynamic)
    })
    .unwrap()
}

fn bits(c: &gait::Costs) -> [u64; 5] {
    [c.j1, c.j2, c.energy, c.violation, c.distance].map(f64::to_bits)
}

fn genomes(n: usize) -> impl Strategy<Value = Vec<Genome>> {
    proptest::collection::vec(
        proptest::array::uniform12(0.0..=1.0f64).prop_map(|u| SearchBox::default().genome_at(&u)),
        n,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// The batched dynamic kernel gives the scalar dynamic rollout's bits at every lane count
    /// and instruction set, and the scalar path's FMA copy the portable one's, on the nominal
    /// bench and with the servo frame at a random phase from a random start pose (issue 29).
    #[test]
    fn every_kernel_gives_the_scalar_dynamic_bits(
        gs in genomes(9),
        perturbed in any::<bool>(),
        frame_phase in 0.0..=1.0f64,
        start in proptest::array::uniform2(0.0..0.05f64),
    ) {
        let mut bench = Bench::NOMINAL;
        if perturbed {
            bench.servo.frame_phase = frame_phase;
            [bench.start.hip_lift, bench.start.knee] = start;
        }
        let sim = Simulator::new(Settings {
            duration: 1.0,
            ..Settings::for_model(Model::Dynamic).with_bench(bench)
        })
        .unwrap();
        for g in &gs {
            let a = sim.score(g).map(|c| bits(&c));
            let b = sim.rollout_portable(g, ()).map(|c| bits(&c));
            prop_assert_eq!(a, b);
        }
        for kernel in Kernel::all_available() {
            let mut out = vec![Ok(gait::Costs::default()); gs.len()];
            sim.score_batch(kernel, &gs, &mut out);
            for (g, got) in gs.iter().zip(&out) {
                prop_assert_eq!(sim.score(g).map(|c| bits(&c)), got.map(|c| bits(&c)), "{}", kernel);
            }
        }
    }
}

/// The trace's costs are the rollout's, its samples carry the dynamic state, and the
/// actual angles are not the commanded ones (the servos lag), unlike in flight kinematically.
#[test]
fn a_dynamic_trace_has_the_dynamic_columns_and_reproduces_the_costs() {
    let sim = dynamic(10.0);
    let mut trace = sim.trace_buffer();
    let costs = sim.rollout(&Genome::EXAMPLE, &mut trace).unwrap();
    assert!(trace.is_dynamic());
    assert_eq!(trace.len() as u64, sim.steps() + 1);
    assert_eq!(bits(&trace.costs(1.0, None)), bits(&costs));
    let names: Vec<_> = trace.float_columns().map(|(c, _)| c.name).collect();
    assert_eq!(
        names.len(),
        columns::FLOAT_COLUMNS.len() + columns::DYNAMIC_COLUMNS.len()
    );
    let normal = trace.column("f_normal").unwrap();
    assert!(normal.iter().all(|&f| f >= 0.0));
    let max_normal = normal.iter().copied().fold(0.0, f64::max);
    // The servos press the braced leg into the ground with several times the robot's weight.
    assert!(max_normal > 7.0, "largest normal force {max_normal} N");
    // Stance is the contact force above its threshold.
    let threshold = Bench::NOMINAL.contact.stance_force;
    for (i, (&f, &s)) in normal.iter().zip(trace.stance()).enumerate().skip(1) {
        assert_eq!(s, f > threshold, "sample {i}");
    }
    // Friction within the cone.
    let tangential = trace.column("f_tangential").unwrap();
    for (&n, &t) in normal.iter().zip(tangential) {
        assert!(t.abs() <= 0.8 * n + 1e-12);
    }
    // The knee servo cannot follow the reference instantly: lag of more than 0.05 rad somewhere.
    let lag = trace
        .column("theta3")
        .unwrap()
        .iter()
        .zip(trace.column("theta3_cmd").unwrap())
        .map(|(a, c)| (a - c).abs())
        .fold(0.0, f64::max);
    assert!(lag > 0.05, "largest knee lag {lag} rad");
    // Speeds bounded by the servos' no-load speed, give or take the contact's pushes.
    let speed = trace.column("dtheta3").unwrap();
    assert!(speed.iter().all(|v| v.abs() < 20.0));
    // Read back through the columns.
    let copy = Trace::from_columns(
        |name| trace.column(name).map(<[f64]>::to_vec),
        trace.stance().to_vec(),
        true,
    )
    .unwrap();
    assert_eq!(copy, trace);
}

/// The CSV keeps the kinematic columns first and adds the dynamic ones.
#[test]
fn the_dynamic_csv_adds_columns_after_the_kinematic_ones() {
    let sim = dynamic(0.05);
    let mut out = Vec::new();
    let mut sink = gait::csv::CsvSink::new(&mut out, true).unwrap();
    sim.rollout(&Genome::EXAMPLE, &mut sink).unwrap();
    sink.finish().unwrap();
    let text = String::from_utf8(out).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with(gait::csv::HEADER));
    assert_eq!(
        &header[gait::csv::HEADER.len()..],
        ",dx_b,dtheta2,dtheta3,f_normal,f_tangential,tau2,tau3"
    );
    assert_eq!(text.lines().count(), 52);
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').count(), 20, "{line}");
    }
}

/// The same genome walks differently in the two models (the dynamic one is not a copy of
/// the kinematic rule), and the kinematic model is untouched by the dynamic settings.
#[test]
fn the_models_differ_and_the_kinematic_one_ignores_the_bench() {
    let kinematic = Simulator::new(Settings::default()).unwrap();
    let k = kinematic.score(&Genome::EXAMPLE).unwrap();
    let d = dynamic(10.0).score(&Genome::EXAMPLE).unwrap();
    assert!((k.distance - d.distance).abs() > 1e-3, "{k:?} {d:?}");
    let mut heavy = Bench::NOMINAL;
    heavy.carriage.mass = 5.0;
    let with_bench = Simulator::new(Settings {
        bench: Some(heavy),
        ..Settings::default()
    })
    .unwrap();
    assert_eq!(bits(&with_bench.score(&Genome::EXAMPLE).unwrap()), bits(&k));
    let heavy_dynamic = Simulator::new(Settings::for_model(Model::Dynamic).with_bench(heavy))
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    assert!(heavy_dynamic.distance != d.distance);
}

/// A bench whose links disagree with the leg geometry, or an invalid bench, is refused
/// naming the field.
#[test]
fn an_inconsistent_or_invalid_bench_is_refused_naming_the_field() {
    let mut long = Bench::NOMINAL;
    long.links.l1 = 0.12;
    let err = Simulator::new(Settings {
        bench: Some(long),
        ..Settings::for_model(Model::Dynamic)
    })
    .unwrap_err();
    assert!(
        err.to_string().starts_with("settings.leg.l1 = 0.1"),
        "{err}"
    );
    assert!(Simulator::new(Settings::for_model(Model::Dynamic).with_bench(long)).is_ok());
    let mut bad = Bench::NOMINAL;
    bad.carriage.mass = f64::NAN;
    let err = Simulator::new(Settings::for_model(Model::Dynamic).with_bench(bad)).unwrap_err();
    assert!(matches!(err, GaitError::Bench(_)));
    assert!(
        err.to_string().starts_with("settings.bench.carriage.mass"),
        "{err}"
    );
    // A servo frame that is not a whole number of internal steps.
    let err = Simulator::new(Settings {
        // 6 internal steps of 0.1167 ms: 20 ms is 171.4 of them.
        dt: 7e-4,
        pulse_period: 0.7,
        pulse_width: 0.07,
        duration: 0.7,
        ..Settings::for_model(Model::Dynamic)
    })
    .unwrap_err();
    assert!(err.to_string().contains("bench.servo.frame"), "{err}");
}
