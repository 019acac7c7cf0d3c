use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::util::{bad, ok, run, s, temp_dir};

/// The example gait (2 s, to keep the tests quick) in `dir`.
fn example_gait(dir: &Path) -> PathBuf {
    let settings = gait::Settings {
        duration: 2.0,
        ..gait::Settings::default()
    };
    let file = gait::file::GaitFile::new(gait::Genome::EXAMPLE, settings);
    let path = dir.join("example.json");
    std::fs::write(&path, file.to_json()).unwrap();
    path
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `simulate`'s costs line: (energy, violation, distance), exactly as printed.
fn simulated_costs(args: &[&str]) -> [f64; 3] {
    let out = run(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr.lines().find(|l| l.starts_with("J1 = ")).unwrap();
    let value = |key: &str| -> f64 {
        let rest = &line[line.find(key).unwrap() + key.len()..];
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    [
        value("energy = "),
        value("violation = "),
        value("distance = "),
    ]
}

fn costs_of(v: &Value) -> [f64; 3] {
    ["energy", "violation", "distance"].map(|k| v[k].as_f64().unwrap())
}

/// The example gait over randomised benches: the table, the JSON, the nominal row equal to
/// `simulate --model dynamic` and a randomised row equal to `simulate` on that bench, bit
/// for bit; the same seed gives the same numbers on any number of threads.
#[test]
fn evaluate_reproduces_simulate_and_its_own_numbers() {
    let dir = temp_dir("evaluate-example");
    let gait = example_gait(&dir);
    let json = dir.join("eval.json");
    let base = [
        "evaluate",
        "--params",
        s(&gait),
        "--benches",
        "6",
        "--seed",
        "7",
    ];
    let table = ok(&[&base[..], &["--json", s(&json), "--threads", "2", "-q"]].concat());
    for row in [
        "nominal",
        "mean",
        "worst (bench",
        "5 % quantile",
        "median",
        "kept = ",
    ] {
        assert!(table.contains(row), "{row}: {table}");
    }
    let report = read_json(&json);
    assert_eq!(report["seed"], 7);
    assert_eq!(report["benches"], 6);
    let benches = report["randomized"].as_array().unwrap();
    assert_eq!(benches.len(), 6);

    // The nominal row is `simulate --model dynamic`, bit for bit.
    let nominal = costs_of(&report["nominal"]["costs"]);
    let simulated = simulated_costs(&["simulate", "--params", s(&gait), "--model", "dynamic"]);
    assert_eq!(nominal.map(f64::to_bits), simulated.map(f64::to_bits));

    // A randomised bench's parameters, as a bench file, give its costs in `simulate`.
    let third = &benches[3];
    let p = &third["params"];
    let bench_file = dir.join("third.toml");
    // Every drawn parameter (`table.field`) in its table.
    let mut tables: std::collections::BTreeMap<&str, String> = Default::default();
    for (name, value) in p.as_object().unwrap() {
        let (table, field) = name.split_once('.').unwrap();
        let line = format!("{field} = {:?}\n", value.as_f64().unwrap());
        tables.entry(table).or_default().push_str(&line);
    }
    assert_eq!(tables.len(), 4, "{tables:?}"); // servo, contact, carriage, start
    let text: String = tables
        .iter()
        .map(|(table, lines)| format!("[{table}]\n{lines}"))
        .collect();
    std::fs::write(&bench_file, text).unwrap();
    let simulated = simulated_costs(&[
        "simulate",
        "--params",
        s(&gait),
        "--model",
        "dynamic",
        "--bench",
        s(&bench_file),
    ]);
    assert_eq!(
        costs_of(&third["costs"]).map(f64::to_bits),
        simulated.map(f64::to_bits)
    );
    // Within the default ranges.
    let kp = p["servo.kp"].as_f64().unwrap();
    assert!((3.0..=30.0).contains(&kp), "{kp}");
    let frame = p["servo.frame"].as_f64().unwrap();
    assert!(frame == 0.001 || frame == 0.02, "{frame}");
    let stiffness = p["contact.stiffness"].as_f64().unwrap();
    assert!((4e3..=5e4).contains(&stiffness), "{stiffness}");

    // The spread and the bistable flag, in the table and the JSON, from its quantiles.
    let d = &report["summary"]["distance"];
    let [q05, q50, q95] = ["q05", "q50", "q95"].map(|k| d[k].as_f64().unwrap());
    let spread = d["spread"].as_f64().unwrap();
    assert_eq!(spread.to_bits(), ((q95 - q05) / q50).to_bits());
    let bistable = spread > 0.2 || d["two_clusters"].as_bool().unwrap();
    assert_eq!(d["bistable"].as_bool(), Some(bistable));
    assert!(table.contains("95 % quantile"), "{table}");
    let line = table.lines().find(|l| l.starts_with("spread = ")).unwrap();
    assert!(line.contains(&format!("{:.1} %", 100.0 * spread)), "{line}");
    assert_eq!(line.ends_with("not bistable"), !bistable, "{line}");

    // The same seed: the same table and file, on one thread as on two.
    let again = dir.join("again.json");
    let table1 = ok(&[&base[..], &["--json", s(&again), "--threads", "1", "-q"]].concat());
    assert_eq!(table1, table);
    assert_eq!(read_json(&again), report);
    // Another seed, other benches.
    let other = dir.join("other.json");
    ok(&[
        "evaluate",
        "--params",
        s(&gait),
        "--benches",
        "6",
        "--seed",
        "8",
        "--json",
        s(&other),
        "-q",
    ]);
    assert_ne!(read_json(&other)["randomized"], report["randomized"]);
}

/// A bench file's `[randomize]` table sets the ranges; ranges fixed at the nominal values
/// give the nominal costs on every randomised bench (and so no spread: not bistable).
#[test]
fn evaluate_reads_the_ranges_from_the_bench_file() {
    let dir = temp_dir("evaluate-ranges");
    let gait = example_gait(&dir);
    let bench = dir.join("fixed.toml");
    std::fs::write(
        &bench,
        "[randomize]\nservo_kp = [10.0, 10.0]\ncontact_friction = [0.8, 0.8]\n\
         carriage_viscous = [0.5, 0.5]\ncarriage_mass = [0.6, 0.6]\nservo_frame = [0.02, 0.02]\n\
         contact_stiffness = [1e4, 1e4]\ncontact_damping = [3.0, 3.0]\n\
         contact_slip_speed = [0.01, 0.01]\nservo_frame_phase = [0.0, 0.0]\n\
         start_hip_lift = [0.0, 0.0]\nstart_knee = [0.0, 0.0]\n",
    )
    .unwrap();
    let json = dir.join("fixed.json");
    ok(&[
        "evaluate",
        "--params",
        s(&gait),
        "--benches",
        "3",
        "--bench",
        s(&bench),
        "--json",
        s(&json),
        "-q",
    ]);
    let report = read_json(&json);
    let nominal = costs_of(&report["nominal"]["costs"]);
    for b in report["randomized"].as_array().unwrap() {
        assert_eq!(
            costs_of(&b["costs"]).map(f64::to_bits),
            nominal.map(f64::to_bits)
        );
    }
    assert_eq!(report["summary"]["kept"].as_f64(), Some(1.0));
    // Equal distances: no spread, one cluster, not bistable.
    let d = &report["summary"]["distance"];
    assert_eq!(d["spread"].as_f64(), Some(0.0));
    assert_eq!(d["bistable"].as_bool(), Some(false));
    assert_eq!(
        report["ranges"]["servo_kp"],
        serde_json::json!([10.0, 10.0])
    );
    // `simulate --bench` takes the same file (the table is the bench's, not an error).
    ok(&[
        "simulate",
        "--params",
        s(&gait),
        "--model",
        "dynamic",
        "--bench",
        s(&bench),
    ]);
}

/// Bad input: exit 2, the flag or field named, no JSON written.
#[test]
fn evaluate_refuses_bad_input() {
    let dir = temp_dir("evaluate-bad");
    let gait = example_gait(&dir);
    let json = dir.join("never.json");
    let g = s(&gait);
    let j = s(&json);
    let e = bad(&["evaluate", "--params", g, "--benches", "0", "--json", j]);
    assert!(e.contains("--benches 0"), "{e}");
    let e = bad(&[
        "evaluate",
        "--params",
        g,
        "--benches",
        "100001",
        "--json",
        j,
    ]);
    assert!(
        e.contains("--benches 100001") && e.contains("100000"),
        "{e}"
    );
    let e = bad(&["evaluate", "--params", g, "--threads", "0", "--json", j]);
    assert!(e.contains("--threads 0"), "{e}");
    let e = bad(&[
        "evaluate",
        "--params",
        s(&dir.join("missing.json")),
        "--json",
        j,
    ]);
    assert!(e.contains("missing.json"), "{e}");
    for (name, text, field) in [
        (
            "kp.toml",
            "[randomize]\nservo_kp = [0.0, 30.0]\n",
            "randomize.servo_kp",
        ),
        (
            "order.toml",
            "[randomize]\ncarriage_mass = [1.0, 0.5]\n",
            "randomize.carriage_mass",
        ),
        (
            "unknown.toml",
            "[randomize]\ngain = [1.0, 2.0]\n",
            "unknown field `gain`",
        ),
        (
            "frame.toml",
            "[randomize]\nservo_frame = [0.0003, 0.02]\n",
            "randomised bench",
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = bad(&[
            "evaluate",
            "--params",
            g,
            "--bench",
            s(&path),
            "--json",
            j,
            "--seed",
            "3",
        ]);
        assert!(e.contains(field), "{name}: {e}");
        assert!(e.contains(name), "{name}: {e}");
    }
    assert!(!json.exists());
}
