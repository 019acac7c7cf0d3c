use ga::Strategy as _;
use gait::limits::{GENE_LIMITS, MAX_GENERATIONS, MAX_STEPS};
use gait::{ConfigError, EvolveConfig, GaitError, Genome, JointGenes, Settings, Simulator};
use proptest::prelude::*;

/// A value spread over many decades: `sign · 10^e`, `e` in `[lo, hi]`.
fn decades(lo: f64, hi: f64, signed: bool) -> impl Strategy<Value = f64> {
    (lo..hi, any::<bool>()).prop_map(move |(e, neg)| {
        let x = 10f64.powf(e);
        if signed && neg { -x } else { x }
    })
}

/// Genes anywhere within (and a little past) the gene limits, on log scales.
fn joint() -> impl Strategy<Value = JointGenes> {
    (
        decades(-4.0, 3.2, true),
        decades(-4.0, 3.2, false),
        decades(-7.0, 6.2, false),
        decades(-7.0, 6.2, false),
        decades(-4.0, 3.2, true),
        prop_oneof![Just(0.0), decades(-4.0, 6.2, false)],
    )
        .prop_map(|(a, a_f, tau_s, tau_m, sigma_f, sigma_s)| JointGenes {
            a,
            a_f,
            tau_s,
            tau_m,
            sigma_f,
            sigma_s,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Every genome the simulator accepts runs to the end with finite costs: what would
    /// diverge or overflow is refused up front, naming a gene.
    #[test]
    fn an_accepted_genome_never_diverges(hip in joint(), knee in joint()) {
        let sim = Simulator::new(Settings { duration: 2.0, ..Settings::default() }).unwrap();
        let genome = Genome {
            cpg: gait::CpgKind::RowatSelverston,
            hip,
            knee,
            feedback: gait::Feedback::NONE,
            legs: gait::InterLeg::NONE,
        };
        match sim.cpg(&genome) {
            Ok(_) => {
                let costs = sim.score(&genome);
                prop_assert!(costs.is_ok(), "{genome:?}: {costs:?}");
                let c = costs.unwrap();
                for x in [c.j1, c.j2, c.energy, c.violation, c.distance] {
                    prop_assert!(x.is_finite(), "{genome:?}: {c:?}");
                }
            }
            Err(e) => {
                let named = matches!(
                    e,
                    GaitError::GeneOutOfRange { .. }
                        | GaitError::Stiff { .. }
                        | GaitError::Gene { .. }
                );
                prop_assert!(named, "{e}");
                prop_assert!(e.to_string().starts_with("genome."), "{e}");
            }
        }
    }

    /// No settings that pass validation ask for more than `MAX_STEPS` steps.
    #[test]
    fn valid_settings_stay_within_the_step_limit(
        duration in decades(-4.0, 18.0, false),
        dt in decades(-9.0, 0.0, false),
    ) {
        let settings = Settings { duration, dt, pulse_period: dt, pulse_width: 0.0, ..Settings::default() };
        if let Ok(steps) = settings.validate() {
            prop_assert!(steps <= MAX_STEPS && steps as f64 * dt <= duration * (1.0 + 1e-9));
        }
        if duration / dt > MAX_STEPS as f64 + 1.0 {
            prop_assert!(settings.validate().is_err());
        }
    }

    /// No evolve configuration that passes validation asks for more than the limits: its
    /// optimiser asks for at most `MAX_POPULATION` genomes of rollouts of at most
    /// `MAX_STEPS`, for at most `MAX_GENERATIONS` generations.
    #[test]
    fn valid_configurations_stay_within_the_limits(
        pop in (0.0f64..13.0).prop_map(|e| 10f64.powf(e) as usize),
        generations in prop_oneof![Just(None), (0.0f64..8.0).prop_map(|e| Some(10f64.powf(e) as u64))],
        duration in decades(-3.0, 9.0, false),
        cma in any::<bool>(),
    ) {
        let mut config = EvolveConfig::default();
        if cma {
            config.strategy = ga::StrategyConfig::CmaEs(ga::CmaEsConfig::default());
        }
        config.set_population(pop);
        config.stop.max_generations = generations;
        config.settings.duration = duration;
        if config.validate().is_ok() {
            prop_assert!(pop <= ga::MAX_POPULATION);
            prop_assert!(generations.is_some_and(|g| g <= MAX_GENERATIONS));
            prop_assert!(config.settings.validate().unwrap() <= MAX_STEPS);
            let mut strategy = config.strategy(1).unwrap();
            prop_assert!(strategy.ask().len() <= ga::MAX_POPULATION);
        } else {
            let within = (2..=ga::MAX_POPULATION).contains(&pop)
                && generations.is_some_and(|g| g <= MAX_GENERATIONS)
                && (duration / 1e-3 - (duration / 1e-3).round()).abs() > 1e-6;
            // A configuration within every limit is refused only for its duration (not a
            // whole number of steps, or too long).
            if within {
                prop_assert!(matches!(config.validate(), Err(ConfigError::Gait(_))));
            }
        }
    }
}

#[test]
fn each_limit_names_its_field() {
    let err = |s: Settings| s.validate().unwrap_err().to_string();
    let long = err(Settings {
        duration: 1e7,
        ..Settings::default()
    });
    assert!(long.starts_with("settings.duration = 10000000 s"), "{long}");
    let tiny_dt = err(Settings {
        dt: 1e-300,
        ..Settings::default()
    });
    assert!(tiny_dt.starts_with("settings.dt = "), "{tiny_dt}");
    let weight = err(Settings {
        energy_weight: 1e308,
        ..Settings::default()
    });
    assert!(weight.starts_with("settings.energy_weight = "), "{weight}");
    let mut leg = Settings::default();
    leg.leg.l1 = 1e308;
    assert!(err(leg).starts_with("settings.leg.l1 = "));

    let sim = Simulator::new(Settings::default()).unwrap();
    for (i, limit) in GENE_LIMITS.iter().enumerate() {
        let mut g = Genome::EXAMPLE.to_array();
        g[6 + i] = 1e308;
        let e = sim.cpg(&Genome::from_array(g)).unwrap_err().to_string();
        let field = format!("genome.knee.{} = ", limit.name);
        assert!(e.starts_with(&field), "{e}");
    }

    let mut config = EvolveConfig::default();
    config.set_population(1_000_000_000_000);
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("population = 1000000000000 is too large"),
        "{e}"
    );
    let mut config = EvolveConfig::default();
    config.stop.max_generations = None;
    let e = config.validate().unwrap_err().to_string();
    assert!(e.starts_with("stop.max_generations = none"), "{e}");
    let mut config = EvolveConfig::default();
    config.search_box.hip.A.max = 1e308;
    let e = config.validate().unwrap_err().to_string();
    assert!(e.starts_with("search_box.hip.A.max = "), "{e}");
    // An inverted range is refused before the optimiser sees it, named by the kind's gene.
    let mut config = EvolveConfig::default();
    config.search_box.hip.tau_m.min = 0.5;
    config.search_box.hip.tau_m.max = 0.2;
    let err = config.validate().unwrap_err();
    let e = err.to_string();
    assert!(
        e.starts_with("search_box.hip.tau_m = 0.5..0.2 on a log scale: give min <= max"),
        "{e}"
    );
    assert!(matches!(
        err,
        ConfigError::SearchBoxRange {
            gene: "hip.tau_m",
            ..
        }
    ));
    let mut config = EvolveConfig {
        search_box: gait::SearchBox::for_cpg(gait::CpgKind::Matsuoka),
        ..EvolveConfig::default()
    };
    config.search_box.hip.tau_m.min = 0.5; // the fourth gene: Matsuoka's beta
    config.search_box.hip.tau_m.max = 0.2;
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("search_box.hip.beta = 0.5..0.2: give min <= max"),
        "{e}"
    );
    // A bound the optimiser refuses names its gene by field, not by index (CLI and Python).
    let ga = ga::GaError::InvertedBound {
        gene: 3,
        min: 0.5,
        max: 0.2,
    };
    assert_eq!(
        gait::ga_error_field(&ga).as_deref(),
        Some("search_box.hip.tau_m")
    );
    assert!(
        gait::describe_ga_error(&ga)
            .starts_with("bound of search_box.hip.tau_m has min = 0.5 > max = 0.2")
    );
}

#[test]
fn costs_and_strategies_are_named_once() {
    use gait::Objective;
    for cost in Objective::ALL {
        assert_eq!(Objective::from_name(cost.name()), Some(cost));
        // the name is the configuration's (TOML, JSON)
        let json = serde_json::to_string(&EvolveConfig {
            cost,
            ..EvolveConfig::default()
        })
        .unwrap();
        assert!(
            json.starts_with(&format!("{{\"cost\":\"{}\",", cost.name())),
            "{json}"
        );
        let config = EvolveConfig {
            strategy: gait::strategy_config(cost.default_strategy()),
            ..EvolveConfig::default()
        };
        assert_eq!(config.strategy_name(), cost.default_strategy().name());
    }
    assert_eq!(Objective::from_name("J2"), Some(Objective::J2));
    assert_eq!(Objective::from_name("j3"), None);
    assert_eq!(
        gait::strategy_config(ga::StrategyKind::Nsga2),
        ga::StrategyConfig::Nsga2(gait::nsga2_config())
    );
}

#[test]
fn a_checkpoint_must_belong_to_its_configuration() {
    let config = EvolveConfig::default();
    let mut strategy = config.strategy(3).unwrap();
    strategy.ask();
    assert_eq!(config.validate_strategy(&strategy), Ok(()));
    // Three genes: not a gait's optimiser.
    let three = ga::StrategyConfig::default()
        .build(vec![ga::Bound::linear(0.0, 1.0); 3], 3)
        .unwrap();
    let e = config.validate_strategy(&three).unwrap_err().to_string();
    assert!(e.contains("3 genes but a gait has 12"), "{e}");
    // Another search box.
    let mut other = config.clone();
    other.search_box.knee.A.max = 1.0;
    let e = other.validate_strategy(&strategy).unwrap_err().to_string();
    assert!(e.contains("search_box"), "{e}");
    // Another kind of optimiser.
    let mut cma = config.clone();
    cma.strategy = ga::StrategyConfig::CmaEs(ga::CmaEsConfig::default());
    let e = cma.validate_strategy(&strategy).unwrap_err().to_string();
    assert!(e.contains("cma_es"), "{e}");
}

/// How many generated checkpoints passed validation (the property must not be vacuous).
static VALID_CHECKPOINTS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

#[test]
fn some_generated_checkpoints_are_valid() {
    valid_checkpoints_stay_within_the_limits();
    assert!(VALID_CHECKPOINTS.load(std::sync::atomic::Ordering::Relaxed) >= 3);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// No checkpoint that passes validation asks for more than the limits, whatever its
    /// configuration and its optimiser's own settings say.
    #[test]
    fn valid_checkpoints_stay_within_the_limits(
        pop in prop_oneof![3u64..200, (0.0f64..13.0).prop_map(|e| 10f64.powf(e) as u64)],
        other_pop in prop_oneof![Just(None), (0.0f64..13.0).prop_map(|e| Some(10f64.powf(e) as u64))],
        generations in prop_oneof![Just(None), Just(Some(100)), (0.0f64..8.0).prop_map(|e| Some(10f64.powf(e) as u64))],
        duration in prop_oneof![Just(2.0), decades(-3.0, 9.0, false)],
    ) {
        let inner_pop = other_pop.unwrap_or(pop);
        let config = EvolveConfig {
            settings: Settings { duration: 0.05, pulse_period: 0.01, pulse_width: 0.002, ..Settings::default() },
            ..EvolveConfig::default()
        };
        let mut strategy = config.strategy(2).unwrap();
        strategy.ask();
        let json = gait::RunCheckpoint::new(2, Vec::new(), config, strategy).to_json().unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["config"]["strategy"]["population"] = pop.into();
        v["optimizer"]["strategy"]["ga"]["config"]["population"] = inner_pop.into();
        v["config"]["stop"]["max_generations"] = generations.into();
        v["config"]["settings"]["duration"] = duration.into();
        let Ok(state) = gait::RunCheckpoint::from_json(&v.to_string()) else {
            return Ok(());
        };
        if let Ok(mut run) = state.validate() {
            VALID_CHECKPOINTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            prop_assert!(pop as usize <= ga::MAX_POPULATION && pop == inner_pop);
            prop_assert!(generations.is_some_and(|g| g <= MAX_GENERATIONS));
            prop_assert!(run.config.settings.validate().unwrap() <= MAX_STEPS);
            prop_assert!(run.strategy.ask().len() <= ga::MAX_POPULATION);
        }
    }
}

/// A dynamic-model configuration (issue 26's F1, F2: the randomised benches are checked
/// before any is drawn).
fn dynamic_config() -> EvolveConfig {
    let mut config = EvolveConfig {
        settings: Settings::for_model(gait::Model::Dynamic),
        ..EvolveConfig::default()
    };
    config.settings.duration = 1.0;
    config
}

#[test]
fn too_many_randomised_benches_are_refused_before_any_is_drawn() {
    // A billion benches took minutes to draw and then aborted on an 8 GiB allocation.
    let mut config = dynamic_config();
    config.randomize.benches = 1_000_000_000;
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("randomize.benches = 1000000000: at most 64"),
        "{e}"
    );
    // The problem refuses it too, before drawing.
    let problem = gait::GaitProblem::new(
        config.settings,
        &config.search_box,
        gait::Objective::J1,
        true,
    )
    .unwrap();
    assert!(matches!(
        problem.with_randomized_benches(&config.randomize),
        Err(GaitError::TooManyBenches {
            benches: 1_000_000_000
        })
    ));
    assert!(gait::robust::Randomize::check_benches(64).is_ok());
    // And a resumed checkpoint's.
    let fine = dynamic_config();
    let strategy = fine.strategy(1).unwrap();
    let mut checkpoint = gait::RunCheckpoint::new(1, Vec::new(), fine, strategy);
    checkpoint.config.randomize.benches = usize::MAX;
    let e = checkpoint.validate().unwrap_err().to_string();
    assert!(e.starts_with("randomize.benches = "), "{e}");
}

#[test]
fn bad_randomise_ranges_name_the_configurations_field() {
    type Spoil = (&'static str, fn(&mut dynamics::BenchRanges));
    let cases: [Spoil; 6] = [
        ("randomize.ranges.servo_kp = 3 must be at least", |r| {
            r.servo_kp = [30.0, 3.0]
        }),
        (
            "randomize.ranges.carriage_viscous = NaN must be within",
            |r| r.carriage_viscous = [f64::NAN, 1.0],
        ),
        // Was `settings.bench.contact.friction = -0.9076…`, a drawn value.
        (
            "randomize.ranges.contact_friction = -2 must be within",
            |r| r.contact_friction = [-2.0, 1.0],
        ),
        // Made every evaluation NaN, and the run still wrote a best gait.
        (
            "randomize.ranges.contact_friction = 1e308 must be within [0, 10]",
            |r| r.contact_friction = [0.0, 1e308],
        ),
        (
            "randomize.ranges.servo_frame = 0.00101: each frame must be a whole number",
            |r| r.servo_frame = [0.00101, 0.02],
        ),
        ("randomize.ranges.servo_kp = 0 must be", |r| {
            r.servo_kp = [0.0, 3.0]
        }),
    ];
    for (want, spoil) in cases {
        let mut config = dynamic_config();
        config.randomize.benches = 4;
        spoil(&mut config.randomize.ranges);
        let e = config.validate().unwrap_err().to_string();
        assert!(e.starts_with(want), "{e}");
        // The same from a checkpoint.
        let mut fine = dynamic_config();
        fine.randomize.benches = 4;
        let strategy = fine.strategy(1).unwrap();
        let mut checkpoint = gait::RunCheckpoint::new(1, Vec::new(), fine, strategy);
        spoil(&mut checkpoint.config.randomize.ranges);
        let e = checkpoint.validate().unwrap_err().to_string();
        assert!(e.starts_with(want), "{e}");
    }
}

#[test]
fn an_inverted_feedback_range_names_its_field_and_floats_print_short() {
    let mut config = EvolveConfig::default();
    config.search_box.feedback = gait::FeedbackBox::with_laws(&["load"]).unwrap();
    config.search_box.feedback.hip.load = Some(gait::GeneRange::linear(1.0, -1.0));
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("search_box.feedback.hip.load = 1..-1: give min <= max"),
        "{e}"
    );
    // 1e308 as 1e308, not 309 digits.
    let mut config = EvolveConfig::default();
    config.search_box.hip.A.max = 1e308;
    let e = config.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("search_box.hip.A.max = 1e308 is outside [-1000, 1000]"),
        "{e}"
    );
    let mut settings = Settings::for_model(gait::Model::Dynamic);
    let mut bench = dynamics::Bench::NOMINAL;
    bench.contact.stiffness = 1e308;
    settings.bench = Some(bench);
    let e = Simulator::new(settings).unwrap_err().to_string();
    assert!(
        e.starts_with("settings.bench.contact.stiffness = 1e308 must be within (0, 1e8] N/m"),
        "{e}"
    );
}
