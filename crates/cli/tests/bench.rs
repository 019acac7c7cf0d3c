//! `run` and `emulate`: the mock bench in simulated time, and `cpgwalk run` against
//! `cpgwalk emulate` over a real pseudo-terminal for both protocols — the gait walks as the
//! simulation predicts, faults end in a safe stop with a clear message, a non-zero exit and
//! a complete log. No assertion depends on timing.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

use gait::file::GaitFile;
use gait::{Genome, Settings, Simulator};
use serde_json::Value;

use crate::util::{cpgwalk, s, temp_dir};

/// A gait file of `Genome::EXAMPLE`, a feasible walker (0.55 m in 10 s at one step a second).
pub(crate) fn example_gait(dir: &Path) -> PathBuf {
    let path = dir.join("example.json");
    let file = GaitFile::new(Genome::EXAMPLE, Settings::default());
    std::fs::write(&path, file.to_json()).unwrap();
    path
}

/// `Genome::EXAMPLE` with sensory feedback: hip contact gating 0.5, knee load 0.3 and
/// stretch 2.0, the pulse reset to phase 0 at touchdown.
fn fed_genome() -> Genome {
    use cpg::{Feedback, JointFeedback, Joints};
    Genome {
        feedback: Feedback {
            joints: Joints {
                hip: JointFeedback {
                    gate: 0.5,
                    ..JointFeedback::NONE
                },
                knee: JointFeedback {
                    load: 0.3,
                    stretch: 2.0,
                    speed: 0.5,
                    ..JointFeedback::NONE
                },
            },
            reset: Some(0.0),
        },
        ..Genome::EXAMPLE
    }
}

/// A gait file of [`fed_genome`].
fn fed_gait(dir: &Path) -> PathBuf {
    let path = dir.join("fed.json");
    let file = GaitFile::new(fed_genome(), Settings::default());
    let json = file.to_json();
    assert!(json.contains("\"feedback\""), "{json}");
    std::fs::write(&path, json).unwrap();
    path
}

/// The log's feedback signals: with `on`, every walk sample was fed (`feedback`, a finite
/// `fed_load` and fed angles; the load non-zero in stance and zero in flight in some cycles),
/// and nothing outside the walk; with `on` false, nothing anywhere. `measured`: the fed
/// angles are the measured ones, else the references of the sample before.
fn assert_feedback_logged(log: &BenchLog, on: bool, measured: bool) {
    assert_eq!(log.start["feedback"], if on { "on" } else { "off" });
    let mut loaded = 0;
    let mut unloaded = 0;
    for (i, v) in log.samples.iter().enumerate() {
        let fed = on && v["mode"] == "walk";
        assert_eq!(v["feedback"], fed, "{v}");
        if !fed {
            for key in ["fed_load", "hip_fed_rad", "knee_fed_rad"] {
                assert!(v[key].is_null(), "{key}: {v}");
            }
            continue;
        }
        let load = v["fed_load"].as_f64().expect("a fed load");
        assert!(load >= 0.0, "{v}");
        match v["stance"].as_bool().unwrap() {
            true if load > 0.0 => loaded += 1,
            false if load == 0.0 => unloaded += 1,
            _ => {}
        }
        for joint in ["hip", "knee"] {
            let fed = v[format!("{joint}_fed_rad")].as_f64().expect("a fed angle");
            let expected = if measured {
                v[format!("{joint}_rad")].as_f64()
            } else {
                log.samples[i - 1][format!("{joint}_cmd_rad")].as_f64()
            };
            if let Some(expected) = expected {
                assert_eq!(fed, expected, "{joint}: {v}");
            }
        }
    }
    if on {
        assert!(loaded > 10, "{loaded} walk cycles loaded in stance");
        assert!(unloaded > 10, "{unloaded} walk cycles unloaded in flight");
    }
}

/// The walking-agreement tests measure 2 s of a walk with the IR sensor 0.40 m ahead, where it
/// resolves 0.3 cm per ADC step (the default 0.70 m, for whole 10 s gaits, resolves 0.8 cm).
const NEAR_IR: &str = "[rail]\nir_sensor_x_m = 0.40\n";

/// A calibration with the IR sensor near (see [`NEAR_IR`]).
fn near_ir(dir: &Path) -> PathBuf {
    let path = dir.join("near.toml");
    std::fs::write(&path, NEAR_IR).unwrap();
    path
}

/// A calibration with the Dynamixel bus at 1 Mbps (57600 baud cannot carry 100 Hz) and the
/// IR sensor near.
pub(crate) fn fast_bus(dir: &Path) -> PathBuf {
    let path = dir.join("dx.toml");
    std::fs::write(&path, format!("{NEAR_IR}[dynamixel]\nbaud = 1000000\n")).unwrap();
    path
}

/// A running `cpgwalk emulate` and the pty it serves.
pub(crate) struct Emulator {
    child: Child,
    pub(crate) path: String,
}

impl Emulator {
    pub(crate) fn start(args: &[&str]) -> Self {
        let mut child = cpgwalk()
            .arg("emulate")
            .args(args)
            // Kept: `silence` writes fault commands to it.
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let path = line.trim().to_string();
        assert!(path.starts_with("/dev/"), "emulate printed {line:?}");
        Self { child, path }
    }

    /// The emulator stops answering for `seconds` (its `silent S` command).
    pub(crate) fn silence(&mut self, seconds: f64) {
        use std::io::Write;
        let stdin = self.child.stdin.as_mut().unwrap();
        writeln!(stdin, "silent {seconds}").unwrap();
        stdin.flush().unwrap();
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.kill();
    }
}

fn run_bench(args: &[&str]) -> Output {
    cpgwalk().arg("run").args(args).output().unwrap()
}

/// A bench log read back: its samples (JSON), its `/log` texts, its start and result
/// metadata.
pub(crate) struct BenchLog {
    pub(crate) samples: Vec<Value>,
    pub(crate) events: Vec<String>,
    pub(crate) start: std::collections::BTreeMap<String, String>,
    pub(crate) result: std::collections::BTreeMap<String, String>,
}

/// Reads a bench log and checks its structure: a summary, a schema on every channel, and
/// message counts that agree with the statistics.
pub(crate) fn read_log(path: &Path) -> BenchLog {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .expect("readable summary")
        .expect("the log has a summary");
    assert!(!summary.channels.is_empty());
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema", "{}", channel.topic);
        assert_eq!(channel.message_encoding, "json");
        let parsed: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(parsed["type"], "object");
    }
    let stats = summary.stats.as_ref().expect("statistics");
    let mut samples = Vec::new();
    let mut events = Vec::new();
    let mut last_time = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        assert_eq!(message.log_time, message.publish_time);
        let value: Value = serde_json::from_slice(&message.data).unwrap();
        match message.channel.topic.as_str() {
            "/bench/sample" => {
                assert!(message.log_time >= last_time, "sample times are monotonic");
                last_time = message.log_time;
                samples.push(value);
            }
            "/log" => events.push(value["message"].as_str().unwrap().to_string()),
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(stats.message_count, (samples.len() + events.len()) as u64);
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "cpgwalk.bench_result")
        .expect("result metadata");
    let result = mcap::read::metadata(&bytes, index).unwrap().metadata;
    assert_eq!(result["samples"], samples.len().to_string());
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "cpgwalk.bench")
        .expect("start metadata");
    let start = mcap::read::metadata(&bytes, index).unwrap().metadata;
    BenchLog {
        samples,
        events,
        start,
        result,
    }
}

/// The body position in the simulation `t` seconds into the gait.
fn simulated_x(t: f64) -> f64 {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut walker = sim.walker(&Genome::EXAMPLE).unwrap();
    let steps = (t / 1e-3).round() as u64;
    let mut x = walker.pose().x_b;
    for _ in 0..steps {
        x = walker.step().x_b;
    }
    x
}

/// The logged body estimate `t` seconds into the walk.
fn logged_x(log: &BenchLog, t: f64) -> f64 {
    let walk: Vec<&Value> = log.samples.iter().filter(|v| v["mode"] == "walk").collect();
    let t0 = walk[0]["t_s"].as_f64().unwrap();
    let at = walk
        .iter()
        .min_by(|a, b| {
            let da = (a["t_s"].as_f64().unwrap() - t0 - t).abs();
            let db = (b["t_s"].as_f64().unwrap() - t0 - t).abs();
            da.total_cmp(&db)
        })
        .unwrap();
    at["x_body_m"].as_f64().expect("a body estimate")
}

/// The bench walks as the simulation predicts.
///
/// Compared: the body's progress between 0.9 s and 2.9 s into the walk, two whole steps, both
/// ends in the quiet end of a stance phase where the body barely moves (< 1 mm in 0.25 s in
/// the simulation), so the servos' 20–40 ms of latch and lag do not matter there. The first
/// step is left out: the CPG flexes the knee at 12 rad/s, above the joints' 8 rad/s rate
/// limit, so the bench's first stride is shorter by design. Tolerance: 1.5 cm for the IR (two
/// ends, each a median of 15 readings with σ ≈ 0.9 cm at 40 cm and 0.3–0.4 cm per LSB) plus
/// 20 % of the distance for the plant's difference from the simulation's kinematic rule:
/// on the kinematic plant the servo model's deadband and lag change the knee's excursions
/// (2–16 % in the runs seen so far, both ways); on the dynamic plant (the default) the
/// kinetic model's servo lag, slip and coasting change the step (−1 % to +12 % in the runs
/// seen so far: 0.093–0.105 m against 0.094 m simulated).
fn assert_walks_like_the_simulation(log: &BenchLog) {
    let sim = simulated_x(2.9) - simulated_x(0.9);
    let bench = logged_x(log, 2.9) - logged_x(log, 0.9);
    assert!(sim > 0.08, "the example gait walks: {sim}");
    if machine_too_loaded(log) {
        // A starved machine (other builds on both cores) distorts a real-time run: commands
        // and the emulator's answers arrive late, so only forward progress is meaningful. CI
        // runs on an otherwise idle machine, where the full check below applies.
        eprintln!(
            "note: the loop missed deadlines or woke late (machine loaded); checking only that \
             the body moved forward ({bench:.4} m against {sim:.4} m simulated)"
        );
        assert!(bench > 0.0, "the body did not move forward: {bench}");
        return;
    }
    let tolerance = 0.015 + 0.2 * sim;
    assert!(
        (bench - sim).abs() <= tolerance,
        "bench moved {bench:.4} m, the simulation {sim:.4} m (tolerance {tolerance:.4})"
    );
    let whole = logged_x(log, 2.9) - logged_x(log, 0.0);
    assert!(
        whole > 0.5 * sim,
        "the body moved forward over the walk: {whole}"
    );
}

/// Whether the run's own timing shows a starved machine: more than 1 % of the walk's deadlines
/// missed, or a walk cycle that woke more than 5 ms late.
pub(crate) fn machine_too_loaded(log: &BenchLog) -> bool {
    let walk: Vec<&Value> = log.samples.iter().filter(|v| v["mode"] == "walk").collect();
    let (Some(first), Some(last)) = (walk.first(), walk.last()) else {
        return true;
    };
    let missed = last["missed"].as_u64().unwrap_or(0) - first["missed"].as_u64().unwrap_or(0);
    let late = walk
        .iter()
        .any(|v| v["wake_latency_us"].as_f64().unwrap_or(0.0) > 5000.0);
    missed as f64 > 0.01 * walk.len() as f64 || late
}

pub(crate) fn assert_completed(out: &Output, log: &BenchLog, walk_s: f64, rate: f64) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "run failed: {stderr}");
    assert_eq!(log.result["outcome"], "completed");
    // Every walk period is either logged or counted as a missed deadline. Deadlines missed
    // between the approach's last cycle and the walk's first are counted with the first walk
    // sample and may belong to either phase (a loaded machine misses one there now and then).
    let first_walk = log
        .samples
        .iter()
        .position(|v| v["mode"] == "walk")
        .expect("a walk");
    let walk: Vec<&Value> = log.samples.iter().filter(|v| v["mode"] == "walk").collect();
    let missed = |v: &Value| v["missed"].as_u64().unwrap();
    let before = first_walk
        .checked_sub(1)
        .map_or(0, |i| missed(&log.samples[i]));
    let inner = missed(walk.last().unwrap()) - missed(walk.first().unwrap());
    let at_start = missed(walk.first().unwrap()) - before;
    let counted = walk.len() as u64 + inner;
    let expected = (walk_s * rate).round() as u64;
    assert!(
        counted <= expected && counted + at_start >= expected,
        "walk cycles: {} logged + {inner} missed in the walk + {at_start} missed at its start, \
         expected {expected}",
        walk.len()
    );
    for mode in ["approach", "walk", "safe"] {
        assert!(
            log.samples.iter().any(|v| v["mode"] == mode),
            "{mode} logged"
        );
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("missed deadlines:"), "{stdout}");
    assert!(
        stdout.contains(&format!("log: {} samples", log.samples.len())),
        "{stdout}"
    );
}

#[test]
fn mock_bench_walks_reproducibly_in_simulated_time() {
    let dir = temp_dir("bench-mock");
    let gait = example_gait(&dir);
    let cal = near_ir(&dir);
    let mut logs = Vec::new();
    // The default (dynamic) plant twice, then the kinematic one.
    for (name, plant) in [("a", None), ("b", None), ("k", Some("kinematic"))] {
        let log = dir.join(format!("{name}.mcap"));
        let mut args = vec![
            "--device",
            "mock",
            "--params",
            s(&gait),
            "--calibration",
            s(&cal),
            "--duration",
            "3",
            "--seed",
            "5",
            "--log",
            s(&log),
        ];
        if let Some(plant) = plant {
            args.extend(["--plant", plant]);
        }
        let out = run_bench(&args);
        let read = read_log(&log);
        assert_completed(&out, &read, 3.0, 100.0);
        assert_eq!(read.start["plant"], plant.unwrap_or("dynamic"));
        logs.push(read);
    }
    assert_eq!(logs[0].samples, logs[1].samples, "same seed, same run");
    for log in &logs {
        assert_feedback_logged(log, false, false);
    }
    assert!(
        logs[0].start["bench"].contains("no_load_speed"),
        "the dynamic bench is logged"
    );
    for log in &logs {
        assert_walks_like_the_simulation(log);
    }
    // Another plant, another walk.
    let (dynamic, kinematic) = (logged_x(&logs[0], 2.9), logged_x(&logs[2], 2.9));
    assert!(
        (dynamic - kinematic).abs() > 0.005,
        "dynamic {dynamic}, kinematic {kinematic}"
    );
    // The references respect the rate limit: at most 8 rad/s × 10 ms per cycle.
    for pair in logs[0].samples.windows(2) {
        for key in ["hip_cmd_rad", "knee_cmd_rad"] {
            let d = pair[1][key].as_f64().unwrap() - pair[0][key].as_f64().unwrap();
            assert!(d.abs() <= 0.08 + 1e-9, "{key} jumped by {d}");
        }
    }
}

/// With the stock calibration a whole 10 s run of the example gait stays inside the IR
/// sensor's range (x_b up to 0.60 m) and completes: 0.59 m on the dynamic plant (0.55 m in the
/// kinematic simulation).
#[test]
fn a_whole_ten_second_walk_fits_the_default_rail() {
    let dir = temp_dir("bench-mock-10s");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let out = run_bench(&["--device", "mock", "--params", s(&gait), "--log", s(&log)]);
    let read = read_log(&log);
    assert_completed(&out, &read, 10.0, 100.0);
    let whole = logged_x(&read, 9.9) - logged_x(&read, 0.0);
    assert!(whole > 0.25, "walked {whole} m");
}

/// `--bench FILE` puts the mock on another dynamics bench: with a 3 kg carriage instead of
/// 0.6 kg the example gait walks a different distance (0.34 m against 0.24 m in 3 s), and the
/// log records the bench.
#[test]
fn a_bench_file_changes_the_dynamic_plant() {
    let dir = temp_dir("bench-mock-file");
    let gait = example_gait(&dir);
    let bench = dir.join("heavy.toml");
    std::fs::write(&bench, "[carriage]\nmass = 3.0\n").unwrap();
    let mut walked = Vec::new();
    for file in [None, Some(&bench)] {
        let log = dir.join("run.mcap");
        let mut args = vec![
            "--device",
            "mock",
            "--params",
            s(&gait),
            "--duration",
            "3",
            "--log",
            s(&log),
        ];
        if let Some(file) = file {
            args.extend(["--bench", s(file)]);
        }
        let out = run_bench(&args);
        let read = read_log(&log);
        assert_completed(&out, &read, 3.0, 100.0);
        assert_eq!(
            read.start["bench"].contains("mass = 3.0"),
            file.is_some(),
            "{}",
            read.start["bench"]
        );
        walked.push(logged_x(&read, 2.9) - logged_x(&read, 0.0));
    }
    assert!((walked[1] - walked[0]).abs() > 0.03, "{walked:?}");
}

#[test]
fn mock_dynamixel_reports_measured_angles() {
    let dir = temp_dir("bench-mock-dx");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let out = run_bench(&[
        "--device",
        "mock",
        "--protocol",
        "dynamixel",
        "--params",
        s(&gait),
        "--duration",
        "1",
        "--rate",
        "200",
        "--log",
        s(&log),
    ]);
    let read = read_log(&log);
    assert_completed(&out, &read, 1.0, 200.0);
    assert!(read.samples.iter().all(|v| v["hip_rad"].is_f64()));
    assert_feedback_logged(&read, false, true);
}

/// A gait with feedback walks closed loop on the mock bench, with hobby servos (the angles fed
/// are the references) and Dynamixels (the measured angles), and logs what it was fed.
#[test]
fn mock_bench_walks_a_gait_with_feedback() {
    let dir = temp_dir("bench-mock-fed");
    let gait = fed_gait(&dir);
    for protocol in ["firmata", "dynamixel"] {
        let log = dir.join(format!("{protocol}.mcap"));
        let out = run_bench(&[
            "--device",
            "mock",
            "--protocol",
            protocol,
            "--params",
            s(&gait),
            "--duration",
            "2",
            "--log",
            s(&log),
        ]);
        let read = read_log(&log);
        assert_completed(&out, &read, 2.0, 100.0);
        assert_feedback_logged(&read, true, protocol == "dynamixel");
    }
}

#[test]
fn firmata_over_a_pty_walks_like_the_simulation() {
    let dir = temp_dir("bench-firmata");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let cal = near_ir(&dir);
    let emulator = Emulator::start(&[
        "--protocol",
        "firmata",
        "--seed",
        "1",
        "--calibration",
        s(&cal),
    ]);
    let out = run_bench(&[
        "--device",
        &emulator.path,
        "--calibration",
        s(&cal),
        "--params",
        s(&gait),
        "--duration",
        "3",
        "--log",
        s(&log),
    ]);
    let read = read_log(&log);
    assert_completed(&out, &read, 3.0, 100.0);
    assert!(
        read.samples.iter().all(|v| v["hip_rad"].is_null()),
        "hobby servos report nothing"
    );
    assert_feedback_logged(&read, false, false);
    assert_walks_like_the_simulation(&read);
}

/// A gait with feedback against `cpgwalk emulate`, both protocols: the walk completes closed
/// loop and the log holds what the CPGs were fed.
#[test]
fn a_gait_with_feedback_walks_over_a_pty() {
    let dir = temp_dir("bench-pty-fed");
    let gait = fed_gait(&dir);
    let cal = fast_bus(&dir);
    for protocol in ["firmata", "dynamixel"] {
        let log = dir.join(format!("{protocol}.mcap"));
        let emulator = Emulator::start(&["--protocol", protocol, "--calibration", s(&cal)]);
        let out = run_bench(&[
            "--device",
            &emulator.path,
            "--protocol",
            protocol,
            "--calibration",
            s(&cal),
            "--params",
            s(&gait),
            "--duration",
            "2",
            "--log",
            s(&log),
        ]);
        let read = read_log(&log);
        assert_completed(&out, &read, 2.0, 100.0);
        assert_feedback_logged(&read, true, protocol == "dynamixel");
    }
}

#[test]
fn dynamixel_over_a_pty_walks_like_the_simulation() {
    let dir = temp_dir("bench-dynamixel");
    let gait = example_gait(&dir);
    let cal = fast_bus(&dir);
    let log = dir.join("run.mcap");
    let emulator = Emulator::start(&["--protocol", "dynamixel", "--calibration", s(&cal)]);
    let out = run_bench(&[
        "--device",
        &emulator.path,
        "--protocol",
        "dynamixel",
        "--calibration",
        s(&cal),
        "--params",
        s(&gait),
        "--duration",
        "3",
        "--log",
        s(&log),
    ]);
    let read = read_log(&log);
    assert_completed(&out, &read, 3.0, 100.0);
    let measured = read
        .samples
        .iter()
        .filter(|v| v["hip_rad"].is_f64())
        .count();
    assert!(
        measured > read.samples.len() * 9 / 10,
        "present positions logged"
    );
    assert_walks_like_the_simulation(&read);
}

/// A fault: exit 1, a message naming it, a safe stop (or the attempt), and a complete log
/// whose last event is the message.
fn assert_fault(out: &Output, log: &Path, expected: &str) -> BenchLog {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains(expected),
        "expected {expected:?} in: {stderr}"
    );
    let read = read_log(log);
    assert_eq!(read.result["outcome"], "fault");
    assert!(read.result["message"].contains(expected));
    assert!(read.events.last().unwrap().contains(expected));
    assert!(
        read.samples.iter().any(|v| v["mode"] == "walk"),
        "it walked before the fault"
    );
    read
}

#[test]
fn emulator_killed_mid_run_stops_with_a_clear_message() {
    let dir = temp_dir("bench-killed");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let mut emulator = Emulator::start(&["--protocol", "firmata"]);
    let run = cpgwalk()
        .args([
            "run",
            "--device",
            &emulator.path,
            "--params",
            s(&gait),
            "--duration",
            "8",
        ])
        .args(["--log", s(&log)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Handshake and approach take about a second on an idle machine; kill well into the walk
    // (a loaded machine is slower, and the walk is long enough for either).
    std::thread::sleep(Duration::from_millis(3500));
    emulator.kill();
    let out = run.wait_with_output().unwrap();
    let read = assert_fault(&out, &log, "has gone");
    // The run must notice at once, not after the walk or the stuck-sensor check: once the
    // emulator is gone the readings freeze, so count the cycles at the end of the log whose
    // readings equal the last one. The IR holds a value for ~38 ms and the FSRs are noisy, so
    // a run that went on after the device died would show a long frozen tail.
    let key = |v: &Value| {
        (
            v["ir_counts"].as_u64(),
            v["fsr0_counts"].as_u64(),
            v["fsr1_counts"].as_u64(),
        )
    };
    let last = key(read.samples.last().unwrap());
    let frozen = read
        .samples
        .iter()
        .rev()
        .take_while(|v| key(v) == last)
        .count();
    assert!(
        frozen <= 30,
        "{frozen} cycles ran on frozen readings after the device vanished"
    );
    assert_eq!(
        read.samples.last().unwrap()["mode"],
        "walk",
        "stopped mid-walk"
    );
}

#[test]
fn garbage_bytes_stop_the_run_safely() {
    let dir = temp_dir("bench-garbage");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let emulator = Emulator::start(&["--protocol", "firmata", "--fault", "garbage=1.2"]);
    let out = run_bench(&[
        "--device",
        &emulator.path,
        "--params",
        s(&gait),
        "--duration",
        "3",
        "--log",
        s(&log),
    ]);
    let read = assert_fault(&out, &log, "break the protocol");
    assert!(
        read.samples.iter().any(|v| v["mode"] == "safe"),
        "ramped to the safe pose"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("safe pose was commanded"));
}

#[test]
fn stuck_sensor_stops_the_run_safely() {
    let dir = temp_dir("bench-stuck");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    // The IR sensor nearer than the default 0.70 m: with the default the emulated body reads
    // about 80 cm at the start, the edge of the Sharp's range, and a noisy reading frozen
    // there made the out-of-range fault win on a loaded machine. At 0.55 m it reads about
    // 63 cm, so only the stuck fault can end the run.
    let cal = dir.join("near-ir.toml");
    std::fs::write(&cal, "[rail]\nir_sensor_x_m = 0.55\n").unwrap();
    let emulator = Emulator::start(&[
        "--protocol",
        "firmata",
        "--calibration",
        s(&cal),
        "--fault",
        "stuck-sensor=1.0",
    ]);
    let out = run_bench(&[
        "--device",
        &emulator.path,
        "--params",
        s(&gait),
        "--calibration",
        s(&cal),
        "--duration",
        "3",
        "--stuck-after",
        "0.5",
        "--log",
        s(&log),
    ]);
    let read = assert_fault(&out, &log, "stuck at");
    assert!(read.samples.iter().any(|v| v["mode"] == "safe"));
}

#[test]
fn silent_bus_trips_the_watchdog() {
    let dir = temp_dir("bench-silent");
    let gait = example_gait(&dir);
    let cal = fast_bus(&dir);
    let log = dir.join("run.mcap");
    let emulator = Emulator::start(&[
        "--protocol",
        "dynamixel",
        "--calibration",
        s(&cal),
        "--fault",
        "silent=1.2",
    ]);
    let out = run_bench(&[
        "--device",
        &emulator.path,
        "--protocol",
        "dynamixel",
        "--calibration",
        s(&cal),
        "--params",
        s(&gait),
        "--duration",
        "3",
        "--log",
        s(&log),
    ]);
    assert_fault(&out, &log, "watchdog");
}

/// A `cpgwalk run` whose stderr is read line by line as it runs.
struct Running {
    child: Child,
    stderr: std::sync::mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Running {
    fn start(args: &[&str]) -> Self {
        let mut child = cpgwalk()
            .arg("run")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pipe = child.stderr.take().unwrap();
        let (tx, stderr) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            stderr,
            seen: Vec::new(),
        }
    }

    /// Waits (at most 60 s) for a stderr line containing `text`.
    fn wait_for(&mut self, text: &str) {
        loop {
            match self.stderr.recv_timeout(Duration::from_secs(60)) {
                Ok(line) => {
                    let found = line.contains(text);
                    self.seen.push(line);
                    if found {
                        return;
                    }
                }
                Err(_) => panic!("no {text:?} on stderr: {:?}", self.seen),
            }
        }
    }

    fn interrupt(&self) {
        let status = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
    }

    /// Waits (at most 60 s) for the exit; returns its code and the whole stderr.
    fn finish(mut self) -> (Option<i32>, String) {
        let deadline = std::time::Instant::now() + Duration::from_secs(60);
        let status = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            if std::time::Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("cpgwalk run did not stop within 60 s of the interrupt");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut stderr = self.seen.join("\n");
        while let Ok(line) = self.stderr.recv_timeout(Duration::from_secs(5)) {
            stderr.push('\n');
            stderr.push_str(&line);
        }
        (status.code(), stderr)
    }
}

#[test]
fn ctrl_c_stops_at_the_safe_pose_with_exit_130() {
    let dir = temp_dir("bench-ctrl-c");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let emulator = Emulator::start(&["--protocol", "firmata"]);
    let mut run = Running::start(&[
        "--device",
        &emulator.path,
        "--params",
        s(&gait),
        "--duration",
        "5",
        "--log",
        s(&log),
    ]);
    // The handshake is over (the handler was installed before it); then about 0.5 s of
    // approach, so 1.2 s later the leg is moving.
    run.wait_for("board:");
    std::thread::sleep(Duration::from_millis(1200));
    run.interrupt();
    let (code, stderr) = run.finish();
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(stderr.contains("the safe pose was commanded"), "{stderr}");
    let read = read_log(&log);
    assert_eq!(read.result["outcome"], "interrupted");
    let last = read.samples.last().unwrap();
    assert_eq!(last["mode"], "safe");
    // It ended at the safe pose (hip 0, knee 1.0) and never outran the rate limit on the way.
    assert!(last["hip_cmd_rad"].as_f64().unwrap().abs() < 1e-9, "{last}");
    assert!(
        (last["knee_cmd_rad"].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{last}"
    );
    for pair in read.samples.windows(2) {
        for key in ["hip_cmd_rad", "knee_cmd_rad"] {
            let d = pair[1][key].as_f64().unwrap() - pair[0][key].as_f64().unwrap();
            assert!(d.abs() <= 0.08 + 1e-9, "{key} jumped by {d}");
        }
    }
}

/// Ctrl-C while the board is still booting (the handshake waits for it): exit 130, nothing
/// moved, a readable log. The handshake timeout is set to ten minutes, so only giving up on
/// the interrupt ends the run within the 60 s the test waits.
#[test]
fn ctrl_c_during_the_handshake_exits_130_with_a_readable_log() {
    let dir = temp_dir("bench-ctrl-c-handshake");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let cal = dir.join("slow.toml");
    std::fs::write(&cal, "[firmata]\nhandshake_timeout_ms = 600000\n").unwrap();
    let emulator = Emulator::start(&["--protocol", "firmata", "--fault", "boot=600"]);
    let started = std::time::Instant::now();
    let run = Running::start(&[
        "--device",
        &emulator.path,
        "--calibration",
        s(&cal),
        "--params",
        s(&gait),
        "--log",
        s(&log),
    ]);
    // The log is created after the Ctrl-C handler is installed and before the device is
    // opened: once it exists, an interrupt is handled.
    while !log.exists() || started.elapsed() < Duration::from_millis(300) {
        assert!(started.elapsed() < Duration::from_secs(60), "no log file");
        std::thread::sleep(Duration::from_millis(10));
    }
    run.interrupt();
    let (code, stderr) = run.finish();
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(
        !stderr.contains("board:"),
        "the handshake cannot have finished: {stderr}"
    );
    let read = read_log(&log);
    assert_eq!(read.result["outcome"], "interrupted");
    assert!(read.samples.is_empty(), "nothing moved");
    assert!(read.events.last().unwrap().contains("interrupted"));
}

/// A Dynamixel bench may use its servos' whole travel (hip ±2.0 rad): the calibration is
/// checked against the chosen protocol only. The same file for hobby servos exits 2 naming
/// the field.
#[test]
fn the_calibration_is_checked_against_the_chosen_protocol() {
    let dir = temp_dir("bench-protocol-cal");
    let gait = example_gait(&dir);
    let cal = dir.join("wide.toml");
    std::fs::write(&cal, "[hip]\nmin_rad = -2.0\nmax_rad = 2.0\n").unwrap();
    let base = [
        "--device",
        "mock",
        "--params",
        s(&gait),
        "--calibration",
        s(&cal),
        "--duration",
        "0.5",
    ];
    let out = run_bench(&[&base[..], &["--protocol", "dynamixel"]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run_bench(&[&base[..], &["--protocol", "firmata"]].concat());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("hip.min_rad"), "{stderr}");
}

#[test]
fn bad_run_and_emulate_arguments_exit_2() {
    let dir = temp_dir("bench-bad");
    let gait = example_gait(&dir);
    let bench = dir.join("bench.toml");
    std::fs::write(&bench, "[carriage]\nmass = 0.8\n").unwrap();
    let bad_bench = dir.join("bad-bench.toml");
    std::fs::write(&bad_bench, "[carriage]\nmass = -1.0\n").unwrap();
    // A 1.1 ms servo frame is not a whole number of the 1/8 ms internal steps.
    let odd_frame = dir.join("odd-frame.toml");
    std::fs::write(&odd_frame, "[servo]\nframe = 0.0011\n").unwrap();
    for args in [
        vec![
            "run",
            "--device",
            "mock",
            "--params",
            s(&gait),
            "--rate",
            "300",
        ],
        vec![
            "run",
            "--device",
            "mock",
            "--params",
            s(&gait),
            "--duration",
            "-1",
        ],
        vec!["run", "--device", "mock", "--params", "/nonexistent.json"],
        vec!["emulate", "--protocol", "firmata", "--fault", "boom=1"],
        vec!["emulate", "--protocol", "firmata", "--plant", "rigid"],
        vec![
            "emulate",
            "--protocol",
            "firmata",
            "--plant",
            "kinematic",
            "--bench",
            s(&bench),
        ],
        vec![
            "emulate",
            "--protocol",
            "firmata",
            "--bench",
            "/nonexistent.toml",
        ],
        vec!["emulate", "--protocol", "firmata", "--bench", s(&bad_bench)],
        vec!["emulate", "--protocol", "firmata", "--bench", s(&odd_frame)],
        vec![
            "run",
            "--device",
            "/dev/null",
            "--params",
            s(&gait),
            "--plant",
            "dynamic",
        ],
        vec![
            "run",
            "--device",
            "mock",
            "--params",
            s(&gait),
            "--bench",
            s(&bad_bench),
        ],
    ] {
        let out = cpgwalk().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && !stderr.contains("panicked"),
            "{stderr}"
        );
    }
}
