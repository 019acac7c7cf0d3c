//! The bench's second leg: `cpgwalk run --robot robots/two-legs.toml` against `cpgwalk
//! emulate --robot robots/two-legs.toml` over a real pty, for both protocols — four servos
//! commanded within their limits, both feet in stance and in flight, the body moving, a
//! channel per leg in the log, a clean end — the same on the mock bench in simulated time,
//! and the two-leg refusals (a gait of the other number of legs, the one-leg kinetic plant,
//! `evolve --device`, `identify`, a clashing calibration).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use gait::file::GaitFile;
use gait::{Genome, InterLeg, RobotFile, Settings};
use serde_json::Value;

use crate::bench::{Emulator, example_gait, fast_bus};
use crate::util::{bad, cpgwalk, realtime_turn, s, temp_dir};

/// The bench's two-leg robot (front at +0.06 m, rear at −0.06 m, synaptic coupling).
const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/two-legs.toml");
/// The same legs, phase offsets only.
const ROBOT_PHASE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/two-legs-phase.toml"
);
/// The paper's one leg.
const ONE_LEG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/one-leg.toml");

/// The legs, in the robot file's order.
const LEGS: [&str; 2] = ["front", "rear"];

/// A two-leg gait file: `Genome::EXAMPLE` on both legs, the rear half a period behind, no
/// coupling, with the settings of robots/two-legs-phase.toml.
fn two_leg_gait(dir: &Path) -> PathBuf {
    let file = RobotFile::parse(&std::fs::read_to_string(ROBOT_PHASE).unwrap()).unwrap();
    let settings = Settings {
        robot: file.robot,
        leg: file.geometry.unwrap_or_default(),
        ..Settings::default()
    };
    let genome = Genome {
        legs: InterLeg {
            phase: 0.5,
            coupling: 0.0,
        },
        ..Genome::EXAMPLE
    };
    let path = dir.join("two-legs.json");
    std::fs::write(&path, GaitFile::new(genome, settings).to_json()).unwrap();
    path
}

/// A two-leg bench log read back: each channel's messages, the start and result metadata.
struct TwoLegLog {
    samples: Vec<Value>,
    legs: BTreeMap<String, Vec<Value>>,
    events: Vec<String>,
    start: BTreeMap<String, String>,
    result: BTreeMap<String, String>,
}

fn read_two_leg_log(path: &Path) -> TwoLegLog {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .expect("readable summary")
        .expect("the log has a summary");
    let mut topics: Vec<&str> = summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    topics.sort_unstable();
    assert_eq!(
        topics,
        [
            "/bench/leg/front",
            "/bench/leg/rear",
            "/bench/sample",
            "/log"
        ]
    );
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("a schema");
        assert_eq!(schema.encoding, "jsonschema");
        let parsed: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(parsed["type"], "object");
    }
    let mut log = TwoLegLog {
        samples: Vec::new(),
        legs: BTreeMap::new(),
        events: Vec::new(),
        start: BTreeMap::new(),
        result: BTreeMap::new(),
    };
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let value: Value = serde_json::from_slice(&message.data).unwrap();
        match message.channel.topic.as_str() {
            "/bench/sample" => log.samples.push(value),
            "/log" => log
                .events
                .push(value["message"].as_str().unwrap().to_string()),
            topic => {
                let leg = topic.strip_prefix("/bench/leg/").expect("a leg's channel");
                assert_eq!(value["leg"], leg);
                log.legs.entry(leg.to_string()).or_default().push(value);
            }
        }
    }
    for (name, meta) in [
        ("cpgwalk.bench", &mut log.start),
        ("cpgwalk.bench_result", &mut log.result),
    ] {
        let index = summary
            .metadata_indexes
            .iter()
            .find(|m| m.name == name)
            .expect("metadata");
        *meta = mcap::read::metadata(&bytes, index).unwrap().metadata;
    }
    log
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is a number: {v}"))
}

/// Everything a two-leg run must show: it completed; both legs' channels have a message per
/// cycle; the four servos were commanded (each reference moves in the walk, inside the stock
/// limits and 8 rad/s); each foot is seen in stance and in flight; the rear leg lags the
/// front; the body estimate moved; both legs ended at their safe pose.
fn assert_two_legs_walked(out: &Output, log: &TwoLegLog, walk_s: f64, measured: bool) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "run failed: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    for leg in LEGS {
        assert!(stdout.contains(&format!("{leg} leg: stance")), "{stdout}");
        assert!(log.result.contains_key(&format!("{leg}_touchdowns")));
    }
    assert_eq!(log.result["outcome"], "completed");
    assert_eq!(log.start["robot"], "two-legs");
    assert_eq!(log.start["legs"], "front,rear");
    assert!(
        log.events
            .last()
            .unwrap()
            .contains("the legs are at their safe poses"),
        "{:?}",
        log.events
    );
    let walk_cycles = log.samples.iter().filter(|v| v["mode"] == "walk").count();
    let missed = log.samples.last().unwrap()["missed"].as_u64().unwrap();
    assert!(
        walk_cycles as u64 + missed >= (walk_s * 100.0) as u64,
        "{walk_cycles} walk cycles"
    );

    let rate_step = 8.0 * 0.01 + 1e-9;
    for leg in LEGS {
        let msgs = &log.legs[leg];
        assert_eq!(msgs.len(), log.samples.len(), "{leg}: a message per cycle");
        for (m, sample) in msgs.iter().zip(&log.samples) {
            assert_eq!(m["cycle"], sample["cycle"]);
            assert_eq!(m["mode"], sample["mode"]);
        }
        let walk: Vec<&Value> = msgs.iter().filter(|v| v["mode"] == "walk").collect();
        for joint in ["hip", "knee"] {
            let key = format!("{joint}_cmd_rad");
            let cmds: Vec<f64> = msgs.iter().map(|v| number(v, &key)).collect();
            assert!(
                cmds.iter().all(|x| x.abs() <= 1.5),
                "{leg} {key} in its limits"
            );
            for pair in cmds.windows(2) {
                assert!(
                    (pair[1] - pair[0]).abs() <= rate_step,
                    "{leg} {key} jumped from {} to {}",
                    pair[0],
                    pair[1]
                );
            }
            let walked: Vec<f64> = walk.iter().map(|v| number(v, &key)).collect();
            let span = walked.iter().copied().fold(f64::MIN, f64::max)
                - walked.iter().copied().fold(f64::MAX, f64::min);
            assert!(
                span > 0.1,
                "the {leg} {joint} servo was commanded: {span} rad"
            );
            let measured_logged = msgs.iter().filter(|v| v[format!("{joint}_rad")].is_f64());
            if measured {
                assert!(
                    measured_logged.count() > msgs.len() * 9 / 10,
                    "{leg} {joint}"
                );
            } else {
                assert_eq!(measured_logged.count(), 0, "hobby servos report nothing");
            }
        }
        for stance in [true, false] {
            assert!(
                walk.iter().any(|v| v["stance"] == stance),
                "{leg}: stance {stance} seen in the walk"
            );
        }
        let last = msgs.last().unwrap();
        assert!(number(last, "hip_cmd_rad").abs() < 1e-9, "{leg}: {last}");
        assert!(
            (number(last, "knee_cmd_rad") - 1.0).abs() < 1e-9,
            "{leg}: {last}"
        );
    }
    // The first leg's channel repeats /bench/sample's references; the rear leg lags.
    for (front, sample) in log.legs["front"].iter().zip(&log.samples) {
        assert_eq!(front["hip_cmd_rad"], sample["hip_cmd_rad"]);
        assert_eq!(front["stance"], sample["stance"]);
    }
    let differ = log.legs["front"]
        .iter()
        .zip(&log.legs["rear"])
        .filter(|(f, _)| f["mode"] == "walk")
        .any(|(f, r)| (number(f, "hip_cpg_rad") - number(r, "hip_cpg_rad")).abs() > 0.1);
    assert!(
        differ,
        "the rear leg's CPGs are half a period behind the front's"
    );
    // The body estimate moved over the walk.
    let xs: Vec<f64> = log
        .samples
        .iter()
        .filter(|v| v["mode"] == "walk")
        .filter_map(|v| v["x_body_m"].as_f64())
        .collect();
    let moved = xs.last().unwrap() - xs.first().unwrap();
    // Beyond the IR estimate's noise (millimetres). Not more: the walk is in real time, and
    // with the rest of the suite on both cores it loses cycles (0.018 m seen in one full run,
    // where alone it passes with room).
    assert!(moved.abs() > 0.01, "the body moved {moved} m");
}

fn run_bench(args: &[&str]) -> Output {
    cpgwalk().arg("run").args(args).output().unwrap()
}

#[test]
fn two_legs_walk_over_a_pty_on_both_protocols() {
    // Two real-time processes for a few seconds each: one such run at a time.
    let _turn = realtime_turn();
    let dir = temp_dir("two-leg-pty");
    let gait = two_leg_gait(&dir);
    // The IR 0.40 m ahead and the Dynamixel bus at 1 Mbps (57600 baud cannot carry 100 Hz).
    let cal = fast_bus(&dir);
    for protocol in ["firmata", "dynamixel"] {
        let log = dir.join(format!("{protocol}.mcap"));
        let emulator = Emulator::start(&[
            "--protocol",
            protocol,
            "--robot",
            ROBOT,
            "--calibration",
            s(&cal),
            "--seed",
            "3",
        ]);
        let out = run_bench(&[
            "--device",
            &emulator.path,
            "--protocol",
            protocol,
            "--robot",
            ROBOT,
            "--calibration",
            s(&cal),
            "--params",
            s(&gait),
            "--duration",
            "3",
            "--log",
            s(&log),
        ]);
        let read = read_two_leg_log(&log);
        assert_two_legs_walked(&out, &read, 3.0, protocol == "dynamixel");
        assert_eq!(read.start["protocol"], protocol);
    }
}

#[test]
fn two_legs_walk_reproducibly_on_the_mock() {
    let dir = temp_dir("two-leg-mock");
    let gait = two_leg_gait(&dir);
    let cal = fast_bus(&dir);
    let mut runs = Vec::new();
    for (name, protocol, robot) in [
        ("a", "firmata", None),
        ("b", "firmata", None),
        ("c", "dynamixel", Some(ROBOT)),
    ] {
        let log = dir.join(format!("{name}.mcap"));
        let mut args = vec![
            "--device",
            "mock",
            "--protocol",
            protocol,
            "--calibration",
            s(&cal),
            "--params",
            s(&gait),
            "--duration",
            "3",
            "--seed",
            "4",
            "--log",
            s(&log),
        ];
        // Without --robot the gait's own robot (two-legs-phase) is the bench's.
        if let Some(robot) = robot {
            args.extend(["--robot", robot]);
        }
        let out = run_bench(&args);
        let mut read = read_two_leg_log(&log);
        // Only the robot's name differs between the gait's own and robots/two-legs.toml.
        if robot.is_none() {
            assert_eq!(read.start["robot"], "two-legs-phase");
            read.start.insert("robot".into(), "two-legs".into());
        }
        assert_two_legs_walked(&out, &read, 3.0, protocol == "dynamixel");
        assert_eq!(read.start["plant"], "kinematic");
        runs.push(read);
    }
    assert_eq!(runs[0].samples, runs[1].samples, "same seed, same run");
    assert_eq!(runs[0].legs, runs[1].legs);
}

#[test]
fn two_leg_mismatches_and_one_leg_tools_are_refused() {
    let dir = temp_dir("two-leg-bad");
    let two = two_leg_gait(&dir);
    let one = example_gait(&dir);
    let clash = dir.join("clash.toml");
    std::fs::write(&clash, "[firmata.leg2]\nhip_pin = 9\n").unwrap();

    let e = bad(&[
        "run",
        "--device",
        "mock",
        "--params",
        s(&one),
        "--robot",
        ROBOT,
    ]);
    assert!(e.contains("one-leg gait") && e.contains("two legs"), "{e}");
    let e = bad(&[
        "run",
        "--device",
        "mock",
        "--params",
        s(&two),
        "--robot",
        ONE_LEG,
    ]);
    assert!(e.contains("two-leg robot") && e.contains("one leg"), "{e}");
    let e = bad(&[
        "run",
        "--device",
        "mock",
        "--params",
        s(&two),
        "--plant",
        "dynamic",
    ]);
    assert!(
        e.contains("one leg so far") && e.contains("kinematic"),
        "{e}"
    );
    let e = bad(&[
        "emulate",
        "--protocol",
        "firmata",
        "--robot",
        ROBOT,
        "--plant",
        "dynamic",
    ]);
    assert!(e.contains("one leg so far"), "{e}");
    // The calibration is checked for two legs, naming the clashing keys.
    let e = bad(&[
        "run",
        "--device",
        "mock",
        "--params",
        s(&two),
        "--calibration",
        s(&clash),
    ]);
    assert!(
        e.contains("firmata.hip_pin") && e.contains("firmata.leg2.hip_pin"),
        "{e}"
    );
    let e = bad(&[
        "emulate",
        "--protocol",
        "firmata",
        "--robot",
        ROBOT,
        "--calibration",
        s(&clash),
    ]);
    assert!(e.contains("firmata.leg2.hip_pin"), "{e}");
    // ... while a one-leg run never looks at the second leg's keys.
    let log = dir.join("one.mcap");
    let out = run_bench(&[
        "--device",
        "mock",
        "--params",
        s(&one),
        "--calibration",
        s(&clash),
        "--duration",
        "0.5",
        "--log",
        s(&log),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // The bench's evolution and the identification are one-leg so far.
    let e = bad(&[
        "evolve",
        "--device",
        "mock",
        "--robot",
        ROBOT,
        "--evaluations",
        "2",
        "--out",
        s(&dir.join("evolved")),
    ]);
    assert!(e.contains("one-leg") && e.contains("two legs"), "{e}");
    assert!(!dir.join("evolved").exists(), "nothing written");
    let two_log = dir.join("two.mcap");
    let out = run_bench(&[
        "--device",
        "mock",
        "--params",
        s(&two),
        "--duration",
        "0.5",
        "--log",
        s(&two_log),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e = bad(&[
        "identify",
        "--log",
        s(&two_log),
        "--out",
        s(&dir.join("fitted.toml")),
    ]);
    assert!(
        e.contains("two-leg robot") && e.contains("one leg so far"),
        "{e}"
    );
}
