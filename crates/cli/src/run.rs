//! `cpgwalk run`: a gait on the bench, in a fixed-rate loop on absolute deadlines.
//!
//! 1. **Set-up** (may allocate and block): read the gait and the calibration, open the device
//!    (Firmata handshake, or Dynamixel pings of both servos and the sensor node), warn about
//!    an FTDI `latency_timer` above 1 ms, start the log writer thread, install the Ctrl-C
//!    handler, then lock memory (`mlockall`) and switch to `SCHED_FIFO` where permitted (a
//!    note says when not).
//! 2. **The loop**, one cycle per period `T = 1/rate`, woken by `clock_nanosleep` on the
//!    absolute deadline `start + k·T`. A cycle that wakes more than a period late counts the
//!    deadlines it missed and skips them — the CPGs still advance through the skipped
//!    periods, so the gait stays on time — instead of catching up with a burst. Each cycle:
//!    target (CPG, or a pose) → references limited to the joint and rate limits
//!    (`JointCalibration::limit`) → write; read the sensors; estimate `x_b` from the IR
//!    (median over a 150 ms window, which rejects the Sharp's outliers); check the watchdogs;
//!    hand the cycle's record to the log (a `Copy` record into a bounded channel allocated
//!    up front; a full channel drops and counts it). In the steady state nothing in the cycle
//!    allocates or blocks but the port's own I/O; a phase change or a fault queues one text
//!    event.
//!    - *approach*: from the safe pose (foot lifted) the hip swings forward in the air, the
//!      knee straightens until the foot touches down ahead of the hip, and the leg goes to
//!      the CPGs' first command — the touchdown the simulation starts with — then settles;
//!    - *walk*: the CPGs integrate at their own `dt` (`T/dt` RK4 steps per cycle);
//!    - *safe*: at the end, or on a fault the device can still act on, the leg ramps to the
//!      calibration's safe pose and holds it.
//! 3. **The end**: the log is closed with every cycle up to the last (summary included), and
//!    missed deadlines and the wake-up latency and period jitter (p50/p99/max) are printed.
//!
//! Faults — Ctrl-C, a serial error, a vanished device, no fresh sensor data for
//! `--watchdog` periods, an IR reading out of range for as long, a stuck IR, a stream of
//! bytes that break the protocol — end the run with the safe pose (or, where the device
//! cannot be reached, an attempt to release it), a message that says what happened and what
//! to do, and a non-zero exit (130 for Ctrl-C, 1 otherwise).
//!
//! With `--device mock` the loop runs the in-process [`MockBench`] in simulated time: no
//! sleeping, the same numbers on every run.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use bench_io::dynamixel::{DynamixelBus, DynamixelLeg};
use bench_io::firmata::{FirmataBoard, FirmataLeg};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{Calibration, ErrorKind, JointActuator, JointAngles, SensorSample, Sensors};
use gait::file::GaitFile;
use serialport::TTYPort;

use crate::args::{ProtocolArg, RunArgs};
use crate::bench_log::{BenchLog, CycleRecord, Mode, level};
use crate::failure::{Interrupted, bad_input};
use crate::jitter::Histogram;

// ---- The device, as the loop sees it -------------------------------------------------------

/// A failed device call: its generic kind and its message.
#[derive(Debug)]
struct DeviceError {
    kind: ErrorKind,
    message: String,
}

fn dev<E: bench_io::Error>(e: E) -> DeviceError {
    DeviceError {
        kind: e.kind(),
        message: e.to_string(),
    }
}

/// What the loop needs from a back-end.
trait Device {
    fn write(&mut self, angles: JointAngles) -> Result<(), DeviceError>;
    fn read(&mut self) -> Result<SensorSample, DeviceError>;
    fn enable(&mut self) -> Result<(), DeviceError>;
    fn safe_pose(&mut self) -> Result<(), DeviceError>;
    fn release(&mut self) -> Result<(), DeviceError>;
    /// A count that grows with every fresh sensor reading.
    fn fresh(&mut self) -> u64;
    /// A count that grows with every byte or frame that broke the protocol.
    fn garbage(&mut self) -> u64;
    /// Moves a simulated device's time; real devices ignore it.
    fn advance(&mut self, _dt: Duration) {}
    /// Whether time is simulated (no sleeping, no real-time set-up).
    fn simulated(&self) -> bool {
        false
    }
}

/// Forwards the bench traits of a back-end.
macro_rules! forward_bench_traits {
    () => {
        fn write(&mut self, angles: JointAngles) -> Result<(), DeviceError> {
            self.write_angles(angles).map_err(dev)
        }
        fn read(&mut self) -> Result<SensorSample, DeviceError> {
            self.read_sample().map_err(dev)
        }
        fn enable(&mut self) -> Result<(), DeviceError> {
            self.enable_torque().map_err(dev)
        }
        fn safe_pose(&mut self) -> Result<(), DeviceError> {
            self.move_to_safe_pose().map_err(dev)
        }
        fn release(&mut self) -> Result<(), DeviceError> {
            JointActuator::release(self).map_err(dev)
        }
    };
}

impl Device for MockBench {
    forward_bench_traits!();
    fn fresh(&mut self) -> u64 {
        self.steps()
    }
    fn garbage(&mut self) -> u64 {
        0
    }
    fn advance(&mut self, dt: Duration) {
        MockBench::advance(self, dt);
    }
    fn simulated(&self) -> bool {
        true
    }
}

impl Device for FirmataLeg<TTYPort> {
    forward_bench_traits!();
    fn fresh(&mut self) -> u64 {
        self.board_mut().analog_reports()
    }
    fn garbage(&mut self) -> u64 {
        u64::from(self.board_mut().parser_stats().total())
    }
}

impl Device for DynamixelLeg<TTYPort> {
    forward_bench_traits!();
    fn fresh(&mut self) -> u64 {
        self.fresh_samples()
    }
    fn garbage(&mut self) -> u64 {
        u64::from(self.bus_mut().parser_stats().total())
    }
}

fn open_port(path: &str, baud: u32, timeout: Duration) -> Result<TTYPort> {
    serialport::new(path, baud)
        .timeout(timeout)
        .open_native()
        .with_context(|| {
            format!(
                "cannot open {path}: check that the device is plugged in, the path is right \
                 and you may use it (the `dialout` group)"
            )
        })
}

fn open_device(args: &RunArgs, cal: &Calibration, period: Duration) -> Result<Box<dyn Device>> {
    if args.device == "mock" {
        let config = match args.protocol {
            ProtocolArg::Firmata => MockConfig::hobby(args.seed),
            ProtocolArg::Dynamixel => MockConfig::dynamixel(args.seed),
        };
        let bench = MockBench::new(*cal, config).map_err(|e| anyhow!("{e}"))?;
        return Ok(Box::new(bench));
    }
    let path = args.device.as_str();
    match args.protocol {
        ProtocolArg::Firmata => {
            let port = open_port(path, cal.firmata.baud, Duration::from_millis(1))?;
            let mut board = FirmataBoard::new(port, cal.firmata);
            let info = board
                .handshake()
                .with_context(|| format!("the Firmata handshake on {path} failed"))?;
            eprintln!(
                "board: {} {}.{}, Firmata protocol {}.{}, {} pins",
                info.firmware_name,
                info.firmware_version.0,
                info.firmware_version.1,
                info.protocol.0,
                info.protocol.1,
                info.pin_count
            );
            // From now on, polling must not wait: the loop reads what has arrived.
            serialport::SerialPort::set_timeout(board.port_mut(), Duration::ZERO)?;
            Ok(Box::new(FirmataLeg::new(board, *cal)))
        }
        ProtocolArg::Dynamixel => {
            let port = open_port(path, cal.dynamixel.baud, Duration::from_millis(1))?;
            let timeout = Duration::from_millis(u64::from(cal.dynamixel.timeout_ms));
            let mut bus = DynamixelBus::new(port, timeout);
            let dx = cal.dynamixel;
            for (what, id) in [
                ("hip servo", dx.hip_id),
                ("knee servo", dx.knee_id),
                ("sensor node", dx.sensor_id),
            ] {
                let info = bus.ping(id).with_context(|| {
                    format!(
                        "no answer from the {what} (ID {id}) on {path} at {} baud: check its \
                         power, its ID and the baud rate (dynamixel.baud)",
                        dx.baud
                    )
                })?;
                eprintln!(
                    "bus: {what} ID {id}, model {}, firmware {}",
                    info.model, info.firmware
                );
            }
            // In the loop a status may take at most half a period.
            bus.set_timeout(timeout.min(period / 2).max(Duration::from_millis(1)));
            Ok(Box::new(DynamixelLeg::new(bus, *cal)))
        }
    }
}

// ---- Time ------------------------------------------------------------------------------------

/// The loop's clock: the monotonic clock and absolute sleeps, or simulated time.
enum LoopClock {
    Real { start: nix::sys::time::TimeSpec },
    Simulated { now_ns: u64 },
}

fn monotonic() -> nix::sys::time::TimeSpec {
    nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC)
        .unwrap_or_else(|_| nix::sys::time::TimeSpec::new(0, 0))
}

fn timespec_ns(ts: nix::sys::time::TimeSpec) -> i128 {
    i128::from(ts.tv_sec()) * 1_000_000_000 + i128::from(ts.tv_nsec())
}

impl LoopClock {
    fn now_ns(&self) -> u64 {
        match self {
            Self::Real { start } => {
                u64::try_from(timespec_ns(monotonic()) - timespec_ns(*start)).unwrap_or(0)
            }
            Self::Simulated { now_ns } => *now_ns,
        }
    }

    /// Sleeps until `deadline_ns` after the start (returns at once if it has passed).
    fn sleep_until(&mut self, deadline_ns: u64, device: &mut dyn Device) {
        match self {
            Self::Real { start } => {
                let at = *start
                    + nix::sys::time::TimeSpec::from_duration(Duration::from_nanos(deadline_ns));
                // Retry when a signal (Ctrl-C) interrupts the sleep.
                while let Err(nix::errno::Errno::EINTR) = nix::time::clock_nanosleep(
                    nix::time::ClockId::CLOCK_MONOTONIC,
                    nix::time::ClockNanosleepFlags::TIMER_ABSTIME,
                    &at,
                ) {}
            }
            Self::Simulated { now_ns } => {
                if deadline_ns > *now_ns {
                    device.advance(Duration::from_nanos(deadline_ns - *now_ns));
                    *now_ns = deadline_ns;
                }
            }
        }
    }
}

/// Locks memory and asks for `SCHED_FIFO`; returns a note for each that was refused.
fn realtime_setup() -> Vec<String> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    let mut notes = Vec::new();
    if let Err(e) = mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
        notes.push(format!(
            "memory not locked (mlockall: {e}): page faults may add latency; raise the memlock \
             limit (ulimit -l) or run with CAP_IPC_LOCK"
        ));
    }
    if let Err(e) = set_fifo(50) {
        notes.push(format!(
            "no real-time priority (SCHED_FIFO: {e}): other processes may delay the loop; \
             allow rtprio in /etc/security/limits.conf or run with CAP_SYS_NICE"
        ));
    }
    notes
}

/// `sched_setscheduler(0, SCHED_FIFO, priority)` for the calling thread.
#[expect(
    unsafe_code,
    reason = "nix does not wrap sched_setscheduler; the call only reads a local struct"
)]
fn set_fifo(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid, initialised sched_param that outlives the call; pid 0 is
    // the calling thread; the call has no other memory effects.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// A warning when the device is an FTDI adapter whose latency timer holds replies back.
fn ftdi_latency_warning(device: &str) -> Option<String> {
    let real = std::fs::canonicalize(device).ok()?;
    let name = real.file_name()?.to_str()?.to_string();
    if !name.starts_with("ttyUSB") {
        return None;
    }
    let file = format!("/sys/bus/usb-serial/devices/{name}/latency_timer");
    let ms: u32 = std::fs::read_to_string(&file).ok()?.trim().parse().ok()?;
    (ms > 1).then(|| {
        format!(
            "warning: {name} is an FTDI adapter with latency_timer = {ms} ms, which holds every \
             reply back by up to {ms} ms; set it to 1: echo 1 | sudo tee {file}"
        )
    })
}

// ---- Statistics -----------------------------------------------------------------------------

/// A fixed-capacity median filter for the IR distance.
struct Median {
    ring: Vec<f64>,
    scratch: Vec<f64>,
    next: usize,
    len: usize,
}

impl Median {
    fn new(window: usize) -> Self {
        let window = window.max(1);
        Self {
            ring: vec![0.0; window],
            scratch: Vec::with_capacity(window),
            next: 0,
            len: 0,
        }
    }

    fn push(&mut self, x: f64) -> f64 {
        if let Some(slot) = self.ring.get_mut(self.next) {
            *slot = x;
        }
        self.next = (self.next + 1) % self.ring.len();
        self.len = (self.len + 1).min(self.ring.len());
        self.scratch.clear();
        self.scratch
            .extend_from_slice(self.ring.get(..self.len).unwrap_or_default());
        self.scratch.sort_unstable_by(f64::total_cmp);
        self.scratch.get(self.len / 2).copied().unwrap_or(f64::NAN)
    }
}

// ---- Faults ---------------------------------------------------------------------------------

/// Why the loop stopped early.
#[derive(Debug)]
enum Fault {
    Interrupted,
    Device {
        during: &'static str,
        error: DeviceError,
    },
    Watchdog {
        periods: u64,
    },
    OutOfRange {
        periods: u64,
        error: String,
    },
    Stuck {
        counts: u16,
        seconds: f64,
    },
    Garbage {
        count: u64,
    },
}

impl Fault {
    /// Whether the device can still be commanded (so the leg can ramp to the safe pose).
    fn device_usable(&self) -> bool {
        !matches!(self, Self::Device { .. })
    }

    fn describe(&self, device: &str, watchdog_ms: f64) -> String {
        match self {
            Self::Interrupted => "interrupted (Ctrl-C)".into(),
            Self::Device { during, error } => {
                let vanished = device != "mock" && !Path::new(device).exists();
                let mut msg = format!(
                    "serial error while {during} the device ({}): {}",
                    error.kind, error.message
                );
                if vanished || error.kind == ErrorKind::Disconnected {
                    msg.push_str(&format!(
                        "; the device {device} has gone (unplugged, powered off or the emulator \
                         exited): reconnect it and run again"
                    ));
                }
                msg
            }
            Self::Watchdog { periods } => format!(
                "watchdog: no fresh sensor data for {periods} periods ({watchdog_ms:.0} ms): the \
                 device stopped answering; check its power and the cable, then run again"
            ),
            Self::OutOfRange { periods, error } => format!(
                "the IR sensor has read out of range for {periods} periods ({error}): the body is \
                 outside the sensor's 10-80 cm or the sensor is unplugged; check the wiring and \
                 rail.ir_sensor_x_m"
            ),
            Self::Stuck { counts, seconds } => format!(
                "the IR reading has been stuck at {counts} counts for {seconds:.2} s: the sensor \
                 or its wire has failed; check A0's wiring (or raise --stuck-after)"
            ),
            Self::Garbage { count } => format!(
                "the device sent {count} bytes in one second that break the protocol: check the \
                 baud rate in the calibration and the cable"
            ),
        }
    }
}

// ---- The loop -------------------------------------------------------------------------------

/// The loop's fixed inputs.
struct LoopPlan {
    period_ns: u64,
    period_s: f64,
    steps_per_cycle: u64,
    walk_cycles: u64,
    waypoints: Vec<JointAngles>,
    settle_cycles: u64,
    watchdog_periods: u64,
    stuck_cycles: u64,
    median_window: usize,
}

/// What the loop reports at the end.
#[derive(Debug, Default)]
struct Outcome {
    fault: Option<Fault>,
    safe_reached: bool,
    released: bool,
    cycles: u64,
    walk_cycles_done: u64,
    missed: u64,
    /// How late each cycle woke (ns).
    latencies: Histogram,
    /// How far each cycle's period was from the nominal one (ns).
    period_deviations: Histogram,
    x_walk_start: Option<f64>,
    x_end: Option<f64>,
    work_ns_max: u64,
}

fn angles_close(a: JointAngles, b: JointAngles) -> bool {
    (a.hip - b.hip).abs() < 1e-9 && (a.knee - b.knee).abs() < 1e-9
}

/// The approach waypoints: swing the hip forward in the air, straighten the knee until the
/// foot touches down ahead of the hip, then go to the CPGs' first command.
fn approach_waypoints(
    cal: &Calibration,
    leg: &kinematics::LegGeometry,
    first: JointAngles,
) -> Vec<JointAngles> {
    let safe = cal.safe_pose.angles();
    let ratio = (leg.hip_height - leg.l2) / leg.l1;
    let a = if ratio.abs() < 1.0 {
        0.9 * ratio.acos()
    } else {
        0.5
    };
    let clamp = |x: JointAngles| {
        JointAngles::new(
            x.hip.clamp(cal.hip.min_rad, cal.hip.max_rad),
            x.knee.clamp(cal.knee.min_rad, cal.knee.max_rad),
        )
    };
    vec![
        clamp(safe),
        clamp(JointAngles::new(a, safe.knee)),
        clamp(JointAngles::new(a, a)),
        clamp(first),
    ]
}

#[expect(
    clippy::too_many_lines,
    reason = "one cycle of the loop reads best in one place"
)]
fn control_loop(
    device: &mut dyn Device,
    cpg: &mut cpg::LegCpg,
    cal: &Calibration,
    plan: &LoopPlan,
    log: &mut Option<BenchLog>,
    interrupts: &AtomicU32,
) -> Outcome {
    let mut out = Outcome::default();
    let mut clock = if device.simulated() {
        LoopClock::Simulated { now_ns: 0 }
    } else {
        LoopClock::Real { start: monotonic() }
    };
    let mut median = Median::new(plan.median_window);
    let safe = cal.safe_pose.angles();
    let mut refs = safe;
    let mut mode = Mode::Approach;
    let mut waypoint = 0usize;
    let mut hold = 0u64;
    let mut walk_cycle = 0u64;
    let mut safe_cycles = 0u64;
    let safe_cycles_max = (3.0 / plan.period_s) as u64;
    let mut last_fresh = device.fresh();
    let mut last_fresh_cycle = 0u64;
    let mut bad_ir = 0u64;
    let mut last_error = String::new();
    let mut last_ir: Option<u16> = None;
    let mut ir_same_cycles = 0u64;
    let mut garbage_window_start = device.garbage();
    let mut x_est = f64::NAN;
    let mut last_wake_ns = 0u64;
    let mut work_ns = 0u64;
    let mut cycle = 0u64;
    let mut deadline = 0u64;

    // Power-up: the leg starts from the safe pose with torque on.
    let start = device.write(safe).and_then(|()| device.enable());
    if let Err(error) = start {
        out.fault = Some(Fault::Device {
            during: "enabling",
            error,
        });
        return out;
    }
    if let Some(l) = log.as_mut() {
        l.event(
            0,
            level::INFO,
            "approach: from the safe pose to the gait's first pose",
        );
    }

    loop {
        clock.sleep_until(deadline, device);
        let woke = clock.now_ns();
        let late = woke.saturating_sub(deadline);
        // Deadlines missed entirely: skip them, and let the CPGs run through them.
        let skipped = late / plan.period_ns;
        if skipped > 0 {
            out.missed += skipped;
            deadline += skipped * plan.period_ns;
            if mode == Mode::Walk {
                for _ in 0..skipped * plan.steps_per_cycle {
                    cpg.step();
                }
                walk_cycle += skipped;
            }
        }
        out.latencies.record(late);
        if cycle > 0 {
            let period = woke.saturating_sub(last_wake_ns);
            out.period_deviations
                .record(period.abs_diff(plan.period_ns));
        }
        last_wake_ns = woke;

        // Ctrl-C: the first stops the gait, a second one stops the safe ramp too.
        let n_int = interrupts.load(Ordering::Relaxed);
        if n_int > 0 && out.fault.is_none() {
            out.fault = Some(Fault::Interrupted);
        }
        if let Some(fault) = &out.fault {
            if !fault.device_usable() || n_int > 1 {
                break;
            }
            if mode != Mode::Safe {
                mode = Mode::Safe;
                safe_cycles = 0;
            }
        }

        // 1. The target of this cycle.
        let mut cpg_out = (f64::NAN, f64::NAN);
        let target = match mode {
            Mode::Approach => {
                let wp = plan.waypoints.get(waypoint).copied().unwrap_or(refs);
                if angles_close(refs, wp) {
                    if waypoint + 1 < plan.waypoints.len() {
                        waypoint += 1;
                    } else {
                        hold += 1;
                    }
                }
                if hold > plan.settle_cycles {
                    mode = Mode::Walk;
                    out.x_walk_start = x_est.is_finite().then_some(x_est);
                    if let Some(l) = log.as_mut() {
                        l.event(deadline, level::INFO, "walk: the CPGs drive the leg");
                    }
                }
                wp
            }
            Mode::Walk | Mode::Safe => safe,
        };
        let target = if mode == Mode::Walk {
            if walk_cycle >= plan.walk_cycles {
                mode = Mode::Safe;
                if let Some(l) = log.as_mut() {
                    l.event(deadline, level::INFO, "safe: the walk is over");
                }
                safe
            } else {
                let v = cpg.output();
                cpg_out = (v.hip, v.knee);
                for _ in 0..plan.steps_per_cycle {
                    cpg.step();
                }
                walk_cycle += 1;
                out.walk_cycles_done = walk_cycle;
                JointAngles::new(v.hip, v.knee)
            }
        } else {
            target
        };

        // 2. References within the joint and rate limits, written.
        refs = JointAngles::new(
            cal.hip.limit(refs.hip, target.hip, plan.period_s),
            cal.knee.limit(refs.knee, target.knee, plan.period_s),
        );
        if let Err(error) = device.write(refs) {
            if out.fault.is_none() {
                out.fault = Some(Fault::Device {
                    during: "writing to",
                    error,
                });
            }
            break;
        }

        // 3. Sensors.
        let sample = device.read();
        let mut record = CycleRecord {
            t_ns: deadline,
            cycle,
            mode,
            hip_cpg_rad: cpg_out.0,
            knee_cpg_rad: cpg_out.1,
            hip_cmd_rad: refs.hip,
            knee_cmd_rad: refs.knee,
            hip_rad: f64::NAN,
            knee_rad: f64::NAN,
            ir_counts: 0,
            ir_v: f64::NAN,
            ir_m: f64::NAN,
            fsr_counts: [0; 2],
            fsr_v: [f64::NAN; 2],
            fsr_n: [f64::NAN; 2],
            x_body_raw_m: f64::NAN,
            x_body_m: x_est,
            stance: false,
            wake_latency_us: late as f64 / 1e3,
            work_us: work_ns as f64 / 1e3,
            missed: out.missed,
            sensors_ok: false,
        };
        let checking = mode != Mode::Safe;
        match sample {
            Ok(s) => {
                record.sensors_ok = true;
                if let Some(a) = s.joint_angles {
                    record.hip_rad = a.hip;
                    record.knee_rad = a.knee;
                }
                record.ir_counts = s.raw.proximity_counts;
                record.ir_v = s.proximity_volts;
                record.fsr_counts = s.raw.foot_counts;
                record.fsr_v = s.foot_volts;
                record.fsr_n = s.foot_force_n.map(|f| f.unwrap_or(f64::NAN));
                let total: f64 = record.fsr_n.iter().filter(|f| f.is_finite()).sum();
                record.stance = total >= 2.0 * cal.fsr.actuation_n;
                match s.proximity_m {
                    Ok(d) => {
                        bad_ir = 0;
                        record.ir_m = d;
                        record.x_body_raw_m = cal.rail.body_x_m(d);
                        x_est = median.push(record.x_body_raw_m);
                        record.x_body_m = x_est;
                    }
                    Err(e) => {
                        bad_ir += 1;
                        if checking && bad_ir > plan.watchdog_periods {
                            last_error.clear();
                            last_error.push_str(&e.to_string());
                        }
                    }
                }
                if last_ir == Some(s.raw.proximity_counts) {
                    ir_same_cycles += 1;
                } else {
                    ir_same_cycles = 0;
                    last_ir = Some(s.raw.proximity_counts);
                }
            }
            Err(error) => {
                if checking && error.kind != ErrorKind::Timeout && out.fault.is_none() {
                    out.fault = Some(Fault::Device {
                        during: "reading from",
                        error,
                    });
                }
            }
        }
        out.x_end = x_est.is_finite().then_some(x_est);
        if let Some(l) = log.as_mut() {
            l.sample(&record);
        }

        // 4. Watchdogs.
        let fresh = device.fresh();
        if fresh != last_fresh {
            last_fresh = fresh;
            last_fresh_cycle = cycle;
        }
        if checking && out.fault.is_none() {
            if cycle - last_fresh_cycle > plan.watchdog_periods {
                out.fault = Some(Fault::Watchdog {
                    periods: cycle - last_fresh_cycle,
                });
            } else if bad_ir > plan.watchdog_periods {
                out.fault = Some(Fault::OutOfRange {
                    periods: bad_ir,
                    error: last_error.clone(),
                });
            } else if plan.stuck_cycles > 0 && ir_same_cycles > plan.stuck_cycles {
                out.fault = Some(Fault::Stuck {
                    counts: last_ir.unwrap_or(0),
                    seconds: ir_same_cycles as f64 * plan.period_s,
                });
            }
            let rate = (1.0 / plan.period_s).round().max(1.0) as u64;
            if cycle.is_multiple_of(rate) {
                garbage_window_start = device.garbage();
            } else {
                let count = device.garbage().saturating_sub(garbage_window_start);
                if count > 64 {
                    out.fault = Some(Fault::Garbage { count });
                }
            }
        }

        // 5. The safe ramp ends once the pose is reached and has settled.
        if mode == Mode::Safe {
            safe_cycles += 1;
            if angles_close(refs, safe) {
                out.safe_reached = true;
            }
            let settled = out.safe_reached && safe_cycles > plan.settle_cycles;
            if settled || safe_cycles > safe_cycles_max {
                break;
            }
        }
        work_ns = clock.now_ns().saturating_sub(woke);
        out.work_ns_max = out.work_ns_max.max(work_ns);
        cycle += 1;
        out.cycles = cycle;
        deadline += plan.period_ns;
    }

    // A device fault: one attempt at the safe pose, then at releasing the joints.
    if out.fault.as_ref().is_some_and(|f| !f.device_usable()) || !out.safe_reached {
        if device.safe_pose().is_ok() {
            out.safe_reached = true;
        } else if device.release().is_ok() {
            out.released = true;
        }
    }
    out
}

// ---- The command ----------------------------------------------------------------------------

/// The longest bench run `--duration` accepts (s): a day. Nothing is allocated per cycle
/// (the timing statistics are a fixed histogram, the log streams to its writer), so the
/// limit is about the log's size and the cycle counts, which stay far within `u64`.
pub const MAX_RUN_DURATION_S: f64 = 86_400.0;

fn read_gait(path: &Path) -> Result<GaitFile> {
    let text = crate::output::read_capped(path, crate::output::MAX_INPUT_BYTES)
        .map_err(|e| bad_input(format!("cannot read the gait file {}: {e}", path.display())))?;
    GaitFile::from_json(&text)
        .map_err(|e| bad_input(format!("{} is not a valid gait file: {e}", path.display())))
}

fn read_calibration(path: Option<&Path>) -> Result<Calibration> {
    match path {
        None => Ok(Calibration::default()),
        Some(p) => {
            let text =
                crate::output::read_capped(p, crate::output::MAX_INPUT_BYTES).map_err(|e| {
                    bad_input(format!("cannot read the calibration {}: {e}", p.display()))
                })?;
            Calibration::from_toml_str(&text)
                .map_err(|e| bad_input(format!("{}: {e}", p.display())))
        }
    }
}

fn plan(
    args: &RunArgs,
    gait: &GaitFile,
    cal: &Calibration,
    first: JointAngles,
) -> Result<LoopPlan> {
    let dt = gait.settings.dt;
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 10_000.0) {
        return Err(bad_input(format!(
            "--rate {} must be a rate in Hz between 0 and 10000",
            args.rate
        )));
    }
    let period_s = 1.0 / args.rate;
    let steps = (period_s / dt).round();
    if steps < 1.0 || ((steps * dt - period_s) / period_s).abs() > 1e-9 {
        return Err(bad_input(format!(
            "--rate {} Hz gives a period of {:.4} ms, which is not a whole number of the gait's \
             dt = {} ms steps: choose a rate that divides {} Hz (e.g. 1000, 500, 250, 200, 100, 50)",
            args.rate,
            period_s * 1e3,
            dt * 1e3,
            (1.0 / dt).round()
        )));
    }
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= MAX_RUN_DURATION_S) {
        return Err(bad_input(format!(
            "--duration {} must be a positive number of seconds, at most {MAX_RUN_DURATION_S} \
             (24 h); split a longer run into several",
            args.duration
        )));
    }
    if !(args.stuck_after.is_finite() && args.stuck_after >= 0.0) {
        return Err(bad_input(format!(
            "--stuck-after {} must be 0 (off) or a positive number of seconds",
            args.stuck_after
        )));
    }
    let watchdog = match args.watchdog {
        Some(0) => return Err(bad_input("--watchdog must be at least 1 period")),
        Some(n) => u64::from(n),
        None => ((0.25 / period_s).ceil() as u64).max(3),
    };
    Ok(LoopPlan {
        period_ns: (period_s * 1e9).round() as u64,
        period_s,
        steps_per_cycle: steps as u64,
        walk_cycles: (args.duration / period_s).round() as u64,
        waypoints: approach_waypoints(cal, &gait.settings.leg, first),
        settle_cycles: (0.3 / period_s).ceil() as u64,
        watchdog_periods: watchdog,
        stuck_cycles: (args.stuck_after / period_s).ceil() as u64,
        median_window: ((0.15 / period_s).round() as usize).clamp(5, 256),
    })
}

/// `cpgwalk run`.
pub fn run(args: RunArgs) -> Result<()> {
    let gait = read_gait(&args.params)?;
    let cal = read_calibration(args.calibration.as_deref())?;
    let sim = gait::Simulator::new(gait.settings)
        .map_err(|e| bad_input(format!("{}: {e}", args.params.display())))?;
    let mut cpg = sim
        .cpg(&gait.genome)
        .map_err(|e| bad_input(format!("{}: {e}", args.params.display())))?;
    let v0 = cpg.output();
    let plan = plan(&args, &gait, &cal, JointAngles::new(v0.hip, v0.knee))?;
    let protocol = match args.protocol {
        ProtocolArg::Firmata => "firmata",
        ProtocolArg::Dynamixel => "dynamixel",
    };

    if args.device != "mock"
        && let Some(w) = ftdi_latency_warning(&args.device)
    {
        eprintln!("{w}");
    }
    let mut device = open_device(&args, &cal, Duration::from_nanos(plan.period_ns))?;

    let mut log = match &args.log {
        Some(path) => {
            let mut meta = BTreeMap::new();
            meta.insert("device".to_string(), args.device.clone());
            meta.insert("protocol".into(), protocol.into());
            meta.insert("rate_hz".into(), args.rate.to_string());
            meta.insert("duration_s".into(), args.duration.to_string());
            meta.insert("seed".into(), args.seed.to_string());
            meta.insert("gait".into(), gait.to_json());
            meta.insert(
                "calibration".into(),
                cal.to_toml_string().unwrap_or_default(),
            );
            let capacity = (plan.walk_cycles as usize + 4096).min(1 << 20);
            Some(BenchLog::create(path, meta, capacity)?)
        }
        None => None,
    };

    let interrupts = Arc::new(AtomicU32::new(0));
    {
        let interrupts = Arc::clone(&interrupts);
        // Another handler may exist in this process only in tests; then Ctrl-C just kills.
        let _ = ctrlc::set_handler(move || {
            interrupts.fetch_add(1, Ordering::Relaxed);
        });
    }
    if !device.simulated() {
        for note in realtime_setup() {
            eprintln!("note: {note}");
            if let Some(l) = log.as_mut() {
                l.event(0, level::WARNING, note);
            }
        }
    }

    let outcome = control_loop(
        device.as_mut(),
        &mut cpg,
        &cal,
        &plan,
        &mut log,
        &interrupts,
    );

    // ---- Report -------------------------------------------------------------------------
    let lat = outcome.latencies.jitter();
    let per = outcome.period_deviations.jitter();
    let watchdog_ms = plan.watchdog_periods as f64 * plan.period_s * 1e3;
    let message = outcome.fault.as_ref().map(|f| {
        let mut m = f.describe(&args.device, watchdog_ms);
        m.push_str(if outcome.safe_reached {
            "; the safe pose was commanded"
        } else if outcome.released {
            "; the joints were released (the safe pose could not be commanded)"
        } else {
            "; the device could not be reached to move the leg to the safe pose or release it"
        });
        m
    });
    let walked_s = outcome.walk_cycles_done as f64 * plan.period_s;
    let fmt_x = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    println!(
        "walked {walked_s:.2} s of {:.2} s at {} Hz ({} cycles in all, {} on the {protocol} {})",
        args.duration,
        args.rate,
        outcome.cycles,
        if device.simulated() {
            "simulated"
        } else {
            "real"
        },
        if device.simulated() {
            "mock bench"
        } else {
            "device"
        },
    );
    println!(
        "body x (IR): {} m at the start of the walk, {} m at the end",
        fmt_x(outcome.x_walk_start),
        fmt_x(outcome.x_end)
    );
    println!(
        "missed deadlines: {}; wake-up latency p50 {:.0} us, p99 {:.0} us, max {:.0} us; \
         period jitter p50 {:.0} us, p99 {:.0} us, max {:.0} us; longest cycle {:.0} us",
        outcome.missed,
        lat.p50_us,
        lat.p99_us,
        lat.max_us,
        per.p50_us,
        per.p99_us,
        per.max_us,
        outcome.work_ns_max as f64 / 1e3
    );

    if let Some(mut l) = log.take() {
        let t_end = outcome.cycles.saturating_mul(plan.period_ns);
        if let Some(m) = &message {
            l.event(t_end, level::ERROR, m.clone());
        } else {
            l.event(
                t_end,
                level::INFO,
                "done: the walk is over, the leg is at the safe pose",
            );
        }
        let mut result = BTreeMap::new();
        let outcome_name = match &outcome.fault {
            None => "completed",
            Some(Fault::Interrupted) => "interrupted",
            Some(_) => "fault",
        };
        result.insert("outcome".to_string(), outcome_name.to_string());
        result.insert("message".into(), message.clone().unwrap_or_default());
        result.insert("cycles".into(), outcome.cycles.to_string());
        result.insert("walk_cycles".into(), outcome.walk_cycles_done.to_string());
        result.insert("missed_deadlines".into(), outcome.missed.to_string());
        result.insert("latency_p50_us".into(), format!("{:.1}", lat.p50_us));
        result.insert("latency_p99_us".into(), format!("{:.1}", lat.p99_us));
        result.insert("latency_max_us".into(), format!("{:.1}", lat.max_us));
        result.insert("period_jitter_p50_us".into(), format!("{:.1}", per.p50_us));
        result.insert("period_jitter_p99_us".into(), format!("{:.1}", per.p99_us));
        result.insert("period_jitter_max_us".into(), format!("{:.1}", per.max_us));
        result.insert("x_walk_start_m".into(), fmt_x(outcome.x_walk_start));
        result.insert("x_end_m".into(), fmt_x(outcome.x_end));
        let dropped = l.dropped();
        let counts = l.finish(result)?;
        println!(
            "log: {} samples, {} events{}",
            counts.samples,
            counts.events,
            if dropped > 0 {
                format!(", {dropped} samples dropped (the writer fell behind)")
            } else {
                String::new()
            }
        );
    }

    match (outcome.fault, message) {
        (None, _) => Ok(()),
        (Some(Fault::Interrupted), Some(m)) => Err(anyhow::Error::new(Interrupted(m))),
        (Some(_), Some(m)) => Err(anyhow!(m)),
        (Some(_), None) => Err(anyhow!("the run stopped on a fault")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_rejects_a_short_outlier() {
        let mut m = Median::new(9);
        for _ in 0..9 {
            m.push(0.1);
        }
        for _ in 0..4 {
            assert_eq!(m.push(5.0), 0.1);
        }
        assert_eq!(m.push(5.0), 5.0);
    }

    #[test]
    fn approach_touches_down_ahead_of_the_hip() {
        // Replay the approach through the model's contact rule at fine steps: it must end in
        // stance with the foot ahead (side +1), as the simulation starts.
        let cal = Calibration::default();
        let geom = kinematics::LegGeometry::default();
        let wps = approach_waypoints(&cal, &geom, JointAngles::new(0.0, 0.0));
        let mut leg = kinematics::Leg::new(geom);
        let mut refs = wps[0];
        for wp in &wps {
            while !angles_close(refs, *wp) {
                refs = JointAngles::new(
                    cal.hip.limit(refs.hip, wp.hip, 1e-3),
                    cal.knee.limit(refs.knee, wp.knee, 1e-3),
                );
                leg.step(kinematics::JointAngles {
                    hip: refs.hip,
                    knee: refs.knee,
                });
            }
        }
        match leg.contact() {
            kinematics::Contact::Stance(s) => assert_eq!(s.side, 1.0),
            other => panic!("not in stance: {other:?}"),
        }
    }
}
