//! Opening the mock, and what a run reads before it starts.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32};
use std::time::Duration;

use bench_host::device::{bench_robot, read_calibration, read_gait};
use bench_host::{SetupClock, SetupError, open_device};
use bench_io::mock::MockConfig;
use bench_io::{Calibration, Protocol, Sensors as _};
use gait::file::GaitFile;
use gait::{Genome, Settings};

use crate::common::{mock_bench, temp_path};

fn clock() -> SetupClock {
    SetupClock::new(Arc::new(AtomicU32::new(0)), Arc::new(AtomicBool::new(true)))
}

/// The mock opens for either protocol, as the protocol's servos, and reads sensors at once.
#[test]
fn open_device_gives_the_mock_for_each_protocol() {
    for protocol in [Protocol::Firmata, Protocol::Dynamixel] {
        let mut bench = mock_bench(protocol, 7);
        assert_eq!(*bench.config(), MockConfig::for_protocol(protocol, 7));
        let reading = bench.read_legs().expect("the mock reads");
        assert!(reading.second.is_none(), "one leg");
        assert_eq!(bench.time(), Duration::ZERO);
    }
}

/// A port that does not exist is a device problem (not bad input) naming the path.
#[test]
fn a_missing_port_says_which_and_what_to_check() {
    let path = "/dev/no-such-bench-port";
    let err = open_device(
        path,
        Protocol::Firmata,
        &Calibration::default(),
        &gait::Robot::ONE_LEG,
        None,
        Duration::from_millis(10),
        clock(),
    )
    .err()
    .expect("no such port");
    assert!(matches!(err, SetupError::OpenPort { .. }), "{err:?}");
    assert!(!err.is_bad_input());
    let text = err.to_string();
    assert!(text.contains(path) && text.contains("dialout"), "{text}");
}

/// A gait file round trip, and a missing or broken one as bad input naming the file.
#[test]
fn read_gait_reads_a_gait_and_names_a_bad_file() {
    let path = temp_path("gait.json");
    let gait = GaitFile::new(Genome::EXAMPLE, Settings::default());
    std::fs::write(&path, gait.to_json()).unwrap();
    assert_eq!(read_gait(&path).unwrap().genome, Genome::EXAMPLE);

    let missing = temp_path("no-such-gait.json");
    let err = read_gait(&missing).unwrap_err();
    assert!(err.is_bad_input());
    assert!(
        err.to_string().starts_with("cannot read the gait file"),
        "{err}"
    );

    let broken = temp_path("broken-gait.json");
    std::fs::write(&broken, "{\"genome\": 3}").unwrap();
    let err = read_gait(&broken).unwrap_err();
    assert!(
        matches!(err, SetupError::Gait { .. }) && err.is_bad_input(),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("is not a valid gait file"),
        "{err}"
    );
}

/// The stock calibration fits both protocols; a file is read and checked, a bad one named.
#[test]
fn read_calibration_checks_the_file_for_the_protocol() {
    for protocol in [Protocol::Firmata, Protocol::Dynamixel] {
        assert_eq!(
            read_calibration(None, protocol, 1).unwrap(),
            Calibration::default()
        );
    }
    let path = temp_path("calibration.toml");
    std::fs::write(&path, Calibration::default().to_toml_string().unwrap()).unwrap();
    assert_eq!(
        read_calibration(Some(&path), Protocol::Firmata, 1).unwrap(),
        Calibration::default()
    );
    let bad = temp_path("bad-calibration.toml");
    std::fs::write(&bad, "baud = \"fast\"\n").unwrap();
    let err = read_calibration(Some(&bad), Protocol::Firmata, 1).unwrap_err();
    assert!(matches!(err, SetupError::Calibration { .. }) && err.is_bad_input());
    assert!(
        err.to_string().starts_with(&bad.display().to_string()),
        "{err}"
    );
}

/// A gait drives a robot of its own number of legs: its own robot without a file, a
/// one-leg gait refused on a two-leg robot.
#[test]
fn bench_robot_refuses_a_gait_of_another_number_of_legs() {
    let gait = GaitFile::new(Genome::EXAMPLE, Settings::default());
    let gait_path = Path::new("best.json");
    let own = bench_robot(None, &gait, gait_path).unwrap();
    assert!(own.robot.is_one_leg() && own.geometry.is_none());

    let text = include_str!("../../../robots/two-legs.toml");
    let two = gait::RobotFile::parse(text).unwrap();
    assert!(!two.robot.is_one_leg());
    let robot_path = Path::new("robots/two-legs.toml");
    let err = bench_robot(Some((robot_path, two)), &gait, gait_path).unwrap_err();
    assert!(matches!(err, SetupError::OneLegGaitOnTwoLegs { .. }) && err.is_bad_input());
    let text = err.to_string();
    assert!(text.contains("best.json is a one-leg gait"), "{text}");
    assert!(text.contains("robots/two-legs.toml has two legs"), "{text}");
}
