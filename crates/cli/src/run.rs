//! `cpgwalk run`: a gait on the bench, in a fixed-rate loop on absolute deadlines.
//!
//! The control logic — phases, joint and rate limits, the IR filter, stance, every watchdog,
//! the safe stop — is `bench_io::controller::Controller`, which does no I/O. This file keeps
//! what only the binary can do:
//!
//! 1. **Set-up** (may allocate and block): read the gait and the calibration (validated for
//!    the chosen protocol), install the Ctrl-C handler, create the log (its writer thread),
//!    start the live view when asked (`--live`, `live.rs`: it binds its port first, so a
//!    taken port stops the run before anything exists), open the port and bring the bench up (`bench_io::host::HostBench::open`: the Firmata
//!    handshake, or Dynamixel pings; a Ctrl-C makes them give up at once), warn about an FTDI `latency_timer` above 1 ms, then lock memory (`mlockall`) and
//!    switch to `SCHED_FIFO` where permitted (a note says when not).
//! 2. **The loop**, one cycle per period `T = 1/rate`, woken by `clock_nanosleep` on the
//!    absolute deadline `start + k·T`. A cycle that wakes more than a period late counts the
//!    deadlines it missed and skips them (the controller runs the CPGs through them) instead
//!    of catching up with a burst. Each cycle: read the sensors, step the controller, do
//!    what it says (write the references, or release the joints, or stop), hand the cycle's
//!    record to the log (a `Copy` record into a bounded channel allocated up front; a full
//!    channel drops and counts it). The log's writer thread, not the loop, feeds the live view. Nothing in the cycle allocates or blocks but the port's
//!    own I/O; a phase change or a fault queues one text event.
//! 3. **The end** (`bench_report.rs`): the log is closed with every cycle up to the last
//!    (summary included), and missed deadlines and the wake-up latency and period jitter
//!    (p50/p99/max) are printed.
//!
//! Every way a run ends — done, Ctrl-C at any moment (the handshake included), a serial
//! error, a vanished device, a watchdog — leaves a closed, readable log, a message that says
//! what happened and what to do, and an exit code (0, 130 for Ctrl-C, 1 otherwise).
//!
//! With `--device mock` the loop runs the in-process [`MockBench`] in simulated time: no
//! sleeping, the same numbers on every run; by default on the kinetic model (`--plant
//! kinematic` for the kinematic leg behind servo models, `--bench FILE` for another dynamics
//! bench).
//!
//! **Two legs** (`--robot FILE`, or a two-leg gait's own robot): the gait's CPGs are built by
//! `gait::Simulator::robot_cpgs` and stepped by the controller with `LegCpg::step_pair`, as the
//! simulator steps them; the calibration is checked for two legs (`[leg2]` and the protocol's
//! `leg2` wiring), the device is brought up with four servos and both legs' FSRs
//! (`HostBench::open_two_legs`, or the mock's kinematic two-leg plant), and the log has a
//! channel per leg. A one-leg gait on a two-leg robot, or the other way round, is refused.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use bench_io::controller::{
    Action, ConfigError, Controller, ControllerConfig, Cpgs, CycleRecord, DeviceOp, Event, Fault,
    Inputs, Pattern, Phase, ReleaseReason,
};
use bench_io::host::{HostBench, Port};
use bench_io::mock::{MockBench, MockConfig, Plant};
use bench_io::{Bench, Calibration, Clock, ErrorKind, Protocol};
use gait::file::GaitFile;
use serialport::TTYPort;

use crate::args::RunArgs;
use crate::bench_log::{self, BenchLog, leg_channels, level};
use crate::bench_report::{event_text, finish_log, report};
use crate::failure::bad_input;
use crate::jitter::Histogram;
use crate::live::{self, LiveServer};
use crate::realtime::{WallClock, ftdi_latency_warning, realtime_setup};

/// The longest bench run `--duration` accepts (s): a day. Nothing is allocated per cycle
/// (the timing statistics are a fixed histogram, the log streams to its writer), so the
/// limit is about the log's size and the cycle counts, which stay far within `u64`.
pub const MAX_RUN_DURATION_S: f64 = ControllerConfig::MAX_DURATION_S;

// ---- Opening the device ---------------------------------------------------------------------

/// The set-up's clock: the system clock, except that once Ctrl-C is pressed during the
/// set-up it reads "the end of time", so a handshake or a ping waiting for the device gives
/// up at once. Disarmed when the loop starts, so status timeouts in the loop stay real.
#[derive(Debug, Clone)]
pub(crate) struct SetupClock {
    start: Instant,
    interrupts: Arc<AtomicU32>,
    armed: Arc<AtomicBool>,
}

impl SetupClock {
    /// A set-up clock that gives up once `interrupts` counts a Ctrl-C, while `armed`.
    pub(crate) fn new(interrupts: Arc<AtomicU32>, armed: Arc<AtomicBool>) -> Self {
        Self {
            start: Instant::now(),
            interrupts,
            armed,
        }
    }
}

impl Clock for SetupClock {
    fn now(&mut self) -> Duration {
        if self.armed.load(Ordering::Relaxed) && self.interrupts.load(Ordering::Relaxed) > 0 {
            Duration::MAX
        } else {
            self.start.elapsed()
        }
    }
}

/// An opened bench: in-process and simulated, or on a serial port.
pub(crate) enum Device {
    Mock(Box<MockBench>),
    Host(Box<HostBench<Serial, SetupClock>>),
}

/// The serial port, as the host drivers see it.
pub(crate) struct Serial(TTYPort);

impl std::io::Read for Serial {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf)
    }
}

impl std::io::Write for Serial {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

impl Port for Serial {
    fn set_read_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        Ok(serialport::SerialPort::set_timeout(&mut self.0, timeout)?)
    }
}

/// Opens the bench of `robot`'s legs: the mock (when `mock` is given, built for those legs)
/// or the serial device at `path`, brought up for `protocol`.
pub(crate) fn open_device(
    path: &str,
    protocol: Protocol,
    cal: &Calibration,
    robot: &gait::Robot,
    mock: Option<MockConfig>,
    period: Duration,
    clock: SetupClock,
) -> Result<Device> {
    if let Some(config) = mock {
        let bench = crate::emulate::mock_bench(*cal, config)?;
        return Ok(Device::Mock(Box::new(bench)));
    }
    let baud = cal.baud(protocol);
    let port = serialport::new(path, baud)
        .timeout(Duration::from_millis(1))
        .open_native()
        .with_context(|| {
            format!(
                "cannot open {path}: check that the device is plugged in, the path is right \
                 and you may use it (the `dialout` group)"
            )
        })?;
    let opened = if robot.is_one_leg() {
        HostBench::open(protocol, Serial(port), cal, clock, period)
    } else {
        HostBench::open_two_legs(protocol, Serial(port), cal, clock, period)
    };
    let (bench, found) =
        opened.with_context(|| format!("bringing up the {protocol} bench on {path} failed"))?;
    for line in found {
        eprintln!("{line}");
    }
    Ok(Device::Host(Box::new(bench)))
}

// ---- Time ------------------------------------------------------------------------------------

/// The loop's time: when it is, and waiting for a deadline.
pub(crate) trait Pacer<D: ?Sized> {
    /// Nanoseconds since the loop started.
    fn now_ns(&self) -> u64;
    /// Sleeps until `deadline_ns` after the start (returns at once if it has passed).
    fn sleep_until(&mut self, deadline_ns: u64, device: &mut D);
}

/// Simulated time: sleeping moves the mock bench's physics.
#[derive(Default)]
pub(crate) struct SimulatedTime {
    now_ns: u64,
}

impl Pacer<MockBench> for SimulatedTime {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }

    fn sleep_until(&mut self, deadline_ns: u64, device: &mut MockBench) {
        if deadline_ns > self.now_ns {
            device.advance(Duration::from_nanos(deadline_ns - self.now_ns));
            self.now_ns = deadline_ns;
        }
    }
}

/// Simulated time at the wall clock's pace: each deadline waits for the wall clock, then moves
/// the mock bench's physics to it (`run --device mock --live`). The loop's time is the
/// simulation's, so the run's numbers are those of simulated time.
pub(crate) struct WallPaced {
    simulated: SimulatedTime,
    wall: WallClock,
}

impl WallPaced {
    /// Time 0 now, on both clocks.
    pub(crate) fn start() -> Self {
        Self {
            simulated: SimulatedTime::default(),
            wall: WallClock::start(),
        }
    }
}

impl Pacer<MockBench> for WallPaced {
    fn now_ns(&self) -> u64 {
        self.simulated.now_ns
    }

    fn sleep_until(&mut self, deadline_ns: u64, device: &mut MockBench) {
        Pacer::<MockBench>::sleep_until(&mut self.wall, deadline_ns, device);
        self.simulated.sleep_until(deadline_ns, device);
    }
}

// ---- The loop -------------------------------------------------------------------------------

/// One leg's stance over the walk's cycles that were written (and logged).
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct StanceStats {
    /// Walk cycles counted.
    pub walk_cycles: u64,
    /// Of them, in stance.
    pub stance_cycles: u64,
    /// Flight-to-stance changes.
    pub touchdowns: u64,
    was_stance: bool,
}

impl StanceStats {
    fn add(&mut self, stance: bool) {
        self.walk_cycles += 1;
        self.stance_cycles += u64::from(stance);
        self.touchdowns += u64::from(stance && !self.was_stance && self.walk_cycles > 1);
        self.was_stance = stance;
    }
}

/// What the loop measured besides the controller's summary.
#[derive(Debug, Default)]
pub(crate) struct LoopStats {
    /// How late each cycle woke (ns).
    pub latencies: Histogram,
    /// How far each cycle's period was from the nominal one (ns).
    pub period_deviations: Histogram,
    /// The longest cycle's work (ns).
    pub work_ns_max: u64,
    /// The message of the device error that stopped the run.
    pub device_error: Option<String>,
    /// Why the joints were released, when the controller asked for it.
    pub release: Option<ReleaseReason>,
    /// Each leg's stance over the walk (the first leg's, then a second's).
    pub stance: [StanceStats; bench_io::MAX_LEGS],
}

/// Runs the controller on a device until it says stop: the one loop for every back-end.
/// `on_record` sees every cycle's record that was written to the device (what the log gets).
pub(crate) fn drive<D: Bench, T: Pacer<D>, P: Pattern>(
    device: &mut D,
    pacer: &mut T,
    ctrl: &mut Controller<P>,
    log: &mut Option<BenchLog>,
    interrupts: &AtomicU32,
    on_record: &mut dyn FnMut(&CycleRecord),
) -> LoopStats {
    let mut stats = LoopStats::default();
    let period_ns = ctrl.config().period_ns();
    let Some(pose) = ctrl.power_up_legs(
        interrupts.load(Ordering::Relaxed),
        device.fresh_readings(),
        device.garbage(),
    ) else {
        return stats;
    };
    // Power-up: every leg starts from its safe pose with torque on.
    let mut last = match device
        .write_legs(pose)
        .and_then(|()| device.enable_torque())
    {
        Ok(()) => {
            if let Some(l) = log.as_mut() {
                l.event(
                    0,
                    level::INFO,
                    "approach: from the safe pose to the gait's first pose",
                );
            }
            None
        }
        Err(e) => {
            stats.device_error = Some(e.to_string());
            Some(ctrl.device_failed(DeviceOp::Enabling, bench_io::Error::kind(&e)))
        }
    };
    let mut deadline = 0u64;
    let mut last_wake: Option<u64> = None;
    let mut work_ns = 0u64;
    while last.is_none() {
        pacer.sleep_until(deadline, device);
        let woke = pacer.now_ns();
        let late = woke.saturating_sub(deadline);
        let skipped = late / period_ns;
        deadline += skipped * period_ns;
        stats.latencies.record(late);
        if let Some(previous) = last_wake {
            stats
                .period_deviations
                .record(woke.saturating_sub(previous).abs_diff(period_ns));
        }
        last_wake = Some(woke);

        let mut read_error = None;
        let (sample, second) = match device.read_legs() {
            Ok(reading) => (Ok(reading.sample), reading.second),
            Err(e) => {
                let kind = bench_io::Error::kind(&e);
                if kind != ErrorKind::Timeout {
                    read_error = Some(e.to_string());
                }
                (Err(kind), None)
            }
        };
        let inputs = Inputs {
            t_ns: deadline,
            skipped,
            sample,
            fresh: device.fresh_readings(),
            garbage: device.garbage(),
            stop_requests: interrupts.load(Ordering::Relaxed),
        };
        let step = ctrl.step_legs(&inputs, second.as_ref());
        if matches!(ctrl.fault(), Some(Fault::Device { .. })) && stats.device_error.is_none() {
            stats.device_error = read_error;
        }
        if let Some(event) = step.event {
            if let Event::Releasing(reason) = event {
                stats.release = Some(reason);
            }
            if let Some(l) = log.as_mut() {
                let (lvl, text) = event_text(event);
                l.event(deadline, lvl, text);
            }
        }
        match step.references() {
            Some(refs) => match device.write_legs(refs) {
                Ok(()) => {
                    let mut record = step.record;
                    record.wake_latency_us = late as f64 / 1e3;
                    record.work_us = work_ns as f64 / 1e3;
                    if record.mode == Phase::Walk {
                        for ((_, part), counted) in record.legs().iter().zip(&mut stats.stance) {
                            counted.add(part.stance);
                        }
                    }
                    on_record(&record);
                    if let Some(l) = log.as_mut() {
                        l.sample(&record);
                    }
                }
                Err(e) => {
                    stats.device_error.get_or_insert_with(|| e.to_string());
                    last = Some(ctrl.device_failed(DeviceOp::Writing, bench_io::Error::kind(&e)));
                }
            },
            None => last = Some(step.action),
        }
        work_ns = pacer.now_ns().saturating_sub(woke);
        stats.work_ns_max = stats.work_ns_max.max(work_ns);
        deadline += period_ns;
    }
    if last == Some(Action::Release) {
        stats.release.get_or_insert(ReleaseReason::DeviceFault);
        ctrl.released(device.release().is_ok());
    }
    stats
}

// ---- The command ----------------------------------------------------------------------------

pub(crate) fn read_gait(path: &Path) -> Result<GaitFile> {
    let text = crate::output::read_capped(path, crate::output::MAX_INPUT_BYTES)
        .map_err(|e| bad_input(format!("cannot read the gait file {}: {e}", path.display())))?;
    GaitFile::from_json(&text)
        .map_err(|e| bad_input(format!("{} is not a valid gait file: {e}", path.display())))
}

/// The calibration at `path` (or the stock bench's), checked for a bench of `protocol` with
/// `legs` legs; a problem is bad input naming the file and the key.
pub(crate) fn read_calibration(
    path: Option<&Path>,
    protocol: Protocol,
    legs: usize,
) -> Result<Calibration> {
    match path {
        None => Calibration::default()
            .validate_for_legs(protocol, legs)
            .map(|()| Calibration::default())
            .map_err(|e| bad_input(format!("the stock calibration: {e}"))),
        Some(p) => {
            let text =
                crate::output::read_capped(p, crate::output::MAX_INPUT_BYTES).map_err(|e| {
                    bad_input(format!("cannot read the calibration {}: {e}", p.display()))
                })?;
            Calibration::from_toml_str_for_legs(&text, protocol, legs)
                .map_err(|e| bad_input(format!("{}: {e}", p.display())))
        }
    }
}

/// The robot on the bench: `--robot FILE` (its legs and, if the file has one, its geometry),
/// or the gait's own. A gait drives a robot of its own number of legs only: a one-leg gait
/// on a two-leg robot, or the other way round, is bad input (nothing maps one onto the
/// other: a two-leg gait's genome has the phase and coupling a one-leg gait lacks).
pub(crate) fn bench_robot(
    flag: Option<&Path>,
    gait: &GaitFile,
    params: &Path,
) -> Result<gait::RobotFile> {
    let own = gait.settings.robot;
    let Some(path) = flag else {
        return Ok(gait::RobotFile {
            robot: own,
            geometry: None,
        });
    };
    let file = crate::model::load_robot(path)?;
    match (own.is_one_leg(), file.robot.is_one_leg()) {
        (true, false) => Err(bad_input(format!(
            "{} is a one-leg gait and the robot {} has two legs: run a two-leg gait on it \
             (evolve one with `cpgwalk evolve --robot {}`), or drop --robot",
            params.display(),
            path.display(),
            path.display()
        ))),
        (false, true) => Err(bad_input(format!(
            "{} is a gait of the two-leg robot {:?} and {} has one leg: give --robot a \
             two-leg robot file, or drop --robot to run the gait's own",
            params.display(),
            own.name().as_str(),
            path.display()
        ))),
        _ => Ok(file),
    }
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

fn start_metadata(
    args: &RunArgs,
    gait: &GaitFile,
    cal: &Calibration,
    robot: &gait::Robot,
    mock: Option<&MockConfig>,
) -> BTreeMap<String, String> {
    let mut meta = BTreeMap::new();
    // A two-leg robot: its name and its legs, in order (a one-leg log is as it always was).
    if !robot.is_one_leg() {
        meta.insert("robot".to_string(), robot.name().as_str().to_string());
        meta.insert("legs".to_string(), leg_channels(robot).join(","));
    }
    // The mock's plant: which, and the dynamic bench in full.
    match mock.map(|m| m.plant) {
        Some(Plant::Dynamic(bench)) => {
            meta.insert("plant".to_string(), "dynamic".to_string());
            meta.insert("bench".to_string(), bench.to_toml());
        }
        Some(Plant::Kinematic(_)) => {
            meta.insert("plant".to_string(), "kinematic".to_string());
        }
        None => {}
    }
    meta.insert("device".to_string(), args.device.clone());
    meta.insert("protocol".into(), args.protocol.name().into());
    meta.insert("rate_hz".into(), args.rate.to_string());
    meta.insert("duration_s".into(), args.duration.to_string());
    meta.insert("seed".into(), args.seed.to_string());
    meta.insert("gait".into(), gait.to_json());
    // Whether the CPGs walk closed loop (each sample's `feedback` says which cycles were fed).
    let feedback = if gait.genome.feedback.is_none() {
        "off"
    } else {
        "on"
    };
    meta.insert("feedback".into(), feedback.into());
    meta.insert(
        "calibration".into(),
        cal.to_toml_string().unwrap_or_default(),
    );
    meta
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
    let robot = bench_robot(args.robot.as_deref(), &gait, &args.params)?;
    let mock = if args.device == "mock" {
        Some(crate::emulate::mock_config(
            protocol,
            args.seed,
            &args.plant,
            &robot,
        )?)
    } else {
        None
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
    let sim = gait::Simulator::new(settings)
        .map_err(|e| bad_input(format!("{}: {e}", args.params.display())))?;
    let cpgs = sim
        .robot_cpgs(&gait.genome)
        .map_err(|e| bad_input(format!("{}: {e}", args.params.display())))?;
    let config = loop_config(&args, settings.dt)?;
    let pattern = Cpgs {
        first: cpgs.first,
        second: cpgs.second,
    };
    let mut ctrl = Controller::new(cal, config, pattern, &settings.leg);

    // The live view binds its port before anything else is created: a taken port is bad
    // input, found before a log file exists or the device is opened.
    let live = match args.live {
        Some(addr) => {
            let server = LiveServer::start(addr, &bench_log::channels(&legs), live::BACKLOG)?;
            eprintln!(
                "live view: ws://{} (in Foxglove: Open connection, Foxglove WebSocket)",
                server.addr()
            );
            if let Some(warning) = live::exposure_warning(server.addr()) {
                eprintln!("{warning}");
            }
            if args.device == "mock" {
                eprintln!(
                    "live view: the mock bench runs at the wall clock's pace (not in simulated \
                     time), so a viewer sees the run as it happens"
                );
            }
            Some(server)
        }
        None => None,
    };
    let mut log = if args.log.is_some() || live.is_some() {
        let capacity = (config.walk_cycles as usize + 4096).min(1 << 20);
        Some(BenchLog::create(
            args.log.as_deref(),
            live,
            start_metadata(&args, &gait, &cal, &robot.robot, mock.as_ref()),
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
    let opened = open_device(
        &args.device,
        protocol,
        &cal,
        &robot.robot,
        mock,
        Duration::from_nanos(config.period_ns()),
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

    let simulated = matches!(device, Some(Device::Mock(_)));
    if device.is_some() && !simulated {
        for note in realtime_setup() {
            eprintln!("note: {note}");
            if let Some(l) = log.as_mut() {
                l.event(0, level::WARNING, note);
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
        Some(Device::Mock(mut bench)) if args.live.is_some() => drive(
            &mut *bench,
            &mut WallPaced::start(),
            &mut ctrl,
            &mut log,
            &interrupts,
            &mut |_| {},
        ),
        Some(Device::Mock(mut bench)) => drive(
            &mut *bench,
            &mut SimulatedTime::default(),
            &mut ctrl,
            &mut log,
            &interrupts,
            &mut |_| {},
        ),
        Some(Device::Host(mut bench)) => drive(
            &mut *bench,
            &mut WallClock::start(),
            &mut ctrl,
            &mut log,
            &interrupts,
            &mut |_| {},
        ),
    };
    report(&args, protocol, simulated, &ctrl, &stats, log, &legs)
}
