use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Stdio;

use gait::RunCheckpoint;
use gait::file::GaitFile;

use crate::util::{bad, cpgwalk, ok, s, temp_dir};

/// One-second rollouts keep the repertoire tests quick.
fn short(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("short.toml");
    std::fs::write(&path, "[settings]\nduration = 1.0\n").unwrap();
    path
}

fn repertoire(out: &Path, cfg: &Path, evaluations: &str, extra: &[&str]) -> String {
    ok(&[
        &[
            "repertoire",
            "--model",
            "dynamic",
            "--evaluations",
            evaluations,
            "--cells",
            "8",
            "--seed",
            "4",
            "--threads",
            "2",
            "--config",
            s(cfg),
            "--out",
            s(out),
        ][..],
        extra,
    ]
    .concat())
}

#[test]
fn a_small_repertoire_writes_its_archive_and_inspect_summarises_it() {
    let dir = temp_dir("repertoire-files");
    let out = dir.join("run");
    let stdout = repertoire(&out, &short(&dir), "2000", &[]);
    assert!(stdout.contains("evaluations/s"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("archive.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "cell");
    assert_eq!(header[1], "hip.A");
    assert_eq!(
        &header[header.len() - 5..],
        [
            "j1",
            "violation",
            "distance",
            "duty_factor",
            "stride_frequency"
        ]
    );
    // Every row is an elite of the checkpoint's archive, its floats to the bit.
    let text = std::fs::read_to_string(out.join("checkpoint.json")).unwrap();
    let run = RunCheckpoint::from_json(&text).unwrap().validate().unwrap();
    let archive = run.strategy.archive().unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), archive.len());
    assert!(rows.len() > 5, "{} elites", rows.len());
    for row in &rows {
        assert_eq!(row.len(), header.len());
        let elite = archive.elite(row[0] as usize).unwrap();
        let genes = &row[1..1 + elite.genome.len()];
        assert_eq!(genes, elite.genome.as_slice());
        let tail = &row[row.len() - 5..];
        assert_eq!(tail[0].to_bits(), elite.evaluation.cost.to_bits());
        assert_eq!(tail[1], 0.0, "elites are feasible");
        assert_eq!(&tail[3..], elite.evaluation.measures.as_slice());
        assert!((0.0..=1.0).contains(&tail[3]), "duty factor {}", tail[3]);
    }
    let best =
        GaitFile::from_json(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let best_cost = best.costs.unwrap().j1;
    assert_eq!(
        best_cost.to_bits(),
        archive.best().unwrap().evaluation.cost.to_bits()
    );
    let shown = ok(&["inspect", s(&out)]);
    let stats = archive.stats();
    assert!(
        shown.contains(&format!("elites {} of {} cells", stats.elites, stats.cells)),
        "{shown}"
    );
    assert!(
        shown.contains("coverage") && shown.contains("QD score"),
        "{shown}"
    );
    assert!(shown.contains("best: cell"), "{shown}");
}

#[test]
fn map_elites_and_two_leg_descriptors_run() {
    let dir = temp_dir("repertoire-map-elites");
    let cfg = short(&dir);
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/two-legs.toml");
    let out = dir.join("two");
    repertoire(
        &out,
        &cfg,
        "500",
        &[
            "--strategy",
            "map_elites",
            "--robot",
            robot,
            "--descriptors",
            "duty_factor,second_duty_factor,phase_lag",
            "--quiet",
        ],
    );
    let csv = std::fs::read_to_string(out.join("archive.csv")).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with("duty_factor,second_duty_factor,phase_lag")
    );
}

/// A run interrupted by Ctrl-C and resumed to the budget leaves the archive an
/// uninterrupted run of that budget leaves.
#[test]
fn ctrl_c_then_resume_gives_the_uninterrupted_archive() {
    let dir = temp_dir("repertoire-resume");
    let cfg = short(&dir);
    let whole = dir.join("whole");
    repertoire(&whole, &cfg, "9000", &["--quiet"]);
    let split = dir.join("split");
    let mut child = cpgwalk()
        .args([
            "repertoire",
            "--model",
            "dynamic",
            "--evaluations",
            "1000000",
        ])
        .args(["--cells", "8", "--seed", "4", "--threads", "1"])
        .args(["--config", s(&cfg), "--out", s(&split)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    for line in lines.by_ref() {
        if line.unwrap().starts_with("gen ") {
            break;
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
    ok(&[
        "repertoire",
        "--resume",
        s(&split),
        "--evaluations",
        "9000",
        "--quiet",
    ]);
    let archive = |p: &Path| std::fs::read_to_string(p.join("archive.csv")).unwrap();
    assert_eq!(archive(&whole), archive(&split));
}

#[test]
fn bad_repertoire_input_exits_2_naming_the_flag() {
    let dir = temp_dir("repertoire-bad");
    let out = dir.join("run");
    let o = s(&out);
    for (args, flag) in [
        (vec!["--descriptors", "duty"], "--descriptors"),
        (vec!["--descriptors", ""], "--descriptors"),
        (vec!["--strategy", "ga"], "--strategy"),
        (vec!["--cells", "0"], "--cells"),
        (vec!["--cells", "1000"], "--cells"),
        (vec!["--evaluations", "0"], "--evaluations"),
        (vec!["--descriptors", "phase_lag"], "phase_lag"),
        (vec!["--threads", "0"], "--threads"),
    ] {
        let e = bad(&[&["repertoire", "--out", o][..], &args].concat());
        assert!(e.contains(flag), "{args:?}: {e}");
    }
    let e = bad(&["repertoire", "--resume", s(&dir.join("nothing"))]);
    assert!(e.contains("checkpoint.json"), "{e}");
}
