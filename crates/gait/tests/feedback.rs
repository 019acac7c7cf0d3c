use gait::{
    Feedback, GeneLayout, Genome, JointFeedback, Joints, Kernel, Model, SearchBox, Settings,
    Simulator, Trace,
};
use proptest::prelude::*;

fn bits(c: &gait::Costs) -> [u64; 5] {
    [c.j1, c.j2, c.energy, c.violation, c.distance].map(f64::to_bits)
}

/// Feedback of zero strength that still runs the closed loop: every gain `-0.0`
/// (`Feedback::is_none` is false for it).
pub(crate) fn zero_strength() -> Feedback {
    let zero = JointFeedback {
        gate: -0.0,
        load: -0.0,
        slow: -0.0,
        stretch: -0.0,
        speed: -0.0,
    };
    Feedback {
        joints: Joints {
            hip: zero,
            knee: zero,
        },
        reset: None,
    }
}

fn with_feedback(g: Genome, feedback: Feedback) -> Genome {
    Genome { feedback, ..g }
}

fn trace_bits(sim: &Simulator, g: &Genome) -> Vec<u64> {
    let mut t: Trace = sim.trace_buffer();
    sim.rollout(g, &mut t).unwrap();
    t.float_columns()
        .flat_map(|(_, c)| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect()
}

/// The closed loop with zero gains is the open loop, every sample of both models to the bit
/// (so the pinned example trace of `costs.rs` holds for it), scalar and batched.
#[test]
fn zero_gains_reproduce_the_open_loop_bits() {
    let fed = with_feedback(Genome::EXAMPLE, zero_strength());
    assert!(!fed.feedback.is_none());
    for model in [Model::Kinematic, Model::Dynamic] {
        let sim = Simulator::new(Settings::for_model(model)).unwrap();
        assert_eq!(
            trace_bits(&sim, &fed),
            trace_bits(&sim, &Genome::EXAMPLE),
            "{model:?}"
        );
        let open = bits(&sim.score(&Genome::EXAMPLE).unwrap());
        for kernel in Kernel::all_available() {
            let mut out = [Ok(gait::Costs::default())];
            sim.score_batch(kernel, &[fed], &mut out);
            assert_eq!(out[0].map(|c| bits(&c)), Ok(open), "{model:?} {kernel}");
        }
    }
}

fn feedbacks() -> impl Strategy<Value = Feedback> {
    let joint = (
        -1.0..=1.0f64,
        -1.5..=1.5f64,
        -5.0..=5.0f64,
        -10.0..=10.0f64,
        -3.0..=3.0f64,
    )
        .prop_map(|(gate, load, slow, stretch, speed)| JointFeedback {
            gate,
            load,
            slow,
            stretch,
            speed,
        });
    (joint.clone(), joint, proptest::option::of(0.0..0.999f64)).prop_map(|(hip, knee, reset)| {
        Feedback {
            joints: Joints { hip, knee },
            reset,
        }
    })
}

fn fed_genomes(n: usize) -> impl Strategy<Value = Vec<Genome>> {
    proptest::collection::vec(
        (proptest::array::uniform12(0.0..=1.0f64), feedbacks())
            .prop_map(|(u, f)| with_feedback(SearchBox::default().genome_at(&u), f)),
        n,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// The batched closed loop gives the scalar closed loop's bits at every lane count and
    /// instruction set, on both models, with open-loop genomes in the same batch.
    #[test]
    fn every_kernel_gives_the_scalar_closed_loop_bits(mut gs in fed_genomes(9)) {
        gs[3].feedback = Feedback::NONE;
        for model in [Model::Kinematic, Model::Dynamic] {
            let sim = Simulator::new(Settings { duration: 2.0, ..Settings::for_model(model) }).unwrap();
            for g in &gs {
                let a = sim.score(g).map(|c| bits(&c));
                prop_assert_eq!(a, sim.rollout_portable(g, ()).map(|c| bits(&c)));
            }
            for kernel in Kernel::all_available() {
                let mut out = vec![Ok(gait::Costs::default()); gs.len()];
                sim.score_batch(kernel, &gs, &mut out);
                for (g, got) in gs.iter().zip(&out) {
                    prop_assert_eq!(sim.score(g).map(|c| bits(&c)), got.map(|c| bits(&c)), "{:?} {}", model, kernel);
                }
            }
        }
    }
}

/// The body speed fed back is the kinematic body's change over the last step and the
/// dynamic carriage's `ẋ_b`; fed into the current it changes the walk, on both models.
#[test]
fn the_speed_law_feeds_the_bodys_speed() {
    let speed = JointFeedback {
        speed: 2.0,
        ..JointFeedback::NONE
    };
    let fb = Feedback {
        joints: Joints {
            hip: speed,
            knee: speed,
        },
        reset: None,
    };
    let fed = with_feedback(Genome::EXAMPLE, fb);
    for model in [Model::Kinematic, Model::Dynamic] {
        let sim = Simulator::new(Settings::for_model(model)).unwrap();
        let mut walker = sim.walker(&fed).unwrap();
        let dt = sim.settings().dt;
        let mut moving = 0;
        for _ in 0..3000 {
            let before = walker.sample().x_b;
            walker.step();
            let sample = walker.sample();
            let expected = match sample.dynamic {
                Some(d) => d.dx_b,
                None => (sample.x_b - before) / dt,
            };
            assert_eq!(walker.senses().speed, expected, "{model:?}");
            moving += usize::from(expected != 0.0);
        }
        assert!(moving > 10, "{model:?}: the body moved in {moving} steps");
        let (a, b) = (
            sim.score(&fed).unwrap(),
            sim.score(&Genome::EXAMPLE).unwrap(),
        );
        assert_ne!(a.j1, b.j1, "{model:?}");
    }
}

/// Full contact gating on the hip: its pulse passes only in stance, so in flight from rest
/// the hip's neuron gets no current and stays at rest; and the gating changes the walk.
#[test]
fn a_gated_pulse_passes_only_in_stance() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let gate = |g: f64| JointFeedback {
        gate: g,
        ..JointFeedback::NONE
    };
    let fb = Feedback {
        joints: Joints {
            hip: gate(1.0),
            knee: gate(0.0),
        },
        reset: None,
    };
    let gated = with_feedback(Genome::EXAMPLE, fb);
    let mut walker = sim.walker(&gated).unwrap();
    let mut open = sim.walker(&Genome::EXAMPLE).unwrap();
    for _ in 0..3000 {
        let s = walker.senses();
        let before = walker.cpg().output();
        walker.step();
        open.step();
        if s.load == 0.0 && before.hip == 0.0 {
            assert_eq!(walker.cpg().output().hip, 0.0);
        }
    }
    let (a, b) = (
        sim.score(&gated).unwrap(),
        sim.score(&Genome::EXAMPLE).unwrap(),
    );
    assert_ne!(a.j1, b.j1);
}

/// The phase reset: at each touchdown the pulse trains restart at the reset phase, so with a
/// reset at phase 0 a pulse begins at every touchdown (the step the load rises above the
/// contact threshold).
#[test]
fn the_phase_reset_starts_a_pulse_at_touchdown() {
    let sim = Simulator::new(Settings::for_model(Model::Dynamic)).unwrap();
    let fb = Feedback {
        reset: Some(0.0),
        ..Feedback::NONE
    };
    let g = with_feedback(Genome::EXAMPLE, fb);
    let mut walker = sim.walker(&g).unwrap();
    let mut contact = false;
    let mut touchdowns = 0;
    for _ in 0..10_000 {
        let now = walker.senses().load > cpg::CONTACT_LOAD;
        walker.step();
        if now && !contact {
            touchdowns += 1;
            // Reset to phase 0, then stepped once.
            assert_eq!(walker.cpg().pulse_step(), 1);
        }
        contact = now;
    }
    assert!(touchdowns >= 2, "{touchdowns} touchdowns");
    assert_ne!(
        sim.score(&g).unwrap().j1,
        sim.score(&Genome::EXAMPLE).unwrap().j1
    );
}

/// A layout's genes round-trip through the genome, and the search box lists the bounds of
/// the feedback genes it searches after the 12.
#[test]
fn layouts_round_trip_and_bound_the_feedback_genes() {
    let b = SearchBox {
        feedback: gait::FeedbackBox::with_laws(&["gate", "stretch", "reset"]).unwrap(),
        ..SearchBox::default()
    };
    let layout = b.layout();
    assert_eq!(layout.len(), 17);
    let bounds = gait::GaitProblem::bounds_of(&b);
    assert_eq!(bounds.len(), 17);
    let g = Genome {
        feedback: Feedback {
            joints: Joints {
                hip: JointFeedback {
                    gate: 0.5,
                    stretch: -2.0,
                    ..JointFeedback::NONE
                },
                knee: JointFeedback {
                    gate: -0.25,
                    stretch: 3.0,
                    ..JointFeedback::NONE
                },
            },
            reset: Some(0.5),
        },
        ..Genome::EXAMPLE
    };
    let (genes, n) = g.genes(&layout);
    assert_eq!(Genome::from_genes(&genes[..n], &layout), Some(g));
    assert_eq!(
        Genome::from_genes(&genes[..12], &GeneLayout::OPEN_LOOP),
        Some(Genome::EXAMPLE)
    );
    assert_eq!(Genome::from_genes(&genes[..n - 1], &layout), None);
}

/// A gait file with feedback round-trips to the bit; one without stays without the field;
/// a gain out of range is refused naming it.
#[test]
fn gait_files_carry_the_feedback() {
    use gait::file::GaitFile;
    let mut g = Genome::EXAMPLE;
    g.feedback.joints.hip.gate = 0.5;
    g.feedback.joints.knee.stretch = -2.25;
    g.feedback.reset = Some(0.125);
    let file = GaitFile::new(g, Settings::default());
    let json = file.to_json();
    assert!(json.contains("\"feedback\""), "{json}");
    assert_eq!(GaitFile::from_json(&json).unwrap().genome, g);
    let open = GaitFile::new(Genome::EXAMPLE, Settings::default()).to_json();
    assert!(!open.contains("feedback"), "{open}");
    let bad = json.replace("\"gate\": 0.5", "\"gate\": 5.0");
    let e = GaitFile::from_json(&bad).unwrap_err().to_string();
    assert!(e.contains("hip.gate = 5"), "{e}");
}
