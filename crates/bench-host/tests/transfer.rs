//! The transfer on the mock bench in simulated time, the mock's bench not the one the probes
//! are evolved on: probes, a fit, candidates judged on the trial's footing, validations; the
//! report's numbers against the records; a resume that replays the trials done.

use std::path::PathBuf;
use std::sync::Arc;

use bench_host::Device;
use bench_host::transfer::{Transfer, TransferConfig, TransferNote};
use bench_host::trials::{BenchTrials, Purpose, ResetMode, TrialsFile, TrialsSetup};
use bench_io::mock::MockConfig;
use bench_io::{Calibration, Protocol};
use gait::file::GaitFile;
use gait::{Genome, Model, Objective, Settings};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-host-transfer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn setup() -> TrialsSetup {
    let settings = Settings {
        model: Model::Dynamic,
        duration: 3.0,
        bench: Some(dynamics::Bench::NOMINAL),
        ..Settings::default()
    };
    TrialsSetup {
        base: GaitFile::new(Genome::EXAMPLE, settings),
        calibration: Calibration::default(),
        protocol: Protocol::Firmata,
        objective: Objective::J1,
        rate_hz: 100.0,
        trial_duration_s: 3.0,
        reset: ResetMode::Auto,
        reset_tolerance_m: 0.05,
        seed: 3,
        command: vec!["test".into()],
        strategy: Some("transfer".into()),
    }
}

/// The bench the mock has: weaker, slower servos, a heavier carriage with more friction.
fn truth() -> dynamics::Bench {
    let mut b = dynamics::Bench::NOMINAL;
    b.servo.kp = 6.0;
    b.servo.no_load_speed = 4.5;
    b.carriage.mass = 0.7;
    b.carriage.coulomb = 0.2;
    b.contact.friction = 0.7;
    b
}

fn mock() -> Device {
    let config = MockConfig::for_protocol(Protocol::Firmata, 3).with_dynamics(truth());
    crate::common::mock_device(Protocol::Firmata, config)
}

fn small(trials: u64) -> TransferConfig {
    TransferConfig {
        trials,
        population: 20,
        generations: 15,
        benches: 3,
        identify_evaluations: 120,
        ..TransferConfig::default()
    }
}

#[test]
fn a_transfer_trials_probes_then_candidates_and_reports_what_it_measured() {
    let d = dir("run");
    let file = TrialsFile::new(&setup()).unwrap();
    let mut trials = BenchTrials::open(&d, file, mock(), "mock", Arc::default()).unwrap();
    let mut transfer = Transfer::new(small(8), &trials, 2).unwrap();
    let mut stages = Vec::new();
    let report = transfer
        .run(&mut trials, &mut |n| {
            if let TransferNote::Stage(s) = n {
                stages.push(s);
            }
        })
        .unwrap();
    let records = trials.trials();
    assert_eq!(records.len(), 8);
    // Two probes twice each, then the rounds' validations.
    let purposes: Vec<Purpose> = records.iter().map(|r| r.purpose).collect();
    assert_eq!(&purposes[..4], &[Purpose::Probe; 4]);
    assert!(purposes[4..].iter().all(|p| *p == Purpose::Validation));
    assert_eq!(report.trials_used, 8);
    assert!(!report.rounds.is_empty(), "{stages:?}");
    // The first round's fit used exactly the probes' logs and lowered the replay's cost.
    let first = &report.rounds[0];
    assert_eq!(first.fitted_trials, vec![0, 1, 2, 3]);
    assert!(
        first.fit.cost_fitted <= first.fit.cost_start,
        "{:?}",
        first.fit
    );
    // Each gait's measured mean is its trials' distances' mean (a failed trial counting 0).
    for g in &report.gaits {
        let distances: Vec<f64> = g
            .trials
            .iter()
            .map(|&i| records[i as usize].costs.map_or(0.0, |c| c.distance))
            .collect();
        if distances.is_empty() {
            continue;
        }
        let mean = distances.iter().sum::<f64>() / distances.len() as f64;
        assert!((mean - g.measured_mean_m.unwrap()).abs() < 1e-12, "{g:?}");
        assert!(
            g.trials
                .iter()
                .all(|&i| records[i as usize].genes == g.genes)
        );
    }
    // The result walked at least as far as every probe, and is on the last fit's bench.
    let best = report.best.as_ref().unwrap();
    let probe = report.best_probe.as_ref().unwrap();
    assert!(best.measured_mean_m.unwrap() >= probe.measured_mean_m.unwrap());
    let file = transfer.best_file(&trials, &report).unwrap();
    assert_eq!(file.settings.duration, 3.0);
    assert_eq!(file.settings.bench, Some(transfer.final_bench()));
    assert_eq!(file.genome.to_array().to_vec(), best.genes);
    // The report round-trips through JSON.
    let json = serde_json::to_string(&report).unwrap();
    let back: bench_host::transfer::TransferReport = serde_json::from_str(&json).unwrap();
    assert_eq!(back, report);
}

#[test]
fn a_resumed_transfer_replays_its_trials_and_goes_on() {
    let d = dir("resume");
    let file = TrialsFile::new(&setup()).unwrap();
    let mut trials = BenchTrials::open(&d, file, mock(), "mock", Arc::default()).unwrap();
    Transfer::new(small(5), &trials, 1)
        .unwrap()
        .run(&mut trials, &mut |_| {})
        .unwrap();
    let first: Vec<_> = trials.trials().to_vec();
    assert_eq!(first.len(), 5);
    drop(trials);
    // Reopened on two threads with a larger budget: the five recorded trials answer the same
    // fits and evolutions (the results do not depend on the threads), then three more run.
    let file = TrialsFile::read(&d).unwrap();
    let mut trials = BenchTrials::open(&d, file, mock(), "mock", Arc::default())
        .unwrap()
        .replaying();
    Transfer::new(small(8), &trials, 2)
        .unwrap()
        .run(&mut trials, &mut |_| {})
        .unwrap();
    assert_eq!(trials.trials().len(), 8);
    assert_eq!(&trials.trials()[..5], &first[..]);
}

#[test]
fn a_base_gait_on_the_kinematic_model_is_refused() {
    let mut s = setup();
    s.base.settings.model = Model::Kinematic;
    let d = dir("kinematic");
    let file = TrialsFile::new(&s).unwrap();
    let trials = BenchTrials::open(&d, file, mock(), "mock", Arc::default()).unwrap();
    let e = Transfer::new(small(4), &trials, 1).unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("kinetic model"),
        "{e}"
    );
}
