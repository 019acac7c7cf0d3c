use gait::file::GaitFile;

use crate::util::{ok, run, s, short_config, temp_dir};

/// Evolves a small run and returns its best.json path.
fn evolved(name: &str) -> std::path::PathBuf {
    let dir = temp_dir(name);
    let out = dir.join("run");
    ok(&[
        "evolve",
        "--pop",
        "10",
        "--generations",
        "3",
        "--seed",
        "2",
        "--out",
        s(&out),
        "--config",
        s(&short_config(&dir)),
        "--quiet",
    ]);
    out.join("best.json")
}

#[test]
fn simulating_best_json_reproduces_its_costs_bit_for_bit() {
    let best = evolved("simulate-costs");
    let gait = GaitFile::from_json(&std::fs::read_to_string(&best).unwrap()).unwrap();
    let recorded = gait.costs.unwrap();
    let out = run(&["simulate", "--params", s(&best), "--csv", "-"]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("reproduced bit for bit"), "{stderr}");
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t,theta2,theta3,theta2_cmd,theta3_cmd,V2,q2,V3,q3,x_b,x_foot,y_foot,stance")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2001);
    let sum: f64 = rows[1..].iter().map(|r| r[9]).sum();
    assert_eq!((-sum).to_bits(), recorded.j1.to_bits());
    let energy: f64 = rows[1..].iter().map(|r| r[1] * r[1] + r[2] * r[2]).sum();
    assert_eq!(energy.to_bits(), recorded.energy.to_bits());
}

#[test]
fn the_mcap_log_reads_back_with_schemas_and_the_csv_sample_count() {
    let best = evolved("simulate-mcap");
    let dir = best.parent().unwrap();
    let (csv, log) = (dir.join("g.csv"), dir.join("g.mcap"));
    ok(&[
        "simulate",
        "--params",
        s(&best),
        "--csv",
        s(&csv),
        "--mcap",
        s(&log),
    ]);
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    let bytes = std::fs::read(&log).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    assert_eq!(summary.channels.len(), 4);
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(channel.message_encoding, "json");
        let parsed: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(parsed["type"], "object");
    }
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, 4 * rows as u64);
    assert!(!summary.chunk_indexes.is_empty());
    let mut per_topic = std::collections::BTreeMap::<String, (usize, u64)>::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.log_time, m.publish_time);
        let e = per_topic.entry(m.channel.topic.clone()).or_default();
        e.0 += 1;
        e.1 = m.log_time;
    }
    for (topic, (count, last)) in per_topic {
        assert_eq!(count, rows, "{topic}");
        assert_eq!(last, 2_000_000_000, "{topic}: last sample at t = 2 s");
    }
    // `inspect` reads the log back to the same costs as the gait file.
    let from_log = ok(&["inspect", s(&log)]);
    let from_file = ok(&["inspect", s(&best)]);
    let body = |t: &str| t.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&from_log), body(&from_file));
    assert!(from_file.contains("duty factor"), "{from_file}");
}

#[test]
fn a_duration_override_shortens_the_rollout() {
    let best = evolved("simulate-duration");
    let out = run(&["simulate", "--params", s(&best), "--duration", "0.5"]);
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap().lines().count(),
        1 + 501
    );
}

/// An output path that is not a regular file (a FIFO here; `/dev/null` and `/dev/stdout` alike)
/// is written in place: the atomic write's rename must never replace it with a regular file.
#[test]
fn writing_to_a_fifo_writes_through_it_and_leaves_it_a_fifo() {
    use std::os::unix::fs::FileTypeExt;
    let dir = temp_dir("simulate-fifo");
    let gait = crate::bench::example_gait(&dir);
    let fifo = dir.join("rows.csv");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success(), "mkfifo failed");
    // The reader is a child process, so that a failure (the FIFO replaced, the reader blocked
    // for ever opening it) can be cleaned up by killing it.
    let mut reader = std::process::Command::new("cat")
        .arg(&fifo)
        .stdout(std::fs::File::create(dir.join("read.csv")).unwrap())
        .spawn()
        .unwrap();
    ok(&["simulate", "--params", s(&gait), "--csv", s(&fifo)]);
    let kind = std::fs::metadata(&fifo).unwrap().file_type();
    if !kind.is_fifo() {
        let _ = reader.kill();
        panic!("the FIFO was replaced by {kind:?}");
    }
    assert!(reader.wait().unwrap().success());
    let csv = std::fs::read_to_string(dir.join("read.csv")).unwrap();
    assert!(
        csv.starts_with("t,theta2,theta3,"),
        "{}",
        &csv[..csv.len().min(200)]
    );
    assert!(csv.lines().count() > 100);
}
