use gait::file::GaitFile;
use gait::{
    Coupling, EvolveConfig, GaitError, GaitProblem, Genome, InterLeg, LegsBox, MetricsSink, Model,
    Objective, Phase, Robot, RobotFile, SearchBox, Settings, Simulator,
};

const ONE_LEG: &str = include_str!("../../../robots/one-leg.toml");
const TWO_LEGS: &str = include_str!("../../../robots/two-legs.toml");
const TWO_LEGS_PHASE: &str = include_str!("../../../robots/two-legs-phase.toml");

/// The settings a robot file gives over the defaults.
fn settings_of(text: &str) -> Settings {
    let file = RobotFile::parse(text).unwrap();
    Settings {
        robot: file.robot,
        leg: file.geometry.unwrap_or_default(),
        ..Settings::default()
    }
}

fn two_leg_genome(phase: f64, coupling: f64) -> Genome {
    Genome {
        legs: InterLeg { phase, coupling },
        ..Genome::EXAMPLE
    }
}

#[test]
fn the_one_leg_robot_file_is_the_default_to_the_bit() {
    let settings = settings_of(ONE_LEG);
    assert_eq!(settings, Settings::default());
    assert!(settings.robot.is_one_leg());
    let a = Simulator::new(settings)
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    let b = Simulator::new(Settings::default())
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    assert_eq!(a.j1.to_bits(), b.j1.to_bits());
    assert_eq!(a.energy.to_bits(), b.energy.to_bits());
    // And a one-leg gait file has no robot in it: the files written before robots existed.
    let json = GaitFile::new(Genome::EXAMPLE, settings).to_json();
    assert!(
        !json.contains("robot") && !json.contains("\"legs\""),
        "{json}"
    );
}

#[test]
fn an_old_gait_file_loads_as_the_one_leg_robot() {
    let text = include_str!("../../../docs/reproduction/exp1_best.json");
    let gait = GaitFile::from_json(text).unwrap();
    assert!(gait.settings.robot.is_one_leg());
    assert_eq!(gait.genome.legs, InterLeg::NONE);
}

#[test]
fn the_robot_files_describe_their_genes() {
    let two = RobotFile::parse(TWO_LEGS).unwrap().robot;
    assert_eq!(two.legs().len(), 2);
    assert_eq!(two.legs()[0].name.as_str(), "front");
    assert_eq!(two.controller().phase, Phase::Evolved);
    assert_eq!(two.controller().coupling, Coupling::Synaptic);
    let phase_only = RobotFile::parse(TWO_LEGS_PHASE).unwrap().robot;
    assert_eq!(phase_only.leg_genes(), [true, false]);
    // The genome's genes follow from the robot: 12, then legs.phase (and legs.coupling).
    for (robot, names) in [
        (two, vec!["legs.phase", "legs.coupling"]),
        (phase_only, vec!["legs.phase"]),
        (Robot::ONE_LEG, vec![]),
    ] {
        let search_box = SearchBox {
            legs: LegsBox::for_robot(&robot),
            ..SearchBox::default()
        };
        let layout = search_box.layout();
        assert_eq!(layout.names().skip(12).collect::<Vec<_>>(), names);
        assert_eq!(GaitProblem::bounds_of(&search_box).len(), layout.len());
        let g = two_leg_genome(0.25, -0.5);
        let (genes, n) = g.genes(&layout);
        let back = Genome::from_genes(&genes[..n], &layout).unwrap();
        assert_eq!(back.legs.phase, if names.is_empty() { 0.0 } else { 0.25 });
    }
}

#[test]
fn bad_robot_files_say_what_is_wrong() {
    let three = format!("{TWO_LEGS}\n[[legs]]\nname = \"middle\"\nhip_x = 0.0\n");
    for (text, expected) in [
        (three.as_str(), "1 or 2 legs, not 3"),
        (
            &TWO_LEGS.replace("\"rear\"", "\"front\""),
            "two legs are named \"front\"",
        ),
        (
            &TWO_LEGS.replace("hip_x = -0.06", "hip_x = 5.0"),
            "legs.rear.hip_x = 5",
        ),
        (
            &TWO_LEGS.replace("phase = \"evolve\"", "phase = 1.5"),
            "controller.phase = 1.5",
        ),
        (
            &TWO_LEGS.replace("[\"hip\", \"knee\"]\n\n[[legs]]", "[\"hip\"]\n\n[[legs]]"),
            "legs.front.joints",
        ),
        (
            &TWO_LEGS[..TWO_LEGS.find("[controller]").unwrap()],
            "needs a [controller] table",
        ),
        (
            &ONE_LEG.replace("hip_x = 0.0", "hip_x = 0.1"),
            "a one-leg robot has its hip at x_b",
        ),
        ("legs = 3", "not a robot file"),
        (
            &TWO_LEGS.replace("knee = 2.5", "knee = -1.0"),
            "joint_max.knee = -1",
        ),
        (
            &TWO_LEGS.replace("knee = 2.5", "knee = 2.5\nankle = 1.0"),
            "not a robot file",
        ),
    ] {
        let e = RobotFile::parse(text).unwrap_err().to_string();
        assert!(e.contains(expected), "{expected:?} not in {e:?}");
    }
}

#[test]
fn two_legs_share_the_carriage_and_both_count_in_the_costs() {
    let settings = settings_of(TWO_LEGS_PHASE);
    let sim = Simulator::new(settings).unwrap();
    let g = two_leg_genome(0.5, 0.0);
    let mut trace = sim.trace_buffer();
    let costs = sim.rollout(&g, &mut trace).unwrap();
    assert!(trace.has_two_legs());
    // The trace sums the same costs, the second leg's energy included.
    let again = trace.costs(settings.energy_weight, settings.robot.joint_max());
    assert_eq!(again.j2.to_bits(), costs.j2.to_bits());
    // Deterministic, and the second leg's energy is in J2: more than one leg's.
    assert_eq!(sim.score(&g).unwrap(), costs);
    let one = Simulator::new(Settings::default())
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    assert!(
        costs.energy > 1.5 * one.energy,
        "{} vs {}",
        costs.energy,
        one.energy
    );
    // Both legs' samples: the same x_b, each foot on the ground when in stance.
    for i in 0..trace.len() {
        let s = trace.sample(i).unwrap();
        let second = s.second.unwrap();
        if second.stance {
            assert!(second.foot.y.abs() < 1e-9, "sample {i}: {}", second.foot.y);
        }
    }
}

#[test]
fn legs_half_a_period_apart_step_half_a_stride_apart() {
    // Identical CPGs, uncoupled: the rear leg's touchdowns come half a pulse period, the
    // stride, after the front's.
    let sim = Simulator::new(settings_of(TWO_LEGS_PHASE)).unwrap();
    for phase in [0.25, 0.5] {
        let mut sink = MetricsSink::default();
        sim.rollout(&two_leg_genome(phase, 0.0), &mut sink).unwrap();
        let m = sink.metrics();
        let second = m.second_leg.unwrap();
        let lag = second.phase_lag.unwrap();
        assert!((lag - phase).abs() < 0.02, "phase {phase}: lag {lag}");
        assert!(second.phase_locking > 0.99, "{second:?}");
        assert!(second.duty_factor > 0.0 && second.steps > 0, "{second:?}");
    }
}

#[test]
fn the_controller_decides_which_genes_count() {
    let phase_only = Simulator::new(settings_of(TWO_LEGS_PHASE)).unwrap();
    // Without coupling the weight gene is not read.
    let a = phase_only.score(&two_leg_genome(0.5, 0.0)).unwrap();
    let b = phase_only.score(&two_leg_genome(0.5, 0.7)).unwrap();
    assert_eq!(a, b);
    // With coupling it is, and changes the gait.
    let coupled = Simulator::new(settings_of(TWO_LEGS)).unwrap();
    let c = coupled.score(&two_leg_genome(0.5, 0.0)).unwrap();
    let d = coupled.score(&two_leg_genome(0.5, 0.3)).unwrap();
    assert_eq!(a, c, "zero weight is the uncoupled gait");
    assert_ne!(c, d);
    // Out of range: an error naming the gene.
    let e = coupled.score(&two_leg_genome(1.2, 0.0)).unwrap_err();
    assert!(
        matches!(
            e,
            GaitError::LegGene {
                gene: "legs.phase",
                ..
            }
        ),
        "{e}"
    );
    let e = coupled.score(&two_leg_genome(0.5, f64::NAN)).unwrap_err();
    assert!(e.to_string().contains("genome.legs.coupling"), "{e}");
}

#[test]
fn a_two_leg_gait_file_records_the_robot_and_round_trips() {
    let settings = settings_of(TWO_LEGS);
    let g = two_leg_genome(0.4375, -0.125);
    let file = GaitFile::new(g, settings);
    let json = file.to_json();
    assert!(
        json.contains("\"robot\"") && json.contains("\"front\"") && json.contains("\"synaptic\""),
        "{json}"
    );
    assert!(json.contains("\"joint_max\""), "{json}");
    let back = GaitFile::from_json(&json).unwrap();
    assert_eq!(back.settings, settings);
    assert_eq!(back.genome, g);
    assert_eq!(
        back.simulator().unwrap().score(&g).unwrap(),
        Simulator::new(settings).unwrap().score(&g).unwrap()
    );
}

fn dynamic_two_legs(duration: f64) -> Settings {
    Settings {
        model: Model::Dynamic,
        duration,
        ..settings_of(TWO_LEGS)
    }
}

/// Two legs on the kinetic model: the walker steps `dynamics::DynamicTwoLegs` on the CPGs'
/// commands (the trace's first and second leg are that model's, to the bit), the dynamic
/// columns are the first leg's, both legs count in the costs, and the one-sided rail is
/// refused.
#[test]
fn two_legs_walk_on_the_kinetic_model() {
    let settings = dynamic_two_legs(3.0);
    let sim = Simulator::new(settings).unwrap();
    assert!(sim.is_dynamic());
    let g = two_leg_genome(0.5, 0.2);
    let mut trace = sim.trace_buffer();
    let costs = sim.rollout(&g, &mut trace).unwrap();
    assert!(trace.is_dynamic() && trace.has_two_legs());
    assert_eq!(
        trace.costs(settings.energy_weight, settings.robot.joint_max()),
        costs
    );
    assert_eq!(sim.score(&g).unwrap(), costs);
    // The model itself on the trace's commands.
    let bench = settings.bench();
    let hips = [0.06, -0.06];
    let mut legs = dynamics::DynamicTwoLegs::new(
        (),
        &bench,
        hips,
        settings.dt,
        dynamics::substeps_for(settings.dt),
    )
    .unwrap();
    let (mut stance, mut second_stance) = (0, 0);
    let (mut energy, mut first_energy) = (0.0, 0.0);
    for k in 0..trace.len() {
        let s = trace.sample(k).unwrap();
        let second = s.second.unwrap();
        if k > 0 {
            let [a, b] = legs.step([
                (s.commanded.hip, s.commanded.knee),
                (second.commanded.hip, second.commanded.knee),
            ]);
            let d = s.dynamic.unwrap();
            assert_eq!(d.normal.to_bits(), a.normal.to_bits(), "sample {k}");
            assert_eq!(d.dx_b.to_bits(), a.v[0].to_bits());
            assert_eq!(d.torque.knee.to_bits(), a.torque[1].to_bits());
            assert_eq!((s.stance, second.stance), (a.stance, b.stance));
        }
        let q = legs.q();
        assert_eq!(s.x_b.to_bits(), q[0].to_bits(), "sample {k}");
        assert_eq!(
            [
                s.angles.hip,
                s.angles.knee,
                second.angles.hip,
                second.angles.knee
            ],
            [q[1], q[2], q[3], q[4]]
        );
        let [(xa, ya), (xb, yb)] = legs.feet();
        assert_eq!((s.foot.x, s.foot.y), (xa, ya));
        assert_eq!((second.foot.x, second.foot.y), (xb, yb));
        stance += usize::from(s.stance);
        second_stance += usize::from(second.stance);
        if k > 0 {
            let leg = s.angles.hip * s.angles.hip + s.angles.knee * s.angles.knee;
            let other =
                second.angles.hip * second.angles.hip + second.angles.knee * second.angles.knee;
            energy += leg + other;
            first_energy += leg;
        }
    }
    assert!(
        stance > 100 && second_stance > 100,
        "{stance} {second_stance}"
    );
    assert!(costs.distance.abs() > 1e-3, "{costs:?}");
    // The energy is both legs' (the body counted once, in J1 and the distance).
    assert!(
        (costs.energy - energy).abs() <= 1e-9 * energy,
        "{} vs {energy}",
        costs.energy
    );
    assert!(costs.energy > 1.2 * first_energy);
    let sum_x_b: f64 = trace.x_b()[1..].iter().sum();
    assert!((costs.j1 + sum_x_b).abs() <= 1e-9 * sum_x_b.abs().max(1.0));
    // The one-sided rail has no two-leg model.
    let mut bench = settings.bench();
    bench.carriage.one_sided = true;
    let e = Simulator::new(settings.with_bench(bench)).unwrap_err();
    assert_eq!(e, GaitError::TwoLegsOneSided);
    assert!(e.to_string().contains("one_sided"), "{e}");
}

/// On the kinetic model the batched path scores two legs genome by genome, as the scalar
/// rollout does, to the bit.
#[test]
fn two_leg_dynamic_batches_score_as_the_scalar_path() {
    let sim = Simulator::new(dynamic_two_legs(1.0)).unwrap();
    let genomes: Vec<Genome> = (0..3)
        .map(|i| two_leg_genome(0.2 * i as f64, 0.1 * i as f64))
        .collect();
    let scalar: Vec<_> = genomes.iter().map(|g| sim.score(g)).collect();
    let kernel = gait::Kernel::all_available().last().unwrap();
    let mut out = vec![Err(GaitError::TwoLegsOneSided); genomes.len()];
    sim.score_batch(kernel, &genomes, &mut out);
    assert_eq!(out, scalar);
}

#[test]
fn an_evolution_of_two_legs_searches_the_robots_genes() {
    let settings = Settings {
        duration: 2.0,
        ..settings_of(TWO_LEGS)
    };
    let mut config = EvolveConfig {
        settings,
        ..EvolveConfig::default()
    };
    // The box must search what the robot evolves.
    let e = config.validate().unwrap_err();
    assert!(e.to_string().contains("search_box.legs"), "{e}");
    config.search_box.legs = LegsBox::for_robot(&settings.robot);
    config.validate().unwrap();
    let problem = GaitProblem::new(settings, &config.search_box, Objective::J1, true).unwrap();
    let names: Vec<_> = problem.layout().names().collect();
    assert_eq!(&names[12..], ["legs.phase", "legs.coupling"]);
}

#[test]
fn two_leg_batches_score_as_the_scalar_path_on_every_kernel() {
    let fed = gait::JointFeedback {
        gate: 0.3,
        load: 0.2,
        ..gait::JointFeedback::NONE
    };
    let feedback = gait::Feedback {
        joints: gait::Joints {
            hip: fed,
            knee: fed,
        },
        reset: Some(0.1),
    };
    for robot in [TWO_LEGS, TWO_LEGS_PHASE] {
        let settings = Settings {
            duration: 3.0,
            ..settings_of(robot)
        };
        let sim = Simulator::new(settings).unwrap();
        let mut genomes: Vec<Genome> = (0..11)
            .map(|i| two_leg_genome(0.09 * i as f64, 0.4 - 0.08 * i as f64))
            .collect();
        // Closed loop in some lanes, and a lane that fails validation.
        genomes[3].feedback = feedback;
        genomes[7].feedback = feedback;
        genomes[5].legs.phase = 2.0;
        let scalar: Vec<_> = genomes
            .iter()
            .map(|g| sim.rollout_portable(g, ()))
            .collect();
        for kernel in gait::Kernel::all_available() {
            let mut out = vec![Err(GaitError::TwoLegsOneSided); genomes.len()];
            sim.score_batch(kernel, &genomes, &mut out);
            for (i, (b, s)) in out.iter().zip(&scalar).enumerate() {
                match (b, s) {
                    (Ok(b), Ok(s)) => {
                        assert_eq!(b.j1.to_bits(), s.j1.to_bits(), "{kernel:?} lane {i}");
                        assert_eq!(
                            b.energy.to_bits(),
                            s.energy.to_bits(),
                            "{kernel:?} lane {i}"
                        );
                        assert_eq!(
                            b.violation.to_bits(),
                            s.violation.to_bits(),
                            "{kernel:?} lane {i}"
                        );
                        assert_eq!(
                            b.distance.to_bits(),
                            s.distance.to_bits(),
                            "{kernel:?} lane {i}"
                        );
                    }
                    (b, s) => assert_eq!(b, s, "{kernel:?} lane {i}"),
                }
            }
        }
    }
}

/// The bounded one-leg robot: the example gait with its knee bound below the knee's peak.
fn bounded_one_leg(model: Model, knee_max: f64) -> Settings {
    let mut settings = Settings {
        model,
        duration: 2.0,
        robot: Robot::ONE_LEG
            .with_joint_max(gait::JointAngles::new(10.0, knee_max))
            .unwrap(),
        ..Settings::default()
    };
    if model == Model::Dynamic {
        settings.bench = Some(dynamics::Bench::NOMINAL);
    }
    settings
}

#[test]
fn the_robot_files_bound_the_joints() {
    let two = RobotFile::parse(TWO_LEGS).unwrap().robot;
    assert_eq!(
        two.joint_max(),
        Some(gait::JointAngles::new(core::f64::consts::FRAC_PI_2, 2.5))
    );
    assert_eq!(Robot::ONE_LEG.joint_max(), None);
    assert_eq!(RobotFile::parse(ONE_LEG).unwrap().robot.joint_max(), None);
}

/// A joint bound adds `max(0, theta - theta_max)` per sample to the violation and changes
/// nothing else; a bound the gait never reaches changes no bit.
#[test]
fn a_joint_bound_counts_each_sample_past_it_as_violation() {
    let free = Simulator::new(Settings {
        duration: 2.0,
        ..Settings::default()
    })
    .unwrap();
    let mut trace = free.trace_buffer();
    let unbounded = free.rollout(&Genome::EXAMPLE, &mut trace).unwrap();
    assert!(unbounded.feasible());
    let knees: Vec<f64> = (1..trace.len())
        .map(|i| trace.sample(i).unwrap().angles.knee)
        .collect();
    let peak = knees.iter().copied().fold(f64::MIN, f64::max);
    let bound = 0.8 * peak;
    let expected: f64 = knees.iter().map(|k| (k - bound).max(0.0)).sum();
    let bounded = Simulator::new(bounded_one_leg(Model::Kinematic, bound))
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    assert!(!bounded.feasible());
    assert!(
        (bounded.violation - expected).abs() <= 1e-12 * expected,
        "{} vs {expected}",
        bounded.violation
    );
    assert_eq!(bounded.j1.to_bits(), unbounded.j1.to_bits());
    assert_eq!(bounded.energy.to_bits(), unbounded.energy.to_bits());
    // The trace read back sums the same violation with the robot's bound.
    let bounded_settings = bounded_one_leg(Model::Kinematic, bound);
    assert_eq!(
        trace
            .costs(1.0, bounded_settings.robot.joint_max())
            .violation
            .to_bits(),
        bounded.violation.to_bits()
    );
    let loose = Simulator::new(bounded_one_leg(Model::Kinematic, 1.01 * peak))
        .unwrap()
        .score(&Genome::EXAMPLE)
        .unwrap();
    assert_eq!(loose, unbounded);
}

/// The batched kernels apply the bound as the scalar path does, on both models.
#[test]
fn bounded_batches_score_as_the_scalar_path_on_every_kernel() {
    for model in [Model::Kinematic, Model::Dynamic] {
        let genomes: Vec<Genome> = (0..9)
            .map(|i| {
                let mut g = Genome::EXAMPLE;
                g.knee.a *= 0.6 + 0.1 * i as f64;
                g
            })
            .collect();
        // The bound at the median of the genomes' knee peaks, so that it binds in some lanes.
        let free = Simulator::new(Settings {
            robot: Robot::ONE_LEG,
            ..bounded_one_leg(model, 1.0)
        })
        .unwrap();
        let mut peaks: Vec<f64> = genomes
            .iter()
            .map(|g| {
                let mut trace = free.trace_buffer();
                free.rollout(g, &mut trace).unwrap();
                (1..trace.len())
                    .map(|i| trace.sample(i).unwrap().angles.knee)
                    .fold(f64::MIN, f64::max)
            })
            .collect();
        peaks.sort_by(f64::total_cmp);
        let sim = Simulator::new(bounded_one_leg(model, peaks[peaks.len() / 2])).unwrap();
        let scalar: Vec<_> = genomes
            .iter()
            .map(|g| sim.rollout_portable(g, ()))
            .collect();
        assert!(
            scalar
                .iter()
                .any(|c| c.as_ref().is_ok_and(|c| !c.feasible()))
                && scalar
                    .iter()
                    .any(|c| c.as_ref().is_ok_and(|c| c.feasible())),
            "{model:?}: the bound should bind on some genomes and not on others: {scalar:?}"
        );
        for kernel in gait::Kernel::all_available() {
            let mut out = vec![Err(GaitError::TwoLegsOneSided); genomes.len()];
            sim.score_batch(kernel, &genomes, &mut out);
            for (i, (b, s)) in out.iter().zip(&scalar).enumerate() {
                let (b, s) = (b.as_ref().unwrap(), s.as_ref().unwrap());
                assert_eq!(
                    b.violation.to_bits(),
                    s.violation.to_bits(),
                    "{model:?} {kernel:?} lane {i}"
                );
                assert_eq!(
                    b.j1.to_bits(),
                    s.j1.to_bits(),
                    "{model:?} {kernel:?} lane {i}"
                );
            }
        }
    }
}
