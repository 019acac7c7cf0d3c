//! An evolution run's mechanics (`gait::run`): segments between checkpoints, a short run's best
//! gait against an independent rollout, its provenance, the history file and the checkpoint's
//! resume; and an evaluation on randomised benches (`gait::randomized`): the draws, the
//! quantiles and the summary against hand computation, the report's JSON.

use gait::randomized::{self, EvaluationReport, RandomizedBenches, Summary, quantile};
use gait::run::{self, CHECKPOINT_EVERY, TimedProblem};
use gait::{Bench, BenchRanges, Costs, EvolveConfig, RunCheckpoint, Settings, history_row};

#[test]
fn segments_end_at_the_checkpoints_and_the_limit() {
    let mut stop = ga::StopCriteria {
        max_generations: Some(25),
        max_wall_time_s: Some(5.0),
        ..Default::default()
    };
    let first = run::segment_stop(&stop, 0, 1.5);
    assert_eq!(first.max_generations, Some(CHECKPOINT_EVERY));
    assert_eq!(first.max_wall_time_s, Some(3.5));
    assert_eq!(run::segment_stop(&stop, 20, 9.0).max_generations, Some(25));
    assert_eq!(run::segment_stop(&stop, 20, 9.0).max_wall_time_s, Some(0.0));
    stop.max_generations = None;
    assert_eq!(run::segment_stop(&stop, 30, 0.0).max_generations, Some(40));
    use ga::StopReason::*;
    assert!(!run::segment_done(Generations, 10, Some(25)));
    assert!(run::segment_done(Generations, 25, Some(25)));
    assert!(!run::segment_done(Generations, 40, None));
    assert!(run::segment_done(Stagnation, 10, Some(25)));
    assert!(run::segment_done(Observer, 3, None));
}

fn small_config() -> EvolveConfig {
    let mut config = EvolveConfig::default();
    config.set_population(8);
    config.stop.max_generations = Some(2);
    config.settings.duration = 1.0;
    config
}

#[test]
fn a_short_run_gives_its_best_gait_as_a_fresh_rollout_scores_it() {
    let config = small_config();
    config.validate().unwrap();
    let mut strategy = config.strategy(7).unwrap();
    let problem = TimedProblem::new(config.problem().unwrap());
    // Nothing yet: no result, and no failure either.
    assert_eq!(run::check_finite(&strategy), Ok(()));
    assert!(
        run::best_gait(&config, &strategy, &problem.inner, 7, None)
            .unwrap()
            .is_none()
    );
    let options = ga::RunOptions {
        threads: 1,
        chunk_size: None,
        stop: run::segment_stop(&config.stop, 0, 0.0),
    };
    ga::run(strategy.as_dyn_mut(), &problem, &options, &mut ()).unwrap();
    assert_eq!(strategy.as_dyn().generation(), 2);
    assert!(problem.rollout_seconds() > 0.0);
    assert_eq!(run::check_finite(&strategy), Ok(()));
    let command = vec!["cpgwalk".to_string(), "evolve".to_string()];
    let (gait, trace) =
        run::best_gait(&config, &strategy, &problem.inner, 7, Some(command.clone()))
            .unwrap()
            .expect("a best gait");
    let best = config.pick(&strategy).unwrap();
    let genome = problem.inner.genome(&best.genome).unwrap();
    assert_eq!(gait.genome, genome);
    let rescored = problem.inner.simulator().score(&genome).unwrap();
    assert_eq!(gait.costs, Some(rescored));
    assert_ne!(trace.len(), 0);
    let p = gait.provenance.unwrap();
    assert_eq!(p.seed, Some(7));
    assert_eq!(p.generations, Some(2));
    assert_eq!(p.evaluations, Some(strategy.as_dyn().evaluations()));
    assert_eq!(p.strategy.as_deref(), Some(config.strategy_name()));
    assert_eq!(p.cost.as_deref(), Some(config.cost.name()));
    assert_eq!(p.command, Some(command));

    // The history file: a header and a row per generation.
    let csv = gait::history_csv(strategy.as_dyn().stats());
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], gait::history_header());
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[2], history_row(&strategy.as_dyn().stats()[1]));
    assert!(csv.ends_with('\n'));

    // The checkpoint resumes the run, further if asked.
    let json = RunCheckpoint::new(7, vec![], config.clone(), strategy.clone())
        .to_json()
        .unwrap();
    let resumed = RunCheckpoint::resume(&json, Some(5)).unwrap();
    assert_eq!(resumed.seed, 7);
    assert_eq!(resumed.config.stop.max_generations, Some(5));
    assert_eq!(resumed.strategy.as_dyn().generation(), 2);
    assert_eq!(RunCheckpoint::resume(&json, None).unwrap().config, config);
    assert!(RunCheckpoint::resume("{}", None).is_err());
}

#[test]
fn quantiles_interpolate_between_order_statistics() {
    let v = [1.0, 2.0, 3.0, 4.0, 5.0];
    assert_eq!(quantile(&v, 0.0), 1.0);
    assert_eq!(quantile(&v, 0.5), 3.0);
    assert_eq!(quantile(&v, 0.25), 2.0);
    assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-15);
    assert_eq!(quantile(&v, 1.0), 5.0);
    assert_eq!(quantile(&[7.0], 0.05), 7.0);
}

fn costs(distance: f64, feasible: bool) -> Costs {
    Costs {
        j1: -distance,
        j2: -distance,
        energy: 2.0 * distance,
        violation: if feasible { 0.0 } else { 1.0 },
        distance,
    }
}

#[test]
fn a_report_summarises_the_benches_as_counted_by_hand() {
    let settings = Settings::default();
    let ranges = BenchRanges::DEFAULT;
    let drawn = RandomizedBenches::draw(&settings, &Bench::NOMINAL, &ranges, 3, 4).unwrap();
    assert_eq!(
        drawn.benches,
        gait::robust::draw_benches(&Bench::NOMINAL, &ranges, 3, 4).unwrap()
    );
    assert_eq!(drawn.simulators.len(), 4);
    let nominal = costs(0.5, true);
    let per_bench = [
        costs(0.4, true),
        costs(0.1, false),
        costs(0.3, true),
        costs(0.1, true),
    ];
    let report = EvaluationReport::new(
        "gait.json".into(),
        None,
        3,
        ranges,
        (Bench::NOMINAL, nominal),
        &drawn.benches,
        &per_bench,
    );
    assert_eq!(report.benches, 4);
    let s = report.summary.unwrap();
    assert_eq!(s.worst_bench, 1, "the first of the shortest");
    assert_eq!(s.distance.worst, 0.1);
    assert_eq!(s.distance.best, 0.4);
    assert_eq!(s.distance.q50, 0.2);
    assert_eq!(s.distance.mean, (0.4 + 0.1 + 0.3 + 0.1) / 4.0);
    assert_eq!(s.energy_mean, 2.0 * s.distance.mean);
    assert_eq!(s.violation_mean, 0.25);
    assert_eq!(s.feasible_fraction, 0.75);
    assert_eq!(s.kept, Some(0.1 / 0.5));
    assert_eq!(Summary::of(&[], &nominal), None);
    assert_eq!(
        Summary::of(&report.randomized, &costs(0.0, true))
            .unwrap()
            .kept,
        None
    );

    // The JSON: its keys in order, each bench's drawn parameters by their bench-file names.
    let text = serde_json::to_string(&report).unwrap();
    let at = |key: &str| text.find(&format!("\"{key}\":")).expect(key);
    let keys = [
        "gait",
        "bench_file",
        "seed",
        "benches",
        "ranges",
        "nominal",
        "summary",
        "randomized",
    ];
    assert!(keys.windows(2).all(|w| at(w[0]) < at(w[1])), "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json.as_object().unwrap().len(), keys.len());
    let params = json["randomized"][2]["params"].as_object().unwrap();
    assert_eq!(params.len(), dynamics::DRAWS);
    assert_eq!(params["servo.kp"], drawn.benches[2].servo.kp);
    assert_eq!(json["randomized"][1]["feasible"], false);

    // A bench the simulator refuses is named by its index.
    let mut bad = ranges;
    bad.servo_frame = [0.0123, 0.0123];
    let e = RandomizedBenches::draw(&settings, &Bench::NOMINAL, &bad, 3, 2).unwrap_err();
    assert!(e.to_string().starts_with("randomised bench 0: "), "{e}");
    assert!(randomized::dynamic(&settings, Bench::NOMINAL).is_ok());
}

/// The rules a run's configuration is built by, which the CLI's flags and Python's keyword
/// arguments share: the optimiser named or picked by the cost, another kind of CPG keeping
/// the feedback searched, the genes between the legs following the robot, the drawn benches.
#[test]
fn a_configuration_follows_the_shared_rules() {
    use ga::StrategyKind;
    use gait::{CpgKind, FeedbackBox, LegsBox, Objective, RobotFile, SearchBox};

    let mut c = EvolveConfig {
        cost: Objective::J2,
        ..EvolveConfig::default()
    };
    c.name_strategy(None, false);
    assert_eq!(c.strategy_name(), "nsga2", "J2 picks NSGA-II");
    c.name_strategy(Some(StrategyKind::CmaEs), false);
    assert_eq!(c.strategy_name(), "cma_es");
    c.name_strategy(None, true);
    assert_eq!(c.strategy_name(), "cma_es", "the file's optimiser stays");

    let fed = SearchBox {
        feedback: FeedbackBox::with_laws(&["gate"]).unwrap(),
        ..SearchBox::default()
    };
    assert_eq!(fed.with_cpg(fed.cpg), fed);
    let hopf = fed.with_cpg(CpgKind::Hopf);
    assert_eq!(hopf.cpg, CpgKind::Hopf);
    assert_eq!(hopf.hip, SearchBox::for_cpg(CpgKind::Hopf).hip);
    assert_eq!(hopf.feedback, fed.feedback);

    let two = RobotFile::parse(include_str!("../../../robots/two-legs.toml")).unwrap();
    let mut c = EvolveConfig::default();
    c.settings.robot = two.robot;
    c.search_box.legs = LegsBox::default();
    c.fit_legs_box(false);
    assert_eq!(c.search_box.legs, LegsBox::for_robot(&two.robot));
    assert!(!c.search_box.legs.is_empty());
    c.settings.robot = gait::Robot::ONE_LEG;
    c.fit_legs_box(false);
    assert!(!c.search_box.legs.is_empty(), "a box it has is kept");
    c.fit_legs_box(true);
    assert!(c.search_box.legs.is_empty(), "a named robot decides");

    let mut r = gait::robust::Randomize::default();
    let mut wide = BenchRanges::DEFAULT;
    wide.carriage_mass = [0.1, 2.0];
    r.draw_on(8, Some(wide)).unwrap();
    assert_eq!((r.benches, r.ranges), (8, wide));
    r.draw_on(3, None).unwrap();
    assert_eq!((r.benches, r.ranges), (3, wide));
    let too_many = gait::robust::Randomize::MAX_BENCHES + 1;
    assert!(r.draw_on(too_many, None).is_err());
    assert_eq!(r.benches, 3, "nothing changes");
}
