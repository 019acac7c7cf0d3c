use std::path::Path;

use crate::util::{bad, ok, s, temp_dir};

/// Every file under `dir`, as sorted names with their bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

fn repo_file(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn an_over_long_bench_run_is_refused_before_the_device_is_opened() {
    let dir = temp_dir("limits-run");
    let gait = repo_file("docs/reproduction/exp2_best.json");
    let log = dir.join("run.mcap");
    for duration in ["1e17", "1e12", "86401"] {
        let e = bad(&[
            "run",
            "--device",
            "mock",
            "--params",
            &gait,
            "--duration",
            duration,
            "--log",
            s(&log),
        ]);
        assert!(e.contains("error: --duration "), "{e}");
        assert!(e.contains("at most 86400"), "{e}");
        assert!(!log.exists(), "a log was written for --duration {duration}");
    }
    // A device that does not exist: the duration is what is reported, so nothing was opened.
    let e = bad(&[
        "run",
        "--device",
        "/dev/cpgwalk-no-such-port",
        "--params",
        &gait,
        "--duration",
        "1e17",
    ]);
    assert!(e.contains("error: --duration "), "{e}");
}

#[test]
fn a_gait_file_with_too_many_steps_is_refused_naming_the_duration() {
    let dir = temp_dir("limits-steps");
    let mut gait: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo_file("docs/reproduction/exp2_best.json")).unwrap(),
    )
    .unwrap();
    gait["settings"]["duration"] = serde_json::json!(1e7);
    let path = dir.join("long.json");
    std::fs::write(&path, gait.to_string()).unwrap();
    let mcap = dir.join("long.mcap");
    let e = bad(&["simulate", "--params", s(&path), "--mcap", s(&mcap)]);
    assert!(e.contains("settings.duration = 10000000 s"), "{e}");
    assert!(e.contains("at most 1000000 steps"), "{e}");
    assert!(!mcap.exists());
    // And as a flag.
    let e = bad(&[
        "simulate",
        "--params",
        &repo_file("docs/reproduction/exp2_best.json"),
        "--duration",
        "1e7",
    ]);
    assert!(e.contains("settings.duration"), "{e}");
}

#[test]
fn values_that_would_overflow_are_refused_naming_the_field() {
    let dir = temp_dir("limits-values");
    let base: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo_file("docs/reproduction/exp2_best.json")).unwrap(),
    )
    .unwrap();
    let cases: [(&str, &[&str], serde_json::Value, &str); 5] = [
        (
            "gene-max",
            &["genome", "hip", "A"],
            1e308.into(),
            "genome.hip.A = ",
        ),
        (
            "gene-min",
            &["genome", "knee", "sigma_f"],
            (-1e308).into(),
            "genome.knee.sigma_f = ",
        ),
        (
            "stiff",
            &["genome", "hip", "tau_m"],
            1e-6.into(),
            "genome.hip.tau_m = ",
        ),
        (
            "weight",
            &["settings", "energy_weight"],
            1e308.into(),
            "settings.energy_weight = ",
        ),
        ("dt", &["settings", "dt"], 1e-300.into(), "settings.dt = "),
    ];
    for (name, at, value, field) in cases {
        let mut gait = base.clone();
        gait.as_object_mut().unwrap().remove("costs");
        let mut slot = &mut gait;
        for key in at {
            slot = &mut slot[*key];
        }
        *slot = value;
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, gait.to_string()).unwrap();
        for cmd in [&["simulate", "--params"][..], &["inspect"][..]] {
            let mut args = cmd.to_vec();
            args.push(s(&path));
            let e = bad(&args);
            assert!(e.contains(field), "{name}: {e}");
        }
    }
}

#[test]
fn an_over_large_population_or_generation_count_writes_nothing() {
    let dir = temp_dir("limits-evolve");
    let out = dir.join("out");
    let e = bad(&["evolve", "--pop", "1000000000000", "--out", s(&out)]);
    assert!(e.contains("population = 1000000000000 is too large"), "{e}");
    assert!(!out.exists(), "evolve left {}", out.display());
    let e = bad(&["evolve", "--generations", "1000000", "--out", s(&out)]);
    assert!(e.contains("stop.max_generations = 1000000"), "{e}");
    assert!(!out.exists());
    let e = bad(&[
        "evolve",
        "--strategy",
        "cma-es",
        "--pop",
        "200000",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("population = 200000 is too large"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_resumed_checkpoint_is_validated_like_a_fresh_configuration() {
    let dir = temp_dir("limits-resume");
    let cfg = dir.join("short.toml");
    std::fs::write(&cfg, "[settings]\nduration = 0.5\n").unwrap();
    let run = dir.join("run");
    ok(&[
        "evolve",
        "--config",
        s(&cfg),
        "--pop",
        "6",
        "--generations",
        "2",
        "--seed",
        "4",
        "--out",
        s(&run),
        "--quiet",
    ]);
    let checkpoint = run.join("checkpoint.json");
    let original: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&checkpoint).unwrap()).unwrap();

    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, Edit, &str); 6] = [
        (
            "population 1e12",
            |c| c["config"]["strategy"]["population"] = serde_json::json!(1_000_000_000_000u64),
            "population = 1000000000000 is too large",
        ),
        (
            "the optimiser's population 1e12",
            |c| {
                c["optimizer"]["strategy"]["ga"]["config"]["population"] =
                    serde_json::json!(1_000_000_000_000u64);
            },
            "population = 1000000000000 is too large",
        ),
        (
            "no generation limit",
            |c| c["config"]["stop"]["max_generations"] = serde_json::Value::Null,
            "stop.max_generations = none",
        ),
        (
            "a duration of 1e7 s",
            |c| c["config"]["settings"]["duration"] = serde_json::json!(1e7),
            "settings.duration = 10000000 s",
        ),
        (
            "three genes",
            |c| {
                let ga = &mut c["optimizer"]["strategy"]["ga"];
                ga["bounds"].as_array_mut().unwrap().truncate(3);
                for ind in ga["population"].as_array_mut().unwrap() {
                    ind["genome"].as_array_mut().unwrap().truncate(3);
                }
                ga["record"]["best"]["genome"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(3);
            },
            "the optimiser has 3 genes but a gait has 12",
        ),
        (
            "settings that differ",
            |c| c["optimizer"]["strategy"]["ga"]["config"]["elitism"] = serde_json::json!(1),
            "settings differ",
        ),
    ];
    let before = snapshot(&run);
    for (name, edit, expected) in cases {
        let mut c = original.clone();
        edit(&mut c);
        std::fs::write(&checkpoint, c.to_string()).unwrap();
        let e = bad(&["evolve", "--resume", s(&run), "--quiet"]);
        assert!(e.contains("checkpoint.json"), "{name}: {e}");
        assert!(e.contains(expected), "{name}: {e}");
        // Nothing written: the directory holds what it held, with the edited checkpoint.
        std::fs::write(&checkpoint, original.to_string()).unwrap();
        let after = snapshot(&run);
        assert_eq!(
            after.iter().map(|f| &f.0).collect::<Vec<_>>(),
            before.iter().map(|f| &f.0).collect::<Vec<_>>(),
            "{name}"
        );
    }
    // Resuming the untouched checkpoint still works.
    std::fs::write(&checkpoint, serde_json::to_vec(&original).unwrap()).unwrap();
    ok(&[
        "evolve",
        "--resume",
        s(&run),
        "--generations",
        "3",
        "--quiet",
    ]);
}

#[test]
fn the_summary_names_only_files_that_exist() {
    let dir = temp_dir("limits-summary");
    let out = dir.join("zero");
    let stdout = ok(&["evolve", "--generations", "0", "--out", s(&out)]);
    let files = stdout
        .lines()
        .find(|l| l.starts_with("files:"))
        .unwrap_or_else(|| panic!("no files line in {stdout}"));
    for name in files.split_whitespace().skip(1) {
        assert!(Path::new(name).exists(), "{name} listed but missing");
    }
    assert!(!files.contains("best.json"), "{files}");
    assert!(!stdout.contains("next: cpgwalk simulate"), "{stdout}");
}

#[test]
fn an_endless_input_file_is_refused_not_read_into_memory() {
    let e = bad(&["simulate", "--params", "/dev/zero"]);
    assert!(e.contains("larger than"), "{e}");
    let e = bad(&["evolve", "--config", "/dev/zero", "--out", "/nonexistent/x"]);
    assert!(e.contains("larger than"), "{e}");
}
