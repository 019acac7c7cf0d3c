//! The kinds of CPG in genomes, search boxes and the simulator: files name each kind's genes,
//! the simulator steps the kind's oscillator driven by the pulse train, and an evolution over
//! a kind's search box keeps the kind.

use cpg::{Hopf, Matsuoka, MatsuokaState, PulseTrain};
use ga::Strategy as _;
use gait::{
    CpgKind, EvolveConfig, Feedback, GaitError, Genome, JointFeedback, Joints, Kernel, Model,
    SearchBox, Settings, Simulator, Trace,
};
use proptest::prelude::*;

fn matsuoka() -> Genome {
    Genome::of_kind(
        CpgKind::Matsuoka,
        [0.8, 0.05, 0.6, 2.5, 0.6, 0.6, 0.5, 0.04, 0.5, 3.0, 0.8, 0.9],
    )
}

fn hopf() -> Genome {
    Genome::of_kind(
        CpgKind::Hopf,
        [
            0.5, 0.25, 10.0, 6.0, 0.6, 0.5, 0.3, 0.36, 8.0, 6.5, 0.9, 0.4,
        ],
    )
}

fn column(sim: &Simulator, g: &Genome, name: &str) -> Vec<f64> {
    let mut t: Trace = sim.trace_buffer();
    sim.rollout(g, &mut t).unwrap();
    t.column(name).unwrap().to_vec()
}

#[test]
fn a_genome_file_names_the_genes_of_its_kind() {
    let json = serde_json::to_string(&matsuoka()).unwrap();
    assert!(json.starts_with(r#"{"cpg":"matsuoka","hip":{"A":0.8,"tau_r":0.05,"tau_a":0.6,"beta":2.5,"gain":0.6,"offset":0.6}"#), "{json}");
    assert_eq!(serde_json::from_str::<Genome>(&json).unwrap(), matsuoka());
    let json = serde_json::to_string(&hopf()).unwrap();
    assert!(
        json.contains(
            r#""hip":{"A":0.5,"offset":0.6,"mu":0.25,"gamma":10.0,"omega0":6.0,"scale":0.5}"#
        ),
        "{json}"
    );
    assert_eq!(serde_json::from_str::<Genome>(&json).unwrap(), hopf());
    // The paper's kind is left out, so its files are as before.
    let json = serde_json::to_string(&Genome::EXAMPLE).unwrap();
    assert!(
        json.starts_with(r#"{"hip":{"A":0.9931,"A_f":0.1655,"#),
        "{json}"
    );
    assert_eq!(
        serde_json::from_str::<Genome>(&json).unwrap(),
        Genome::EXAMPLE
    );
}

#[test]
fn genes_of_another_kind_are_refused_by_name() {
    let rs = serde_json::to_string(&Genome::EXAMPLE).unwrap();
    let as_matsuoka = rs.replacen('{', r#"{"cpg":"matsuoka","#, 1);
    let e = serde_json::from_str::<Genome>(&as_matsuoka)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("hip.A_f is not a gene of a matsuoka CPG (its genes are A, tau_r, tau_a, beta, gain, offset)"),
        "{e}"
    );
    let missing =
        r#"{"cpg":"hopf","hip":{"A":1,"mu":1,"gamma":1,"omega0":1,"offset":0},"knee":{}}"#;
    let e = serde_json::from_str::<Genome>(missing)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(
            "hip.scale is missing (a hopf CPG has the genes A, mu, gamma, omega0, offset, scale)"
        ),
        "{e}"
    );
    let unknown = r#"{"cpg":"van-der-pol","hip":{},"knee":{}}"#;
    assert!(serde_json::from_str::<Genome>(unknown).is_err());
}

/// The simulator's commanded angles are the kind's oscillator stepped by RK4 with the pulse
/// train as its input: checked against the oscillators of `cpg` stepped here by hand.
#[test]
fn the_simulator_drives_each_kind_with_its_pulse_train() {
    let settings = Settings {
        duration: 3.0,
        ..Settings::default()
    };
    let sim = Simulator::new(settings).unwrap();
    let timing = PulseTrain::from_seconds(
        0.0,
        settings.pulse_period,
        settings.pulse_width,
        settings.dt,
    )
    .unwrap();
    let steps = (settings.duration / settings.dt).round() as usize;

    let g = matsuoka().to_array();
    let cell = Matsuoka::new(g[7], g[8], g[9], cpg::MATSUOKA_W, cpg::MATSUOKA_S, g[10]).unwrap();
    let pulse = timing.with_amplitude(g[6]);
    let mut state = MatsuokaState::START;
    let mut expected = vec![g[11] + cell.output(&state)];
    for k in 0..steps {
        state = cell.step(state, 0.0, pulse.level(k as u64), settings.dt);
        expected.push(g[11] + cell.output(&state));
    }
    assert_eq!(column(&sim, &matsuoka(), "V3"), expected);

    let g = hopf().to_array();
    let cell = Hopf::new(g[1], g[2], g[3], cpg::HOPF_EPS, g[4], g[5]).unwrap();
    let pulse = timing.with_amplitude(g[0]);
    let mut state = cell.start();
    let mut expected = vec![cell.output(&state)];
    for k in 0..steps {
        state = cell.step(state, pulse.level(k as u64), settings.dt);
        expected.push(cell.output(&state));
    }
    assert_eq!(column(&sim, &hopf(), "V2"), expected);
}

fn bits(c: &gait::Costs) -> [u64; 5] {
    [c.j1, c.j2, c.energy, c.violation, c.distance].map(f64::to_bits)
}

/// Genomes of `kind` drawn from its default search box; every third with feedback (gains in
/// the feedback box, and a phase reset), the others open loop.
fn genomes_of(kind: CpgKind, n: usize) -> impl Strategy<Value = Vec<Genome>> {
    let one = (
        proptest::array::uniform12(0.0..=1.0f64),
        proptest::array::uniform10(-1.0..=1.0f64),
        0.0..0.999f64,
    );
    proptest::collection::vec(one, n).prop_map(move |draws| {
        let search = SearchBox::for_cpg(kind);
        draws
            .iter()
            .enumerate()
            .map(|(i, (u, f, reset))| {
                let g = search.genome_at(u);
                if i % 3 != 0 {
                    return g;
                }
                let joint = |k: usize| JointFeedback {
                    gate: f[k],
                    load: 1.5 * f[k + 1],
                    slow: 5.0 * f[k + 2],
                    stretch: 10.0 * f[k + 3],
                    speed: 3.0 * f[k + 4],
                };
                let feedback = Feedback {
                    joints: Joints {
                        hip: joint(0),
                        knee: joint(5),
                    },
                    reset: Some(*reset),
                };
                Genome { feedback, ..g }
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// `score_batch` gives every kind the scalar bits (Hopf batched, Matsuoka one genome at
    /// a time): random Matsuoka and Hopf genomes, open and closed loop in one call, at every
    /// kernel this machine has, on both models.
    #[test]
    fn every_kernel_gives_every_kind_the_scalar_bits(
        ms in genomes_of(CpgKind::Matsuoka, 7),
        hs in genomes_of(CpgKind::Hopf, 7),
    ) {
        for model in [Model::Kinematic, Model::Dynamic] {
            let sim = Simulator::new(Settings { duration: 2.0, ..Settings::for_model(model) }).unwrap();
            for gs in [&ms, &hs] {
                let alone: Vec<_> = gs.iter().map(|g| sim.score(g).map(|c| bits(&c))).collect();
                for kernel in Kernel::all_available() {
                    let mut out = vec![Ok(gait::Costs::default()); gs.len()];
                    sim.score_batch(kernel, gs, &mut out);
                    let got: Vec<_> = out.iter().map(|c| c.as_ref().map(bits).map_err(Clone::clone)).collect();
                    prop_assert_eq!(&got, &alone, "{:?} {} {}", model, kernel, gs[0].cpg);
                }
            }
        }
    }
}

/// The example genomes of each kind over the full 10 s, batched with the detected kernel.
#[test]
fn every_kind_scores_the_same_batched_and_alone() {
    let sim = Simulator::new(Settings::default()).unwrap();
    for genome in [matsuoka(), hopf(), Genome::EXAMPLE] {
        let genomes = [genome; 5];
        let mut out = [const { Err(GaitError::Diverged { step: 0 }) }; 5];
        sim.score_batch(
            Kernel::detect().expect("AVX2 on the test machine"),
            &genomes,
            &mut out,
        );
        let alone = sim.score(&genome).unwrap();
        for c in out {
            assert_eq!(c.unwrap(), alone);
        }
        assert!(alone.distance.is_finite());
    }
}

#[test]
fn feedback_acts_on_every_kind_and_zero_gains_are_the_open_loop() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let stretch = JointFeedback {
        stretch: 2.0,
        ..JointFeedback::NONE
    };
    let fed = Feedback {
        joints: Joints {
            hip: stretch,
            knee: stretch,
        },
        reset: None,
    };
    let zero = super::feedback::zero_strength();
    for g in [matsuoka(), hopf()] {
        let open = column(&sim, &g, "V2");
        assert_ne!(column(&sim, &Genome { feedback: fed, ..g }, "V2"), open);
        let closed = column(
            &sim,
            &Genome {
                feedback: zero,
                ..g
            },
            "V2",
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&closed), bits(&open));
    }
}

#[test]
fn a_stiff_or_invalid_gene_is_named_by_its_kind() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut g = matsuoka().to_array();
    g[1] = 1e-4; // hip.tau_r
    let e = sim.cpg(&Genome::of_kind(CpgKind::Matsuoka, g)).unwrap_err();
    assert!(matches!(e, GaitError::Stiff { gene: "tau_r", .. }), "{e}");
    let mut g = hopf().to_array();
    g[9] = -1.0; // knee.omega0
    let e = sim
        .cpg(&Genome::of_kind(CpgKind::Hopf, g))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("genome.knee.omega0 = -1 must be > 0"), "{e}");
    let mut g = hopf().to_array();
    g[4] = 2e3; // hip.offset: valid for the oscillator, beyond the gene limit
    let e = sim
        .cpg(&Genome::of_kind(CpgKind::Hopf, g))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("genome.hip.offset = 2000 is outside [-1000, 1000]"),
        "{e}"
    );
}

#[test]
fn a_search_box_file_names_the_ranges_of_its_kind() {
    let text = "cpg = \"hopf\"\n[hip.omega0]\nmin = 2.0\nmax = 8.0\nlog = true\n";
    let b: SearchBox = toml::from_str(text).unwrap();
    assert_eq!(b.cpg, CpgKind::Hopf);
    assert_eq!(
        (b.hip.to_array()[3].min, b.hip.to_array()[3].max),
        (2.0, 8.0)
    );
    assert_eq!(b.knee, SearchBox::for_cpg(CpgKind::Hopf).knee);
    let back: SearchBox = toml::from_str(&toml::to_string(&b).unwrap()).unwrap();
    assert_eq!(back, b);
    let e = toml::from_str::<SearchBox>("[hip.tau_m]\nmin = 0.1\nmax = 1.0\n");
    assert!(e.is_ok(), "the Rowat-Selverston box still reads");
    let e = toml::from_str::<SearchBox>("cpg = \"matsuoka\"\n[hip.tau_m]\nmin = 0.1\nmax = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("search_box.hip.tau_m is not a gene of a matsuoka CPG"),
        "{e}"
    );
}

#[test]
fn an_evolution_over_a_kind_keeps_the_kind() {
    for cpg in [CpgKind::Matsuoka, CpgKind::Hopf] {
        let mut config = EvolveConfig {
            search_box: SearchBox::for_cpg(cpg),
            settings: Settings {
                duration: 2.0,
                ..Settings::default()
            },
            ..EvolveConfig::default()
        };
        config.set_population(10);
        config.stop.max_generations = Some(3);
        config.validate().unwrap();
        let problem = config.problem().unwrap();
        let mut strategy = config.strategy(7).unwrap();
        for _ in 0..3 {
            let batch = strategy.ask();
            let evals: Vec<ga::Evaluation> = batch
                .iter()
                .map(|g| ga::Problem::evaluate(&problem, g))
                .collect();
            strategy.tell(&evals).unwrap();
        }
        let best = config.pick(&strategy).unwrap();
        let genome = problem.genome(&best.genome).unwrap();
        assert_eq!(genome.cpg, cpg);
        assert!(SearchBox::for_cpg(cpg).contains(&genome));
        let names: Vec<&str> = problem.layout().names().collect();
        assert_eq!(names[1], format!("hip.{}", cpg.gene_names()[1]));
    }
}
