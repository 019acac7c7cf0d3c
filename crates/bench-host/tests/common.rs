//! What the tests share.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32};
use std::time::Duration;

use bench_host::{Device, SetupClock, open_device};
use bench_io::controller::{Controller, ControllerConfig};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, Protocol};
use gait::{Genome, Settings, Simulator};

/// 100 Hz over the gait's 1 ms steps, walking for `seconds`.
pub fn config(seconds: f64) -> ControllerConfig {
    ControllerConfig::new(100.0, 1e-3, seconds).unwrap()
}

/// The controller of `Genome::EXAMPLE` on the stock calibration.
pub fn controller(config: ControllerConfig) -> Controller {
    let settings = Settings::default();
    let cpg = Simulator::new(settings)
        .unwrap()
        .cpg(&Genome::EXAMPLE)
        .unwrap();
    Controller::new(Calibration::default(), config, cpg, &settings.leg)
}

/// The mock bench of `config` on `protocol`, opened as a run opens it, on the stock
/// calibration at 100 Hz.
pub fn mock_device(protocol: Protocol, config: MockConfig) -> Device {
    let clock = SetupClock::new(Arc::new(AtomicU32::new(0)), Arc::new(AtomicBool::new(true)));
    let (device, found) = open_device(
        "mock",
        protocol,
        &Calibration::default(),
        &gait::Robot::ONE_LEG,
        Some(config),
        Duration::from_millis(10),
        clock,
    )
    .unwrap();
    assert!(found.is_empty(), "{found:?}");
    device
}

/// The mock bench of `protocol`'s servos, opened as a run opens it.
pub fn mock_bench(protocol: Protocol, seed: u64) -> MockBench {
    match mock_device(protocol, MockConfig::for_protocol(protocol, seed)) {
        Device::Mock(bench) => *bench,
        Device::Host(_) => panic!("the mock opened a port"),
    }
}

/// A fresh path under the system's temporary directory.
pub fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bench-host-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
