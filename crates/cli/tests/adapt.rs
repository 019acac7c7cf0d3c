//! `adapt`: Intelligent Trial and Error over a repertoire made by `repertoire`, on the mock
//! bench (a damaged one) and over a pty against `cpgwalk emulate`, resumed with a larger
//! budget; bad input refused naming the flag.

use std::path::{Path, PathBuf};

use crate::bench::Emulator;
use crate::util::{bad, ok, s, temp_dir};

/// A repertoire of the kinetic model with the defaults (10 s rollouts, 20 × 20 cells).
fn repertoire(dir: &Path) -> PathBuf {
    let out = dir.join("repertoire");
    ok(&[
        "repertoire",
        "--model",
        "dynamic",
        "--evaluations",
        "3000",
        "--seed",
        "1",
        "--threads",
        "2",
        "-q",
        "--out",
        s(&out),
    ]);
    out
}

fn scenario(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../benches/damage")
        .join(format!("{name}.toml"))
}

/// `adaptation.csv`'s rows: (trial, performance, best so far).
fn curve(dir: &Path) -> Vec<(u64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("adaptation.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("trial,point,cell,prior,performance,best")
    );
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].parse().unwrap(),
                v[4].parse().unwrap(),
                v[5].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn adapt_on_a_damaged_mock_writes_its_trials_and_resumes_with_a_larger_budget() {
    let dir = temp_dir("adapt-mock");
    let rep = repertoire(&dir);
    let out = dir.join("run");
    let slippery = scenario("slippery-foot");
    let text = ok(&[
        "adapt",
        "--device",
        "mock",
        "--repertoire",
        s(&rep),
        "--mock-bench",
        s(&slippery),
        "--trials",
        "3",
        // No early stop: the budget decides, so the resume has trials to add.
        "--stop-fraction",
        "1000",
        "--seed",
        "1",
        "--out",
        s(&out),
    ]);
    assert!(
        text.contains("the trial budget is spent after 3 trials"),
        "{text}"
    );
    let rows = curve(&out);
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2]);
    let mut best = f64::NEG_INFINITY;
    for &(_, p, b) in &rows {
        best = best.max(p);
        assert_eq!(b, best);
    }
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 4, "{trials}");
    for name in ["trials/0000.mcap", "trials/0002.mcap", "gaits.csv"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let text = ok(&[
        "adapt",
        "--device",
        "mock",
        "--mock-bench",
        s(&slippery),
        "--resume",
        s(&out),
        "--trials",
        "5",
    ]);
    assert!(text.contains("3 of 5 trials done"), "{text}");
    let rows = curve(&out);
    assert_eq!(rows.len(), 5, "{rows:?}");
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 6, "{trials}");
}

#[test]
fn adapt_over_a_pty_against_the_emulator_completes() {
    let _turn = crate::util::realtime_turn();
    let dir = temp_dir("adapt-pty");
    let rep = repertoire(&dir);
    let out = dir.join("run");
    let bench = scenario("heavy-carriage");
    let emulator = Emulator::start(&["--protocol", "firmata", "--bench", s(&bench)]);
    let text = ok(&[
        "adapt",
        "--device",
        &emulator.path,
        "--repertoire",
        s(&rep),
        "--trials",
        "3",
        "--trial-duration",
        "2",
        "--seed",
        "1",
        "--out",
        s(&out),
    ]);
    let rows = curve(&out);
    assert!((1..=3).contains(&rows.len()), "{rows:?}\n{text}");
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let mut lines = trials.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let failed = header.iter().position(|h| *h == "failed").unwrap();
    for row in lines {
        // The columns before `fault` hold no comma.
        assert_eq!(
            row.split(',').nth(failed),
            Some("0"),
            "a failed trial: {row}\n{text}"
        );
    }
}

#[test]
fn adapt_refuses_bad_input_naming_the_flag() {
    let dir = temp_dir("adapt-bad");
    let missing = dir.join("nothing");
    let e = bad(&["adapt", "--device", "mock", "--repertoire", s(&missing)]);
    assert!(e.contains("archive.csv"), "{e}");
    std::fs::create_dir_all(&missing).unwrap();
    std::fs::write(missing.join("archive.csv"), "cell,x\n").unwrap();
    let e = bad(&["adapt", "--device", "mock", "--repertoire", s(&missing)]);
    assert!(e.contains("header"), "{e}");
    let e = bad(&[
        "adapt",
        "--device",
        "mock",
        "--repertoire",
        s(&missing),
        "--stop-fraction",
        "0",
    ]);
    assert!(e.contains("--stop-fraction"), "{e}");
    let e = bad(&[
        "adapt",
        "--device",
        "mock",
        "--repertoire",
        s(&missing),
        "--trials",
        "0",
    ]);
    assert!(e.contains("--trials"), "{e}");
    let e = bad(&["adapt", "--repertoire", s(&missing)]);
    assert!(e.contains("--device"), "{e}");
}
