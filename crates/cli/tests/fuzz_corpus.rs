//! Every input of the fuzz targets' saved corpus (`fuzz/corpus/<target>/`) through its
//! target's properties. The properties are `fuzz/src/properties.rs`, the file the fuzz
//! targets call under libFuzzer, compiled here as a module: the replay shares this
//! workspace's build instead of building the fuzz crate (its own workspace) again.

#[path = "../../../fuzz/src/properties.rs"]
mod properties;

/// The MCAP log reader's properties (`fuzz/mcap/`, a fuzz package of its own).
#[path = "../../../fuzz/mcap/src/properties.rs"]
mod mcap_properties;

use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) {
    replay_from("../../fuzz/corpus", target, check);
}

fn replay_from(corpus: &str, target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(corpus)
        .join(target);
    let entries = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("no corpus for {target} at {}: {e}", dir.display()));
    let mut count = 0;
    for entry in entries {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let result = std::panic::catch_unwind(|| check(&data));
        assert!(result.is_ok(), "{target}: {} fails", path.display());
        count += 1;
    }
    assert!(count > 0, "the {target} corpus is empty");
}

#[test]
fn firmata_report() {
    replay("firmata_report", properties::firmata_report);
}

#[test]
fn firmata_command() {
    replay("firmata_command", properties::firmata_command);
}

#[test]
fn dynamixel_status() {
    replay("dynamixel_status", properties::dynamixel_status);
}

#[test]
fn dynamixel_instruction() {
    replay("dynamixel_instruction", properties::dynamixel_instruction);
}

#[test]
fn gait_file() {
    replay("gait_file", properties::gait_file);
}

#[test]
fn evolve_config() {
    replay("evolve_config", properties::evolve_config);
}

#[test]
fn checkpoint() {
    replay("checkpoint", properties::checkpoint);
}

#[test]
fn bench_file() {
    replay("bench_file", properties::bench_file);
}

#[test]
fn robot_file() {
    replay("robot_file", properties::robot_file);
}

#[test]
fn calibration() {
    replay("calibration", properties::calibration);
}

#[test]
fn rollout_log() {
    replay_from(
        "../../fuzz/mcap/corpus",
        "rollout_log",
        mcap_properties::rollout_log,
    );
}

#[test]
fn bench_log() {
    replay_from(
        "../../fuzz/mcap/corpus",
        "bench_log",
        mcap_properties::bench_log,
    );
}
