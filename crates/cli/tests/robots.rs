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
    // Two legs run on the kinetic model, but not on its one-sided rail.
    let two = robot("two-legs.toml");
    let csv = ok(&[
        "simulate",
        "--params",
        s(&gait),
        "--robot",
        s(&two),
        "--model",
        "dynamic",
        "--duration",
        "0.05",
    ]);
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("f_normal") && header.contains("leg2.theta2"),
        "{header}"
    );
    let one_sided = dir.join("one-sided.toml");
    std::fs::write(&one_sided, "[carriage]\none_sided = true\n").unwrap();
    let e = bad(&[
        "simulate",
        "--params",
        s(&gait),
        "--robot",
        s(&two),
        "--model",
        "dynamic",
        "--bench",
        s(&one_sided),
    ]);
    assert!(e.contains("one_sided"), "{e}");
    let e = bad(&[
        "evolve",
        "--robot",
        s(&dir.join("missing.toml")),
        "--out",
        s(&dir.join("o")),
    ]);
    assert!(e.contains("cannot read the robot file"), "{e}");
}

/// An NSGA-II front of a two-leg robot names its 14 genes in `pareto.csv`'s header, every row
/// carries them, and `cpgwalk inspect` reads it back (it read 12-gene fronts only).
#[test]
fn a_two_leg_front_names_and_reads_back_its_leg_genes() {
    let dir = temp_dir("robot-two-front");
    let out = dir.join("run");
    let config = short_config(&dir);
    let two = robot("two-legs.toml");
    ok(&[
        "evolve",
        "--strategy",
        "nsga2",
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
        "--robot",
        s(&two),
        "--quiet",
    ]);
    let text = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 4 + 14, "{text}");
    assert_eq!(&header[16..], ["legs.phase", "legs.coupling"]);
    let rows: Vec<&str> = lines.filter(|l| !l.is_empty()).collect();
    assert!(!rows.is_empty(), "{text}");
    for row in &rows {
        assert_eq!(row.split(',').count(), header.len(), "{row}");
    }
    let shown = run(&["inspect", s(&out.join("pareto.csv"))]);
    assert!(shown.status.success(), "{shown:?}");
    let stdout = String::from_utf8_lossy(&shown.stdout);
    assert!(
        stdout.contains(&format!("gaits             {}", rows.len())),
        "{stdout}"
    );
    assert!(
        stdout.contains("legs.phase=") && stdout.contains("legs.coupling="),
        "{stdout}"
    );
}

/// `export mjcf --robot`: a two-leg robot file exports both legs on one carriage at the file's
/// hips (`dynamics::mjcf_two_legs`), the one-leg file the one-leg model, and a two-leg robot on
/// the one-sided rail is bad input that says so.
#[test]
fn export_mjcf_takes_the_robot() {
    let two = robot("two-legs.toml");
    let xml = ok(&["export", "mjcf", "--robot", s(&two)]);
    let expected = dynamics::mjcf_two_legs(&dynamics::Bench::NOMINAL, [0.06, -0.06]).unwrap();
    assert_eq!(xml, expected);
    assert!(xml.contains(r#"name="theta3_2""#), "{xml}");
    let one = ok(&["export", "mjcf", "--robot", s(&robot("one-leg.toml"))]);
    assert_eq!(one, dynamics::mjcf(&dynamics::Bench::NOMINAL));
    let dir = temp_dir("robot-export");
    let bench = dir.join("one-sided.toml");
    std::fs::write(&bench, "[carriage]\none_sided = true\n").unwrap();
    let msg = bad(&["export", "mjcf", "--robot", s(&two), "--bench", s(&bench)]);
    assert!(
        (msg.contains("two-legs") || msg.contains("two legs")) && msg.contains("one_sided"),
        "{msg}"
    );
}

/// The robot file's joint bounds are constraints: the example gait with the legs in step and
/// strongly coupled turns its knees past 2.5 rad (15 rad in 10 s). On the unbounded robot it
/// is feasible, as the paper's constraints are only `theta > 0`; `inspect --robot
/// robots/two-legs.toml` (which bounds the knee at 2.5 rad) calls it infeasible.
#[test]
fn the_robots_joint_bounds_make_a_spinning_knee_infeasible() {
    let dir = temp_dir("robot-joint-max");
    let two = robot("two-legs.toml");
    let text = std::fs::read_to_string(&two).unwrap();
    let unbounded = &text[..text
        .find("[joint_max]")
        .expect("two-legs.toml bounds its joints")];
    let free = gait::RobotFile::parse(unbounded).unwrap().robot;
    assert_eq!(free.joint_max(), None);
    let mut genome = gait::Genome::EXAMPLE;
    genome.legs = gait::InterLeg {
        phase: 0.0,
        coupling: 0.95,
    };
    let settings = gait::Settings {
        robot: free,
        ..gait::Settings::default()
    };
    let gait_path = dir.join("spinning.json");
    std::fs::write(&gait_path, GaitFile::new(genome, settings).to_json()).unwrap();
    let free_report = ok(&["inspect", s(&gait_path)]);
    assert!(free_report.contains("(feasible)"), "{free_report}");
    let bounded_report = ok(&["inspect", s(&gait_path), "--robot", s(&two)]);
    assert!(bounded_report.contains("(infeasible)"), "{bounded_report}");
}
