use crate::util::{bad, ok, s, short_config, temp_dir};

/// `evolve --model dynamic` writes gait files that say so and record their bench; simulate
/// reproduces their costs; `--model kinematic` simulates the same file on the paper's model.
#[test]
fn evolve_simulate_and_inspect_run_the_dynamic_model() {
    let dir = temp_dir("model-dynamic");
    let cfg = short_config(&dir);
    let out = dir.join("run");
    ok(&[
        "evolve",
        "--model",
        "dynamic",
        "--pop",
        "8",
        "--generations",
        "2",
        "--seed",
        "3",
        "--threads",
        "2",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
        "-q",
    ]);
    let best = std::fs::read_to_string(out.join("best.json")).unwrap();
    let gait: serde_json::Value = serde_json::from_str(&best).unwrap();
    assert_eq!(gait["settings"]["model"], "dynamic");
    assert_eq!(gait["settings"]["bench"]["carriage"]["mass"], 0.6);
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("model = \"dynamic\""), "{config}");
    let best = out.join("best.json");
    let csv = ok(&["simulate", "--params", s(&best), "--csv", "-"]);
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",stance,dx_b,dtheta2,dtheta3,f_normal,f_tangential,tau2,tau3"));
    let rows = best.with_file_name("rows.csv");
    let out = crate::util::run(&["simulate", "--params", s(&best), "--csv", s(&rows)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("reproduced bit for bit"), "{stderr}");
    let kinematic = ok(&[
        "simulate",
        "--params",
        s(&best),
        "--csv",
        "-",
        "--model",
        "kinematic",
    ]);
    assert_eq!(kinematic.lines().next(), Some(gait::csv::HEADER));
    let shown = ok(&["inspect", s(&best)]);
    let kin_shown = ok(&["inspect", s(&best), "--model", "kinematic"]);
    assert_ne!(shown, kin_shown);
    // The MCAP log of a dynamic rollout has the /dynamics channel and reads back.
    let mcap = dir.join("best.mcap");
    ok(&["simulate", "--params", s(&best), "--mcap", s(&mcap)]);
    let inspected = ok(&["inspect", s(&mcap)]);
    let from_gait = shown.lines().skip(1).collect::<Vec<_>>();
    let from_log = inspected.lines().skip(1).collect::<Vec<_>>();
    assert_eq!(
        from_gait, from_log,
        "the log reproduces the rollout's costs and metrics"
    );
}

/// `--bench FILE` changes the dynamic model, its links become the leg's, and bad benches are
/// bad input naming the field.
#[test]
fn a_bench_file_sets_the_dynamic_model_and_bad_ones_are_refused() {
    let dir = temp_dir("model-bench");
    let gait = dir.join("example.json");
    let example = gait::file::GaitFile::new(gait::Genome::EXAMPLE, gait::Settings::default());
    std::fs::write(&gait, example.to_json()).unwrap();
    let heavy = dir.join("heavy.toml");
    std::fs::write(&heavy, "[carriage]\nmass = 3.0\n[links]\nl1 = 0.12\n").unwrap();
    let nominal = ok(&[
        "simulate",
        "--params",
        s(&gait),
        "--model",
        "dynamic",
        "--csv",
        "-",
    ]);
    let loaded = ok(&[
        "simulate",
        "--params",
        s(&gait),
        "--model",
        "dynamic",
        "--bench",
        s(&heavy),
        "--csv",
        "-",
    ]);
    assert_ne!(nominal.lines().last(), loaded.lines().last());
    let msg = bad(&["simulate", "--params", s(&gait), "--bench", s(&heavy)]);
    assert!(msg.contains("--model dynamic"), "{msg}");
    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "[carriage]\nmass = -1.0\n").unwrap();
    let msg = bad(&[
        "inspect",
        s(&gait),
        "--model",
        "dynamic",
        "--bench",
        s(&broken),
    ]);
    assert!(msg.contains("carriage.mass"), "{msg}");
    std::fs::write(&broken, "[carriage]\nmas = 1.0\n").unwrap();
    let msg = bad(&[
        "evolve",
        "--model",
        "dynamic",
        "--bench",
        s(&broken),
        "--out",
        s(&dir.join("x")),
    ]);
    assert!(msg.contains("mas"), "{msg}");
    assert!(!dir.join("x").exists(), "nothing written for a bad bench");
    let msg = bad(&["simulate", "--params", s(&gait), "--model", "kinetic"]);
    assert!(msg.contains("kinematic"), "{msg}");
}

/// A bench file with the servo and rail effects (latency, deadband, backlash, stiction) runs
/// the dynamic model (a different walk from the nominal one) and exports its latency to
/// MuJoCo; the file parses to what it says, and a bad value of a new key exits 2 naming it.
#[test]
fn a_bench_file_with_the_servo_and_rail_effects_runs_and_bad_ones_are_refused() {
    let dir = temp_dir("model-effects");
    let gait = dir.join("example.json");
    let example = gait::file::GaitFile::new(gait::Genome::EXAMPLE, gait::Settings::default());
    std::fs::write(&gait, example.to_json()).unwrap();
    let effects = dir.join("effects.toml");
    let text = "[servo]\nlatency = 0.02\ndeadband = 0.01\nbacklash = 0.03\n\
                [carriage]\nstatic = 0.4\nstribeck_speed = 0.02\n";
    std::fs::write(&effects, text).unwrap();
    let bench = dynamics::Bench::from_toml(text).unwrap();
    assert_eq!(bench.servo.latency, 0.02);
    assert_eq!(bench.carriage.static_friction, 0.4);
    assert_eq!(dynamics::Bench::from_toml(&bench.to_toml()).unwrap(), bench);
    let simulate = |bench: Option<&std::path::Path>| {
        let mut args = vec!["simulate", "--params", s(&gait), "--model", "dynamic"];
        if let Some(b) = bench {
            args.extend(["--bench", s(b)]);
        }
        args.extend(["--csv", "-"]);
        ok(&args)
    };
    let (nominal, with_effects) = (simulate(None), simulate(Some(&effects)));
    assert_ne!(nominal.lines().last(), with_effects.lines().last());
    let xml = ok(&["export", "mjcf", "--bench", s(&effects)]);
    assert_eq!(xml, dynamics::mjcf(&bench));
    assert!(xml.contains(r#"delay="0.02""#), "{xml}");
    let broken = dir.join("broken.toml");
    for (text, field) in [
        ("[servo]\nbacklash = -0.1\n", "bench.servo.backlash = -0.1"),
        (
            "[carriage]\nstribeck_speed = 0\n",
            "bench.carriage.stribeck_speed = 0",
        ),
        (
            "[servo]\nlatency = 0.0001\n",
            "bench.servo.latency = 0.0001",
        ),
    ] {
        std::fs::write(&broken, text).unwrap();
        let msg = bad(&[
            "simulate",
            "--params",
            s(&gait),
            "--model",
            "dynamic",
            "--bench",
            s(&broken),
        ]);
        assert!(msg.contains(field), "{msg}");
    }
}

/// `export mjcf` writes the bench as a MuJoCo model: the nominal one, or a bench file's.
#[test]
fn export_mjcf_writes_the_bench() {
    let dir = temp_dir("model-export");
    let xml = ok(&["export", "mjcf"]);
    assert!(xml.starts_with("<mujoco model=\"cpgwalk-bench\">"), "{xml}");
    assert_eq!(xml, dynamics::mjcf(&dynamics::Bench::NOMINAL));
    let bench = dir.join("bench.toml");
    std::fs::write(&bench, "[carriage]\nmass = 3.0\n").unwrap();
    let file = dir.join("bench.xml");
    ok(&["export", "mjcf", "--bench", s(&bench), "--out", s(&file)]);
    let mut heavy = dynamics::Bench::NOMINAL;
    heavy.carriage.mass = 3.0;
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        dynamics::mjcf(&heavy)
    );
    bad(&["export", "mjcf", "--bench", s(&dir.join("missing.toml"))]);
}
