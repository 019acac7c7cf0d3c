//! Issue 26's bad inputs: the randomised benches checked before any is drawn (F1, F2), the
//! bench's values bounded above as below, a start bench that cannot be replayed (F6), and the
//! smaller ones (a three-number range, `export mjcf`, `pareto.csv`, `--trial-duration`, the
//! feedback box, long floats). Each exits 2 naming the field as the user wrote it, with no
//! panic and no file left behind.

use std::path::{Path, PathBuf};

use crate::util::{bad, ok, run, s, temp_dir};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The example gait on the default settings (2 s).
fn example_gait(dir: &Path) -> PathBuf {
    let settings = gait::Settings {
        duration: 2.0,
        ..gait::Settings::default()
    };
    let file = gait::file::GaitFile::new(gait::Genome::EXAMPLE, settings);
    write(dir, "example.json", &file.to_json())
}

/// An error message holds no float printed as hundreds of digits.
fn no_long_digits(e: &str) {
    assert!(!e.contains("0000000000"), "{e}");
}

/// A short kinematic run's checkpoint, for resuming with a spoiled configuration.
fn kinematic_run(dir: &Path) -> PathBuf {
    let out = dir.join("run");
    let config = write(dir, "short.toml", "[settings]\nduration = 1.0\n");
    ok(&[
        "evolve",
        "--config",
        s(&config),
        "--pop",
        "4",
        "--generations",
        "1",
        "--seed",
        "1",
        "--quiet",
        "--out",
        s(&out),
    ]);
    out
}

/// `checkpoint.json` of `run` with `randomize` set to `value` in its configuration.
fn spoil_checkpoint(run: &Path, randomize: serde_json::Value) {
    let path = run.join("checkpoint.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["config"]["randomize"] = randomize;
    std::fs::write(&path, v.to_string()).unwrap();
}

#[test]
fn too_many_randomised_benches_are_refused_where_they_enter() {
    let dir = temp_dir("inputs-benches");
    let out = dir.join("out");
    // The flag: named as the flag, before a bench is drawn (it hung, then aborted on 8 GiB).
    let e = bad(&[
        "evolve",
        "--model",
        "dynamic",
        "--randomize",
        "1000000000",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("--randomize 1000000000: at most 64"), "{e}");
    // The configuration file's field.
    let config = write(
        &dir,
        "many.toml",
        "[settings]\nmodel = \"dynamic\"\n\n[randomize]\nbenches = 1000000000\n",
    );
    let e = bad(&["evolve", "--config", s(&config), "--out", s(&out)]);
    assert!(
        e.contains("randomize.benches = 1000000000: at most 64"),
        "{e}"
    );
    assert!(!out.exists());
    // A resumed checkpoint's.
    let run_dir = kinematic_run(&dir);
    spoil_checkpoint(&run_dir, serde_json::json!({ "benches": 1_000_000_000u64 }));
    let e = bad(&["evolve", "--resume", s(&run_dir)]);
    assert!(
        e.contains("checkpoint") && e.contains("randomize.benches = 1000000000: at most 64"),
        "{e}"
    );
}

#[test]
fn bad_randomise_ranges_in_a_configuration_or_checkpoint_name_the_range() {
    let dir = temp_dir("inputs-ranges");
    let out = dir.join("out");
    for (range, want) in [
        (
            "servo_kp = [30.0, 3.0]",
            "randomize.ranges.servo_kp = 3 must be at least",
        ),
        (
            "carriage_viscous = [nan, 1.0]",
            "randomize.ranges.carriage_viscous = NaN",
        ),
        // Named a drawn value before: `settings.bench.contact.friction = -0.9076…`.
        (
            "contact_friction = [-2.0, 1.0]",
            "randomize.ranges.contact_friction = -2",
        ),
        // Made every evaluation NaN, and the run still wrote a best.json.
        (
            "contact_friction = [0.0, 1e308]",
            "randomize.ranges.contact_friction = 1e308 must be within [0, 10]",
        ),
    ] {
        let config = write(
            &dir,
            "ranges.toml",
            &format!(
                "[settings]\nmodel = \"dynamic\"\nduration = 1.0\n\n[randomize]\nbenches = 2\n\n\
                 [randomize.ranges]\n{range}\n"
            ),
        );
        let e = bad(&["evolve", "--config", s(&config), "--out", s(&out)]);
        assert!(e.contains(want), "{range}: {e}");
        assert!(!e.contains("settings.bench"), "{e}");
        no_long_digits(&e);
        assert!(!out.exists());
    }
    let run_dir = kinematic_run(&dir);
    spoil_checkpoint(
        &run_dir,
        serde_json::json!({ "benches": 2, "ranges": { "servo_kp": [30.0, 3.0] } }),
    );
    let e = bad(&["evolve", "--resume", s(&run_dir)]);
    assert!(e.contains("randomize.ranges.servo_kp = 3"), "{e}");
}

#[test]
fn bench_values_are_bounded_above_and_a_range_takes_two_numbers() {
    let dir = temp_dir("inputs-bench-values");
    let gait = example_gait(&dir);
    let out = dir.join("out");
    let stiff = write(&dir, "stiff.toml", "[contact]\nstiffness = 1e308\n");
    // Was "the simulation diverged … use larger time constants", exit 1.
    let e = bad(&[
        "simulate",
        "--params",
        s(&gait),
        "--model",
        "dynamic",
        "--bench",
        s(&stiff),
    ]);
    assert!(
        e.contains("bench.contact.stiffness = 1e308 must be within (0, 1e8] N/m"),
        "{e}"
    );
    no_long_digits(&e);
    // `evolve --bench` left a checkpoint and an all-NaN history.csv.
    let e = bad(&[
        "evolve",
        "--model",
        "dynamic",
        "--bench",
        s(&stiff),
        "--out",
        s(&out),
    ]);
    assert!(e.contains("contact.stiffness"), "{e}");
    assert!(!out.exists());
    for (text, field) in [
        ("gravity = 1e308\n", "bench.gravity = 1e308"),
        (
            "[contact]\nfriction = 1e308\n",
            "bench.contact.friction = 1e308",
        ),
        (
            "[servo]\narmature = 1e308\n",
            "bench.servo.armature = 1e308",
        ),
        (
            "[servo]\ntorque_limit = 1e308\n",
            "bench.servo.torque_limit = 1e308",
        ),
        (
            "[links]\nfoot_radius = 1e308\n",
            "bench.links.foot_radius = 1e308",
        ),
        // A bench file's randomise range is refused the same way.
        (
            "[randomize]\ncontact_friction = [0.0, 1e308]\n",
            "bench.randomize.contact_friction = 1e308",
        ),
    ] {
        let bench = write(&dir, "b.toml", text);
        let e = bad(&["export", "mjcf", "--bench", s(&bench)]);
        assert!(e.contains(field), "{text}: {e}");
        no_long_digits(&e);
    }
    let bench = write(
        &dir,
        "b.toml",
        "[randomize]\ncontact_friction = [0.0, 1e308]\n",
    );
    let e = bad(&[
        "evolve",
        "--model",
        "dynamic",
        "--bench",
        s(&bench),
        "--randomize",
        "2",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("randomize.contact_friction = 1e308"), "{e}");
    assert!(!out.exists());
    // A third number was dropped silently.
    let three = write(
        &dir,
        "three.toml",
        "[links]\nhip_range = [-1.0, 1.0, 2.0]\n",
    );
    for args in [
        vec!["export", "mjcf", "--bench", s(&three)],
        vec![
            "simulate",
            "--params",
            s(&gait),
            "--model",
            "dynamic",
            "--bench",
            s(&three),
        ],
    ] {
        let e = bad(&args);
        assert!(
            e.contains("hip_range") && e.contains("invalid length 3"),
            "{e}"
        );
    }
}

#[test]
fn export_mjcf_refuses_what_simulate_refuses() {
    let dir = temp_dir("inputs-export");
    let gait = example_gait(&dir);
    // A frame that is not a whole number of the model's 1/8 ms internal steps.
    let bench = write(&dir, "frame.toml", "[servo]\nframe = 0.0011\n");
    let e = bad(&[
        "simulate",
        "--params",
        s(&gait),
        "--model",
        "dynamic",
        "--bench",
        s(&bench),
    ]);
    assert!(e.contains("servo.frame"), "{e}");
    let model = dir.join("bench.xml");
    let e = bad(&["export", "mjcf", "--bench", s(&bench), "--out", s(&model)]);
    assert!(e.contains("servo.frame = 0.0011"), "{e}");
    assert!(!model.exists());
    ok(&["export", "mjcf", "--out", s(&model)]);
    assert!(model.exists());
}

#[test]
fn identify_refuses_a_start_bench_it_cannot_replay() {
    let dir = temp_dir("inputs-identify");
    let gait = example_gait(&dir);
    let log = dir.join("walk.mcap");
    ok(&[
        "run",
        "--device",
        "mock",
        "--params",
        s(&gait),
        "--duration",
        "1",
        "--log",
        s(&log),
    ]);
    // It replayed as a perfect fit (cost 0 -> 0), exit 0, and wrote the bench.
    let start = write(&dir, "start.toml", "[contact]\nstiffness = 1e308\n");
    let out = dir.join("fitted.toml");
    let e = bad(&[
        "identify",
        "--log",
        s(&log),
        "--start",
        s(&start),
        "--evaluations",
        "10",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("contact.stiffness = 1e308"), "{e}");
    assert!(!out.exists());
    assert!(!out.with_extension("report.json").exists());
}

#[test]
fn a_pareto_front_with_a_non_finite_value_is_refused() {
    let dir = temp_dir("inputs-pareto");
    let mut header = vec!["j1", "energy", "distance", "violation"];
    header.extend(gait::GENE_NAMES);
    let genes = gait::Genome::EXAMPLE
        .to_array()
        .map(|g| g.to_string())
        .join(",");
    let good = format!("-3.5,100,1.0,0,{genes}");
    // A NaN J1 was summarised as the lowest J2.
    for (row, want) in [
        (
            format!("NaN,100,1.0,0,{genes}"),
            "line 3: j1 = \"NaN\" is not a finite number",
        ),
        (
            format!("-3,inf,1.0,0,{genes}"),
            "line 3: energy = \"inf\" is not a finite number",
        ),
    ] {
        let path = write(
            &dir,
            "pareto.csv",
            &format!("{}\n{good}\n{row}\n", header.join(",")),
        );
        let e = bad(&["inspect", s(&path)]);
        assert!(e.contains(want), "{e}");
    }
    // A NaN distance (not simulated) is kept.
    let path = write(
        &dir,
        "pareto.csv",
        &format!("{}\n-3.5,100,NaN,0,{genes}\n", header.join(",")),
    );
    ok(&["inspect", s(&path)]);
}

#[test]
fn a_trial_shorter_than_ten_control_cycles_is_refused() {
    let dir = temp_dir("inputs-trial");
    let out = dir.join("out");
    for value in ["1e-9", "0.05", "601"] {
        let e = bad(&[
            "evolve",
            "--device",
            "mock",
            "--trial-duration",
            value,
            "--out",
            s(&out),
        ]);
        assert!(e.contains(&format!("--trial-duration {value}")), "{e}");
        assert!(e.contains("10 control cycles"), "{e}");
        assert!(!out.exists());
    }
}

#[test]
fn an_inverted_feedback_range_names_its_field() {
    let dir = temp_dir("inputs-feedback");
    let out = dir.join("out");
    let config = write(
        &dir,
        "fb.toml",
        "[search_box.feedback.hip]\nload = { min = 1.0, max = -1.0 }\n",
    );
    let e = bad(&["evolve", "--config", s(&config), "--out", s(&out)]);
    assert!(
        e.contains("search_box.feedback.hip.load = 1..-1: give min <= max"),
        "{e}"
    );
    assert!(!e.contains("gene 1"), "{e}");
    assert!(!out.exists());
}

/// A run none of whose evaluations is finite exits 1, saying what to check, and leaves no
/// checkpoint, history or best gait (it wrote them, and `best.json` with exit 0 when the
/// randomised benches were NaN). Here every genome of the box is too fast for RK4 at the 1 ms
/// step (a hip `tau_m` of 1–2 µs, within the gene's limits), so each evaluation fails.
#[test]
fn a_run_of_only_non_finite_evaluations_is_an_error() {
    let dir = temp_dir("inputs-all-nan");
    let out = dir.join("out");
    let config = write(
        &dir,
        "stiff.toml",
        "[settings]\nduration = 1.0\n\n[search_box.hip.tau_m]\nmin = 1e-6\nmax = 2e-6\nlog = true\n",
    );
    let result = run(&[
        "evolve",
        "--config",
        s(&config),
        "--pop",
        "4",
        "--generations",
        "2",
        "--seed",
        "1",
        "--quiet",
        "--out",
        s(&out),
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("evaluations were non-finite") && stderr.contains("docs/limits.md"),
        "{stderr}"
    );
    for file in ["best.json", "best.mcap", "checkpoint.json", "history.csv"] {
        assert!(!out.join(file).exists(), "{file}");
    }
}
