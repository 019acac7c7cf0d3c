//! Bad configurations and misuse give typed errors (never panics), NaN
//! evaluations are ranked worst and counted, and the stop criteria stop.

use core::ops::ControlFlow;

use crate::common::*;
use ga::test_problems::Sphere;
use ga::{
    AnyStrategy, Bound, CmaEs, CmaEsConfig, ConstraintHandling, Crossover, Evaluation, Ga,
    GaConfig, GaError, GenerationStats, Individual, Mutation, Problem, RunOptions, Selection,
    StopCriteria, StopReason, Strategy, StrategyConfig, StrategyKind,
};

fn ga_err(config: GaConfig) -> GaError {
    Ga::new(config, vec![Bound::linear(0.0, 1.0); 3], 0).expect_err("config must be rejected")
}

fn cma_err(config: CmaEsConfig) -> GaError {
    CmaEs::new(config, vec![Bound::linear(0.0, 1.0); 3], 0).expect_err("config must be rejected")
}

fn invalid_name(err: &GaError) -> &'static str {
    match err {
        GaError::InvalidParameter { name, .. } => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn bad_bounds() {
    let build = |b: Vec<Bound>| Ga::new(GaConfig::default(), b, 0).expect_err("bad bounds");
    assert_eq!(build(vec![]), GaError::EmptyBounds);
    assert!(matches!(
        build(vec![Bound::linear(0.0, 1.0), Bound::linear(f64::NAN, 1.0)]),
        GaError::NonFiniteBound { gene: 1, .. }
    ));
    assert!(matches!(
        build(vec![Bound::linear(0.0, f64::INFINITY)]),
        GaError::NonFiniteBound { gene: 0, .. }
    ));
    let inverted = build(vec![Bound::linear(2.0, 1.0)]);
    assert_eq!(
        inverted,
        GaError::InvertedBound {
            gene: 0,
            min: 2.0,
            max: 1.0
        }
    );
    assert!(
        inverted.to_string().contains("min must be <= max"),
        "{inverted}"
    );
    assert_eq!(
        build(vec![Bound::log(0.0, 1.0)]),
        GaError::NonPositiveLogBound { gene: 0, min: 0.0 }
    );
    // The same checks guard CMA-ES.
    let cma = CmaEs::new(CmaEsConfig::default(), vec![Bound::log(-1.0, 1.0)], 0);
    assert!(matches!(cma, Err(GaError::NonPositiveLogBound { .. })));
}

#[test]
fn bad_ga_settings() {
    let d = GaConfig::default;
    assert_eq!(
        ga_err(GaConfig {
            population: 1,
            elitism: 0,
            ..d()
        }),
        GaError::PopulationTooSmall { population: 1 }
    );
    assert_eq!(
        ga_err(GaConfig { elitism: 50, ..d() }),
        GaError::ElitismTooLarge {
            elitism: 50,
            population: 50
        }
    );
    let t0 = GaConfig {
        selection: Selection::Tournament { size: 0 },
        ..d()
    };
    assert_eq!(
        ga_err(t0),
        GaError::TournamentSize {
            size: 0,
            population: 50
        }
    );
    let t51 = GaConfig {
        selection: Selection::Tournament { size: 51 },
        ..d()
    };
    assert_eq!(
        ga_err(t51),
        GaError::TournamentSize {
            size: 51,
            population: 50
        }
    );

    let cases: Vec<(GaConfig, &str)> = vec![
        (
            GaConfig {
                crossover_probability: f64::NAN,
                ..d()
            },
            "crossover_probability",
        ),
        (
            GaConfig {
                crossover_probability: 1.5,
                ..d()
            },
            "crossover_probability",
        ),
        (
            GaConfig {
                mutation_probability: Some(-0.1),
                ..d()
            },
            "mutation_probability",
        ),
        (
            GaConfig {
                mutation_probability: Some(f64::NAN),
                ..d()
            },
            "mutation_probability",
        ),
        (
            GaConfig {
                crossover: Crossover::Sbx { eta: f64::NAN },
                ..d()
            },
            "crossover.eta",
        ),
        (
            GaConfig {
                crossover: Crossover::Blx { alpha: -1.0 },
                ..d()
            },
            "crossover.alpha",
        ),
        (
            GaConfig {
                mutation: Mutation::Polynomial { eta: f64::INFINITY },
                ..d()
            },
            "mutation.eta",
        ),
        (
            GaConfig {
                mutation: Mutation::Gaussian { sigma: 0.0 },
                ..d()
            },
            "mutation.sigma",
        ),
        (
            GaConfig {
                constraints: ConstraintHandling::Penalty { weight: f64::NAN },
                ..d()
            },
            "constraints.weight",
        ),
    ];
    for (config, name) in cases {
        let err = ga_err(config);
        assert_eq!(invalid_name(&err), name);
        assert!(
            err.to_string().contains("expected"),
            "message should say what is valid: {err}"
        );
    }
}

#[test]
fn bad_cmaes_settings() {
    let d = CmaEsConfig::default;
    assert_eq!(
        cma_err(CmaEsConfig {
            population: Some(1),
            ..d()
        }),
        GaError::PopulationTooSmall { population: 1 }
    );
    assert_eq!(
        invalid_name(&cma_err(CmaEsConfig {
            initial_sigma: 0.0,
            ..d()
        })),
        "initial_sigma"
    );
    assert_eq!(
        invalid_name(&cma_err(CmaEsConfig {
            initial_sigma: f64::NAN,
            ..d()
        })),
        "initial_sigma"
    );
    assert_eq!(
        invalid_name(&cma_err(CmaEsConfig {
            population_growth: 0.5,
            ..d()
        })),
        "population_growth"
    );
    assert_eq!(
        invalid_name(&cma_err(CmaEsConfig { tol_x: -1.0, ..d() })),
        "tol_x"
    );
    assert_eq!(
        invalid_name(&cma_err(CmaEsConfig {
            tol_fun: f64::INFINITY,
            ..d()
        })),
        "tol_fun"
    );
}

#[test]
fn bad_run_options_and_protocol() {
    let problem = Sphere::new(3);
    let mut s = ga(10).build(problem.bounds().to_vec(), 0).expect("build");
    let run = |s: &mut AnyStrategy, options: RunOptions| s.run(&problem, &options, &mut ());
    assert_eq!(
        run(
            &mut s,
            RunOptions {
                threads: 0,
                ..RunOptions::default()
            }
        ),
        Err(GaError::ZeroThreads)
    );
    assert_eq!(
        run(
            &mut s,
            RunOptions {
                threads: 2,
                chunk_size: Some(0),
                ..RunOptions::default()
            }
        ),
        Err(GaError::ZeroChunkSize)
    );
    let never = StopCriteria {
        max_generations: None,
        max_evaluations: None,
        target_cost: None,
        stagnation_generations: None,
        max_wall_time_s: None,
    };
    assert_eq!(
        run(
            &mut s,
            RunOptions {
                stop: never,
                ..RunOptions::default()
            }
        ),
        Err(GaError::NoStopCriterion)
    );
    let nan_target = StopCriteria {
        target_cost: Some(f64::NAN),
        ..StopCriteria::default()
    };
    assert!(matches!(
        run(
            &mut s,
            RunOptions {
                stop: nan_target,
                ..RunOptions::default()
            }
        ),
        Err(GaError::InvalidParameter {
            name: "stop.target_cost",
            ..
        })
    ));
    let wrong_dim = Sphere::new(4);
    assert_eq!(
        s.run(&wrong_dim, &RunOptions::default(), &mut ()),
        Err(GaError::DimensionMismatch {
            expected: 3,
            got: 4
        })
    );

    // ask/tell protocol.
    assert_eq!(s.tell(&[]).map(|_| ()), Err(GaError::NothingAsked));
    let n = s.ask().len();
    assert_eq!(
        s.tell(&vec![Evaluation::new(1.0); n + 1]).map(|_| ()),
        Err(GaError::WrongEvaluationCount {
            expected: n,
            got: n + 1
        })
    );
    // The batch is still pending after a rejected tell.
    assert!(s.tell(&vec![Evaluation::new(1.0); n]).is_ok());
    assert_eq!(s.generation(), 1);
}

#[test]
fn bad_checkpoints() {
    let err = AnyStrategy::from_json("{not json").expect_err("malformed");
    assert!(matches!(err, GaError::Checkpoint(_)));
    let s = ga(4)
        .build(vec![Bound::linear(0.0, 1.0); 2], 0)
        .expect("build");
    let json = s.to_json().expect("json");
    let future = json.replacen("\"format\":1", "\"format\":99", 1);
    let err = AnyStrategy::from_json(&future).expect_err("future format");
    assert!(err.to_string().contains("format 99"), "{err}");
    // A checkpoint whose config was edited into nonsense is refused with the config error.
    let edited = json.replacen("\"population\":4", "\"population\":1", 1);
    assert!(matches!(
        AnyStrategy::from_json(&edited),
        Err(GaError::PopulationTooSmall { .. })
    ));
}

/// NaN for x0 > 0 and for a band of x1: those genomes rank worst, are
/// counted, and the run still converges on the valid half.
struct HalfNan;

impl Problem for HalfNan {
    fn bounds(&self) -> &[Bound] {
        const B: [Bound; 3] = [Bound::linear(-1.0, 1.0); 3];
        &B
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        if x[0] > 0.0 || (0.2..0.3).contains(&x[1]) {
            Evaluation::new(f64::NAN)
        } else {
            Evaluation::new((x[0] + 0.5).powi(2) + x[1] * x[1] + x[2] * x[2])
        }
    }
}

#[test]
fn nan_evaluations_rank_worst_and_are_counted() {
    for config in [ga(30), cmaes()] {
        let (s, report) = solve(config, &HalfNan, 3, &generations(80, 2)).expect("run goes on");
        assert_eq!(report.reason, StopReason::Generations);
        let first = &s.stats()[0];
        assert!(
            first.invalid > 0,
            "about half the random start is NaN: {first:?}"
        );
        let total_invalid: usize = s.stats().iter().map(|st| st.invalid).sum();
        assert!(total_invalid > 0);
        let best = report.best.expect("best");
        assert!(best.evaluation.is_valid());
        assert!(best.evaluation.cost < 1e-4, "{best:?}");
    }
}

#[test]
fn all_nan_problem_still_runs() {
    struct AllNan;
    impl Problem for AllNan {
        fn bounds(&self) -> &[Bound] {
            const B: [Bound; 2] = [Bound::log(0.1, 10.0); 2];
            &B
        }
        fn evaluate(&self, _: &[f64]) -> Evaluation {
            Evaluation::constrained(f64::NAN, f64::NAN)
        }
    }
    for config in [ga(8), cmaes()] {
        let (s, report) = solve(config, &AllNan, 0, &generations(5, 1)).expect("run");
        assert_eq!(report.generation, 5);
        assert!(
            s.stats()
                .iter()
                .all(|st| st.invalid > 0 && st.mean_cost.is_nan())
        );
        assert_eq!(s.stats()[0].feasible_fraction, 0.0);
    }
}

#[test]
fn stop_reasons() {
    let problem = Sphere::new(3);
    let stop = |stop: StopCriteria| RunOptions {
        stop,
        ..RunOptions::default()
    };
    let none = StopCriteria {
        max_generations: None,
        ..StopCriteria::default()
    };

    let (s, r) = solve(
        ga(20),
        &problem,
        0,
        &stop(StopCriteria {
            target_cost: Some(1e-2),
            ..none.clone()
        }),
    )
    .expect("run");
    assert_eq!(r.reason, StopReason::TargetReached);
    assert!(s.best().expect("best").evaluation.cost <= 1e-2);

    let (_, r) = solve(
        ga(20),
        &problem,
        0,
        &stop(StopCriteria {
            max_evaluations: Some(100),
            ..none.clone()
        }),
    )
    .expect("run");
    assert_eq!((r.reason, r.evaluations), (StopReason::Evaluations, 110)); // 20 + 5 × 18

    let (_, r) = solve(
        ga(20),
        &problem,
        0,
        &stop(StopCriteria {
            max_wall_time_s: Some(0.0),
            ..none.clone()
        }),
    )
    .expect("run");
    assert_eq!((r.reason, r.generations_run), (StopReason::WallTime, 0));

    struct Flat;
    impl Problem for Flat {
        fn bounds(&self) -> &[Bound] {
            const B: [Bound; 1] = [Bound::linear(0.0, 1.0)];
            &B
        }
        fn evaluate(&self, _: &[f64]) -> Evaluation {
            Evaluation::new(1.0)
        }
    }
    let (s, r) = solve(
        ga(10),
        &Flat,
        0,
        &stop(StopCriteria {
            stagnation_generations: Some(7),
            ..none
        }),
    )
    .expect("run");
    // The first generation sets the best; 7 more without improvement stop the run.
    assert_eq!((r.reason, s.generation()), (StopReason::Stagnation, 8));

    // An observer sees every generation and can stop the run.
    let mut seen = Vec::new();
    let mut observer = |st: &GenerationStats, best: Option<&Individual>| {
        assert!(best.is_some());
        seen.push(st.generation);
        if st.generation == 4 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let mut s = ga(10).build(problem.bounds().to_vec(), 0).expect("build");
    let r = s
        .run(&problem, &RunOptions::default(), &mut observer)
        .expect("run");
    assert_eq!(r.reason, StopReason::Observer);
    assert_eq!(seen, vec![0, 1, 2, 3, 4]);
    // Generation limits count over the strategy's life: already past 3, stop at once.
    let r = s.run(&problem, &generations(3, 1), &mut ()).expect("run");
    assert_eq!((r.reason, r.generations_run), (StopReason::Generations, 0));
}

/// The strategy config reads from TOML with defaults for missing fields and
/// rejects unknown ones.
#[test]
fn strategy_config_from_toml() {
    let ga: StrategyConfig = toml::from_str(
        "kind = \"ga\"\npopulation = 80\ncrossover = { kind = \"blx\" }\nconstraints = { kind = \"penalty\", weight = 50.0 }",
    )
    .expect("ga toml");
    let StrategyConfig::Ga(c) = ga else {
        panic!("expected GA")
    };
    assert_eq!(c.population, 80);
    assert_eq!(c.crossover, Crossover::Blx { alpha: 0.5 });
    assert_eq!(c.constraints, ConstraintHandling::Penalty { weight: 50.0 });
    assert_eq!(c.elitism, GaConfig::default().elitism);

    let cma: StrategyConfig =
        toml::from_str("kind = \"cma_es\"\ninitial_sigma = 0.2").expect("cma toml");
    assert_eq!(
        cma,
        StrategyConfig::CmaEs(CmaEsConfig {
            initial_sigma: 0.2,
            ..CmaEsConfig::default()
        })
    );

    let typo = toml::from_str::<StrategyConfig>("kind = \"ga\"\npopulaton = 80");
    assert!(
        typo.expect_err("unknown field")
            .to_string()
            .contains("populaton")
    );
    let bad_op = toml::from_str::<StrategyConfig>(
        "kind = \"ga\"\nmutation = { kind = \"gaussian\", eta = 3.0 }",
    );
    assert!(bad_op.is_err());
    let bound: Bound = toml::from_str("min = 0.01\nmax = 2.0\nscale = \"log\"").expect("bound");
    assert_eq!(bound, Bound::log(0.01, 2.0));
}

/// Each `StrategyKind`'s name is its config's `kind` tag, and every name and alias reads back.
#[test]
fn strategy_kind_names_are_the_kind_tags() {
    let configs = [
        StrategyConfig::Ga(GaConfig::default()),
        StrategyConfig::CmaEs(CmaEsConfig::default()),
        StrategyConfig::Nsga2(ga::Nsga2Config::default()),
        StrategyConfig::MapElites(ga::MapElitesConfig::default()),
        StrategyConfig::CmaMe(ga::CmaMeConfig::default()),
    ];
    let kinds = StrategyKind::ALL
        .into_iter()
        .chain(StrategyKind::QUALITY_DIVERSITY);
    assert_eq!(kinds.clone().count(), configs.len());
    for (kind, config) in kinds.zip(configs) {
        assert_eq!(config.kind(), kind);
        let toml = toml::to_string(&config).expect("toml");
        assert!(
            toml.starts_with(&format!("kind = \"{}\"\n", kind.name())),
            "{toml}"
        );
        assert_eq!(StrategyKind::from_name(kind.name()), Some(kind));
        for alias in kind.aliases() {
            assert_eq!(StrategyKind::from_name(alias), Some(kind));
        }
    }
    assert_eq!(StrategyKind::from_name("CMA-ES"), None);
}
