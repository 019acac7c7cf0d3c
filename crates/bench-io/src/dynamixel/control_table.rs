//! The X-series control table (Protocol 2.0), baud-rate codes and position units.
//!
//! Addresses and sizes are from the ROBOTIS e-manual pages for the XL430-W250 and the
//! XM430-W350 (section 2.4 of the bench-hardware guide). Multi-byte items are little-endian.

/// One control-table item: where it is and how many bytes it takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Register {
    /// The item's address.
    pub address: u16,
    /// Its size in bytes (1, 2 or 4).
    pub size: u16,
}

const fn reg(address: u16, size: u16) -> Register {
    Register { address, size }
}

/// Model number (XL430-W250 1060, XM430-W350 1020). EEPROM.
pub const MODEL_NUMBER: Register = reg(0, 2);
/// Firmware version. EEPROM.
pub const FIRMWARE_VERSION: Register = reg(6, 1);
/// Servo ID (factory 1). EEPROM.
pub const ID: Register = reg(7, 1);
/// Baud-rate code (see [`baud_rate`]; factory 1 = 57600). EEPROM.
pub const BAUD_RATE: Register = reg(8, 1);
/// Return delay time, 2 µs per unit (factory 250 = 500 µs; set 0 for a fast loop). EEPROM.
pub const RETURN_DELAY_TIME: Register = reg(9, 1);
/// Operating mode (see [`operating_mode`]; factory 3 = position). EEPROM.
pub const OPERATING_MODE: Register = reg(11, 1);
/// Protocol type (2). EEPROM.
pub const PROTOCOL_TYPE: Register = reg(13, 1);
/// Current limit, about 2.69 mA per unit (XM430 only). EEPROM.
pub const CURRENT_LIMIT: Register = reg(38, 2);
/// Maximum position limit (pulses, factory 4095). EEPROM.
pub const MAX_POSITION_LIMIT: Register = reg(48, 4);
/// Minimum position limit (pulses, factory 0). EEPROM.
pub const MIN_POSITION_LIMIT: Register = reg(52, 4);
/// Torque enable (0/1). EEPROM items below this address are writable only while it is 0.
pub const TORQUE_ENABLE: Register = reg(64, 1);
/// Status return level (0 ping only, 1 ping and read, 2 all; default 2).
pub const STATUS_RETURN_LEVEL: Register = reg(68, 1);
/// Hardware error status (read it when a status's alert bit is set).
pub const HARDWARE_ERROR_STATUS: Register = reg(70, 1);
/// Goal current (XM430 only).
pub const GOAL_CURRENT: Register = reg(102, 2);
/// Goal velocity, 0.229 rpm per unit.
pub const GOAL_VELOCITY: Register = reg(104, 4);
/// Profile acceleration (0 = no profile).
pub const PROFILE_ACCELERATION: Register = reg(108, 4);
/// Profile velocity (0 = no profile).
pub const PROFILE_VELOCITY: Register = reg(112, 4);
/// Goal position (pulses).
pub const GOAL_POSITION: Register = reg(116, 4);
/// Realtime tick (ms, wraps at 32767).
pub const REALTIME_TICK: Register = reg(120, 2);
/// Moving flag.
pub const MOVING: Register = reg(122, 1);
/// Present load (XL430, 0.1 % units, estimated) or present current (XM430, about 2.69 mA).
pub const PRESENT_LOAD: Register = reg(126, 2);
/// Present current: the same address as [`PRESENT_LOAD`] on current-sensing models (XM430).
pub const PRESENT_CURRENT: Register = reg(126, 2);
/// Present velocity, 0.229 rpm per unit.
pub const PRESENT_VELOCITY: Register = reg(128, 4);
/// Present position (pulses, signed).
pub const PRESENT_POSITION: Register = reg(132, 4);
/// Present input voltage, 0.1 V per unit.
pub const PRESENT_INPUT_VOLTAGE: Register = reg(144, 2);
/// Present temperature (°C).
pub const PRESENT_TEMPERATURE: Register = reg(146, 1);

/// Operating-mode values for [`OPERATING_MODE`].
pub mod operating_mode {
    /// Current control (XM430 only).
    pub const CURRENT: u8 = 0;
    /// Velocity control.
    pub const VELOCITY: u8 = 1;
    /// Position control, 0–4095 (factory default).
    pub const POSITION: u8 = 3;
    /// Extended position control (±256 rev).
    pub const EXTENDED_POSITION: u8 = 4;
    /// Current-based position control (XM430 only).
    pub const CURRENT_BASED_POSITION: u8 = 5;
    /// PWM control.
    pub const PWM: u8 = 16;
}

/// Model numbers as read from [`MODEL_NUMBER`].
pub mod model {
    /// XL430-W250.
    pub const XL430_W250: u16 = 1060;
    /// XM430-W350.
    pub const XM430_W350: u16 = 1020;
    /// XM430-W210.
    pub const XM430_W210: u16 = 1030;
}

/// The factory baud rate of X-series servos (code 1). Note that the ROBOTIS SDK's own default
/// is 1 000 000, which does not match.
pub const DEFAULT_BAUD: u32 = 57_600;

/// Position pulses per revolution (0.088° per pulse).
pub const TICKS_PER_REV: i32 = 4096;

/// The centre position in ROBOTIS convention (servo angle 0).
pub const CENTER_TICK: i32 = 2048;

/// The highest position in position mode (the lowest is 0).
pub const MAX_POSITION_TICK: i32 = 4095;

const BAUD_RATES: [u32; 8] = [
    9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000, 4_500_000,
];

/// The baud rate that a [`BAUD_RATE`] code selects on the X series.
pub fn baud_rate(code: u8) -> Option<u32> {
    BAUD_RATES.get(usize::from(code)).copied()
}

/// The [`BAUD_RATE`] code for a baud rate, if the X series supports it.
pub fn baud_code(rate: u32) -> Option<u8> {
    let index = BAUD_RATES.iter().position(|&r| r == rate)?;
    u8::try_from(index).ok()
}

/// A servo angle (rad, 0 at [`CENTER_TICK`], positive with increasing ticks) from ticks.
pub fn ticks_to_radians(ticks: i32) -> f64 {
    (f64::from(ticks) - f64::from(CENTER_TICK)) * core::f64::consts::TAU / f64::from(TICKS_PER_REV)
}

/// The nearest tick for a servo angle (rad); saturates at the `i32` range for huge angles.
pub fn radians_to_ticks(radians: f64) -> i32 {
    let ticks = libm::round(radians * f64::from(TICKS_PER_REV) / core::f64::consts::TAU);
    // `as` saturates and maps NaN to 0.
    (ticks as i32).saturating_add(CENTER_TICK)
}
