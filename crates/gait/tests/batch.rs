use gait::{Genome, Isa, Kernel, SearchBox, Settings, Simulator};
use proptest::prelude::*;

fn genomes(n: usize) -> impl Strategy<Value = Vec<Genome>> {
    proptest::collection::vec(
        proptest::array::uniform12(0.0..=1.0f64).prop_map(|u| SearchBox::default().genome_at(&u)),
        n,
    )
}

/// Every costs field, as bits (NaN-safe equality).
fn bits(c: &gait::Costs) -> [u64; 5] {
    [c.j1, c.j2, c.energy, c.violation, c.distance].map(f64::to_bits)
}

/// The kernel `auto` picks (the test machines have AVX2).
fn detected() -> Kernel {
    Kernel::detect().expect("the test machine has a batched kernel (AVX2)")
}

fn assert_same(sim: &Simulator, kernel: Kernel, genomes: &[Genome]) -> Result<(), TestCaseError> {
    let mut out = vec![Ok(gait::Costs::default()); genomes.len()];
    sim.score_batch(kernel, genomes, &mut out);
    for (i, (g, batched)) in genomes.iter().zip(&out).enumerate() {
        match (sim.score(g), batched) {
            (Ok(a), Ok(b)) => prop_assert_eq!(bits(&a), bits(b), "{} genome {}", kernel, i),
            (a, b) => prop_assert_eq!(&a, b, "{} genome {}", kernel, i),
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Batched and scalar rollouts agree to the bit over random genomes of the default box,
    /// for every lane count and instruction set this machine has (a short rollout, so every
    /// kernel gets many genomes).
    #[test]
    fn every_kernel_gives_the_scalar_bits(gs in genomes(19)) {
        let sim = Simulator::new(Settings { duration: 2.0, ..Settings::default() }).unwrap();
        for kernel in Kernel::all_available() {
            assert_same(&sim, kernel, &gs)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// The same over the full default 10 s, for the kernel `auto` picks.
    #[test]
    fn the_detected_kernel_gives_the_scalar_bits_over_ten_seconds(gs in genomes(16)) {
        let sim = Simulator::new(Settings::default()).unwrap();
        assert_same(&sim, detected(), &gs)?;
    }
}

#[test]
fn invalid_and_stiff_genomes_give_the_scalar_errors_in_their_lanes() {
    let sim = Simulator::new(Settings {
        duration: 1.0,
        ..Settings::default()
    })
    .unwrap();
    let mut bad_tau = Genome::EXAMPLE;
    bad_tau.knee.tau_m = -1.0;
    let mut nan_a = Genome::EXAMPLE;
    nan_a.hip.a = f64::NAN;
    // RK4 at dt = 1 ms cannot follow tau_m = 1e-5 s: refused before the rollout.
    let mut stiff = Genome::EXAMPLE;
    stiff.hip.tau_m = 1e-5;
    let genomes = [Genome::EXAMPLE, bad_tau, stiff, nan_a, Genome::EXAMPLE];
    assert!(matches!(
        sim.score(&stiff),
        Err(gait::GaitError::Stiff { gene: "tau_m", .. })
    ));
    for kernel in Kernel::all_available() {
        let mut out = vec![Ok(gait::Costs::default()); genomes.len()];
        sim.score_batch(kernel, &genomes, &mut out);
        for (g, got) in genomes.iter().zip(&out) {
            assert_eq!(
                format!("{:?}", sim.score(g)),
                format!("{got:?}"),
                "{kernel}"
            );
        }
    }
    // Unequal lengths: only the common prefix is scored, nothing panics.
    let mut short = vec![Ok(gait::Costs::default()); 2];
    sim.score_batch(detected(), &genomes, &mut short);
    assert_eq!(short[0], sim.score(&Genome::EXAMPLE));
    let mut long = vec![Err(gait::GaitError::Diverged { step: 7 }); 3];
    sim.score_batch(detected(), &genomes[..1], &mut long);
    assert_eq!(long[0], sim.score(&Genome::EXAMPLE));
    assert_eq!(long[2], Err(gait::GaitError::Diverged { step: 7 }));
    // A batch with no valid genome leaves its slots alone.
    let mut out = vec![Ok(gait::Costs::default()); 2];
    sim.score_batch(detected(), &[bad_tau, nan_a], &mut out);
    assert!(out.iter().all(Result::is_err));
}

#[test]
fn kernels_parse_and_refuse_what_cannot_run() {
    let k: Kernel = "avx2-x4".parse().unwrap();
    assert_eq!((k.lanes(), k.isa()), (4, Isa::Avx2));
    assert_eq!(k.to_string(), "avx2-x4");
    assert_eq!("auto".parse::<Kernel>().unwrap(), detected());
    assert_eq!(Kernel::choice("auto"), Ok(Some(detected())));
    assert_eq!(Kernel::choice("scalar"), Ok(None));
    assert_eq!(Kernel::choice("avx2-x4"), Ok(Some(k)));
    assert!(Kernel::choice("avx2").is_err());
    assert_eq!(Kernel::choice_name(None).to_string(), "scalar");
    assert_eq!(Kernel::choice_name(Some(k)).to_string(), "avx2-x4");
    assert!(
        "avx2-x8".parse::<Kernel>().is_err(),
        "only the wide and the tail width"
    );
    // The portable kernels are compiled on x86_64 only for benchmarks (cpgwalk_all_kernels).
    assert_eq!(Isa::Portable.is_available(), !cfg!(target_arch = "x86_64"));
    // A short batch runs on the tail width of the same instruction set.
    let wide = detected();
    assert_eq!(wide.for_batch(wide.lanes() + 3), wide);
    assert_eq!(wide.for_batch(3).lanes(), wide.isa().lane_counts()[0]);
    assert!("sse9-x4".parse::<Kernel>().is_err());
    assert!("avx2".parse::<Kernel>().is_err());
    for isa in [Isa::Avx2, Isa::Avx512] {
        let wide = *isa.lane_counts().last().unwrap();
        assert_eq!(Kernel::new(wide, isa).is_ok(), isa.is_available());
    }
    assert!(Kernel::new(4, Isa::Avx512).is_err());
    assert!(Kernel::all_available().count() >= 2);
    for k in Kernel::all_available() {
        assert_eq!(k.to_string().parse::<Kernel>().unwrap(), k);
    }
}

/// The gait problem's two objectives (J1, energy) for NSGA-II: the batched path gives the
/// genome-by-genome evaluations to the bit, each carrying the rollout's J1 and energy sum
/// with the constraint violation; a failed rollout is `Evaluation::INVALID`; without the
/// flag the problem still scores J1 or J2 alone.
#[test]
fn the_energy_objective_is_the_same_on_the_batched_and_scalar_paths() {
    use ga::Problem;
    let settings = gait::Settings {
        duration: 1.0,
        ..gait::Settings::default()
    };
    let search_box = gait::SearchBox::default();
    let problem = gait::GaitProblem::new(settings, &search_box, gait::Objective::J2, true)
        .unwrap()
        .with_energy_objective(true);
    assert!(problem.has_energy_objective());
    let mut rows: Vec<Vec<f64>> = (0..19)
        .map(|i| {
            let mut g = Genome::EXAMPLE.to_array().to_vec();
            g[0] *= 0.5 + 0.05 * i as f64;
            g[7] *= 1.5 - 0.04 * i as f64;
            g
        })
        .collect();
    rows[5][3] = -1.0; // a negative time constant cannot be simulated
    let mut batched = vec![ga::Evaluation::INVALID; rows.len()];
    problem.evaluate_batch(&rows, &mut batched);
    let scalar = problem.clone().with_kernel(None);
    let sim = problem.simulator();
    for (i, (row, e)) in rows.iter().zip(&batched).enumerate() {
        let one = scalar.evaluate(row);
        assert_eq!(format!("{e:?}"), format!("{one:?}"), "row {i}");
        if i == 5 {
            assert!(!e.is_valid());
            continue;
        }
        let c = sim.score(&Genome::from_slice(row).unwrap()).unwrap();
        assert_eq!(e.objective_values(), &[c.j1, c.energy][..], "row {i}");
        assert_eq!(e.violation.to_bits(), c.violation.to_bits());
        assert_eq!(e.cost.to_bits(), c.j1.to_bits());
    }
    let single = gait::GaitProblem::new(settings, &search_box, gait::Objective::J2, true).unwrap();
    let e = single.evaluate(&rows[0]);
    assert!(e.objectives.is_empty());
    let j2 = sim
        .score(&Genome::from_slice(&rows[0]).unwrap())
        .unwrap()
        .j2;
    assert_eq!(e.cost.to_bits(), j2.to_bits());
}

/// The bits of every float column of a trace, and its stance flags.
fn trace_bits(t: &gait::Trace) -> (Vec<Vec<u64>>, Vec<bool>) {
    let floats = t
        .float_columns()
        .map(|(_, c)| c.iter().map(|x| x.to_bits()).collect())
        .collect();
    let stance = (0..t.len())
        .map(|i| t.sample(i).expect("in range").stance)
        .collect();
    (floats, stance)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// The scalar rollout's FMA copy (which `rollout` and `score` take where the machine has
    /// FMA) and its portable path give the same bits: the costs, errors included, and every
    /// sample of the trace.
    #[test]
    fn the_fma_scalar_path_gives_the_portable_bits(gs in genomes(4)) {
        let sim = Simulator::new(Settings { duration: 3.0, ..Settings::default() }).unwrap();
        for (i, g) in gs.iter().chain([&Genome::EXAMPLE]).enumerate() {
            let (mut fast, mut portable) = (gait::Trace::with_capacity(3_001, false), gait::Trace::with_capacity(3_001, false));
            let (a, b) = (sim.rollout(g, &mut fast), sim.rollout_portable(g, &mut portable));
            match (&a, &b) {
                (Ok(a), Ok(b)) => prop_assert_eq!(bits(a), bits(b), "genome {}", i),
                (a, b) => prop_assert_eq!(a, b, "genome {}", i),
            }
            prop_assert_eq!(trace_bits(&fast), trace_bits(&portable), "genome {}", i);
            match (sim.score(g), sim.rollout_portable(g, ())) {
                (Ok(a), Ok(b)) => prop_assert_eq!(bits(&a), bits(&b), "genome {}", i),
                (a, b) => prop_assert_eq!(a, b, "genome {}", i),
            }
        }
    }
}
