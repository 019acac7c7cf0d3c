//! [`FirmataEmulator`]: an Arduino Uno running StandardFirmata 2.5, with the bench's servos
//! and sensors on its pins.
//!
//! What it does, as the sketch does:
//!
//! - at boot, sends the version report `F9 02 05` and the firmware report
//!   (`StandardFirmata`, 2.5);
//! - answers the version, firmware, capability, analog mapping and pin state queries with an
//!   Uno's pins: 0–1 are the serial link (no modes), 2–19 digital, SERVO on 2–13
//!   (`MAX_SERVOS` = 12), PWM on 3, 5, 6, 9, 10, 11, ANALOG on 14–19 (A0–A5);
//! - SERVO_CONFIG and SET_PIN_MODE SERVO attach a servo (the second with 544–2400 µs); any
//!   other mode detaches it (the joint is released);
//! - a servo write (ANALOG_MESSAGE or EXTENDED_ANALOG) below 544 is degrees mapped onto the
//!   pulse range, otherwise microseconds, clamped to the attached range, and turned into a
//!   joint angle through the calibration;
//! - SAMPLING_INTERVAL (at least 1 ms) and REPORT_ANALOG set what it streams: every interval,
//!   an ANALOG_MESSAGE for each channel whose reporting is on and whose pin is in ANALOG mode
//!   (analog pins boot in ANALOG mode, reporting off);
//! - SYSTEM_RESET detaches the servos and stops reporting.
//!
//! The IR is on `firmata.proximity_channel` and the FSRs on `firmata.fsr_channels`; other
//! channels read 0. On a two-leg bench the second leg's servos are on `firmata.leg2.hip_pin`
//! and `knee_pin` and its FSRs on `firmata.leg2.fsr_channels`.

use core::time::Duration;
use std::vec::Vec;

use super::Emulator;
use crate::legs::LegId;
use joints::Joint;

use crate::firmata::{
    Command, CommandParser, DEFAULT_SAMPLING_INTERVAL_MS, PROTOCOL_VERSION, PinCapability, PinMode,
    SERVO_DEFAULT_MAX_US, SERVO_DEFAULT_MIN_US, SERVO_MICROSECONDS_THRESHOLD,
    STANDARD_FIRMATA_NAME, encode_analog, encode_analog_mapping, encode_capabilities,
    encode_firmware, encode_pin_state, encode_version,
};
use crate::mock::MockBench;

/// Pins on an Uno.
const PINS: usize = 20;
/// The first analog pin (A0).
const FIRST_ANALOG_PIN: u8 = 14;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Servo {
    min_us: u16,
    max_us: u16,
}

/// The StandardFirmata board emulator. See the module docs.
#[derive(Debug, Clone)]
pub struct FirmataEmulator {
    bench: MockBench,
    parser: CommandParser,
    modes: [PinMode; PINS],
    servos: [Option<Servo>; PINS],
    reporting: u16,
    sampling_ms: u16,
    since_report: Duration,
}

fn servo_capable(pin: u8) -> bool {
    (2..=13).contains(&pin)
}

fn pwm_capable(pin: u8) -> bool {
    matches!(pin, 3 | 5 | 6 | 9 | 10 | 11)
}

fn analog_channel(pin: u8) -> Option<u8> {
    pin.checked_sub(FIRST_ANALOG_PIN).filter(|&c| c < 6)
}

fn append(out: &mut Vec<u8>, encoded: impl FnOnce(&mut [u8]) -> Result<usize, crate::EncodeError>) {
    let mut buf = [0u8; 256];
    if let Ok(n) = encoded(&mut buf) {
        out.extend_from_slice(buf.get(..n).unwrap_or_default());
    }
}

impl FirmataEmulator {
    /// A board just powered up, attached to `bench` (whose calibration gives the wiring).
    pub fn new(bench: MockBench) -> Self {
        let mut emulator = Self {
            bench,
            parser: CommandParser::new(),
            modes: [PinMode::OUTPUT; PINS],
            servos: [None; PINS],
            reporting: 0,
            sampling_ms: DEFAULT_SAMPLING_INTERVAL_MS,
            since_report: Duration::ZERO,
        };
        emulator.reset();
        emulator
    }

    /// SYSTEM_RESET: servos detached, analog pins in ANALOG mode, reporting off.
    fn reset(&mut self) {
        for pin in 0..PINS as u8 {
            self.detach(pin);
            let mode = if analog_channel(pin).is_some() {
                PinMode::ANALOG
            } else {
                PinMode::OUTPUT
            };
            if let Some(slot) = self.modes.get_mut(usize::from(pin)) {
                *slot = mode;
            }
        }
        self.reporting = 0;
        self.sampling_ms = DEFAULT_SAMPLING_INTERVAL_MS;
    }

    /// The leg and joint whose servo is on `pin`, of the legs the bench has.
    fn joint_of(&self, pin: u8) -> Option<(LegId, Joint)> {
        let fw = &self.bench.calibration().firmata;
        let legs = LegId::ALL.into_iter().take(self.bench.leg_count());
        legs.flat_map(|leg| Joint::ALL.map(|j| (leg, j)))
            .find(|&(leg, j)| fw.wiring(leg).pin(j) == pin)
    }

    fn attach(&mut self, pin: u8, min_us: u16, max_us: u16) {
        if !servo_capable(pin) {
            return;
        }
        if let Some(slot) = self.servos.get_mut(usize::from(pin)) {
            *slot = Some(Servo { min_us, max_us });
        }
        if let Some(slot) = self.modes.get_mut(usize::from(pin)) {
            *slot = PinMode::SERVO;
        }
        if let Some((leg, joint)) = self.joint_of(pin) {
            self.bench.set_leg_torque(leg, joint, true);
        }
    }

    fn detach(&mut self, pin: u8) {
        if let Some(slot) = self.servos.get_mut(usize::from(pin)) {
            *slot = None;
        }
        if let Some((leg, joint)) = self.joint_of(pin) {
            self.bench.set_leg_torque(leg, joint, false);
        }
    }

    fn servo_write(&mut self, pin: u8, value: u32) {
        let Some(Some(servo)) = self.servos.get(usize::from(pin)).copied() else {
            return;
        };
        let (lo, hi) = (u32::from(servo.min_us), u32::from(servo.max_us));
        let pulse = if value < u32::from(SERVO_MICROSECONDS_THRESHOLD) {
            // Degrees, as Servo::write maps them.
            lo + value.min(180) * hi.saturating_sub(lo) / 180
        } else {
            value.clamp(lo, hi.max(lo))
        };
        if let Some((leg, joint)) = self.joint_of(pin) {
            let pulse = u16::try_from(pulse).unwrap_or(u16::MAX);
            let angle = self
                .bench
                .calibration()
                .leg_angle_from_pulse(leg, joint, pulse);
            self.bench.command_leg(leg, joint, angle);
        }
    }

    fn capabilities(out: &mut Vec<u8>) {
        let cap = |mode, resolution| PinCapability { mode, resolution };
        let mut tables: [[PinCapability; 6]; PINS] = [[cap(PinMode::INPUT, 0); 6]; PINS];
        let mut lens = [0usize; PINS];
        for pin in 2..PINS as u8 {
            let mut list = std::vec![
                cap(PinMode::INPUT, 1),
                cap(PinMode::INPUT_PULLUP, 1),
                cap(PinMode::OUTPUT, 1),
            ];
            if let Some(_channel) = analog_channel(pin) {
                list.push(cap(PinMode::ANALOG, 10));
            }
            if pwm_capable(pin) {
                list.push(cap(PinMode::PWM, 8));
            }
            if servo_capable(pin) {
                list.push(cap(PinMode::SERVO, 14));
            }
            let i = usize::from(pin);
            if let (Some(table), Some(len)) = (tables.get_mut(i), lens.get_mut(i)) {
                for (slot, c) in table.iter_mut().zip(&list) {
                    *slot = *c;
                }
                *len = list.len().min(6);
            }
        }
        let mut pins: [&[PinCapability]; PINS] = [&[]; PINS];
        for ((slot, table), len) in pins.iter_mut().zip(&tables).zip(lens) {
            *slot = table.get(..len).unwrap_or_default();
        }
        append(out, |b| encode_capabilities(b, &pins));
    }

    fn handle(&mut self, command: Command, out: &mut Vec<u8>) {
        match command {
            Command::ReportVersion => {
                append(out, |b| {
                    encode_version(b, PROTOCOL_VERSION.0, PROTOCOL_VERSION.1)
                });
            }
            Command::FirmwareQuery => append(out, |b| {
                encode_firmware(
                    b,
                    PROTOCOL_VERSION.0,
                    PROTOCOL_VERSION.1,
                    STANDARD_FIRMATA_NAME,
                )
            }),
            Command::CapabilityQuery => Self::capabilities(out),
            Command::AnalogMappingQuery => {
                let mut channels = [None; PINS];
                for (pin, slot) in channels.iter_mut().enumerate() {
                    *slot = u8::try_from(pin).ok().and_then(analog_channel);
                }
                append(out, |b| encode_analog_mapping(b, &channels));
            }
            Command::PinStateQuery { pin } => {
                if let Some(&mode) = self.modes.get(usize::from(pin)) {
                    append(out, |b| encode_pin_state(b, pin, mode, 0));
                }
            }
            Command::SetPinMode { pin, mode } => {
                if usize::from(pin) >= PINS {
                    return;
                }
                if mode == PinMode::SERVO {
                    self.attach(pin, SERVO_DEFAULT_MIN_US, SERVO_DEFAULT_MAX_US);
                } else {
                    self.detach(pin);
                    if let Some(slot) = self.modes.get_mut(usize::from(pin)) {
                        *slot = mode;
                    }
                }
            }
            Command::ServoConfig {
                pin,
                min_us,
                max_us,
            } => self.attach(pin, min_us, max_us),
            Command::AnalogWrite { pin, value } => self.servo_write(pin, u32::from(value)),
            Command::ExtendedAnalogWrite { pin, value } => self.servo_write(pin, value),
            Command::SamplingInterval { ms } => self.sampling_ms = ms.max(1),
            Command::ReportAnalog { channel, enable } => {
                let bit = 1u16.checked_shl(u32::from(channel)).unwrap_or(0);
                if enable {
                    self.reporting |= bit;
                } else {
                    self.reporting &= !bit;
                }
            }
            Command::SystemReset => self.reset(),
            Command::SetDigitalPinValue { .. }
            | Command::ReportDigital { .. }
            | Command::DigitalPortWrite { .. } => {}
        }
    }

    fn report_analog(&mut self, out: &mut Vec<u8>) {
        if self.reporting == 0 {
            return;
        }
        let (raw, second) = self.bench.raw_legs();
        let fw = self.bench.calibration().firmata;
        for pin in FIRST_ANALOG_PIN..PINS as u8 {
            let Some(channel) = analog_channel(pin) else {
                continue;
            };
            let on = self.reporting & (1 << channel) != 0;
            if !on || self.modes.get(usize::from(pin)) != Some(&PinMode::ANALOG) {
                continue;
            }
            let value = if channel == fw.proximity_channel {
                raw.proximity_counts
            } else if let Some(i) = fw.fsr_channels.iter().position(|&c| c == channel) {
                raw.foot_counts.get(i).copied().unwrap_or(0)
            } else if let (Some(feet), Some(i)) = (
                second,
                fw.leg2.fsr_channels.iter().position(|&c| c == channel),
            ) {
                feet.get(i).copied().unwrap_or(0)
            } else {
                0
            };
            append(out, |b| encode_analog(b, channel, value));
        }
    }

    /// The current sampling interval (ms).
    pub fn sampling_interval_ms(&self) -> u16 {
        self.sampling_ms
    }
}

impl Emulator for FirmataEmulator {
    fn boot(&mut self, out: &mut Vec<u8>) {
        self.handle(Command::ReportVersion, out);
        self.handle(Command::FirmwareQuery, out);
    }

    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        for &b in bytes {
            if let Some(command) = self.parser.push(b) {
                self.handle(command, out);
            }
        }
    }

    fn advance(&mut self, dt: Duration, out: &mut Vec<u8>) {
        self.bench.advance(dt);
        self.since_report = self.since_report.saturating_add(dt);
        let interval = Duration::from_millis(u64::from(self.sampling_ms));
        if self.since_report >= interval {
            // One report per call even if several intervals passed: the board samples on its
            // own clock and never bursts.
            self.since_report = self
                .since_report
                .checked_sub(interval)
                .unwrap_or_default()
                .min(interval);
            self.report_analog(out);
        }
    }

    fn bench(&self) -> &MockBench {
        &self.bench
    }

    fn bench_mut(&mut self) -> &mut MockBench {
        &mut self.bench
    }

    fn rejected_bytes(&self) -> u32 {
        self.parser.stats().total()
    }
}
