//! `transfer`: on a mock whose bench is not the start bench, the files it writes (the
//! session's, `best.json` on the identified bench, `report.json`), a resume with a larger
//! budget that runs only the new trials; bad flags refused naming the flag.

use std::path::Path;

use crate::util::{bad, ok, s, temp_dir};

/// The mock's bench: weaker, slower servos, a heavier carriage with more friction.
const TRUTH: &str = "[servo]\nkp = 6.0\nno_load_speed = 4.5\n[carriage]\nmass = 0.7\n\
                     coulomb = 0.2\n[contact]\nfriction = 0.7\n";

/// A transfer at a small budget on the mock, into `out`.
fn transfer(dir: &Path, out: &Path, trials: &str) -> String {
    let truth = dir.join("truth.toml");
    std::fs::write(&truth, TRUTH).unwrap();
    ok(&[
        "transfer",
        "--device",
        "mock",
        "--mock-bench",
        s(&truth),
        "--trials",
        trials,
        "--pop",
        "16",
        "--generations",
        "10",
        "--benches",
        "2",
        "--identify-evaluations",
        "80",
        "--seed",
        "1",
        "--threads",
        "2",
        "--out",
        s(out),
    ])
}

fn report(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

#[test]
fn transfer_on_a_mismatched_mock_writes_its_result_and_resumes_with_a_larger_budget() {
    let dir = temp_dir("transfer-mock");
    let out = dir.join("run");
    let stdout = transfer(&dir, &out, "6");
    assert!(
        stdout.contains("before (evolved on the start bench)"),
        "{stdout}"
    );
    let r = report(&out);
    assert_eq!(r["trials_used"], 6);
    assert_eq!(r["trial_duration_s"], 3.0);
    assert_eq!(r["trials"].as_array().unwrap().len(), 6);
    assert!(!r["rounds"].as_array().unwrap().is_empty());
    assert!(r["rounds"][0]["fit"]["params"][0]["interval"].is_array());
    for f in ["trials.csv", "gaits.csv", "best.json", "trials/0005.mcap"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // best.json is the best gait on the last identified bench over a trial's duration.
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    assert_eq!(best["settings"]["duration"], 3.0);
    assert_eq!(best["settings"]["model"], "dynamic");
    let final_bench: toml::Value = toml::from_str(r["final_bench"].as_str().unwrap()).unwrap();
    assert_eq!(
        best["settings"]["bench"]["servo"]["kp"].as_f64(),
        final_bench["servo"]["kp"].as_float()
    );
    let genes: Vec<f64> = r["best"]["genes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_f64().unwrap())
        .collect();
    assert_eq!(genes.len(), 12);
    ok(&[
        "simulate",
        "--params",
        s(&out.join("best.json")),
        "--csv",
        s(&dir.join("b.csv")),
    ]);
    // Resumed with two more trials: the six recorded ones are handed back, two run.
    let more = ok(&[
        "transfer",
        "--resume",
        s(&out),
        "--device",
        "mock",
        "--mock-bench",
        s(&dir.join("truth.toml")),
        "--trials",
        "8",
    ]);
    assert!(more.contains("6 of 8 trials done"), "{more}");
    let r2 = report(&out);
    assert_eq!(r2["trials_used"], 8);
    assert_eq!(
        r2["trials"].as_array().unwrap()[..6],
        r["trials"].as_array().unwrap()[..]
    );
}

#[test]
fn transfer_refuses_bad_flags_naming_them() {
    let dir = temp_dir("transfer-bad");
    let out = dir.join("run");
    for (flag, value) in [
        ("--sigmas", "nan"),
        ("--pop", "1"),
        ("--trials", "0"),
        ("--keep-target", "0"),
        ("--repeats", "11"),
    ] {
        let e = bad(&[
            "transfer",
            "--device",
            "mock",
            flag,
            value,
            "--out",
            s(&out),
        ]);
        assert!(e.contains(flag), "{flag}: {e}");
    }
    let e = bad(&["transfer", "--out", s(&out)]);
    assert!(e.contains("--device"), "{e}");
    assert!(
        !out.join("trials.csv").exists(),
        "a refused run leaves nothing"
    );
}
