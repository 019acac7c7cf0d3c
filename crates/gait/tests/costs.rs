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
fn a_diverging_genome_is_an_error_not_a_panic() {
    // tau_m far below the box: RK4 at 1 ms is unstable and the state overflows.
    let mut g = Genome::EXAMPLE;
    g.hip.tau_m = 1e-6;
    let err = Simulator::new(Settings::default())
        .unwrap()
        .score(&g)
        .unwrap_err();
    assert!(matches!(err, GaitError::Diverged { .. }), "{err}");
    assert!(err.to_string().contains("diverged"));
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
