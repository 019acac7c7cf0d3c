//! Evolution on the bench (`trials::search`) on the mock in simulated time: the trials in
//! their order (the initial gait, the batch, the incumbent again), the state kept in the
//! session's checkpoint, a resume that books the trials recorded after the last save.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicU32;

use bench_host::trials::search::{self, Search, SearchError};
use bench_host::trials::{BenchTrials, Purpose, ResetMode, TrialsFile, TrialsSetup};
use bench_io::mock::MockConfig;
use bench_io::{Calibration, Protocol};
use ga::{AnyStrategy, Bound, StrategyKind};
use gait::file::GaitFile;
use gait::{Genome, Objective, Settings};

/// The batch of every search here.
const POPULATION: usize = 3;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-host-search-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn setup() -> TrialsSetup {
    TrialsSetup {
        base: GaitFile::new(Genome::EXAMPLE, Settings::default()),
        calibration: Calibration::default(),
        protocol: Protocol::Firmata,
        objective: Objective::J1,
        rate_hz: 100.0,
        trial_duration_s: 1.0,
        reset: ResetMode::Auto,
        reset_tolerance_m: 0.05,
        seed: 5,
        command: vec!["test".into()],
        strategy: Some("ga".into()),
    }
}

fn open(dir: &Path, file: TrialsFile) -> BenchTrials {
    let device = crate::common::mock_device(
        Protocol::Firmata,
        MockConfig::for_protocol(Protocol::Firmata, 5),
    );
    BenchTrials::open(dir, file, device, "mock", Arc::new(AtomicU32::new(0))).unwrap()
}

/// The box of radius 0.1 around the example gait.
fn bounds() -> Vec<Bound> {
    let full = gait::SearchBox::for_cpg(Genome::EXAMPLE.cpg);
    let full: Vec<Bound> = gait::GaitProblem::bounds_of(&full)
        .into_iter()
        .take(12)
        .collect();
    search::box_around(&full, &Genome::EXAMPLE.to_array(), 0.1)
}

/// A new GA search of `evaluations` trials from the example gait, in a session in `dir`.
fn new_search(dir: &Path, evaluations: u64) -> (BenchTrials, Search) {
    let strategy = search::strategy(StrategyKind::Ga, POPULATION, bounds(), 11).unwrap();
    let init = vec![Genome::EXAMPLE.to_array().to_vec()];
    let search = Search::new(strategy, bounds(), evaluations, init).unwrap();
    let mut file = TrialsFile::new(&setup()).unwrap();
    file.driver = Some(search.state());
    (open(dir, file), search)
}

fn purposes(trials: &BenchTrials) -> Vec<Purpose> {
    trials.trials().iter().map(|r| r.purpose).collect()
}

#[test]
fn a_search_trials_the_initial_gait_a_batch_and_the_incumbent_again() {
    let d = dir("order");
    let (mut trials, mut search) = new_search(&d, 6);
    let mut heard = Vec::new();
    search.run(&mut trials, |r| heard.push(r.index)).unwrap();
    use Purpose::{Candidate, Init, Reevaluation};
    assert_eq!(
        purposes(&trials),
        [
            Init,
            Candidate,
            Candidate,
            Candidate,
            Reevaluation,
            Candidate
        ]
    );
    assert_eq!(heard, [0, 1, 2, 3, 4, 5]);
    // The first batch was told: the trials after it are of the next generation.
    let generations: Vec<u64> = trials.trials().iter().map(|r| r.generation).collect();
    assert_eq!(generations, [0, 0, 0, 0, 1, 1]);
    assert!(search.generation() >= 1);
    let records = trials.trials();
    assert_eq!(records[0].genes, Genome::EXAMPLE.to_array().to_vec());
    // The re-evaluation is of the incumbent: the gait of the lowest mean J1 so far.
    let best = (0..4)
        .filter(|&i| records[i].costs.is_some())
        .min_by(|&a, &b| {
            let j1 = |i: usize| records[i].costs.unwrap().j1;
            j1(a).total_cmp(&j1(b))
        })
        .unwrap();
    assert_eq!(records[4].genes, records[best].genes);
    // The candidates are in the box; the next batch's first is new.
    let b = bounds();
    for r in &records[1..4] {
        assert!(
            r.genes
                .iter()
                .zip(&b)
                .all(|(g, b)| (b.min..=b.max).contains(g))
        );
    }
    assert!(records[..5].iter().all(|r| r.genes != records[5].genes));
}

#[test]
fn the_state_round_trips_through_the_checkpoint() {
    let d = dir("state");
    let (mut trials, mut search) = new_search(&d, 5);
    search.run(&mut trials, |_| {}).unwrap();
    drop(trials);
    let file = TrialsFile::read(&d).unwrap();
    let saved = file.driver.clone().unwrap();
    assert_eq!(saved, search.state());
    let read = Search::from_state(Some(&saved)).unwrap();
    assert_eq!(read.state(), saved);
    assert_eq!(read.evaluations(), 5);
    assert_eq!(read.generation(), 1);
    assert_eq!(read.strategy_name(), "ga");
    // Reopened with the same budget, the search has nothing left to run.
    let mut trials = open(&d, file);
    let mut read = read;
    read.run(&mut trials, |_| panic!("no trial is due"))
        .unwrap();
    assert_eq!(trials.trials().len(), 5);
    // What is not a search's state says so.
    let no = Search::from_state(None).unwrap_err();
    assert!(no.to_string().contains("no optimiser"), "{no}");
    let mut bad = saved.clone();
    bad["told"] = serde_json::json!("many");
    let bad = Search::from_state(Some(&bad)).unwrap_err();
    assert!(bad.to_string().contains("the optimiser's state"), "{bad}");
}

#[test]
fn a_resume_books_the_trials_recorded_after_the_last_save() {
    // Four trials straight through: the initial gait and the first batch.
    let a = dir("straight");
    let (mut trials, mut search) = new_search(&a, 4);
    search.run(&mut trials, |_| {}).unwrap();
    let straight = trials.trials().to_vec();
    drop(trials);
    // Three trials, then the fourth recorded by the session alone (as if the run had stopped
    // between the record and the state's save): the state has booked three.
    let b = dir("resumed");
    let (mut trials, mut search) = new_search(&b, 3);
    search.run(&mut trials, |_| {}).unwrap();
    let saved = trials.driver().unwrap().clone();
    let mut asked: AnyStrategy = serde_json::from_value(saved["strategy"].clone()).unwrap();
    let third = asked.as_dyn_mut().ask()[2].clone();
    assert_eq!(
        third, straight[3].genes,
        "the same seed asks the same batch"
    );
    trials.run(&third, Purpose::Candidate, 0).unwrap();
    drop(trials);
    // Resumed with a budget of 5: the fourth trial completes the batch, which is told, so
    // the fifth is the incumbent's re-evaluation (not the third candidate again).
    let mut trials = open(&b, TrialsFile::read(&b).unwrap());
    let mut search = Search::from_state(trials.driver()).unwrap();
    search.set_evaluations(5);
    let mut heard = Vec::new();
    search.run(&mut trials, |r| heard.push(r.index)).unwrap();
    assert_eq!(heard, [4], "only the new trial is heard of");
    assert_eq!(trials.trials()[4].purpose, Purpose::Reevaluation);
    assert_eq!(search.generation(), 1);
}

#[test]
fn a_search_refuses_what_it_cannot_run() {
    let e = search::strategy(StrategyKind::Nsga2, POPULATION, bounds(), 1).unwrap_err();
    assert!(
        matches!(e, SearchError::Strategy(StrategyKind::Nsga2)),
        "{e}"
    );
    assert!(e.to_string().contains("one cost"), "{e}");
    let e = search::strategy(StrategyKind::Ga, 1, bounds(), 1).unwrap_err();
    assert!(matches!(e, SearchError::Invalid(_)), "{e}");
    let strategy = || search::strategy(StrategyKind::CmaEs, POPULATION, bounds(), 1).unwrap();
    for budget in [0, search::MAX_EVALUATIONS + 1] {
        let e = Search::new(strategy(), bounds(), budget, Vec::new()).unwrap_err();
        assert!(e.to_string().contains("evaluations"), "{e}");
    }
    let e = Search::new(strategy(), bounds(), 5, vec![vec![1.0; 3]]).unwrap_err();
    assert!(e.to_string().contains("12"), "{e}");
    assert_eq!(
        Search::new(strategy(), bounds(), 5, Vec::new())
            .unwrap()
            .strategy_name(),
        "cma_es"
    );
}

#[test]
fn the_box_around_a_gait_is_inside_the_bounds_and_holds_it() {
    let full = gait::SearchBox::for_cpg(Genome::EXAMPLE.cpg);
    let full: Vec<Bound> = gait::GaitProblem::bounds_of(&full)
        .into_iter()
        .take(12)
        .collect();
    let centre = Genome::EXAMPLE.to_array();
    let small = search::box_around(&full, &centre, 0.1);
    let all = search::box_around(&full, &centre, 1.0);
    for (((s, a), f), x) in small.iter().zip(&all).zip(&full).zip(centre) {
        assert!(
            f.min <= s.min && s.min <= x && x <= s.max && s.max <= f.max,
            "{s:?} {x}"
        );
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs();
        assert!(
            close(a.min, f.min) && close(a.max, f.max),
            "radius 1 is the whole box"
        );
        let width = f.to_unit(s.max) - f.to_unit(s.min);
        assert!(width <= 0.2 + 1e-12, "{s:?}");
    }
}
