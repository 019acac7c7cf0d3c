//! `evolve --device`: evolution on the bench, every evaluation a trial. Against `cpgwalk
//! emulate` over a real pty for both protocols: 12 trials of 2 s with the automatic reset,
//! interrupted by SIGINT after about half and resumed, end with exactly 12 trials, no index
//! twice, every trial's log readable and a `best.json` with the bench-measured cost; a trial
//! during which the emulator stops answering for a second is scored as failed and the run
//! goes on. In simulated time on the mock bench: the same run twice gives the same trials.
//!
//! With the default calibration (the IR sensor at 0.70 m, the window −0.10…0.60 m) and the
//! whole search box, or a fast gait (the dynamic model's seed 2, 5 m in 10 s) as `--init`, both
//! protocols' runs complete all 12 trials: the walks that would leave the window stop at its
//! edge and are scored, and the reset brings the carriage back without leaving it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use gait::file::GaitFile;

use crate::bench::{Emulator, example_gait, read_log};
use crate::util::{cpgwalk, s, temp_dir};

/// The default calibration but the Dynamixel bus at 1 Mbps (the silent-bus fault is timed
/// against the trial's start).
fn calibration(dir: &Path) -> PathBuf {
    let path = dir.join("cal.toml");
    std::fs::write(&path, "[dynamixel]\nbaud = 1000000\n").unwrap();
    path
}

/// The dynamic model's seed-2 gait (`cpgwalk evolve --model dynamic --pop 50 --threads 2
/// --seed 2`): it walks 5.0 m in 10 s in the model.
fn fast_gait() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/bench-evolution/dynamic-seed2.json")
}

/// The data rows of `trials.csv` (header checked), as column → value maps.
fn trials(dir: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let Ok(text) = std::fs::read_to_string(dir.join("trials.csv")) else {
        return Vec::new();
    };
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return Vec::new();
    };
    let names: Vec<&str> = header.split(',').collect();
    lines
        .map(|l| {
            // The quoted fields (fault, log) are the last but one and the last; the fault
            // text may hold commas.
            let mut fields: Vec<String> = Vec::new();
            let mut quoted = false;
            let mut field = String::new();
            for c in l.chars() {
                match c {
                    '"' => quoted = !quoted,
                    ',' if !quoted => fields.push(std::mem::take(&mut field)),
                    c => field.push(c),
                }
            }
            fields.push(field);
            assert_eq!(fields.len(), names.len(), "row {l}");
            names.iter().map(|n| n.to_string()).zip(fields).collect()
        })
        .collect()
}

/// Waits (at most `limit`) until `ready` holds, polling; on a timeout `child` is stopped
/// and its output is the panic's message.
fn wait_until(child: &mut Child, limit: Duration, what: &str, mut ready: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !ready() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let mut out = String::new();
            if let Some(mut pipe) = child.stdout.take() {
                let _ = std::io::Read::read_to_string(&mut pipe, &mut out);
            }
            if let Some(mut pipe) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut pipe, &mut out);
            }
            panic!("timed out waiting for {what}: {out}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Waits for the exit (at most `limit`) and returns the code and the output.
fn finish(mut child: Child, limit: Duration) -> (Option<i32>, String) {
    let deadline = Instant::now() + limit;
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("cpgwalk evolve --device did not stop in {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

fn evolve(args: &[&str]) -> Child {
    cpgwalk()
        .arg("evolve")
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// 12 trials of 2 s, SIGINT after 6, resumed; with `fault`, the emulator goes silent for a
/// second during the resumed run's first trial.
fn twelve_trials_interrupted_and_resumed(protocol: &str, fault: bool) {
    // One real-time run at a time: each is an emulator and a 100 Hz loop for two minutes.
    let _turn = crate::util::realtime_turn();
    let dir = temp_dir(&format!("bench-evolve-{protocol}"));
    let cal = calibration(&dir);
    let gait = example_gait(&dir);
    let out = dir.join("run");
    let mut emulator = Emulator::start(&["--protocol", protocol, "--calibration", s(&cal)]);
    let mut first = evolve(&[
        "--device",
        &emulator.path,
        "--protocol",
        protocol,
        "--calibration",
        s(&cal),
        "--trial-duration",
        "2",
        "--evaluations",
        "12",
        "--init",
        s(&gait),
        "--reset",
        "auto",
        // CMA-ES samples close to the initial gait; the GA (the default) tries gaits that
        // walk off the IR's 70 cm window more often, which is a failed trial but not what
        // this test is about.
        "--strategy",
        "cma_es",
        "--seed",
        "3",
        "--out",
        s(&out),
    ]);
    wait_until(&mut first, Duration::from_secs(400), "6 trials", || {
        trials(&out).len() >= 6
    });
    let status = Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let (code, text) = finish(first, Duration::from_secs(60));
    assert_eq!(code, Some(130), "{text}");
    assert!(text.contains("--resume"), "{text}");
    let done = trials(&out).len();
    assert!(
        (6..12).contains(&done),
        "{done} trials before the resume: {text}"
    );

    let mut resumed = evolve(&[
        "--resume",
        s(&out),
        "--device",
        &emulator.path,
        "--protocol",
        protocol,
    ]);
    let faulted = done as u64;
    if fault {
        // The resumed run's first trial: its log exists once its health check passed; the
        // silence then falls in its ramp in or its walk.
        let log = out.join("trials").join(format!("{faulted:04}.mcap"));
        wait_until(
            &mut resumed,
            Duration::from_secs(300),
            "the faulted trial",
            || log.exists(),
        );
        std::thread::sleep(Duration::from_millis(700));
        emulator.silence(1.0);
    }
    let (code, text) = finish(resumed, Duration::from_secs(600));
    assert_eq!(code, Some(0), "{text}");

    let rows = trials(&out);
    assert_eq!(rows.len(), 12, "{text}");
    let indices: Vec<u64> = rows.iter().map(|r| r["trial"].parse().unwrap()).collect();
    assert_eq!(
        indices,
        (0..12).collect::<Vec<u64>>(),
        "each index once, in order"
    );
    for r in &rows {
        let log = read_log(&out.join(&r["log"]));
        assert_eq!(log.start["trial"], r["trial"]);
        assert!(!log.samples.is_empty());
        // The silence falls 0.7 s after the log opens: in the ramp in or the walk, unless the
        // walk stopped at the IR window's edge before it (a fast candidate), whose ramp out
        // to the safe pose does not need the bus's answers.
        let walked_off_first = r["failed"] == "0" && r["edge_stop"] == "1";
        if fault && r["trial"] == faulted.to_string() && !walked_off_first {
            assert_eq!(r["failed"], "1", "{r:?}");
            assert!(r["fault"].contains("watchdog"), "{r:?}");
            assert_eq!(log.result["outcome"], "fault");
        } else if r["failed"] == "1" {
            // A candidate may walk the carriage out of the IR's range: a failed trial too.
            assert!(r["fault"].contains("out of range"), "{r:?} {text}");
        } else {
            let distance: f64 = r["distance_m"].parse().unwrap();
            assert!(distance.is_finite());
        }
    }
    assert_eq!(rows[0]["purpose"], "init");
    assert!(rows.iter().any(|r| r["purpose"] == "reevaluation"));

    // best.json: a gait of the run, with the mean of its bench costs.
    let best =
        GaitFile::from_json(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let costs = best.costs.unwrap();
    let provenance = best.provenance.unwrap();
    assert_eq!(provenance.evaluations, Some(12));
    let gaits = std::fs::read_to_string(out.join("gaits.csv")).unwrap();
    assert!(gaits.lines().count() >= 2);
    let own: Vec<&std::collections::BTreeMap<String, String>> = rows
        .iter()
        .filter(|r| {
            let genes = best.genome.to_array();
            gait::GENE_NAMES
                .iter()
                .zip(genes)
                .all(|(n, g)| r[*n].parse::<f64>().unwrap() == g)
        })
        .collect();
    assert!(!own.is_empty(), "best.json is one of the trialled gaits");
    let mean = own
        .iter()
        .map(|r| r["distance_m"].parse::<f64>().unwrap())
        .sum::<f64>()
        / own.len() as f64;
    assert!(
        (costs.distance - mean).abs() < 1e-9,
        "{} vs {mean}",
        costs.distance
    );
}

#[test]
fn firmata_trials_survive_sigint_and_resume() {
    twelve_trials_interrupted_and_resumed("firmata", false);
}

#[test]
fn dynamixel_trials_survive_sigint_resume_and_a_silent_bus() {
    twelve_trials_interrupted_and_resumed("dynamixel", true);
}

/// On the mock bench in simulated time the trials are reproducible: the same seed gives the
/// same `trials.csv` (but the wall time).
#[test]
fn mock_trials_are_reproducible() {
    let dir = temp_dir("bench-evolve-mock");
    let gait = example_gait(&dir);
    let cal = calibration(&dir);
    let run = |name: &str| {
        let out = dir.join(name);
        let (code, text) = finish(
            evolve(&[
                "--device",
                "mock",
                "--calibration",
                s(&cal),
                "--trial-duration",
                "2",
                "--evaluations",
                "8",
                "--init",
                s(&gait),
                "--seed",
                "5",
                "--out",
                s(&out),
            ]),
            Duration::from_secs(120),
        );
        assert_eq!(code, Some(0), "{text}");
        trials(&out)
            .into_iter()
            .map(|mut r| {
                r.remove("wall_s");
                r
            })
            .collect::<Vec<_>>()
    };
    let a = run("a");
    assert_eq!(a.len(), 8);
    assert_eq!(a, run("b"));
}

/// 12 trials of 2 s against `cpgwalk emulate` with the default calibration, the automatic
/// reset, and `init` (or the whole search box): every trial done and none failed; returns the
/// rows.
fn twelve_trials_with_the_defaults(
    protocol: &str,
    init: Option<&Path>,
) -> Vec<std::collections::BTreeMap<String, String>> {
    let _turn = crate::util::realtime_turn();
    let name = format!(
        "bench-evolve-defaults-{protocol}-{}",
        if init.is_some() { "fast" } else { "box" }
    );
    let dir = temp_dir(&name);
    let out = dir.join("run");
    let emulator = Emulator::start(&["--protocol", protocol]);
    let mut args = vec![
        "--device",
        &emulator.path,
        "--protocol",
        protocol,
        "--evaluations",
        "12",
        "--trial-duration",
        "2",
        "--reset",
        "auto",
        "--seed",
        "1",
        "--out",
        s(&out),
    ];
    if let Some(init) = init {
        args.extend(["--init", s(init)]);
    }
    // Generous: about 10 s a trial with its reset on an idle machine.
    let (code, text) = finish(evolve(&args), Duration::from_secs(900));
    assert_eq!(code, Some(0), "{text}");
    let rows = trials(&out);
    assert_eq!(rows.len(), 12, "{text}");
    for r in &rows {
        assert_eq!(r["failed"], "0", "{r:?}\n{text}");
        let distance: f64 = r["distance_m"].parse().unwrap();
        assert!(distance.is_finite(), "{r:?}");
        // Inside the IR's window at the walk's end (its edges at -0.10 and 0.60 m).
        let x_end: f64 = r["x_end_m"].parse().unwrap();
        assert!((-0.10..=0.60).contains(&x_end), "{r:?}");
        match r["edge_stop"].as_str() {
            "1" => {
                let t: f64 = r["edge_stop_s"].parse().unwrap();
                assert!((0.0..2.0).contains(&t), "{r:?}");
            }
            "0" => assert_eq!(r["edge_stop_s"], "", "{r:?}"),
            other => panic!("edge_stop {other:?}"),
        }
    }
    rows
}

#[test]
fn firmata_with_the_default_calibration_completes_twelve_trials() {
    twelve_trials_with_the_defaults("firmata", None);
}

#[test]
fn dynamixel_with_the_default_calibration_completes_twelve_trials() {
    twelve_trials_with_the_defaults("dynamixel", None);
}

/// The fast gait walks to the window's edge in 2 s: its trials stop there, are scored, and the
/// run goes on (docs/bench-evolution.md, "The defaults").
#[test]
#[ignore = "passes (406 s for both protocols on the 2-core machine, 2026-12-25), kept out of the \
            default run for its time: cargo test --profile ci --test cli -- --ignored a_fast_gait"]
fn a_fast_gait_stops_at_the_edge_and_completes_twelve_trials() {
    for protocol in ["dynamixel", "firmata"] {
        let rows = twelve_trials_with_the_defaults(protocol, Some(&fast_gait()));
        assert_eq!(rows[0]["purpose"], "init");
        assert_eq!(rows[0]["edge_stop"], "1", "{protocol}: {:?}", rows[0]);
    }
}

/// `--resume` takes the protocol and the budget from the checkpoint: a run started on the
/// Dynamixel bus resumes without `--protocol`, a different one is refused, `--evaluations`
/// given again extends the budget, and one below the trials done is refused.
#[test]
fn resume_takes_the_protocol_and_the_budget_from_the_checkpoint() {
    let dir = temp_dir("bench-evolve-resume-flags");
    let gait = example_gait(&dir);
    let out = dir.join("run");
    let base = [
        "--device",
        "mock",
        "--trial-duration",
        "1",
        "--init",
        s(&gait),
        "--seed",
        "4",
    ];
    let mut first: Vec<&str> = base.to_vec();
    first.extend([
        "--protocol",
        "dynamixel",
        "--evaluations",
        "3",
        "--out",
        s(&out),
    ]);
    let (code, text) = finish(evolve(&first), Duration::from_secs(300));
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(trials(&out).len(), 3);

    let refused = crate::util::bad(&[
        "evolve",
        "--resume",
        s(&out),
        "--device",
        "mock",
        "--protocol",
        "firmata",
    ]);
    assert!(refused.contains("dynamixel"), "{refused}");
    let refused = crate::util::bad(&[
        "evolve",
        "--resume",
        s(&out),
        "--device",
        "mock",
        "--evaluations",
        "2",
    ]);
    assert!(refused.contains("--evaluations 2"), "{refused}");

    let (code, text) = finish(
        evolve(&[
            "--resume",
            s(&out),
            "--device",
            "mock",
            "--evaluations",
            "5",
        ]),
        Duration::from_secs(300),
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("dynamixel"), "{text}");
    let rows = trials(&out);
    assert_eq!(rows.len(), 5, "{text}");
    let log = read_log(&out.join(&rows[4]["log"]));
    assert_eq!(log.start["protocol"], "dynamixel");
}
