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
//! Faults for tests, each at `T` seconds after the start: `silent=T` stops answering (the
//! pty stays open), `disconnect=T` closes the pty and exits, `garbage=T` sends 24 stray bytes
//! (0x00–0x7F, which no message starts with) between messages every 10 ms, `stuck-sensor=T`
//! freezes the IR reading, `boot=T` stays silent until `T` and only then boots (sends the
//! banner and answers), like an Uno whose bootloader takes long.
//!
//! `--vary-every S` is the trial-to-trial variation of a real bench (wear, temperature, a
//! battery running down): every `S` seconds the dynamic plant's bench is drawn anew from the
//! bench file's `[randomize]` ranges around its own (`gait::robust::draw_benches`), the
//! carriage and the leg keeping their state.
//!
//! Faults at a moment of your choosing come on stdin, one command a line: `silent S` stops
//! answering for `S` seconds from now (then it answers again, as a board that browned out
//! and recovered would not, but a bus with a loose connector does). A test that knows when a
//! trial runs uses it to fault exactly that trial. `bench FILE` switches the dynamic plant
//! to that bench file from now on (a damage scenario of `benches/damage/` starting mid-run;
//! the carriage and the leg keep their state, `MockBench::set_dynamics`), reported on
//! stderr; a file that cannot be read or used is reported and the plant keeps its bench.

use std::io::{Read, Write};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use bench_io::Calibration;
use bench_io::mock::{MockBench, MockConfig};
use serialport::{SerialPort, TTYPort};

use crate::args::{EmulateArgs, PlantArgs};
use crate::failure::bad_input;
use gait::Model;

/// The mock bench of `protocol`'s servos and `robot`'s legs (its geometry, if its file has
/// one) on the plant the flags choose: the dynamic plant by default (the nominal bench, or
/// `--bench FILE`), or `--plant kinematic`. A two-leg robot runs on the kinematic two-leg
/// plant: the dynamic plant, which has one leg, is bad input.
pub(crate) fn mock_config(
    protocol: bench_io::Protocol,
    seed: u64,
    flags: &PlantArgs,
    robot: &gait::RobotFile,
) -> Result<MockConfig> {
    let mut config = MockConfig::for_protocol(protocol, seed);
    if let Some(geometry) = robot.geometry {
        config.leg = geometry;
    }
    if let [first, second] = robot.robot.legs() {
        if flags.plant == Some(Model::Dynamic) || flags.bench.is_some() {
            return Err(bad_input(format!(
                "--plant dynamic and --bench choose the mock bench's kinetic plant, which has \
                 one leg so far (the simulator's kinetic model has two: `cpgwalk simulate \
                 --model dynamic`): the two-leg robot {:?} runs on the kinematic plant (drop \
                 them, or give --plant kinematic)",
                robot.robot.name().as_str()
            )));
        }
        return Ok(config.two_legs([first.hip_x, second.hip_x]));
    }
    match (flags.plant.unwrap_or(Model::Dynamic), &flags.bench) {
        (Model::Kinematic, Some(_)) => Err(bad_input(
            "--bench describes the dynamic plant; drop it or drop --plant kinematic",
        )),
        (Model::Kinematic, None) => Ok(config.kinematic()),
        (Model::Dynamic, None) => Ok(config),
        (Model::Dynamic, Some(path)) => Ok(config.with_dynamics(crate::model::load_bench(path)?)),
    }
}

/// The mock bench on `cal`; a dynamic bench that cannot be stepped at the mock's 1 ms (its
/// servo frame not a whole number of internal steps) is bad input.
pub(crate) fn mock_bench(cal: Calibration, config: MockConfig) -> Result<MockBench> {
    MockBench::new(cal, config).map_err(|e| match e {
        bench_io::mock::MockError::Dynamics(_) => bad_input(format!("--bench: {e}")),
        e => anyhow::anyhow!("{e}"),
    })
}

/// The fault switches.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct Faults {
    silent: Option<f64>,
    disconnect: Option<f64>,
    garbage: Option<f64>,
    stuck_sensor: Option<f64>,
    boot: Option<f64>,
}

fn parse_faults(specs: &[String]) -> Result<Faults> {
    let mut faults = Faults::default();
    for spec in specs {
        let (kind, t) = spec.split_once('=').ok_or_else(|| {
            bad_input(format!(
                "--fault {spec}: write KIND=SECONDS, e.g. --fault disconnect=1.5"
            ))
        })?;
        let t: f64 = t
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| bad_input(format!("--fault {spec}: {t:?} is not a time in seconds")))?;
        let slot = match kind {
            "silent" => &mut faults.silent,
            "disconnect" => &mut faults.disconnect,
            "garbage" => &mut faults.garbage,
            "stuck-sensor" => &mut faults.stuck_sensor,
            "boot" => &mut faults.boot,
            other => {
                return Err(bad_input(format!(
                    "--fault {other}: unknown fault; use silent, disconnect, garbage, \
                     stuck-sensor or boot"
                )));
            }
        };
        *slot = Some(t);
    }
    Ok(faults)
}

/// A fault command read from stdin.
#[derive(Debug, Clone, PartialEq)]
enum Command {
    /// Stop answering for this many seconds.
    Silent(f64),
    /// Switch the dynamic plant to this bench file.
    Bench(std::path::PathBuf),
}

fn parse_command(line: &str) -> Option<Command> {
    let line = line.trim();
    if let Some(path) = line.strip_prefix("bench ") {
        // The rest of the line is the path (it may hold spaces).
        let path = path.trim();
        return (!path.is_empty()).then(|| Command::Bench(path.into()));
    }
    let mut words = line.split_whitespace();
    match (words.next(), words.next(), words.next()) {
        (Some("silent"), Some(s), None) => s
            .parse()
            .ok()
            .filter(|s: &f64| s.is_finite() && *s >= 0.0 && *s <= 3600.0)
            .map(Command::Silent),
        _ => None,
    }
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
            match parse_command(&line) {
                Some(c) => {
                    if tx.send(c).is_err() {
                        return;
                    }
                }
                None if line.trim().is_empty() => {}
                None => eprintln!(
                    "emulate: unknown command {line:?}: use `silent SECONDS` or `bench FILE`"
                ),
            }
        }
    });
    rx
}

fn reached(at: Option<f64>, t: f64) -> bool {
    at.is_some_and(|at| t >= at)
}

/// `cpgwalk emulate`.
pub fn run(args: EmulateArgs) -> Result<()> {
    if args.mujoco {
        return crate::mujoco_bench::serve(&args);
    }
    let faults = parse_faults(&args.fault)?;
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
        Some(s) if s.is_finite() && s > 0.0 => match config.plant {
            bench_io::mock::Plant::Dynamic(nominal) => {
                let ranges = match &args.plant.bench {
                    Some(p) => crate::model::load_bench_with_ranges(p)?.1,
                    None => None,
                }
                .unwrap_or_default();
                Some((s, nominal, ranges))
            }
            bench_io::mock::Plant::Kinematic(_) => {
                return Err(bad_input(
                    "--vary-every draws dynamics benches: it needs the dynamic plant",
                ));
            }
        },
        Some(s) => {
            return Err(bad_input(format!(
                "--vary-every {s} must be a positive number of seconds"
            )));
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
    let bytes_per_s = f64::from(baud) / 10.0;
    let mut budget = 0.0f64;
    let mut next_garbage = 0.0f64;
    let mut garbage_state: u32 = 0x2545_F491 ^ (args.seed as u32);
    let mut booted = false;
    let commands = stdin_commands();
    let mut silent_until: Option<Instant> = None;
    let mut draws: u64 = 0;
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
                    if let (Some(b), Some((_, nominal, _))) = (switched, &mut variation) {
                        *nominal = b;
                    }
                }
            }
        }
        if let Some((every, nominal, ranges)) = &variation
            && t >= *every * (draws + 1) as f64
        {
            draws += 1;
            let drawn = gait::robust::draw_benches(nominal, ranges, args.seed ^ draws, 1)
                .map_err(|(_, e)| bad_input(format!("--vary-every: {e}")))?;
            if let Some(b) = drawn.into_iter().next() {
                emulator
                    .bench_mut()
                    .set_dynamics(b)
                    .map_err(|e| anyhow::anyhow!("--vary-every: {e}"))?;
                eprintln!(
                    "emulate: bench {draws} at {t:.1} s: servo kp {:.2}, foot friction {:.2}, \
                     rail viscous {:.2}",
                    b.servo.kp, b.contact.friction, b.carriage.viscous
                );
            }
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
            for _ in 0..24 {
                // xorshift32: stray data bytes (bit 7 clear), which no message starts with.
                garbage_state ^= garbage_state << 13;
                garbage_state ^= garbage_state >> 17;
                garbage_state ^= garbage_state << 5;
                outbox.push((garbage_state & 0x7F) as u8);
            }
        }

        // Send at the baud rate: a byte takes 10 bit times.
        budget = (budget + dt.as_secs_f64() * bytes_per_s).min(bytes_per_s * 0.05 + 64.0);
        let send = outbox.len().min(budget as usize);
        if send > 0 {
            master.set_timeout(Duration::from_millis(5))?;
            match master.write(outbox.get(..send).unwrap_or_default()) {
                Ok(written) => {
                    outbox.drain(..written);
                    budget -= written as f64;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse() {
        let f = parse_faults(&["silent=1.5".into(), "stuck-sensor=0".into()]).unwrap();
        assert_eq!(f.silent, Some(1.5));
        assert_eq!(f.stuck_sensor, Some(0.0));
        assert!(parse_faults(&["boom=1".into()]).is_err());
        assert!(parse_faults(&["silent".into()]).is_err());
        assert!(parse_faults(&["silent=-1".into()]).is_err());
    }

    #[test]
    fn commands_parse() {
        assert_eq!(parse_command(" silent 1.5 "), Some(Command::Silent(1.5)));
        assert_eq!(parse_command("silent"), None);
        assert_eq!(parse_command("silent -1"), None);
        assert_eq!(parse_command("silent 1 2"), None);
        assert_eq!(parse_command("loud 1"), None);
        assert_eq!(
            parse_command(" bench benches/damage/weak knee.toml "),
            Some(Command::Bench("benches/damage/weak knee.toml".into()))
        );
        assert_eq!(parse_command("bench "), None);
        assert_eq!(parse_command("bench"), None);
    }
}
