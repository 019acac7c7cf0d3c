//! `identify`: a bench whose parameters differ from the nominal ones is logged on the mock
//! (`run --device mock --bench`), and `identify` recovers them from two logs, predicts a third,
//! held-out walk better than the nominal bench does, and refuses bad input with exit code 2.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::bench::example_gait;
use crate::util::{bad, ok, s, temp_dir};

/// The "real" bench of the test: softer servos (kp 10 → 6 N·m/rad), slower ones (no-load
/// speed 6 → 3 rad/s), a stickier rail (Coulomb 0.1 → 0.2 N) and a more slippery foot (μ 0.8
/// → 0.48), at the Dynamixels' 1 ms frame; the rest nominal. The example gait walks 0.26 m in
/// 6 s on it, 0.42 m on the nominal bench.
const TRUTH: &str = "[servo]\nkp = 6.0\nno_load_speed = 3.0\nframe = 0.001\n\n\
                     [carriage]\ncoulomb = 0.2\n\n[contact]\nfriction = 0.48\n";

/// Each identifiable parameter's true value and the relative error allowed, from the fits
/// with seeds 1–6 (`docs/identify.md`; this test runs seed 1, the default):
///
/// - The servos' gain, stall torque and no-load speed: 10 %. The mock's Dynamixels measure the
///   angles without noise, and the angles show the servos' stiffness, torque and speed under
///   load directly: recovered within 3.4 %, 3.1 % and 0.6 %.
/// - The rail's Coulomb friction and the foot's friction: 25 %. Only the body position shows
///   them, through the IR's noise (3.5 mm RMS after the median at 10–35 cm), and they trade
///   against the rail's viscous friction and each other: recovered within 11 % and 14 % (the
///   foot's friction 0.42–0.52, mostly low: with everything else true the cost of these two
///   logs is least at μ ≈ 0.44, a bias of the IR noise they happen to have).
///
/// Not checked: `carriage.viscous`, which the data hardly constrain (fitted 0.14–0.52 against
/// 0.5: at the carriage's speeds of a few cm/s its force, 0.5 N·s/m × 0.05 m/s, is a tenth
/// of the Coulomb force's and barely changes with the speed), and `servo.frame`, which they
/// cannot (every frame that divides the 10 ms control period, 0.125–1.25 ms, 2 ms, 10 ms,
/// latches each command at once and replays identically: the cost is flat across them;
/// fitted 0.625–1.375 ms).
const RECOVERED: [(&str, f64, f64); 5] = [
    ("servo.kp", 6.0, 0.10),
    ("servo.torque_limit", 1.0, 0.10),
    ("servo.no_load_speed", 3.0, 0.10),
    ("carriage.coulomb", 0.2, 0.25),
    ("contact.friction", 0.48, 0.25),
];

fn truth_file(dir: &Path) -> PathBuf {
    let path = dir.join("truth.toml");
    std::fs::write(&path, TRUTH).unwrap();
    path
}

/// The IR sensor 0.40 m ahead (as the bench tests' walks): 0.3 cm per ADC step over the
/// walks' 10–35 cm instead of about 1 cm at 70 cm, where the body estimate's noise would
/// drown the rail's and the foot's friction.
fn near_ir(dir: &Path) -> PathBuf {
    let path = dir.join("near.toml");
    std::fs::write(&path, "[rail]\nir_sensor_x_m = 0.40\n").unwrap();
    path
}

/// A mock run of the example gait on `bench` with Dynamixels, logged to `name`.mcap.
fn log(dir: &Path, gait: &Path, bench: &Path, name: &str, duration: &str, seed: &str) -> PathBuf {
    let log = dir.join(format!("{name}.mcap"));
    let cal = near_ir(dir);
    ok(&[
        "run",
        "--device",
        "mock",
        "--protocol",
        "dynamixel",
        "--calibration",
        s(&cal),
        "--params",
        s(gait),
        "--bench",
        s(bench),
        "--duration",
        duration,
        "--seed",
        seed,
        "--log",
        s(&log),
    ]);
    log
}

fn report(out: &Path) -> Value {
    let path = out.with_extension("report.json");
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn param(report: &Value, name: &str) -> Value {
    report["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("{name} in {report}"))
        .clone()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number: {v}"))
}

/// Identification end to end: two logs (3 s and 4 s walks) fitted with the default
/// parameters, seed and budget; a third (6 s) held out. About 20 s of the test's time (800
/// evaluations of 9 s of replay each, on two threads).
#[test]
fn identify_recovers_a_mismatched_bench_and_predicts_a_held_out_walk() {
    let dir = temp_dir("identify");
    let gait = example_gait(&dir);
    let truth = truth_file(&dir);
    let a = log(&dir, &gait, &truth, "a", "3", "1");
    let b = log(&dir, &gait, &truth, "b", "4", "2");
    let held = log(&dir, &gait, &truth, "held", "6", "3");
    let out = dir.join("fitted.toml");
    let stdout = ok(&[
        "identify",
        "--log",
        s(&a),
        "--log",
        s(&b),
        "--holdout",
        s(&held),
        "--threads",
        "2",
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert!(
        stdout.contains("servo.kp") && stdout.contains("held-out logs:"),
        "{stdout}"
    );
    let r = report(&out);

    // The recovered parameters.
    for (name, truth, tolerance) in RECOVERED {
        let fitted = f(&param(&r, name)["fitted"]);
        assert!(
            (fitted - truth).abs() <= tolerance * truth,
            "{name}: fitted {fitted}, truth {truth}\n{stdout}"
        );
    }
    // The bench file is the nominal Dynamixel bench with the fitted values.
    let fitted = dynamics::Bench::from_toml(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(fitted.servo.kp, f(&param(&r, "servo.kp")["fitted"]));
    assert_eq!(fitted.links, dynamics::Bench::NOMINAL.links);
    assert_eq!(fitted.carriage.mass, dynamics::Bench::NOMINAL.carriage.mass);

    // The residuals fall, channel by channel (measured: angles 0.16–0.21 rad → 0.0005 rad,
    // body 6.4–6.7 cm → 0.35 cm, the IR's noise: the true bench's own is 0.35–0.38 cm).
    assert!(
        f(&r["cost_fitted"]) < 0.01 * f(&r["cost_start"]),
        "cost {} -> {}",
        r["cost_start"],
        r["cost_fitted"]
    );
    for l in r["logs"].as_array().unwrap() {
        for (key, factor) in [
            ("hip_rms_rad", 0.05),
            ("knee_rms_rad", 0.05),
            ("x_body_rms_m", 0.2),
        ] {
            let (before, after) = (f(&l["start"][key]), f(&l["fitted"][key]));
            assert!(
                after < factor * before,
                "{key}: {before} -> {after}\n{stdout}"
            );
        }
    }

    // The held-out walk: the fitted bench predicts its distance far better than the nominal
    // one (measured: 15 cm off with the nominal bench, 0.2–0.4 cm with the fitted ones of
    // seeds 1–6, 0.5 cm with the true bench: the IR's noise at the walk's two ends).
    let h = &r["holdout"][0];
    let logged = f(&h["logged_distance_m"]);
    let (before, after) = (
        f(&h["start"]["distance_error_m"]).abs(),
        f(&h["fitted"]["distance_error_m"]).abs(),
    );
    assert!(logged > 0.2, "the held-out log walks: {logged}");
    assert!(
        after < 0.25 * before && after < 0.02,
        "held-out distance error: nominal {before}, fitted {after} (logged {logged})\n{stdout}"
    );
}

/// Bad input exits 2 with a message: a missing file, a file that is not MCAP, an MCAP log that
/// is not a bench log, a bench log without samples, an unknown parameter; a kinematic plant's
/// log is a bench log like any other.
#[test]
fn identify_refuses_bad_input_and_reads_any_bench_log() {
    let dir = temp_dir("identify-bad");
    let gait = example_gait(&dir);
    let out = dir.join("fitted.toml");
    let o = s(&out);

    let e = bad(&["identify", "--log", "/nonexistent.mcap", "--out", o]);
    assert!(e.contains("cannot read the log"), "{e}");
    let e = bad(&["identify", "--log", s(&gait), "--out", o]);
    assert!(e.contains("not an MCAP file"), "{e}");

    // A rollout log of `simulate` is MCAP, but not a bench log.
    let rollout = dir.join("rollout.mcap");
    ok(&["simulate", "--params", s(&gait), "--mcap", s(&rollout)]);
    let e = bad(&["identify", "--log", s(&rollout), "--out", o]);
    assert!(e.contains("not a bench log"), "{e}");

    // A run that could not open its device leaves a log without samples.
    let empty = dir.join("empty.mcap");
    let failed = crate::util::run(&[
        "run",
        "--device",
        "/nonexistent-tty",
        "--params",
        s(&gait),
        "--log",
        s(&empty),
    ]);
    assert!(!failed.status.success());
    let e = bad(&["identify", "--log", s(&empty), "--out", o]);
    assert!(e.contains("no /bench/sample messages"), "{e}");

    // A kinematic plant's log, hobby servos: only the body is compared.
    let kin = dir.join("kin.mcap");
    ok(&[
        "run",
        "--device",
        "mock",
        "--plant",
        "kinematic",
        "--params",
        s(&gait),
        "--duration",
        "1",
        "--log",
        s(&kin),
    ]);
    let e = bad(&[
        "identify",
        "--log",
        s(&kin),
        "--params",
        "servo.kp,servo.gain",
        "--out",
        o,
    ]);
    assert!(
        e.contains("unknown parameter \"servo.gain\"") && e.contains("contact.friction"),
        "{e}"
    );
    let e = bad(&[
        "identify",
        "--log",
        s(&kin),
        "--evaluations",
        "0",
        "--out",
        o,
    ]);
    assert!(e.contains("--evaluations"), "{e}");
    let e = bad(&["identify", "--log", s(&kin), "--out", s(&kin)]);
    assert!(e.contains("overwrite"), "{e}");
    ok(&[
        "identify",
        "--log",
        s(&kin),
        "--params",
        "servo.kp",
        "--evaluations",
        "20",
        "--out",
        o,
        "--quiet",
    ]);
    let r = report(&out);
    assert_eq!(r["logs"][0]["plant"], "kinematic");
    assert!(r["logs"][0]["start"]["hip_rms_rad"].is_null(), "{r}");
    assert!(f(&r["logs"][0]["start"]["x_body_rms_m"]) >= 0.0);
    assert!(f(&r["cost_fitted"]) <= f(&r["cost_start"]));
}
