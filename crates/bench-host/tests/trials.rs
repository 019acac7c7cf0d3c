//! The trial session on the mock bench in simulated time: trials booked in order with their
//! logs and rows, the carriage reset between them, the session reopened from its checkpoint
//! and replayed, and what it refuses.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicU32;

use bench_host::Device;
use bench_host::trials::{BenchTrials, Purpose, ResetMode, TrialError, TrialsFile, TrialsSetup};

use crate::common::mock_device;
use bench_io::mock::MockConfig;
use bench_io::{Calibration, Protocol};
use gait::file::GaitFile;
use gait::{Genome, Objective, Settings};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bench-host-trials-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn setup(duration_s: f64) -> TrialsSetup {
    TrialsSetup {
        base: GaitFile::new(Genome::EXAMPLE, Settings::default()),
        calibration: Calibration::default(),
        protocol: Protocol::Firmata,
        objective: Objective::J1,
        rate_hz: 100.0,
        trial_duration_s: duration_s,
        reset: ResetMode::Auto,
        reset_tolerance_m: 0.05,
        seed: 5,
        command: vec!["test".into()],
        strategy: None,
    }
}

fn mock(seed: u64) -> Device {
    mock_device(
        Protocol::Firmata,
        MockConfig::for_protocol(Protocol::Firmata, seed),
    )
}

fn open(dir: &Path, file: TrialsFile) -> BenchTrials {
    BenchTrials::open(dir, file, mock(5), "mock", Arc::new(AtomicU32::new(0))).unwrap()
}

/// The example gait's genes, and a variant with a longer hip period.
fn genes() -> (Vec<f64>, Vec<f64>) {
    let a = Genome::EXAMPLE.to_array().to_vec();
    let mut b = a.clone();
    b[0] *= 1.05;
    (a, b)
}

#[test]
fn trials_are_booked_in_order_with_their_logs_rows_and_resets() {
    let d = dir("order");
    let mut trials = open(&d, TrialsFile::new(&setup(1.5)).unwrap());
    let (a, b) = genes();
    for (i, g) in [&a, &b, &a].into_iter().enumerate() {
        let r = trials.run(g, Purpose::Candidate, 0).unwrap().clone();
        assert_eq!(r.index, i as u64);
        assert_eq!(r.fault, None, "{r:?}");
        let c = r.costs.expect("scored");
        assert!(c.distance.is_finite() && c.j1.is_finite());
        assert!(d.join(r.log_name()).is_file());
    }
    // Every trial after the first started within the reset's tolerance of the first's start.
    let home = trials.trials()[0].x_start_m.unwrap();
    for r in &trials.trials()[1..] {
        assert!(
            (r.x_start_m.unwrap() - home).abs() < 0.05 + 0.02,
            "{r:?} from {home}"
        );
    }
    assert!(
        d.join("trials/0000-reset1.mcap").is_file(),
        "the reset is logged"
    );
    // Two gaits, the first with two trials; the incumbent is the lower mean J1.
    let gaits = trials.gaits();
    assert_eq!(gaits.all().len(), 2);
    assert_eq!(gaits.all()[0].trials, vec![0, 2]);
    let records = trials.trials();
    let mean = |g: usize| gaits.summary(g, records, Objective::J1).cost_mean;
    let best = if mean(0) <= mean(1) { 0 } else { 1 };
    assert_eq!(trials.incumbent(), Some(best));
    let csv = std::fs::read_to_string(d.join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "the header and three rows");
    assert!(d.join("best.json").is_file() && d.join("gaits.csv").is_file());
}

#[test]
fn a_reopened_session_goes_on_and_a_replaying_one_hands_back_its_trials() {
    let d = dir("reopen");
    let (a, b) = genes();
    let first = {
        let mut trials = open(&d, TrialsFile::new(&setup(1.0)).unwrap());
        trials.run(&a, Purpose::Init, 0).unwrap().clone()
    };
    // Reopened: the next trial is trial 1.
    let file = TrialsFile::read(&d).unwrap();
    assert_eq!(file.trials.len(), 1);
    let mut trials = open(&d, file);
    assert_eq!(trials.run(&b, Purpose::Candidate, 0).unwrap().index, 1);
    drop(trials);
    // Replaying: trial 0 and 1 come back as recorded, the bench not moved; then trial 2 runs.
    let mut trials = open(&d, TrialsFile::read(&d).unwrap()).replaying();
    assert_eq!(trials.run(&a, Purpose::Init, 0).unwrap(), &first);
    assert_eq!(trials.run(&b, Purpose::Candidate, 0).unwrap().index, 1);
    assert_eq!(trials.run(&a, Purpose::Reevaluation, 1).unwrap().index, 2);
    let rows = std::fs::read_to_string(d.join("trials.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4, "each trial once");
    // Asked for other genes than trial 0 ran, a replaying session refuses.
    let mut trials = open(&d, TrialsFile::read(&d).unwrap()).replaying();
    let e = trials.run(&b, Purpose::Candidate, 0).unwrap_err();
    assert!(matches!(e, TrialError::Diverged { index: 0 }), "{e}");
    assert!(e.is_bad_input());
}

#[test]
fn a_session_refuses_what_it_cannot_run() {
    let d = dir("refuse");
    let e = TrialsFile::new(&setup(0.01)).unwrap().setup().unwrap_err();
    assert!(e.to_string().contains("trial_duration_s 0.01"), "{e}");
    let mut trials = open(&d, TrialsFile::new(&setup(1.0)).unwrap());
    let e = trials.run(&[0.1; 3], Purpose::Candidate, 0).unwrap_err();
    assert!(e.to_string().contains("12 finite CPG genes"), "{e}");
    let mut nan = genes().0;
    nan[4] = f64::NAN;
    assert!(trials.run(&nan, Purpose::Candidate, 0).is_err());
    assert!(trials.trials().is_empty());
    // A checkpoint that is not one says where and what.
    std::fs::write(d.join("trials-checkpoint.json"), "{\"format\": 1}").unwrap();
    let e = TrialsFile::read(&d).unwrap_err();
    assert!(e.to_string().contains("format 1 is not supported"), "{e}");
}

/// A reset that overshoots its start and loses the carriage from the IR's sight behind it
/// steps blind back the way it came, not towards where the carriage was last seen (which,
/// before this, drove it further out every attempt until the health check gave up). The
/// trials of `evolve --device --mock-bench benches/damage/heavy-carriage.toml --seed 9` from
/// a repertoire's best gait, whose third reset overshoots.
#[test]
fn a_reset_that_overshoots_out_of_sight_steps_back_the_way_it_came() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benches/damage/heavy-carriage.toml"),
    )
    .unwrap();
    let heavy = dynamics::Bench::from_toml_with_ranges(&text).unwrap().0;
    let device = mock_device(
        Protocol::Firmata,
        MockConfig::for_protocol(Protocol::Firmata, 9).with_dynamics(heavy),
    );
    let d = dir("overshoot");
    let mut s = setup(5.0);
    s.base.settings.model = gait::Model::Dynamic;
    s.seed = 9;
    let mut trials = BenchTrials::open(
        &d,
        TrialsFile::new(&s).unwrap(),
        device,
        "mock",
        Arc::default(),
    )
    .unwrap();
    let blind = Arc::new(std::sync::Mutex::new(0));
    let seen = Arc::clone(&blind);
    trials.on_note(move |n| {
        if matches!(n, bench_host::trials::Note::ResetBlind { .. }) {
            *seen.lock().unwrap() += 1;
        }
    });
    let gaits: [[f64; 12]; 4] = [
        [
            0.02873941399662002,
            0.47975727262747436,
            2.9434980753063122,
            0.8267413426985254,
            1.9641622027027295,
            0.9667058731134535,
            1.4918147590922666,
            0.7778508338718534,
            0.11792390579420145,
            0.0983601812589,
            3.7852932489398947,
            0.1461640097157505,
        ],
        [
            0.0289574402123246,
            0.5389790862922275,
            2.404100720643551,
            0.589418080210903,
            2.093037364873389,
            1.2300860746272961,
            1.402519893128694,
            0.7040983874403526,
            0.20534501946369105,
            0.0925077048568271,
            3.7952790049545486,
            0.581172081360622,
        ],
        [
            0.13946638115832277,
            0.5021042437521587,
            4.558651098881192,
            0.5835424721289214,
            1.8927979011537337,
            1.7480225507011395,
            1.374388445125387,
            0.777588618889748,
            0.2010577791845311,
            0.13758625147271394,
            3.977104604219548,
            1.5153124528355248,
        ],
        [
            0.22039132997248562,
            0.47469619900238913,
            4.720588483965383,
            0.5909980601318261,
            2.6013737932405334,
            3.718882302962022,
            1.350484843888286,
            0.7889609087324904,
            0.16627797364390343,
            0.07593249169259535,
            4.295431403226204,
            1.4095180973035006,
        ],
    ];
    for g in &gaits {
        trials.run(g, Purpose::Candidate, 0).unwrap();
    }
    assert!(
        *blind.lock().unwrap() > 0,
        "no reset lost the carriage: the case is gone"
    );
    trials.reset().unwrap();
}
