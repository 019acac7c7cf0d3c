//! Identification on the mock in simulated time: bench logs written here from a mock run on a
//! known bench (the mock driven as `cpgwalk run` drives it: the safe pose, torque on, then one
//! command per control cycle), fitted from a wrong start, and the known parameters recovered;
//! the report's JSON round trip; bad logs refused naming the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use bench_io::mock::{MockBench, MockConfig, Plant, SensorParams};
use bench_io::{Calibration, JointActuator, JointAngles, Protocol};
use dynamics::Bench;
use identify::{Fitting, IdentifyError, Logs, Quiet, Report, parse_params};

const RATE_HZ: f64 = 100.0;
const X0: f64 = 0.45;

/// The upper median of `v` (the controller's).
fn upper_median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// A temporary directory of its own per test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cpgwalk-identify-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a bench log of `seconds` of a swinging leg on the mock's Dynamixel bench on `truth`:
/// 0.5 s holding the first pose, then the walk (`mode = walk`), angles measured every cycle and
/// the body estimated by a running median of the carriage position (window 15).
fn write_log(path: &Path, truth: &Bench, seconds: f64, phase: f64) {
    let cal = Calibration::default();
    let mut config = MockConfig::for_protocol(Protocol::Dynamixel, 0);
    config.sensors = SensorParams::noiseless();
    config.plant = Plant::Dynamic(*truth);
    config.initial_x_b_m = X0;
    let mut mock = MockBench::new(cal, config).unwrap();
    mock.write_angles(cal.safe_pose.angles()).unwrap();
    mock.enable_torque().unwrap();

    let file = std::fs::File::create(path).unwrap();
    let mut writer = mcap::Writer::new(std::io::BufWriter::new(file)).unwrap();
    let mut meta = BTreeMap::new();
    meta.insert("protocol".to_string(), "dynamixel".to_string());
    meta.insert("rate_hz".to_string(), RATE_HZ.to_string());
    meta.insert("calibration".to_string(), cal.to_toml_string().unwrap());
    meta.insert("plant".to_string(), "dynamic".to_string());
    writer
        .write_metadata(&mcap::records::Metadata {
            name: "cpgwalk.bench".into(),
            metadata: meta,
        })
        .unwrap();
    let channel = writer
        .add_channel(0, "/bench/sample", "json", &BTreeMap::new())
        .unwrap();

    let period_ns = (1e9 / RATE_HZ) as u64;
    let cycles = (seconds * RATE_HZ) as u64;
    let mut window = Vec::new();
    for k in 0..cycles {
        let t_ns = k * period_ns;
        if k > 0 {
            mock.advance(Duration::from_nanos(period_ns));
        }
        let q = mock.measured_angles();
        window.push(mock.x_b());
        if window.len() > 15 {
            window.remove(0);
        }
        let t = t_ns as f64 * 1e-9;
        let walk = t >= 0.5;
        let s = if walk { t - 0.5 } else { 0.0 };
        let w = 2.0 * std::f64::consts::PI * 1.5;
        let cmd = JointAngles::new(
            0.35 * (w * s + phase).sin(),
            1.0 + 0.45 * (w * s + phase + 1.2).sin(),
        );
        let sample = serde_json::json!({
            "hip_cmd_rad": cmd.hip,
            "knee_cmd_rad": cmd.knee,
            "hip_rad": q.hip,
            "knee_rad": q.knee,
            "ir_m": 0.3,
            "x_body_m": upper_median(&window),
            "mode": if walk { "walk" } else { "approach" },
        });
        writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: k as u32,
                    log_time: t_ns,
                    publish_time: t_ns,
                },
                sample.to_string().as_bytes(),
            )
            .unwrap();
        mock.write_angles(cmd).unwrap();
    }
    writer.finish().unwrap();
}

fn truth() -> Bench {
    let mut b = Bench::NOMINAL;
    b.servo.kp = 14.0;
    b.servo.no_load_speed = 4.5;
    b.servo.frame = 0.005;
    b
}

#[test]
fn the_truth_replays_its_own_logs_exactly_and_a_fit_recovers_it() {
    let d = dir("recover");
    let (a, b) = (d.join("a.mcap"), d.join("b.mcap"));
    write_log(&a, &truth(), 2.5, 0.0);
    write_log(&b, &truth(), 2.0, 1.0);
    let logs = Logs::read(std::slice::from_ref(&a), std::slice::from_ref(&b)).unwrap();
    assert_eq!(logs.protocol(), Protocol::Dynamixel);
    assert_eq!(logs.fitted[0].cycles(), 250);

    // Started from the truth, the cost is zero: the replay is the bench.
    let mut at_truth = Fitting::new(truth());
    at_truth.params = parse_params(Some(&["servo.kp"])).unwrap();
    at_truth.evaluations = 1;
    let r = identify::identify(&logs, &at_truth, &mut Quiet)
        .unwrap()
        .report;
    assert!(r.cost_start < 1e-20, "{}", r.cost_start);
    assert!(r.logs[0].start.hip_rms_rad.unwrap() < 1e-12);

    // From a wrong start (gain and speed off by 1.6×), the fit finds the truth.
    let mut wrong = truth();
    wrong.servo.kp = 14.0 / 1.6;
    wrong.servo.no_load_speed = 4.5 * 1.6;
    let mut fitting = Fitting::new(wrong);
    fitting.params = parse_params(Some(&["servo.kp", "servo.no_load_speed"])).unwrap();
    fitting.evaluations = 160;
    fitting.threads = 2;
    let fitted = identify::identify(&logs, &fitting, &mut Quiet).unwrap();
    let r = &fitted.report;
    assert_eq!(r.evaluations, 160);
    assert!(r.cost_fitted < r.cost_start * 1e-3, "{r}");
    for (got, want) in [
        (fitted.bench.servo.kp, 14.0),
        (fitted.bench.servo.no_load_speed, 4.5),
    ] {
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "fitted {got}, truth {want}\n{r}"
        );
    }
    // Both are identifiable, each interval holds its fit and is narrow (noise-free logs).
    for p in &r.params {
        assert!(p.identifiable, "{}", p.name);
        let [lo, hi] = p
            .interval
            .unwrap_or_else(|| panic!("{}: no interval", p.name));
        assert!(
            lo <= p.fitted && p.fitted <= hi && hi / lo < 1.05,
            "{}: {lo}..{hi}",
            p.name
        );
    }
    // Everything not fitted is the start's.
    let mut rest = fitted.bench;
    rest.servo.kp = wrong.servo.kp;
    rest.servo.no_load_speed = wrong.servo.no_load_speed;
    assert_eq!(rest, wrong);
    // The held-out log is predicted better too.
    let h = &r.holdout[0];
    assert!(
        h.fitted.hip_rms_rad.unwrap() < 0.2 * h.start.hip_rms_rad.unwrap(),
        "{r}"
    );

    // The report's JSON round trip, and the bench file's.
    let json = serde_json::to_string(r).unwrap();
    let back: Report = serde_json::from_str(&json).unwrap();
    assert_eq!(&back, r);
    let text = fitted.bench_file(&logs, &fitting).unwrap();
    assert!(text.starts_with("# Fitted by `cpgwalk identify` (seed 1, 160 evaluations)"));
    assert_eq!(Bench::from_toml(&text).unwrap(), fitted.bench);
    // The table shows every parameter.
    let table = r.to_string();
    assert!(table.contains("servo.no_load_speed") && table.contains("held-out logs:"));
    std::fs::remove_dir_all(&d).ok();
}

/// The servo latency, an effect fitted only when named, is recovered from logs of a bench
/// that has it, from a start without (to the internal step it is snapped to).
#[test]
fn a_fit_recovers_the_servo_latency() {
    let d = dir("latency");
    let a = d.join("a.mcap");
    let mut late = truth();
    late.servo.latency = 0.012;
    write_log(&a, &late, 2.5, 0.0);
    let logs = Logs::read(std::slice::from_ref(&a), &[]).unwrap();
    let mut fitting = Fitting::new(truth());
    fitting.params = parse_params(Some(&["servo.latency"])).unwrap();
    fitting.evaluations = 60;
    fitting.threads = 2;
    let fitted = identify::identify(&logs, &fitting, &mut Quiet).unwrap();
    let r = &fitted.report;
    assert!(r.cost_fitted < r.cost_start * 1e-3, "{r}");
    let got = fitted.bench.servo.latency;
    eprintln!(
        "fitted latency {got} s, cost {} -> {}",
        r.cost_start, r.cost_fitted
    );
    assert!(
        (got - 0.012).abs() <= 2.0 * identify::FRAME_STEP,
        "fitted {got} s, truth 0.012 s\n{r}"
    );
    let mut rest = fitted.bench;
    rest.servo.latency = 0.0;
    assert_eq!(rest, truth());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_logs_and_names_are_refused_saying_what_is_wrong() {
    let d = dir("bad");
    let missing = d.join("missing.mcap");
    let e = Logs::read(&[missing], &[]).unwrap_err();
    assert!(
        matches!(e, IdentifyError::ReadLog { .. }) && e.is_bad_input(),
        "{e}"
    );
    assert!(e.to_string().contains("cannot read the log"), "{e}");

    let junk = d.join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file").unwrap();
    let e = Logs::read(std::slice::from_ref(&junk), &[]).unwrap_err();
    assert!(
        e.to_string().starts_with(&junk.display().to_string()),
        "{e}"
    );

    assert!(matches!(Logs::read(&[], &[]), Err(IdentifyError::NoLogs)));
    let e = parse_params(Some(&["servo.gain"])).unwrap_err();
    assert!(e.to_string().contains("contact.friction"), "{e}");
    assert!(identify::check_evaluations(0).is_err());
    std::fs::remove_dir_all(&d).ok();
}
