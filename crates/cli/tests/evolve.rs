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
    // No temp files left behind (the run's lock file stays: its flock ended with the run).
    for entry in std::fs::read_dir(&out).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(
            !name.starts_with('.') || name == ".cpgwalk.lock",
            "left {name}"
        );
    }
}

/// The lines of a `history.csv` without the `wall_time_s` column (the 11th), the only one
/// that is not deterministic.
fn strip_wall_time(history: &str) -> Vec<String> {
    history
        .lines()
        .map(|l| {
            let mut fields: Vec<&str> = l.split(',').collect();
            fields.remove(10);
            fields.join(",")
        })
        .collect()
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
    let strip = |h: &str| strip_wall_time(h);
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
            ("1", "avx2-x4"),
            ("2", "avx2-x16"),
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
        stderr.contains("--kernel avx9-x4") && stderr.contains("avx2-x"),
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

/// A small NSGA-II run (pop 12, 2 s rollouts, seed 5) into `out`, with the configuration
/// `cfg` (which names NSGA-II, or the flag does).
fn nsga2_run(out: &std::path::Path, cfg: &std::path::Path, threads: &str, generations: &str) {
    let named = std::fs::read_to_string(cfg).unwrap().contains("nsga2");
    let flag: &[&str] = if named { &[] } else { &["--strategy", "nsga2"] };
    ok(&[
        &["evolve"][..],
        flag,
        &[
            "--pop",
            "12",
            "--generations",
            generations,
            "--seed",
            "5",
            "--threads",
            threads,
            "--out",
            s(out),
            "--config",
            s(cfg),
            "--quiet",
        ],
    ]
    .concat());
}

#[test]
fn nsga2_writes_the_front_and_best_json_is_its_lowest_j2_gait() {
    let dir = temp_dir("evolve-nsga2");
    let cfg = short_config(&dir);
    let out = dir.join("run");
    nsga2_run(&out, &cfg, "2", "4");
    let pareto = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    let mut lines = pareto.lines();
    let header = lines.next().unwrap();
    let mut expected = vec!["j1", "energy", "distance", "violation"];
    expected.extend(gait::GENE_NAMES);
    assert_eq!(header, expected.join(","));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(!rows.is_empty(), "{pareto}");
    for pair in rows.windows(2) {
        // Sorted by J1 and non-dominated: energy rises as J1 falls... so it falls as J1 rises.
        assert!(pair[0][0] <= pair[1][0], "{pareto}");
        assert!(pair[0][1] >= pair[1][1], "{pareto}");
    }
    for row in &rows {
        assert_eq!(row.len(), 16);
        assert!(row[3] <= 0.0, "infeasible member {row:?}");
    }
    // best.json: the row with the lowest J2 = J1 + 1 * energy, simulated again.
    let best =
        GaitFile::from_json(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let lowest = rows
        .iter()
        .min_by(|a, b| (a[0] + a[1]).total_cmp(&(b[0] + b[1])))
        .unwrap();
    assert_eq!(best.genome.to_array().to_vec(), lowest[4..].to_vec());
    let costs = best.costs.unwrap();
    assert_eq!(
        (costs.j1, costs.energy, costs.distance),
        (lowest[0], lowest[1], lowest[2])
    );
    assert_eq!(best.provenance.unwrap().strategy.as_deref(), Some("nsga2"));
    // history.csv: the front's size and hypervolume in the two last columns.
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let last: Vec<&str> = history.lines().last().unwrap().split(',').collect();
    assert_eq!(last.len(), 13, "{history}");
    assert_eq!(last[11].parse::<usize>().unwrap(), rows.len());
    let points: Vec<[f64; 2]> = rows.iter().map(|r| [r[0], r[1]]).collect();
    assert_eq!(
        last[12].parse::<f64>().unwrap(),
        ga::pareto::hypervolume_2d(&points, gait::PARETO_REFERENCE)
    );
    // inspect reads the front from the directory and from the file.
    for target in [out.clone(), out.join("pareto.csv")] {
        let shown = ok(&["inspect", s(&target)]);
        assert!(
            shown.contains(&format!("gaits             {}", rows.len())),
            "{shown}"
        );
        assert!(shown.contains("hypervolume"), "{shown}");
        assert!(shown.contains("lowest J2 at w_E = 1"), "{shown}");
    }
    let shown = ok(&["inspect", s(&out), "--energy-weight", "0"]);
    assert!(
        shown.contains("lowest J2 at w_E = 0 (--energy-weight)"),
        "{shown}"
    );
    // The other strategies leave the front columns empty and write no pareto.csv.
    let ga_out = dir.join("ga");
    ok(&[
        "evolve",
        "--pop",
        "6",
        "--generations",
        "2",
        "--seed",
        "1",
        "--out",
        s(&ga_out),
        "--config",
        s(&cfg),
        "--quiet",
    ]);
    assert!(!ga_out.join("pareto.csv").exists());
    let history = std::fs::read_to_string(ga_out.join("history.csv")).unwrap();
    assert!(history.lines().nth(1).unwrap().ends_with(",,"), "{history}");
}

#[test]
fn nsga2_gives_the_same_front_on_one_and_two_threads_and_after_resume() {
    let dir = temp_dir("evolve-nsga2-same");
    // A warm-up of 4 generations, so the runs cross from the warm-up's ranking to NSGA-II's
    // (and the split run resumes after it).
    let cfg = dir.join("nsga2.toml");
    std::fs::write(
        &cfg,
        "[settings]\nduration = 2.0\n[strategy]\nkind = \"nsga2\"\nwarmup_generations = 4\n\
         reference_point = [0.0, 10000.0]\ncrossover = { kind = \"sbx\", eta = 3.0 }\n",
    )
    .unwrap();
    let (one, two, split) = (dir.join("one"), dir.join("two"), dir.join("split"));
    nsga2_run(&one, &cfg, "1", "14");
    nsga2_run(&two, &cfg, "2", "14");
    // 14 generations in one go, or 6 (interrupted there) and 8 more after a resume: the
    // checkpoint at generation 6 holds the whole state.
    nsga2_run(&split, &cfg, "2", "6");
    ok(&[
        "evolve",
        "--resume",
        s(&split),
        "--generations",
        "14",
        "--quiet",
    ]);
    let read = |p: &std::path::Path, f: &str| std::fs::read_to_string(p.join(f)).unwrap();
    for other in [&two, &split] {
        assert_eq!(read(&one, "pareto.csv"), read(other, "pareto.csv"));
        assert_eq!(
            gait_core(&one.join("best.json")),
            gait_core(&other.join("best.json"))
        );
        assert_eq!(
            strip_wall_time(&read(&one, "history.csv")),
            strip_wall_time(&read(other, "history.csv"))
        );
    }
    assert_eq!(read(&one, "history.csv").lines().count(), 15);
}

#[test]
fn cost_j2_runs_nsga2_unless_an_optimiser_is_named() {
    let dir = temp_dir("evolve-j2-default");
    let cfg = short_config(&dir);
    let strategy_of = |out: &std::path::Path| {
        let best =
            GaitFile::from_json(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
        best.provenance.unwrap().strategy.unwrap()
    };
    let run = |name: &str, extra: &[&str], config: &std::path::Path| {
        let out = dir.join(name);
        let mut args = vec![
            "evolve",
            "--cost",
            "j2",
            "--pop",
            "6",
            "--generations",
            "2",
            "--seed",
            "1",
            "--quiet",
            "--out",
            s(&out),
            "--config",
            s(config),
        ];
        args.extend_from_slice(extra);
        ok(&args);
        out
    };
    let default = run("default", &[], &cfg);
    assert_eq!(strategy_of(&default), "nsga2");
    assert!(default.join("pareto.csv").exists());
    let config = std::fs::read_to_string(default.join("config.toml")).unwrap();
    assert!(config.contains("kind = \"nsga2\""), "{config}");
    assert_eq!(strategy_of(&run("flag", &["--strategy", "ga"], &cfg)), "ga");
    let named = dir.join("named.toml");
    std::fs::write(
        &named,
        "[settings]\nduration = 2.0\n[strategy]\nkind = \"cma_es\"\n",
    )
    .unwrap();
    assert_eq!(strategy_of(&run("file", &[], &named)), "cma_es");
}
