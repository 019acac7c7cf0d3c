//! Firmata command bytes, SysEx IDs, pin modes and StandardFirmata's fixed numbers.
//!
//! Values are from `firmata/arduino` FirmataConstants.h (library 2.5.9) and `firmata/protocol`
//! protocol.md; see section 1 of the bench-hardware guide.

/// StandardFirmata's serial rate (`Firmata.begin(57600)`), 8N1.
pub const DEFAULT_BAUD: u32 = 57_600;

/// The protocol version StandardFirmata reports (`PROTOCOL_MAJOR/MINOR` = 2.5; bug-fix 1 is
/// not sent).
pub const PROTOCOL_VERSION: (u8, u8) = (2, 5);

/// The firmware name StandardFirmata reports (the sketch's file name).
pub const STANDARD_FIRMATA_NAME: &str = "StandardFirmata";

/// StandardFirmata's default sampling interval (ms).
pub const DEFAULT_SAMPLING_INTERVAL_MS: u16 = 19;

/// The Servo library's default minimum pulse (µs), used by a bare `SET_PIN_MODE … SERVO`.
pub const SERVO_DEFAULT_MIN_US: u16 = 544;

/// The Servo library's default maximum pulse (µs).
pub const SERVO_DEFAULT_MAX_US: u16 = 2400;

/// Servo writes below this value are read by StandardFirmata as degrees, not microseconds.
pub const SERVO_MICROSECONDS_THRESHOLD: u16 = 544;

/// The largest value a 14-bit (two 7-bit bytes) field can carry.
pub const MAX_14BIT: u16 = 0x3FFF;

/// The largest value EXTENDED_ANALOG can carry to StandardFirmata (three 7-bit bytes).
pub const MAX_21BIT: u32 = 0x1F_FFFF;

/// The largest 7-bit data byte; pins and modes must not exceed it.
pub const MAX_7BIT: u8 = 0x7F;

/// The highest analog channel or pin an ANALOG_MESSAGE can address (4 bits).
pub const MAX_ANALOG_MESSAGE_CHANNEL: u8 = 15;

/// Command (status) bytes. The low nibble of the first four carries a channel or port.
pub mod command_byte {
    /// Digital port value, `90+port` (8 pins per port).
    pub const DIGITAL_MESSAGE: u8 = 0x90;
    /// Analog value, `E0+channel` (analog input, or PWM/servo output).
    pub const ANALOG_MESSAGE: u8 = 0xE0;
    /// Enable/disable analog reporting, `C0+channel`.
    pub const REPORT_ANALOG: u8 = 0xC0;
    /// Enable/disable digital port reporting, `D0+port`.
    pub const REPORT_DIGITAL: u8 = 0xD0;
    /// Set a pin's mode: `F4 pin mode`.
    pub const SET_PIN_MODE: u8 = 0xF4;
    /// Set one digital pin: `F5 pin value` (protocol 2.5+).
    pub const SET_DIGITAL_PIN_VALUE: u8 = 0xF5;
    /// Query (host) or report (board) the protocol version.
    pub const REPORT_VERSION: u8 = 0xF9;
    /// Reset the board's Firmata state.
    pub const SYSTEM_RESET: u8 = 0xFF;
    /// Start of a SysEx frame.
    pub const START_SYSEX: u8 = 0xF0;
    /// End of a SysEx frame.
    pub const END_SYSEX: u8 = 0xF7;
}

/// SysEx IDs (the first byte after `F0`).
pub mod sysex {
    /// Analog write to any pin, with up to 21 bits of value.
    pub const EXTENDED_ANALOG: u8 = 0x6F;
    /// Ask for the analog channel of every pin.
    pub const ANALOG_MAPPING_QUERY: u8 = 0x69;
    /// The analog channel of every pin (`7F` = none).
    pub const ANALOG_MAPPING_RESPONSE: u8 = 0x6A;
    /// Ask for every pin's modes and resolutions.
    pub const CAPABILITY_QUERY: u8 = 0x6B;
    /// Every pin's `(mode, resolution)` pairs, each pin closed by `7F`.
    pub const CAPABILITY_RESPONSE: u8 = 0x6C;
    /// Ask for one pin's mode and state.
    pub const PIN_STATE_QUERY: u8 = 0x6D;
    /// One pin's mode and state.
    pub const PIN_STATE_RESPONSE: u8 = 0x6E;
    /// Attach a servo with pulse limits: `pin min(2) max(2)`.
    pub const SERVO_CONFIG: u8 = 0x70;
    /// A text message, 2 bytes per character.
    pub const STRING_DATA: u8 = 0x71;
    /// Query (empty) or report (`major minor name…`) the firmware.
    pub const REPORT_FIRMWARE: u8 = 0x79;
    /// Set the analog sampling interval (ms, 14 bits).
    pub const SAMPLING_INTERVAL: u8 = 0x7A;
}

/// A pin mode, as carried by SET_PIN_MODE and the capability response.
///
/// A newtype rather than an enum, so that modes this crate does not name still round-trip.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PinMode(pub u8);

impl PinMode {
    /// Digital input.
    pub const INPUT: Self = Self(0x00);
    /// Digital output.
    pub const OUTPUT: Self = Self(0x01);
    /// Analog input.
    pub const ANALOG: Self = Self(0x02);
    /// PWM output.
    pub const PWM: Self = Self(0x03);
    /// Servo output (Servo library).
    pub const SERVO: Self = Self(0x04);
    /// Shift register.
    pub const SHIFT: Self = Self(0x05);
    /// I²C.
    pub const I2C: Self = Self(0x06);
    /// OneWire.
    pub const ONEWIRE: Self = Self(0x07);
    /// Stepper.
    pub const STEPPER: Self = Self(0x08);
    /// Encoder.
    pub const ENCODER: Self = Self(0x09);
    /// Serial.
    pub const SERIAL: Self = Self(0x0A);
    /// Digital input with pull-up.
    pub const INPUT_PULLUP: Self = Self(0x0B);

    /// The mode's name, if this crate knows it.
    pub const fn name(self) -> Option<&'static str> {
        Some(match self.0 {
            0x00 => "INPUT",
            0x01 => "OUTPUT",
            0x02 => "ANALOG",
            0x03 => "PWM",
            0x04 => "SERVO",
            0x05 => "SHIFT",
            0x06 => "I2C",
            0x07 => "ONEWIRE",
            0x08 => "STEPPER",
            0x09 => "ENCODER",
            0x0A => "SERIAL",
            0x0B => "INPUT_PULLUP",
            _ => return None,
        })
    }
}

impl core::fmt::Debug for PinMode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.name() {
            Some(name) => f.write_str(name),
            None => write!(f, "PinMode({:#04x})", self.0),
        }
    }
}

impl core::fmt::Display for PinMode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self, f)
    }
}
