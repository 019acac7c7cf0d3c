//! `cpgwalk emulate`: a StandardFirmata board or a Dynamixel bus on a pseudo-terminal, attached
//! to the mock bench (the same plant and sensor models as `cpgwalk run --device mock`: by
//! default the kinetic model, `--plant kinematic` for the kinematic leg behind servo models,
//! `--bench FILE` for another dynamics bench), paced by the wall clock — to rehearse
//! `cpgwalk run` without hardware, and for the end-to-end tests.
//!
//! `--robot FILE` emulates that robot's bench: with two legs, four servos (Firmata pins, or
//! Dynamixel IDs, of `[firmata.leg2]` / `[dynamixel.leg2]` besides the first leg's) and both
//! legs' FSRs, on the kinematic two-leg plant (the mock's dynamic plant has one leg:
//! `--plant dynamic` is refused).
//!
//! It opens a pty pair, prints the device path (e.g. `/dev/pts/3`) as the first line on stdout,
//! and then loops: wait for host bytes (at most until the next millisecond), hand them to the
//! emulator, advance the bench by the wall time that has passed, and send what the device
//! says, no faster than the calibration's baud rate allows (10 bits a byte) — a pty itself
//! ignores the baud rate.
//!
//! Faults for tests (`--fault KIND=T`: silent, disconnect, garbage, stuck-sensor, boot) and
//! the commands on stdin (`silent S`, `bench FILE`, the switch reported on stderr; a file
//! that cannot be read or used is reported and the plant keeps its bench) are
//! `bench_host::emulate`'s, which says what each does. `--vary-every S` draws the dynamic
//! plant's bench anew every `S` seconds from the bench file's `[randomize]` ranges around its
//! own (`bench_host::emulate::Variation`), the carriage and the leg keeping their state.

use std::io::{Read, Write};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use bench_io::Calibration;
use bench_io::mock::{MockBench, MockConfig};
use serialport::{SerialPort, TTYPort};

use bench_host::emulate::{Command, Faults, LinePace, StrayBytes, Variation, reached};

use crate::args::{EmulateArgs, PlantArgs};
use crate::failure::bad_input;

/// The mock bench of `protocol`'s servos and `robot`'s legs on the plant the flags choose
/// (`bench_host::emulate::mock_config`; `--bench FILE` read first); a choice it cannot take
/// is bad input.
pub(crate) fn mock_config(
    protocol: bench_io::Protocol,
    seed: u64,
    flags: &PlantArgs,
    robot: &gait::RobotFile,
) -> Result<MockConfig> {
    let bench = flags
        .bench
        .as_deref()
        .map(crate::model::load_bench)
        .transpose()?;
    bench_host::emulate::mock_config(protocol, seed, flags.plant, bench, robot)
        .map_err(|e| bad_input(e.to_string()))
}

/// The mock bench on `cal`; a dynamic bench that cannot be stepped at the mock's 1 ms (its
/// servo frame not a whole number of internal steps) is bad input.
pub(crate) fn mock_bench(cal: Calibration, config: MockConfig) -> Result<MockBench> {
    MockBench::new(cal, config).map_err(|e| match e {
        bench_io::mock::MockError::Dynamics(_) => bad_input(format!("--bench: {e}")),
        e => anyhow::anyhow!("{e}"),
    })
}

/// Switches `bench`'s dynamic plant to the bench file at `path` at `t` s, saying so on
/// stderr; a file that cannot be used, or the kinematic plant, is reported and changes
/// nothing. The new bench, if it was switched to.
fn switch_bench(bench: &mut MockBench, path: &std::path::Path, t: f64) -> Option<dynamics::Bench> {
    let switched = crate::model::load_bench(path).and_then(|b| {
        bench.set_dynamics(b).map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(b)
    });
    match switched {
        Ok(b) => {
            let s = &b.servo;
            eprintln!(
                "emulate: bench {} at {t:.3} s: servo kp {} (hip x{}, knee x{}), knee range \
                 {:?}, foot friction {}, carriage mass {} kg, fsr gain {}",
                path.display(),
                s.kp,
                s.hip_strength,
                s.knee_strength,
                b.links.knee_range,
                b.contact.friction,
                b.carriage.mass,
                b.contact.fsr_gain,
            );
            Some(b)
        }
        Err(e) => {
            eprintln!(
                "emulate: bench {}: {e:#}; the plant keeps its bench",
                path.display()
            );
            None
        }
    }
}

/// The commands on stdin, read by a thread of their own (the loop never blocks on them); an
/// unknown line is reported and ignored, and the end of stdin ends the thread.
fn stdin_commands() -> std::sync::mpsc::Receiver<Command> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::stdin().lines() {
            let Ok(line) = line else { return };
            if line.trim().is_empty() {
                continue;
            }
            match line.parse::<Command>() {
                Ok(c) => {
                    if tx.send(c).is_err() {
                        return;
                    }
                }
                Err(e) => eprintln!("emulate: {e}"),
            }
        }
    });
    rx
}

/// `cpgwalk emulate`.
pub fn run(args: EmulateArgs) -> Result<()> {
    if args.mujoco {
        return crate::mujoco_bench::serve(&args);
    }
    let faults = Faults::parse(&args.fault).map_err(|e| bad_input(e.to_string()))?;
    let robot = match &args.robot {
        Some(path) => crate::model::load_robot(path)?,
        None => gait::RobotFile {
            robot: gait::Robot::ONE_LEG,
            geometry: None,
        },
    };
    let legs = robot.robot.legs().len();
    let cal =
        bench_host::device::read_calibration(args.calibration.as_deref(), args.protocol, legs)?;
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(bad_input(format!(
            "--duration {d} must be a positive number of seconds"
        )));
    }
    let protocol = args.protocol;
    let config = mock_config(protocol, args.seed, &args.plant, &robot)?;
    let mut variation = match args.vary_every {
        None => None,
        Some(every) => {
            let ranges = match (&config.plant, &args.plant.bench) {
                (bench_io::mock::Plant::Dynamic(_), Some(p)) => {
                    crate::model::load_bench_with_ranges(p)?.1
                }
                _ => None,
            };
            let ranges = ranges.unwrap_or_default();
            Some(
                Variation::new(every, &config.plant, ranges, args.seed)
                    .map_err(|e| bad_input(e.to_string()))?,
            )
        }
    };
    let bench = mock_bench(cal, config)?;
    let mut emulator = bench_io::emulator::for_protocol(protocol, bench);
    let baud = cal.baud(protocol);

    let (mut master, slave) = TTYPort::pair().context("cannot open a pseudo-terminal")?;
    let name = slave
        .name()
        .context("the pseudo-terminal has no device name")?;
    {
        let mut stdout = std::io::stdout().lock();
        writeln!(stdout, "{name}")?;
        stdout.flush()?;
    }
    // The slave stays open here, so the master never sees a hang-up between host sessions.
    let _slave = slave;

    let start = Instant::now();
    let mut last = start;
    let mut outbox: Vec<u8> = Vec::with_capacity(1 << 16);
    let mut rx = [0u8; 1024];
    let mut line = LinePace::new(baud);
    let mut next_garbage = 0.0f64;
    let mut stray = StrayBytes::new(args.seed);
    let mut booted = false;
    let commands = stdin_commands();
    let mut silent_until: Option<Instant> = None;
    loop {
        let now = Instant::now();
        let t = now.duration_since(start).as_secs_f64();
        if reached(faults.disconnect, t) {
            eprintln!("emulate: fault injected: disconnecting at {t:.3} s");
            return Ok(());
        }
        if args.duration.is_some_and(|d| t >= d) {
            return Ok(());
        }
        if reached(faults.stuck_sensor, t) {
            emulator.bench_mut().set_proximity_stuck(true);
        }
        let booting = faults.boot.is_some_and(|b| t < b);
        if !booting && !booted {
            emulator.boot(&mut outbox);
            booted = true;
        }
        while let Ok(command) = commands.try_recv() {
            match command {
                Command::Silent(seconds) => {
                    eprintln!("emulate: fault injected: silent for {seconds} s at {t:.3} s");
                    silent_until = Some(now + Duration::from_secs_f64(seconds));
                }
                Command::Bench(path) => {
                    let switched = switch_bench(emulator.bench_mut(), &path, t);
                    // `--vary-every` draws around the bench in force from now on.
                    if let (Some(b), Some(v)) = (switched, &mut variation) {
                        v.nominal = b;
                    }
                }
            }
        }
        if let Some(v) = &mut variation
            && let Some((n, b)) = v
                .due(t)
                .map_err(|e| bad_input(format!("--vary-every: {e}")))?
        {
            emulator
                .bench_mut()
                .set_dynamics(b)
                .map_err(|e| anyhow::anyhow!("--vary-every: {e}"))?;
            eprintln!(
                "emulate: bench {n} at {t:.1} s: servo kp {:.2}, foot friction {:.2}, \
                 rail viscous {:.2}",
                b.servo.kp, b.contact.friction, b.carriage.viscous
            );
        }
        let silent =
            booting || reached(faults.silent, t) || silent_until.is_some_and(|until| now < until);

        // Wait for host bytes, at most until the next millisecond.
        let elapsed_in_ms = now.duration_since(start).as_nanos() % 1_000_000;
        let wait = Duration::from_nanos(1_000_000 - elapsed_in_ms as u64);
        master.set_timeout(wait)?;
        let n = match master.read(&mut rx) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                0
            }
            Err(e) => return Err(e).context("reading from the pseudo-terminal"),
        };

        // The bench follows the wall clock.
        let now = Instant::now();
        let dt = now.duration_since(last);
        last = now;
        if !silent {
            if n > 0 {
                emulator.receive(rx.get(..n).unwrap_or_default(), &mut outbox);
            }
            emulator.advance(dt, &mut outbox);
        } else {
            emulator.bench_mut().advance(dt);
            outbox.clear();
        }
        if reached(faults.garbage, t) && t >= next_garbage {
            next_garbage = t + 0.010;
            outbox.extend((0..24).map(|_| stray.next_byte()));
        }

        // Send at the baud rate.
        let send = line.allow(dt.as_secs_f64(), outbox.len());
        if send > 0 {
            master.set_timeout(Duration::from_millis(5))?;
            match master.write(outbox.get(..send).unwrap_or_default()) {
                Ok(written) => {
                    outbox.drain(..written);
                    line.sent(written);
                }
                // Nobody is reading (the host has not opened the port, or left): drop it.
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => outbox.clear(),
                Err(e) => return Err(e).context("writing to the pseudo-terminal"),
            }
        }
        if outbox.len() > 1 << 20 {
            outbox.clear();
        }
    }
}
