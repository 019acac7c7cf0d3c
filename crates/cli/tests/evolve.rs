use std::io::{BufRead, BufReader};
use std::process::Stdio;

use gait::file::GaitFile;

use crate::util::{cpgwalk, gait_core, ok, s, short_config, temp_dir};

#[test]
fn a_small_evolve_writes_files_that_parse() {
    let dir = temp_dir("evolve-files");
    let out = dir.join("run");
    let stdout = ok(&[
        "evolve",
        "--pop",
        "10",
        "--generations",
        "4",
        "--seed",
        "7",
        "--threads",
        "2",
        "--out",
        s(&out),
        "--config",
        s(&short_config(&dir)),
    ]);
    assert!(stdout.contains("best: J1 = "), "{stdout}");
    assert!(stdout.contains("evaluations/s"), "{stdout}");

    let best =
        GaitFile::from_json(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let prov = best.provenance.clone().unwrap();
    assert_eq!(prov.seed, Some(7));
    assert_eq!(prov.generations, Some(4));
    assert_eq!(prov.cost.as_deref(), Some("j1"));
    assert_eq!(prov.constraints, Some(true));
    assert!(prov.command.unwrap().iter().any(|a| a == "evolve"));
    assert_eq!(best.settings.duration, 2.0);
    let costs = best.costs.unwrap();
    // The recorded costs are the simulator's for the recorded genome and settings.
    assert_eq!(
        costs,
        best.simulator().unwrap().score(&best.genome).unwrap()
    );

    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let lines: Vec<&str> = history.lines().collect();
    assert_eq!(lines.len(), 5, "{history}");
    assert!(lines[0].starts_with("generation,best_cost,best_violation,mean_cost"));
    assert!(lines[4].starts_with("3,"));

    let checkpoint: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("checkpoint.json")).unwrap())
            .unwrap();
    assert_eq!(checkpoint["seed"], 7);
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("duration = 2.0"), "{config}");
    // No temp files left behind.
    for entry in std::fs::read_dir(&out).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(!name.starts_with('.'), "left {name}");
    }
}

/// Runs the same small job once per `(threads, kernel)` and checks that every run chose the
/// same best gait and logged the same statistics (all but the wall-time column).
fn same_runs(name: &str, runs: &[(&str, &str)]) {
    let dir = temp_dir(name);
    let cfg = short_config(&dir);
    for (i, (threads, kernel)) in runs.iter().enumerate() {
        let stdout = ok(&[
            "evolve",
            "--pop",
            "21",
            "--generations",
            "5",
            "--seed",
            "11",
            "--threads",
            threads,
            "--kernel",
            kernel,
            "--out",
            s(&dir.join(i.to_string())),
            "--config",
            s(&cfg),
        ]);
        let shown = if *kernel == "auto" { "kernel " } else { kernel };
        assert!(stdout.contains(shown), "{stdout}");
    }
    let strip = |h: &str| {
        h.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    let first_history = std::fs::read_to_string(dir.join("0/history.csv")).unwrap();
    for i in 1..runs.len() {
        assert_eq!(
            gait_core(&dir.join("0/best.json")),
            gait_core(&dir.join(format!("{i}/best.json"))),
            "{:?} vs {:?}",
            runs[0],
            runs[i]
        );
        let history = std::fs::read_to_string(dir.join(format!("{i}/history.csv"))).unwrap();
        assert_eq!(strip(&first_history), strip(&history), "{:?}", runs[i]);
    }
}

#[test]
fn one_and_two_threads_give_the_same_best_gait() {
    same_runs("evolve-threads", &[("1", "auto"), ("2", "auto")]);
}

#[test]
fn the_scalar_and_batched_paths_give_the_same_run() {
    // 21 genomes in 2 chunks: full batches, a padded tail and the narrow-tail kernel.
    same_runs(
        "evolve-kernels",
        &[
            ("2", "scalar"),
            ("2", "auto"),
            ("1", "portable-x4"),
            ("2", "portable-x16"),
        ],
    );
}

#[test]
fn an_unknown_kernel_is_bad_input() {
    let out = cpgwalk()
        .args(["evolve", "--kernel", "avx9-x4", "--generations", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--kernel avx9-x4") && stderr.contains("portable-x"),
        "{stderr}"
    );
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let dir = temp_dir("evolve-resume");
    let cfg = short_config(&dir);
    let common = ["--pop", "10", "--seed", "3", "--config", s(&cfg), "--quiet"];
    let whole = dir.join("whole");
    let split = dir.join("split");
    ok(&[
        &["evolve", "--generations", "14", "--out", s(&whole)][..],
        &common,
    ]
    .concat());
    ok(&[
        &["evolve", "--generations", "7", "--out", s(&split)][..],
        &common,
    ]
    .concat());
    ok(&[
        "evolve",
        "--resume",
        s(&split),
        "--generations",
        "14",
        "--quiet",
    ]);
    assert_eq!(
        gait_core(&whole.join("best.json")),
        gait_core(&split.join("best.json"))
    );
    let gens = |p: &std::path::Path| {
        std::fs::read_to_string(p.join("history.csv"))
            .unwrap()
            .lines()
            .count()
    };
    assert_eq!(gens(&whole), 15);
    assert_eq!(gens(&split), 15);
}

#[test]
fn ctrl_c_saves_the_state_exits_130_and_resume_finishes_the_run() {
    let dir = temp_dir("evolve-ctrl-c");
    let cfg = short_config(&dir);
    let out = dir.join("run");
    let mut child = cpgwalk()
        .args([
            "evolve",
            "--pop",
            "10",
            "--generations",
            "100000",
            "--seed",
            "5",
            "--threads",
            "1",
        ])
        .args(["--out", s(&out), "--config", s(&cfg)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it reports a few generations, then interrupt it.
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut seen = 0;
    for line in lines.by_ref() {
        if line.unwrap().starts_with("gen ") {
            seen += 1;
            if seen == 3 {
                break;
            }
        }
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    for _ in lines {}
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    let best =
        GaitFile::from_json(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let generations = best.provenance.unwrap().generations.unwrap();
    assert!(generations >= 3);
    assert!(out.join("best.mcap").exists() && out.join("checkpoint.json").exists());
    // Resume to a few generations further: it continues from where it stopped.
    let target = (generations + 2).to_string();
    ok(&[
        "evolve",
        "--resume",
        s(&out),
        "--generations",
        &target,
        "--quiet",
    ]);
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert_eq!(history.lines().count() as u64, generations + 2 + 1);
}
