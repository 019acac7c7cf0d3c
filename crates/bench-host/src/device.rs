//! Opening the bench and reading what a run needs: the serial port as the host drivers see
//! it ([`Serial`]), the mock or a device of any protocol ([`open_device`], giving a
//! [`Device`]), the gait ([`read_gait`]), the calibration checked for the protocol and the
//! number of legs ([`read_calibration`]), and the robot on the bench with the rule that a
//! gait drives a robot of its own number of legs ([`bench_robot`]).
//!
//! Every problem is a [`SetupError`] saying what was wrong and what to do;
//! [`SetupError::is_bad_input`] tells a problem with the input (a file, a value) from a
//! device that failed.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU32;
use std::time::Duration;

use bench_io::controller::{Controller, CycleRecord, Pattern};
use bench_io::host::{HostBench, Port};
use bench_io::mock::{MockBench, MockConfig, MockError};
use bench_io::{Calibration, CalibrationError, Protocol};
use gait::file::{FileError, GaitFile};
use serialport::TTYPort;

use crate::cycle::{LoopStats, drive};
use crate::log::BenchLog;
use crate::time::{SetupClock, SimulatedTime, WallClock, WallPaced};

/// The most bytes a gait or calibration file may have (16 MiB, far more than any valid one).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// Why a bench run could not be set up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The gait file cannot be read.
    #[error("cannot read the gait file {}: {error}", path.display())]
    ReadGait {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The gait file is not a valid gait.
    #[error("{} is not a valid gait file: {error}", path.display())]
    Gait {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        error: FileError,
    },
    /// The stock calibration does not fit the protocol or the number of legs.
    #[error("the stock calibration: {0}")]
    StockCalibration(CalibrationError),
    /// The calibration file cannot be read.
    #[error("cannot read the calibration {}: {error}", path.display())]
    ReadCalibration {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The calibration file is invalid for the protocol or the number of legs.
    #[error("{}: {error}", path.display())]
    Calibration {
        /// The file.
        path: PathBuf,
        /// The key and what is wrong with it.
        error: CalibrationError,
    },
    /// A one-leg gait on a two-leg robot.
    #[error(
        "{} is a one-leg gait and the robot {} has two legs: run a two-leg gait on it \
         (evolve one with `cpgwalk evolve --robot {}`), or drop --robot",
        gait.display(), robot.display(), robot.display()
    )]
    OneLegGaitOnTwoLegs {
        /// The gait file.
        gait: PathBuf,
        /// The robot file.
        robot: PathBuf,
    },
    /// A two-leg gait on a one-leg robot.
    #[error(
        "{} is a gait of the two-leg robot {name:?} and {} has one leg: give --robot a \
         two-leg robot file, or drop --robot to run the gait's own",
        gait.display(), robot.display()
    )]
    TwoLegGaitOnOneLeg {
        /// The gait file.
        gait: PathBuf,
        /// The gait's robot.
        name: String,
        /// The robot file.
        robot: PathBuf,
    },
    /// The mock bench cannot be built (a [`MockError::Dynamics`] is a bench that cannot be
    /// stepped at the mock's 1 ms: bad input).
    #[error(transparent)]
    Mock(MockError),
    /// The serial port cannot be opened.
    #[error(
        "cannot open {path}: check that the device is plugged in, the path is right and you \
         may use it (the `dialout` group)"
    )]
    OpenPort {
        /// The port's path.
        path: String,
        /// Why.
        source: serialport::Error,
    },
    /// The bench on the port did not come up (handshake, pings).
    #[error("bringing up the {protocol} bench on {path} failed")]
    BringUp {
        /// The protocol.
        protocol: Protocol,
        /// The port's path.
        path: String,
        /// Why.
        source: bench_io::host::HostError,
    },
}

impl SetupError {
    /// Whether the input was wrong (a file or a value: fix it and run again), rather than a
    /// device that failed.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Mock(e) => matches!(e, MockError::Dynamics(_)),
            Self::OpenPort { .. } | Self::BringUp { .. } => false,
            _ => true,
        }
    }
}

/// Reads a file of at most `max` bytes.
fn read_capped(path: &Path, max: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(max + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > max {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("the file is larger than {max} bytes, far more than any valid one"),
        ));
    }
    Ok(text)
}

/// The gait file at `path`, read (at most [`MAX_INPUT_BYTES`]) and checked to be simulable.
pub fn read_gait(path: &Path) -> Result<GaitFile, SetupError> {
    let text = read_capped(path, MAX_INPUT_BYTES).map_err(|error| SetupError::ReadGait {
        path: path.to_path_buf(),
        error,
    })?;
    GaitFile::from_json(&text).map_err(|error| SetupError::Gait {
        path: path.to_path_buf(),
        error,
    })
}

/// The calibration at `path` (or the stock bench's), checked for a bench of `protocol` with
/// `legs` legs; a problem names the file and the key.
pub fn read_calibration(
    path: Option<&Path>,
    protocol: Protocol,
    legs: usize,
) -> Result<Calibration, SetupError> {
    match path {
        None => Calibration::default()
            .validate_for_legs(protocol, legs)
            .map(|()| Calibration::default())
            .map_err(SetupError::StockCalibration),
        Some(p) => {
            let text =
                read_capped(p, MAX_INPUT_BYTES).map_err(|error| SetupError::ReadCalibration {
                    path: p.to_path_buf(),
                    error,
                })?;
            Calibration::from_toml_str_for_legs(&text, protocol, legs).map_err(|error| {
                SetupError::Calibration {
                    path: p.to_path_buf(),
                    error,
                }
            })
        }
    }
}

/// The robot on the bench: `robot` (a robot file, read by the caller, and its path: its legs
/// and, if the file has one, its geometry), or else the gait's own. A gait drives a robot of
/// its own number of legs only: a one-leg gait on a two-leg robot, or the other way round,
/// is refused (nothing maps one onto the other: a two-leg gait's genome has the phase and
/// coupling a one-leg gait lacks). `gait_path` names the gait in the error.
pub fn bench_robot(
    robot: Option<(&Path, gait::RobotFile)>,
    gait: &GaitFile,
    gait_path: &Path,
) -> Result<gait::RobotFile, SetupError> {
    let own = gait.settings.robot;
    let Some((path, file)) = robot else {
        return Ok(gait::RobotFile {
            robot: own,
            geometry: None,
        });
    };
    match (own.is_one_leg(), file.robot.is_one_leg()) {
        (true, false) => Err(SetupError::OneLegGaitOnTwoLegs {
            gait: gait_path.to_path_buf(),
            robot: path.to_path_buf(),
        }),
        (false, true) => Err(SetupError::TwoLegGaitOnOneLeg {
            gait: gait_path.to_path_buf(),
            name: own.name().as_str().to_string(),
            robot: path.to_path_buf(),
        }),
        _ => Ok(file),
    }
}

/// The serial port, as the host drivers see it.
pub struct Serial(TTYPort);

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

/// An opened bench: in-process and simulated, or on a serial port.
pub enum Device {
    /// The mock bench, in simulated time.
    Mock(Box<MockBench>),
    /// A bench of any protocol on a serial port.
    Host(Box<HostBench<Serial, SetupClock>>),
}

impl Device {
    /// Whether it is the mock bench (its time simulated).
    pub fn is_simulated(&self) -> bool {
        matches!(self, Self::Mock(_))
    }

    /// Runs `ctrl` on this device until it says stop ([`drive`]), on the device's time: the
    /// wall clock for a real device; for the mock, simulated time, or with `wall_paced`
    /// simulated time at the wall clock's pace (so a viewer sees the run as it happens).
    pub fn drive<P: Pattern>(
        &mut self,
        wall_paced: bool,
        ctrl: &mut Controller<P>,
        log: &mut Option<BenchLog>,
        interrupts: &AtomicU32,
        on_record: &mut dyn FnMut(&CycleRecord),
    ) -> LoopStats {
        match self {
            Self::Mock(bench) if wall_paced => drive(
                &mut **bench,
                &mut WallPaced::start(),
                ctrl,
                log,
                interrupts,
                on_record,
            ),
            Self::Mock(bench) => drive(
                &mut **bench,
                &mut SimulatedTime::default(),
                ctrl,
                log,
                interrupts,
                on_record,
            ),
            Self::Host(bench) => drive(
                &mut **bench,
                &mut WallClock::start(),
                ctrl,
                log,
                interrupts,
                on_record,
            ),
        }
    }
}

/// Opens the bench of `robot`'s legs: the mock (when `mock` is given, built for those legs)
/// or the serial device at `path` at the calibration's baud rate, brought up for `protocol`
/// (`HostBench::open`: no code per protocol here). `period` is the loop's; `clock` gives up
/// the handshake on Ctrl-C. Returns the device and what the bring-up found (one line each).
pub fn open_device(
    path: &str,
    protocol: Protocol,
    cal: &Calibration,
    robot: &gait::Robot,
    mock: Option<MockConfig>,
    period: Duration,
    clock: SetupClock,
) -> Result<(Device, Vec<String>), SetupError> {
    if let Some(config) = mock {
        let bench = MockBench::new(*cal, config).map_err(SetupError::Mock)?;
        return Ok((Device::Mock(Box::new(bench)), Vec::new()));
    }
    let port = serialport::new(path, cal.baud(protocol))
        .timeout(Duration::from_millis(1))
        .open_native()
        .map_err(|source| SetupError::OpenPort {
            path: path.to_string(),
            source,
        })?;
    let opened = if robot.is_one_leg() {
        HostBench::open(protocol, Serial(port), cal, clock, period)
    } else {
        HostBench::open_two_legs(protocol, Serial(port), cal, clock, period)
    };
    let (bench, found) = opened.map_err(|source| SetupError::BringUp {
        protocol,
        path: path.to_string(),
        source,
    })?;
    Ok((Device::Host(Box::new(bench)), found))
}
