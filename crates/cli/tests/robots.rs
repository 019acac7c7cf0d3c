use std::path::PathBuf;

use gait::file::GaitFile;

use crate::util::{bad, gait_core, ok, run, s, short_config, temp_dir};

/// The repository's robot file `name`.
fn robot(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name)
}

/// Evolves a small run of `robot_file` (or the default robot) and returns its directory.
fn evolved(name: &str, robot_file: Option<&str>) -> PathBuf {
    let dir = temp_dir(name);
    let out = dir.join("run");
    let config = short_config(&dir);
    let mut args = vec![
        "evolve",
        "--pop",
        "10",
        "--generations",
        "3",
        "--seed",
        "4",
        "--threads",
        "2",
        "--out",
        s(&out),
        "--config",
        s(&config),
        "--quiet",
    ];
    let path = robot_file.map(robot);
    if let Some(p) = &path {
        args.extend(["--robot", s(p)]);
    }
    ok(&args);
    out
}

#[test]
fn the_one_leg_robot_file_changes_no_bit() {
    let plain = evolved("robot-one-plain", None);
    let filed = evolved("robot-one-file", Some("one-leg.toml"));
    assert_eq!(
        gait_core(&plain.join("best.json")),
        gait_core(&filed.join("best.json"))
    );
    // history.csv: every column but the wall time.
    let costs = |dir: &PathBuf| -> Vec<String> {
        let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
        text.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(10);
                f.join(",")
            })
            .collect()
    };
    assert_eq!(costs(&plain), costs(&filed));
}

#[test]
fn a_two_leg_evolution_records_its_robot_and_reproduces() {
    let out = evolved("robot-two", Some("two-legs.toml"));
    let best = out.join("best.json");
    let gait = GaitFile::from_json(&std::fs::read_to_string(&best).unwrap()).unwrap();
    assert_eq!(gait.settings.robot.legs().len(), 2);
    let (phase, coupling) = (gait.genome.legs.phase, gait.genome.legs.coupling);
    assert!(
        (0.0..1.0).contains(&phase) && (-1.0..=1.0).contains(&coupling),
        "{phase} {coupling}"
    );
    // simulate reproduces the recorded costs; its CSV has the second leg's columns.
    let sim = run(&["simulate", "--params", s(&best), "--csv", "-"]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let stderr = String::from_utf8_lossy(&sim.stderr);
    assert!(stderr.contains("reproduced bit for bit"), "{stderr}");
    let csv = String::from_utf8(sim.stdout).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",stance,leg2.theta2,leg2.theta3,leg2.theta2_cmd,leg2.theta3_cmd,leg2.V2,leg2.q2,leg2.V3,leg2.q3,leg2.x_foot,leg2.y_foot,leg2.stance"), "{header}");
    // Both legs' energy is in the recorded energy.
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let mut energy = 0.0;
    for r in &rows[1..] {
        energy += r[1] * r[1] + r[2] * r[2];
        energy += r[13] * r[13] + r[14] * r[14];
    }
    let recorded = gait.costs.unwrap().energy;
    assert!(
        (energy - recorded).abs() <= 1e-9 * recorded.abs(),
        "{energy} vs {recorded}"
    );
    // The MCAP log has a channel for the second leg and inspect reads both legs from it.
    let log = out.join("best.mcap");
    ok(&["simulate", "--params", s(&best), "--mcap", s(&log)]);
    let from_log = ok(&["inspect", s(&log)]);
    let from_file = ok(&["inspect", s(&best)]);
    assert!(
        from_log.contains("second leg") && from_log.contains("phase lag"),
        "{from_log}"
    );
    let tail = |t: &str| t.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(
        tail(&from_log),
        tail(&from_file),
        "the log and the file give the same figures"
    );
}

#[test]
fn robot_flags_refuse_what_cannot_run() {
    let dir = temp_dir("robot-bad");
    let broken = dir.join("broken.toml");
    std::fs::write(
        &broken,
        "name = \"x\"\n[[legs]]\nname = \"a b\"\nhip_x = 0\n",
    )
    .unwrap();
    let e = bad(&["simulate", "--params", s(&broken), "--robot", s(&broken)]);
    assert!(!e.is_empty());
    let gait = dir.join("g.json");
    std::fs::write(
        &gait,
        GaitFile::new(gait::Genome::EXAMPLE, gait::Settings::default()).to_json(),
    )
    .unwrap();
    let e = bad(&["simulate", "--params", s(&gait), "--robot", s(&broken)]);
    assert!(e.contains("robot file") && e.contains("broken.toml"), "{e}");
    let two = robot("two-legs.toml");
    let e = bad(&[
        "simulate",
        "--params",
        s(&gait),
        "--robot",
        s(&two),
        "--model",
        "dynamic",
    ]);
    assert!(e.contains("one leg so far"), "{e}");
    let e = bad(&[
        "evolve",
        "--robot",
        s(&dir.join("missing.toml")),
        "--out",
        s(&dir.join("o")),
    ]);
    assert!(e.contains("cannot read the robot file"), "{e}");
}
