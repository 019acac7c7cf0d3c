//! The damage scenarios of `benches/damage/` through the CLI: `simulate --bench` and
//! `evolve --bench` score on the damaged bench, `run --device mock --bench` reads a dead FSR
//! as no contact, and `emulate`'s `bench FILE` on stdin changes the running plant (over a
//! pty: the same gait walks far less after a switch to the stuck knee).

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use gait::file::GaitFile;
use gait::{Genome, Settings};

use crate::bench::{assert_completed, example_gait, read_log};
use crate::util::{cpgwalk, ok, s, short_config, temp_dir};

fn scenario(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../benches/damage")
        .join(format!("{name}.toml"))
}

/// `simulate --model dynamic [--bench FILE]`'s 10 s distance (m) of the gait file.
fn simulated_distance(gait: &Path, bench: Option<&Path>) -> f64 {
    let mut args = vec!["simulate", "--params", s(gait), "--model", "dynamic"];
    args.extend(["--csv", "/dev/null"]);
    if let Some(b) = bench {
        args.extend(["--bench", s(b)]);
    }
    let out = cpgwalk().args(&args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let (_, after) = stderr.split_once("distance = ").expect("a distance");
    after.split_whitespace().next().unwrap().parse().unwrap()
}

/// `Genome::EXAMPLE` with contact gating and a knee load reflex: a gait that senses its
/// foot's load.
fn fed_gait(dir: &Path) -> PathBuf {
    use cpg::{Feedback, JointFeedback, Joints};
    let genome = Genome {
        feedback: Feedback {
            joints: Joints {
                hip: JointFeedback {
                    gate: 0.5,
                    ..JointFeedback::NONE
                },
                knee: JointFeedback {
                    load: 0.3,
                    ..JointFeedback::NONE
                },
            },
            reset: None,
        },
        ..Genome::EXAMPLE
    };
    let path = dir.join("fed.json");
    std::fs::write(&path, GaitFile::new(genome, Settings::default()).to_json()).unwrap();
    path
}

/// On the kinetic model the example gait walks less far with a weak or stuck knee,
/// differently with a slippery foot or a heavy carriage; a dead FSR leaves an open-loop gait's
/// distance to the bit and changes a gait that senses its load.
#[test]
fn simulate_scores_each_scenario() {
    let dir = temp_dir("damage-simulate");
    let gait = example_gait(&dir);
    let nominal = simulated_distance(&gait, None);
    let on = |name: &str| simulated_distance(&gait, Some(&scenario(name)));
    assert!(nominal > 0.3, "nominal {nominal} m");
    for name in ["weak-knee", "stuck-knee"] {
        let d = on(name);
        assert!(d < 0.5 * nominal, "{name}: {d} m against {nominal} m");
    }
    // The example gait walks farther on both (0.75 m and 0.79 m against 0.64 m); the seed-2
    // dynamic gait of docs/repertoire.md walks less far on the slippery foot.
    for name in ["slippery-foot", "heavy-carriage"] {
        let d = on(name);
        assert!(
            (d - nominal).abs() > 0.05,
            "{name}: {d} m against {nominal} m"
        );
    }
    assert_eq!(on("dead-fsr").to_bits(), nominal.to_bits());
    let fed = fed_gait(&dir);
    let fed_nominal = simulated_distance(&fed, None);
    let fed_dead = simulated_distance(&fed, Some(&scenario("dead-fsr")));
    assert_ne!(fed_dead.to_bits(), fed_nominal.to_bits(), "{fed_dead} m");
}

/// `evolve --bench` evolves on the damaged bench: the run's gait file records it, and its
/// best scores as `simulate` on that bench says.
#[test]
fn evolve_runs_on_a_damaged_bench() {
    let dir = temp_dir("damage-evolve");
    let out = dir.join("run");
    let weak = scenario("weak-knee");
    ok(&[
        "evolve",
        "--model",
        "dynamic",
        "--bench",
        s(&weak),
        "--config",
        s(&short_config(&dir)),
        "--pop",
        "8",
        "--generations",
        "2",
        "--threads",
        "1",
        "--seed",
        "1",
        "--out",
        s(&out),
    ]);
    let best = std::fs::read_to_string(out.join("best.json")).unwrap();
    let file = GaitFile::from_json(&best).unwrap();
    assert_eq!(file.settings.model, gait::Model::Dynamic);
    let bench = file
        .settings
        .bench
        .expect("the gait file records its bench");
    assert_eq!(bench.servo.knee_strength, 0.35);
    // `simulate` reproduces the recorded costs on the file's own (damaged) bench.
    let check = cpgwalk()
        .args([
            "simulate",
            "--params",
            s(&out.join("best.json")),
            "--csv",
            "/dev/null",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&check.stderr);
    assert!(stderr.contains("reproduced bit for bit"), "{stderr}");
}

/// `run --device mock --bench dead-fsr.toml`: the walk completes and no cycle senses any
/// load on the foot, where the nominal bench senses it in stance.
#[test]
fn a_dead_fsr_on_the_mock_senses_no_load() {
    let dir = temp_dir("damage-mock-fsr");
    let gait = example_gait(&dir);
    let mut loaded = Vec::new();
    for bench in [None, Some(scenario("dead-fsr"))] {
        let log = dir.join("run.mcap");
        let mut args = vec!["run", "--device", "mock", "--params", s(&gait)];
        args.extend(["--duration", "2", "--log", s(&log)]);
        if let Some(b) = &bench {
            args.extend(["--bench", s(b)]);
        }
        let out = cpgwalk().args(&args).output().unwrap();
        let read = read_log(&log);
        assert_completed(&out, &read, 2.0, 100.0);
        let walk: Vec<_> = read
            .samples
            .iter()
            .filter(|v| v["mode"] == "walk")
            .collect();
        let counts = |v: &serde_json::Value, key: &str| v[key].as_u64().unwrap();
        let pressed = |v: &&&serde_json::Value| {
            counts(v, "fsr0_counts") + counts(v, "fsr1_counts") > 0 || v["stance"] == true
        };
        loaded.push(walk.iter().filter(pressed).count());
    }
    assert!(loaded[0] > 20, "nominal: {} cycles loaded", loaded[0]);
    assert_eq!(loaded[1], 0, "dead FSR: {} cycles loaded", loaded[1]);
}

/// The body's move over a bench log's walk (m, from the IR estimate).
fn walked(log: &Path) -> f64 {
    let read = read_log(log);
    let x: Vec<f64> = read
        .samples
        .iter()
        .filter(|v| v["mode"] == "walk")
        .filter_map(|v| v["x_body_m"].as_f64())
        .collect();
    x.last().unwrap() - x.first().unwrap()
}

/// `bench FILE` on `cpgwalk emulate`'s stdin switches the running plant: over one emulator
/// session the example gait walks 3 s on the nominal bench, then the switch to
/// `stuck-knee.toml` is reported on stderr, and the same 3 s walk moves the body far less (on
/// the mock the example gait goes nowhere with its knee stuck). A bench file that cannot be
/// used is reported and changes nothing.
#[test]
fn bench_on_emulate_stdin_changes_the_plant_mid_session() {
    let dir = temp_dir("damage-emulate");
    let gait = example_gait(&dir);
    let mut child = cpgwalk()
        .args(["emulate", "--protocol", "firmata", "--seed", "1"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut device = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut device)
        .unwrap();
    let device = device.trim().to_string();
    assert!(device.starts_with("/dev/"), "{device:?}");
    let (tx, lines) = std::sync::mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                return;
            }
        }
    });
    let walk = |name: &str| {
        let log = dir.join(format!("{name}.mcap"));
        let out = Command::new(env!("CARGO_BIN_EXE_cpgwalk"))
            .args(["run", "--device", &device, "--params", s(&gait)])
            .args(["--duration", "3", "--log", s(&log)])
            .output()
            .unwrap();
        assert_completed(&out, &read_log(&log), 3.0, 100.0);
        walked(&log)
    };
    let mut command = |line: String| {
        let stdin = child.stdin.as_mut().unwrap();
        writeln!(stdin, "{line}").unwrap();
        stdin.flush().unwrap();
        // The emulator's answer on stderr (it reads stdin on its own thread).
        lines
            .recv_timeout(std::time::Duration::from_secs(30))
            .expect("emulate reports the command")
    };
    let before = walk("nominal");
    let refused = command(format!("bench {}", dir.join("missing.toml").display()));
    assert!(refused.contains("the plant keeps its bench"), "{refused}");
    let stuck = scenario("stuck-knee");
    let switched = command(format!("bench {}", stuck.display()));
    assert!(
        switched.starts_with("emulate: bench ") && switched.contains("knee range [0.35, 0.36]"),
        "{switched}"
    );
    let after = walk("stuck");
    let _ = child.kill();
    let _ = child.wait();
    assert!(before > 0.1, "nominal: walked {before} m");
    assert!(
        after < 0.5 * before,
        "weak knee: walked {after} m against {before} m"
    );
}
