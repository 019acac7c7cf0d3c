//! [`FirmataBoard`]: a host-side StandardFirmata driver over any `Read + Write` byte stream.
//!
//! [`FirmataBoard::handshake`] brings a freshly opened board into the bench's configuration:
//!
//! 1. wait (up to `handshake_timeout_ms`) for the version report a board sends when it boots
//!    — opening the port resets an Uno;
//! 2. ask again for the version and the firmware (`F9`, `F0 79 F7`) and require protocol 2.x
//!    with x ≥ 5;
//! 3. query the capabilities and the analog mapping, and check that the servo pins support
//!    SERVO and that the sensor channels exist and support ANALOG;
//! 4. set the sampling interval, and put the sensor pins in ANALOG mode with reporting on.
//!
//! A board that also drives a two-leg bench's second leg ([`FirmataBoard::with_second_leg`])
//! checks and configures that leg's pins and FSR channels (`[firmata.leg2]`) too, after the
//! first leg's, and samples at the two-leg interval.
//!
//! Servos are *not* attached by the handshake: attaching starts pulses at once (the Servo
//! library's 1500 µs), so it is left to [`FirmataBoard::attach_servo`], which the caller sends
//! right before the first position.
//!
//! After the handshake, [`FirmataBoard::poll`] drains what the board has streamed and keeps the
//! newest value of every analog channel.

use std::io::{self, Read, Write};
use std::string::{String, ToString};
use std::time::Duration;

use super::{Command, MAX_COMMAND_LEN, ParserStats, PinMode, Report, ReportParser};
use crate::calibration::FirmataCalibration;
use crate::clock::{Clock, SystemClock};
use crate::stream::{ReadOutcome, io_error_kind, read_some};
use crate::wire::EncodeError;
use crate::{ErrorKind, ErrorType};

/// How many analog channels ANALOG_MESSAGE can carry.
const CHANNELS: usize = 16;

/// Why talking to the board failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FirmataError {
    /// The serial port failed.
    #[error("serial I/O: {0}")]
    Io(#[from] io::Error),
    /// The board did not answer in time.
    #[error(
        "no {waiting_for} from the board within {} ms; check the port, the baud rate \
         (StandardFirmata: 57600) and that StandardFirmata is flashed",
        timeout.as_millis()
    )]
    Timeout {
        /// What the driver was waiting for.
        waiting_for: &'static str,
        /// How long it waited.
        timeout: Duration,
    },
    /// The board speaks an older protocol than StandardFirmata 2.5.
    #[error("the board reports Firmata protocol {major}.{minor}; cpgwalk needs 2.5 or later")]
    UnsupportedVersion {
        /// Major version.
        major: u8,
        /// Minor version.
        minor: u8,
    },
    /// A pin the calibration names cannot do what the bench needs.
    #[error(
        "pin {pin} ({field}) does not support {mode} on this board; wire it to a pin that does \
         or change {field}"
    )]
    MissingCapability {
        /// The calibration field that names the pin.
        field: &'static str,
        /// The pin.
        pin: u8,
        /// The mode it lacks.
        mode: PinMode,
    },
    /// An analog channel the calibration names does not exist on this board.
    #[error("analog channel A{channel} ({field}) does not exist on this board; change {field}")]
    NoSuchChannel {
        /// The calibration field that names the channel.
        field: &'static str,
        /// The channel.
        channel: u8,
    },
    /// A sensor channel has not reported since the handshake.
    #[error(
        "analog channel A{channel} has not reported yet; poll again after the sampling interval"
    )]
    NoReading {
        /// The channel.
        channel: u8,
    },
    /// A command could not be encoded (a value outside the wire format).
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// A joint angle outside the calibrated limits.
    #[error(transparent)]
    Angle(#[from] crate::calibration::AngleError),
    /// A second leg's references for a board that drives one leg.
    #[error(
        "a second leg's angles were written to a one-leg Firmata bench: open it for two legs \
         (FirmataBoard::with_second_leg)"
    )]
    NoSecondLeg,
}

impl crate::Error for FirmataError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Io(e) => io_error_kind(e),
            Self::Timeout { .. } | Self::NoReading { .. } => ErrorKind::Timeout,
            Self::UnsupportedVersion { .. }
            | Self::MissingCapability { .. }
            | Self::NoSuchChannel { .. } => ErrorKind::Protocol,
            Self::Encode(e) => crate::Error::kind(e),
            Self::Angle(_) | Self::NoSecondLeg => ErrorKind::OutOfRange,
        }
    }
}

/// What the board said about itself during the handshake.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BoardInfo {
    /// Protocol version (`F9` reply).
    pub protocol: (u8, u8),
    /// Firmware version.
    pub firmware_version: (u8, u8),
    /// Firmware name (`StandardFirmata`).
    pub firmware_name: String,
    /// Number of pins in the capability response.
    pub pin_count: usize,
    /// For each analog channel, the pin that carries it.
    pub analog_pins: [Option<u8>; CHANNELS],
}

/// What the board has reported, kept by [`FirmataBoard::poll`].
#[derive(Debug, Clone, Default)]
struct BoardState {
    version: Option<(u8, u8)>,
    firmware: Option<((u8, u8), String)>,
    /// Per pin, bit set if the pin supports SERVO / ANALOG (pins 0–127).
    servo_pins: u128,
    analog_capable: u128,
    pin_count: Option<usize>,
    analog_pins: Option<[Option<u8>; CHANNELS]>,
    analog: [Option<u16>; CHANNELS],
    analog_reports: u64,
    last_string: Option<String>,
}

fn bit(pin: u8) -> u128 {
    1u128.checked_shl(u32::from(pin)).unwrap_or(0)
}

impl BoardState {
    fn apply(&mut self, report: Report<'_>) {
        match report {
            Report::Version { major, minor } => self.version = Some((major, minor)),
            Report::Firmware { major, minor, name } => {
                self.firmware = Some(((major, minor), name.to_string()));
            }
            Report::Capabilities(caps) => {
                self.servo_pins = 0;
                self.analog_capable = 0;
                let mut count = 0usize;
                for (pin, modes) in caps.pins().enumerate() {
                    count += 1;
                    let Ok(pin) = u8::try_from(pin) else { continue };
                    if modes.resolution(PinMode::SERVO).is_some() {
                        self.servo_pins |= bit(pin);
                    }
                    if modes.resolution(PinMode::ANALOG).is_some() {
                        self.analog_capable |= bit(pin);
                    }
                }
                self.pin_count = Some(count);
            }
            Report::AnalogMapping(mapping) => {
                let mut pins = [None; CHANNELS];
                for (channel, slot) in pins.iter_mut().enumerate() {
                    *slot = u8::try_from(channel).ok().and_then(|c| mapping.pin_of(c));
                }
                self.analog_pins = Some(pins);
            }
            Report::Analog { channel, value } => {
                if let Some(slot) = self.analog.get_mut(usize::from(channel)) {
                    *slot = Some(value);
                    self.analog_reports = self.analog_reports.saturating_add(1);
                }
            }
            Report::String(text) => self.last_string = Some(text.to_string()),
            Report::Digital { .. } | Report::PinState { .. } => {}
        }
    }
}

/// A StandardFirmata board on a byte stream. See the module docs.
#[derive(Debug)]
pub struct FirmataBoard<T, C = SystemClock> {
    port: T,
    clock: C,
    config: FirmataCalibration,
    second_leg: bool,
    parser: ReportParser,
    state: BoardState,
    info: Option<BoardInfo>,
}

impl<T: Read + Write> FirmataBoard<T, SystemClock> {
    /// A driver on `port` (57600 baud for StandardFirmata, with a short read timeout such as
    /// 1–10 ms) using the host's clock. Nothing is sent until [`handshake`](Self::handshake).
    pub fn new(port: T, config: FirmataCalibration) -> Self {
        Self::with_clock(port, config, SystemClock::new())
    }

    /// [`new`](Self::new) followed by [`handshake`](Self::handshake).
    pub fn connect(port: T, config: FirmataCalibration) -> Result<Self, FirmataError> {
        let mut board = Self::new(port, config);
        board.handshake()?;
        Ok(board)
    }
}

impl<T: Read + Write, C: Clock> FirmataBoard<T, C> {
    /// A driver on `port` with an explicit clock (a [`ManualClock`](crate::ManualClock) in
    /// tests).
    pub fn with_clock(port: T, config: FirmataCalibration, clock: C) -> Self {
        Self {
            port,
            clock,
            config,
            second_leg: false,
            parser: ReportParser::new(),
            state: BoardState::default(),
            info: None,
        }
    }

    /// The same driver for a two-leg bench: the handshake also checks the second leg's
    /// servo pins and turns its FSR channels on (`[firmata.leg2]`). Call before
    /// [`handshake`](Self::handshake).
    #[must_use]
    pub fn with_second_leg(self) -> Self {
        Self {
            second_leg: true,
            ..self
        }
    }

    /// How many legs the board drives (1, or 2 [`with_second_leg`](Self::with_second_leg)).
    pub fn leg_count(&self) -> usize {
        if self.second_leg { 2 } else { 1 }
    }

    /// The wiring this driver was given.
    pub fn config(&self) -> &FirmataCalibration {
        &self.config
    }

    /// What the board said about itself, once the handshake has succeeded.
    pub fn info(&self) -> Option<&BoardInfo> {
        self.info.as_ref()
    }

    /// Bytes and frames the parser had to skip.
    pub fn parser_stats(&self) -> ParserStats {
        self.parser.stats()
    }

    /// The last STRING_DATA message from the board (firmware errors end up here).
    pub fn last_message(&self) -> Option<&str> {
        self.state.last_string.as_deref()
    }

    /// The byte stream.
    pub fn port_mut(&mut self) -> &mut T {
        &mut self.port
    }

    /// The clock.
    pub fn clock_mut(&mut self) -> &mut C {
        &mut self.clock
    }

    /// Gives the byte stream back.
    pub fn into_inner(self) -> T {
        self.port
    }

    /// Sends one command.
    pub fn send(&mut self, command: Command) -> Result<(), FirmataError> {
        let mut buf = [0u8; MAX_COMMAND_LEN];
        let n = command.encode(&mut buf)?;
        self.port.write_all(buf.get(..n).unwrap_or_default())?;
        Ok(())
    }

    /// Sends several commands in one write.
    pub fn send_all(&mut self, commands: &[Command]) -> Result<(), FirmataError> {
        let mut buf = [0u8; 64];
        let mut len = 0;
        for command in commands {
            let room = buf.get_mut(len..).unwrap_or_default();
            let n = match command.encode(room) {
                Ok(n) => n,
                Err(EncodeError::BufferTooSmall { .. }) if len > 0 => {
                    self.port.write_all(buf.get(..len).unwrap_or_default())?;
                    len = 0;
                    command.encode(&mut buf)?
                }
                Err(e) => return Err(e.into()),
            };
            len += n;
        }
        self.port.write_all(buf.get(..len).unwrap_or_default())?;
        self.port.flush()?;
        Ok(())
    }

    /// Reads whatever the board has sent (until a read finds nothing) and updates the analog
    /// values. Returns the number of bytes read.
    pub fn poll(&mut self) -> Result<usize, FirmataError> {
        let mut total = 0;
        let mut buf = [0u8; 256];
        loop {
            match read_some(&mut self.port, &mut buf)? {
                ReadOutcome::Nothing => return Ok(total),
                ReadOutcome::Data(n) => {
                    total += n;
                    for &b in buf.get(..n).unwrap_or_default() {
                        if let Some(report) = self.parser.push(b) {
                            self.state.apply(report);
                        }
                    }
                    if n < buf.len() {
                        return Ok(total);
                    }
                }
            }
        }
    }

    /// Polls until `done(state)` holds or `timeout` passes.
    fn wait_until(
        &mut self,
        waiting_for: &'static str,
        timeout: Duration,
        done: impl Fn(&BoardState) -> bool,
    ) -> Result<(), FirmataError> {
        let deadline = self.clock.now().saturating_add(timeout);
        loop {
            self.poll()?;
            if done(&self.state) {
                return Ok(());
            }
            if self.clock.now() >= deadline {
                return Err(FirmataError::Timeout {
                    waiting_for,
                    timeout,
                });
            }
        }
    }

    /// Brings the board into the bench configuration; see the module docs for the steps.
    pub fn handshake(&mut self) -> Result<BoardInfo, FirmataError> {
        let timeout = Duration::from_millis(u64::from(self.config.handshake_timeout_ms));
        // 1. The boot banner, if the board was reset by opening the port.
        match self.wait_until("version report after reset", timeout, |s| {
            s.version.is_some()
        }) {
            Ok(()) | Err(FirmataError::Timeout { .. }) => {}
            Err(e) => return Err(e),
        }
        // 2. Ask again, and trust only the answers to this request.
        self.state.version = None;
        self.state.firmware = None;
        self.send_all(&[Command::ReportVersion, Command::FirmwareQuery])?;
        self.wait_until("version and firmware reports", timeout, |s| {
            s.version.is_some() && s.firmware.is_some()
        })?;
        let (major, minor) = self.state.version.unwrap_or_default();
        if major != 2 || minor < 5 {
            return Err(FirmataError::UnsupportedVersion { major, minor });
        }
        // 3. What can this board do?
        self.state.pin_count = None;
        self.state.analog_pins = None;
        self.send_all(&[Command::CapabilityQuery, Command::AnalogMappingQuery])?;
        self.wait_until("capability and analog mapping responses", timeout, |s| {
            s.pin_count.is_some() && s.analog_pins.is_some()
        })?;
        let analog_pins = self.state.analog_pins.unwrap_or_default();
        self.check_servo_pin("firmata.hip_pin", self.config.hip_pin)?;
        self.check_servo_pin("firmata.knee_pin", self.config.knee_pin)?;
        let leg2 = self.config.leg2;
        if self.second_leg {
            self.check_servo_pin("firmata.leg2.hip_pin", leg2.hip_pin)?;
            self.check_servo_pin("firmata.leg2.knee_pin", leg2.knee_pin)?;
        }
        let [fsr_a, fsr_b] = self.config.fsr_channels;
        let [fsr_c, fsr_d] = leg2.fsr_channels;
        let mut commands = std::vec![Command::SamplingInterval {
            ms: self.config.sampling_interval_ms_for(self.leg_count())
        }];
        let channels = [
            ("firmata.proximity_channel", self.config.proximity_channel),
            ("firmata.fsr_channels[0]", fsr_a),
            ("firmata.fsr_channels[1]", fsr_b),
            ("firmata.leg2.fsr_channels[0]", fsr_c),
            ("firmata.leg2.fsr_channels[1]", fsr_d),
        ];
        let used = if self.second_leg { 5 } else { 3 };
        for &(field, channel) in channels.get(..used).unwrap_or_default() {
            let pin = analog_pins
                .get(usize::from(channel))
                .copied()
                .flatten()
                .ok_or(FirmataError::NoSuchChannel { field, channel })?;
            if self.state.analog_capable & bit(pin) == 0 {
                return Err(FirmataError::MissingCapability {
                    field,
                    pin,
                    mode: PinMode::ANALOG,
                });
            }
            commands.push(Command::SetPinMode {
                pin,
                mode: PinMode::ANALOG,
            });
            commands.push(Command::ReportAnalog {
                channel,
                enable: true,
            });
        }
        // 4. Configure reporting.
        self.send_all(&commands)?;
        let ((fw_major, fw_minor), name) = self.state.firmware.clone().unwrap_or_default();
        let info = BoardInfo {
            protocol: (major, minor),
            firmware_version: (fw_major, fw_minor),
            firmware_name: name,
            pin_count: self.state.pin_count.unwrap_or_default(),
            analog_pins,
        };
        self.info = Some(info.clone());
        Ok(info)
    }

    fn check_servo_pin(&self, field: &'static str, pin: u8) -> Result<(), FirmataError> {
        if self.state.servo_pins & bit(pin) == 0 {
            Err(FirmataError::MissingCapability {
                field,
                pin,
                mode: PinMode::SERVO,
            })
        } else {
            Ok(())
        }
    }

    /// Attaches a servo with pulse limits (SERVO_CONFIG) and writes its first pulse in the
    /// same write, so it never holds the Servo library's default 1500 µs for a whole frame.
    pub fn attach_servo(
        &mut self,
        pin: u8,
        min_us: u16,
        max_us: u16,
        first_pulse_us: u16,
    ) -> Result<(), FirmataError> {
        self.send_all(&[
            Command::ServoConfig {
                pin,
                min_us,
                max_us,
            },
            Command::servo_write_us(pin, first_pulse_us)?,
        ])
    }

    /// Stops a servo's pulses: SET_PIN_MODE OUTPUT (StandardFirmata detaches the servo) and
    /// drive the pin low. Most hobby servos then go limp.
    pub fn detach_servo(&mut self, pin: u8) -> Result<(), FirmataError> {
        self.send_all(&[
            Command::SetPinMode {
                pin,
                mode: PinMode::OUTPUT,
            },
            Command::SetDigitalPinValue { pin, high: false },
        ])
    }

    /// Writes servo pulses `(pin, µs)`, four to a write.
    pub fn write_servos_us(&mut self, pulses: &[(u8, u16)]) -> Result<(), FirmataError> {
        for chunk in pulses.chunks(4) {
            let mut commands = [Command::SystemReset; 4];
            for (slot, &(pin, us)) in commands.iter_mut().zip(chunk) {
                *slot = Command::servo_write_us(pin, us)?;
            }
            self.send_all(commands.get(..chunk.len()).unwrap_or_default())?;
        }
        Ok(())
    }

    /// The newest value of an analog channel, if it has reported.
    pub fn analog(&self, channel: u8) -> Option<u16> {
        self.state
            .analog
            .get(usize::from(channel))
            .copied()
            .flatten()
    }

    /// How many ANALOG_MESSAGEs have arrived in total (to tell fresh data from old).
    pub fn analog_reports(&self) -> u64 {
        self.state.analog_reports
    }
}

impl<T, C> ErrorType for FirmataBoard<T, C> {
    type Error = FirmataError;
}
