//! `cpgwalk run`: a gait on the bench. The runtime is `bench_host` (the time, the device,
//! the cycle loop `drive`, the log); the control logic is `bench_io::controller::Controller`.
//! This file is the command's glue:
//!
//! 1. **Set-up**: read the gait, the robot and the calibration (validated for the protocol
//!    and the legs: bad input exits 2 naming the file), install the Ctrl-C handler first, start
//!    the live view when asked (`--live`, `live.rs`: it binds its port first, so a taken port
//!    stops the run before anything exists), create the log, open the device
//!    (`bench_host::open_device`: the mock, or the port at `Calibration::baud` brought up by
//!    `bench_io::host::HostBench::open`; a Ctrl-C makes the handshake give up at once), warn
//!    about an FTDI `latency_timer` above 1 ms, then lock memory and ask for `SCHED_FIFO`
//!    (`bench_host::realtime`; a note says what was refused).
//! 2. **The loop**: `bench_host::Device::drive`, on the wall clock for a device, in simulated
//!    time for `--device mock` (the same numbers on every run), at the wall clock's pace for
//!    `--device mock --live`.
//! 3. **The end** (`bench_report.rs`): the figures printed, the log closed.
//!
//! Every way a run ends — done, Ctrl-C at any moment (the handshake included), a serial
//! error, a vanished device, a watchdog — leaves a closed, readable log, a message that says
//! what happened and what to do, and an exit code (0, 130 for Ctrl-C, 1 otherwise).
//!
//! **Two legs** (`--robot FILE`, or a two-leg gait's own robot): the gait's CPGs are built by
//! `gait::Simulator::robot_cpgs` and stepped by the controller with `LegCpg::step_pair`; the
//! calibration is checked for two legs, the device is brought up with four servos and both
//! legs' FSRs, and the log has a channel per leg. A one-leg gait on a two-leg robot, or the
//! other way round, is refused.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Duration;

use anyhow::Result;
use bench_host::realtime::{ftdi_latency_warning, realtime_setup};
use bench_host::schema::{RunInfo, channels, leg_channels, run_metadata};
use bench_host::{BenchLog, Device, LogTap, LoopStats, SetupClock, SetupError, level};
use bench_io::controller::{ConfigError, Controller, ControllerConfig, Cpgs};
use bench_io::mock::{MockConfig, MockError};
use bench_io::{Calibration, Protocol};
use gait::file::GaitFile;

use crate::args::RunArgs;
use crate::bench_report::{finish_log, report};
use crate::failure::bad_input;
use crate::live;
use live_view::LiveServer;

/// The longest bench run `--duration` accepts (s): a day. Nothing is allocated per cycle
/// (the timing statistics are a fixed histogram, the log streams to its writer), so the
/// limit is about the log's size and the cycle counts, which stay far within `u64`.
pub const MAX_RUN_DURATION_S: f64 = ControllerConfig::MAX_DURATION_S;

/// A set-up error at the command's edge: bad input (exit 2) or a device that failed.
fn setup_error(e: SetupError) -> anyhow::Error {
    match e {
        SetupError::Mock(m @ MockError::Dynamics(_)) => bad_input(format!("--bench: {m}")),
        e if e.is_bad_input() => bad_input(e.to_string()),
        e => anyhow::Error::new(e),
    }
}

/// The gait file at `path` (`bench_host::device::read_gait`).
pub(crate) fn read_gait(path: &Path) -> Result<GaitFile> {
    bench_host::device::read_gait(path).map_err(setup_error)
}

/// The calibration at `path`, or the stock one, for `protocol` and `legs` legs
/// (`bench_host::device::read_calibration`).
pub(crate) fn read_calibration(
    path: Option<&Path>,
    protocol: Protocol,
    legs: usize,
) -> Result<Calibration> {
    bench_host::device::read_calibration(path, protocol, legs).map_err(setup_error)
}

/// Opens the device (`bench_host::open_device`) and prints what its bring-up found.
pub(crate) fn open_device(
    path: &str,
    protocol: Protocol,
    cal: &Calibration,
    robot: &gait::Robot,
    mock: Option<MockConfig>,
    period: Duration,
    clock: SetupClock,
) -> Result<Device> {
    let (device, found) = bench_host::open_device(path, protocol, cal, robot, mock, period, clock)
        .map_err(setup_error)?;
    for line in found {
        eprintln!("{line}");
    }
    Ok(device)
}

/// The controller's settings from the flags; errors name the flag.
fn loop_config(args: &RunArgs, dt: f64) -> Result<ControllerConfig> {
    let flag = |e: ConfigError| {
        bad_input(match e {
            ConfigError::Rate { .. } => format!(
                "--rate {} must be a rate in Hz between 0 and 10000",
                args.rate
            ),
            ConfigError::NotWholeSteps { period_s, .. } => format!(
                "--rate {} Hz gives a period of {:.4} ms, which is not a whole number of the \
                 gait's dt = {} ms steps: choose a rate that divides {} Hz (e.g. 1000, 500, \
                 250, 200, 100, 50)",
                args.rate,
                period_s * 1e3,
                dt * 1e3,
                (1.0 / dt).round()
            ),
            ConfigError::Duration { .. } => format!(
                "--duration {} must be a positive number of seconds, at most \
                 {MAX_RUN_DURATION_S} (24 h); split a longer run into several",
                args.duration
            ),
            ConfigError::StuckAfter { .. } => format!(
                "--stuck-after {} must be 0 (off) or a positive number of seconds",
                args.stuck_after
            ),
            ConfigError::Watchdog => "--watchdog must be at least 1 period".to_string(),
            other => other.to_string(),
        })
    };
    let mut config = ControllerConfig::new(args.rate, dt, args.duration)
        .and_then(|c| c.with_stuck_after(args.stuck_after))
        .map_err(flag)?;
    if let Some(n) = args.watchdog {
        config = config.with_watchdog_periods(n).map_err(flag)?;
    }
    Ok(config)
}

/// The live view on `--live`'s address, serving the log's channels, with what it tells
/// the operator.
fn start_live(args: &RunArgs, legs: &[String]) -> Result<Option<LiveServer>> {
    let Some(addr) = args.live else {
        return Ok(None);
    };
    let server = live::start(addr, &channels(legs), live::BACKLOG)?;
    eprintln!(
        "live view: ws://{} (in Foxglove: Open connection, Foxglove WebSocket)",
        server.addr()
    );
    if let Some(warning) = live::exposure_warning(server.addr()) {
        eprintln!("{warning}");
    }
    if args.device == "mock" {
        eprintln!(
            "live view: the mock bench runs at the wall clock's pace (not in simulated time), \
             so a viewer sees the run as it happens"
        );
    }
    Ok(Some(server))
}

/// `cpgwalk run`.
pub fn run(args: RunArgs) -> Result<()> {
    // Ctrl-C is counted from the very start, so it ends every stage safely.
    let interrupts = Arc::new(AtomicU32::new(0));
    {
        let interrupts = Arc::clone(&interrupts);
        // Another handler may exist in this process only in tests; then Ctrl-C just kills.
        let _ = ctrlc::set_handler(move || {
            interrupts.fetch_add(1, Ordering::Relaxed);
        });
    }
    let protocol = args.protocol;
    if args.device != "mock" && (args.plant.plant.is_some() || args.plant.bench.is_some()) {
        return Err(bad_input(
            "--plant and --bench choose the mock bench's plant: they apply to --device mock \
             only (to rehearse over a port, give them to `cpgwalk emulate`)",
        ));
    }
    let gait = read_gait(&args.params)?;
    let robot_file = match args.robot.as_deref() {
        Some(path) => Some((path, crate::model::load_robot(path)?)),
        None => None,
    };
    let robot =
        bench_host::device::bench_robot(robot_file, &gait, &args.params).map_err(setup_error)?;
    let mock = match args.device.as_str() {
        "mock" => Some(crate::emulate::mock_config(
            protocol,
            args.seed,
            &args.plant,
            &robot,
        )?),
        _ => None,
    };
    let legs = leg_channels(&robot.robot);
    let cal = read_calibration(
        args.calibration.as_deref(),
        protocol,
        robot.robot.legs().len(),
    )?;
    // The gait on the bench's robot (its geometry, when the robot file gives one).
    let mut settings = gait.settings;
    settings.robot = robot.robot;
    if let Some(geometry) = robot.geometry {
        settings.leg = geometry;
    }
    let in_params =
        |e: &dyn std::fmt::Display| bad_input(format!("{}: {e}", args.params.display()));
    let sim = gait::Simulator::new(settings).map_err(|e| in_params(&e))?;
    let cpgs = sim.robot_cpgs(&gait.genome).map_err(|e| in_params(&e))?;
    let config = loop_config(&args, settings.dt)?;
    let pattern = Cpgs {
        first: cpgs.first,
        second: cpgs.second,
    };
    let mut ctrl = Controller::new(cal, config, pattern, &settings.leg);

    // The live view binds its port before anything else is created: a taken port is bad
    // input, found before a log file exists or the device is opened.
    let live = start_live(&args, &legs)?;
    let mut log = if args.log.is_some() || live.is_some() {
        let capacity = (config.walk_cycles as usize + 4096).min(1 << 20);
        let info = RunInfo {
            device: &args.device,
            protocol,
            rate_hz: args.rate,
            duration_s: args.duration,
            seed: args.seed,
            gait: &gait,
            calibration: &cal,
            robot: &robot.robot,
            mock: mock.as_ref(),
        };
        let tap = live.map(|server| Box::new(server) as Box<dyn LogTap>);
        Some(BenchLog::create(
            args.log.as_deref(),
            tap,
            run_metadata(&info),
            capacity,
            &legs,
        )?)
    } else {
        None
    };

    if args.device != "mock"
        && let Some(w) = ftdi_latency_warning(&args.device)
    {
        eprintln!("{w}");
    }
    let armed = Arc::new(AtomicBool::new(true));
    let clock = SetupClock::new(Arc::clone(&interrupts), Arc::clone(&armed));
    let period = Duration::from_nanos(config.period_ns());
    let opened = open_device(
        &args.device,
        protocol,
        &cal,
        &robot.robot,
        mock,
        period,
        clock,
    );
    armed.store(false, Ordering::Relaxed);
    let device = match opened {
        Ok(d) => Some(d),
        Err(e) if interrupts.load(Ordering::Relaxed) == 0 => {
            if let Some(l) = log.take() {
                let message = format!("{e:#}");
                let stats = LoopStats::default();
                finish_log(l, 0, Some(&message), "fault", &ctrl, &stats, &legs)?;
            }
            return Err(e);
        }
        // Ctrl-C during the handshake made it give up: nothing has moved.
        Err(_) => None,
    };

    let simulated = device.as_ref().is_some_and(Device::is_simulated);
    if device.is_some() && !simulated {
        for note in realtime_setup() {
            eprintln!("note: {note}");
            if let Some(l) = log.as_mut() {
                l.message(0, level::WARNING, note);
            }
        }
    }
    let stats = match device {
        None => {
            // The controller records the interruption and that nothing moved.
            let _ = ctrl.power_up(interrupts.load(Ordering::Relaxed).max(1), 0, 0);
            LoopStats::default()
        }
        // With a viewer asked for, the simulation keeps the wall clock's pace: in simulated
        // time the run would be over before a viewer could connect.
        Some(mut device) => device.drive(
            args.live.is_some(),
            &mut ctrl,
            &mut log,
            &interrupts,
            &mut |_| {},
        ),
    };
    report(&args, protocol, simulated, &ctrl, &stats, log, &legs)
}
