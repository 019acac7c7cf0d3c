use gait::{GaitError, Genome, Settings, Simulator};

#[test]
fn the_same_genome_gives_the_same_bits() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let a = sim.score(&Genome::EXAMPLE).unwrap();
    let b = sim.score(&Genome::EXAMPLE).unwrap();
    assert_eq!(a.j1.to_bits(), b.j1.to_bits());
    assert_eq!(a.j2.to_bits(), b.j2.to_bits());
}

#[test]
fn the_energy_weight_only_scales_the_energy_term() {
    let s = Settings::default();
    let a = Simulator::new(s).unwrap().score(&Genome::EXAMPLE).unwrap();
    let b = Simulator::new(Settings {
        energy_weight: 0.01,
        ..s
    })
    .unwrap()
    .score(&Genome::EXAMPLE)
    .unwrap();
    assert_eq!(a.j1, b.j1);
    assert_eq!(a.energy, b.energy);
    assert_eq!(b.j2, a.j1 + 0.01 * a.energy);
}

#[test]
fn a_genome_rk4_cannot_follow_is_refused_naming_the_gene() {
    // tau_m far below the box: RK4 at 1 ms would be unstable and the state overflow.
    let mut g = Genome::EXAMPLE;
    g.hip.tau_m = 1e-6;
    let err = Simulator::new(Settings::default())
        .unwrap()
        .score(&g)
        .unwrap_err();
    assert!(
        matches!(err, GaitError::Stiff { gene: "tau_m", .. }),
        "{err}"
    );
    assert!(
        err.to_string().starts_with("genome.hip.tau_m = 1e-6:"),
        "{err}"
    );
    // The same genome at a step RK4 can follow runs.
    let fine = Settings {
        dt: 1e-6,
        duration: 0.01,
        pulse_period: 0.005,
        pulse_width: 0.001,
        ..Settings::default()
    };
    assert!(Simulator::new(fine).unwrap().score(&g).is_ok());
}

#[test]
fn invalid_genes_are_named() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut g = Genome::EXAMPLE;
    g.knee.a = f64::NAN;
    assert_eq!(
        sim.score(&g).unwrap_err().to_string(),
        "genome.knee.A = NaN is not a finite number; give a finite value"
    );
    let mut g = Genome::EXAMPLE;
    g.hip.a_f = 0.0;
    assert!(
        sim.score(&g)
            .unwrap_err()
            .to_string()
            .starts_with("genome.hip.A_f = 0 must be > 0")
    );
}

/// Pins the example genome's rollout at the default settings: J1, J2 and the distance to the
/// bit. A change here means the model's arithmetic changed (operation order, a libm update or
/// a new approximation); if that is intended, say so in the commit and update the constants.
#[test]
fn the_example_gait_is_pinned() {
    let c = Simulator::new(Settings::default())
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    eprintln!(
        "j1 {:#x} j2 {:#x} distance {:#x} ({c:?})",
        c.j1.to_bits(),
        c.j2.to_bits(),
        c.distance.to_bits()
    );
    assert!(c.feasible());
    assert!((c.j1 - -3289.743479).abs() < 1e-6, "{}", c.j1);
    assert!((c.distance - 0.548224).abs() < 1e-6, "{}", c.distance);
    assert_eq!(c.j1.to_bits(), GOLDEN_J1, "J1 = {}", c.j1);
    assert_eq!(c.j2.to_bits(), GOLDEN_J2, "J2 = {}", c.j2);
}

const GOLDEN_J1: u64 = 0xc0a9_b37c_a94a_fda1;

/// FNV-1a over the bits of every sample of every float column of a trace (time included).
fn fingerprint(t: &gait::Trace) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    for x in t.float_columns().flat_map(|(_, c)| c.iter()) {
        for byte in x.to_bits().to_le_bytes() {
            h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The costs sum 10 000 samples and hide last-bit changes of the samples; this pins every
/// sample of the example's trace, so any change to the model's arithmetic (the `lanes` math
/// included) shows here and is made on purpose: update the value, regenerate
/// `docs/reproduction` (`python -m cpgwalk.reproduce --out docs`), say so in the commit.
#[test]
fn the_example_trace_is_pinned_to_the_bit() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut trace = gait::Trace::with_capacity(10_001, false);
    sim.rollout(&Genome::EXAMPLE, &mut trace).unwrap();
    let f = fingerprint(&trace);
    eprintln!("trace fingerprint {f:#x}");
    assert_eq!(f, GOLDEN_TRACE, "trace fingerprint {f:#x}");
}

const GOLDEN_TRACE: u64 = 0xa7b1_01fc_2d37_d9f4;
const GOLDEN_J2: u64 = 0x40a3_d3b0_5aa9_6813;

#[test]
fn the_example_walks_with_regular_steps() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut m = gait::MetricsSink::default();
    sim.rollout(&Genome::EXAMPLE, &mut m).unwrap();
    let m = m.metrics();
    assert_eq!(m.samples, 10_001);
    assert_eq!(m.steps, 11);
    assert!((m.mean_step_length * m.steps as f64 - m.distance).abs() < 1e-9);
    assert!(
        m.duty_factor > 0.5 && m.duty_factor < 1.0,
        "{}",
        m.duty_factor
    );
    assert!((m.stride_frequency - 1.1).abs() < 1e-9);
}
