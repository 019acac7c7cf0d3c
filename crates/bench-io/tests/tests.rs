//! The integration tests of `bench-io`, one binary with a module per subject.

/// Calibration TOML, validation and angle conversions.
mod calibration;
/// The I/O-free controller against the mock bench, in simulated time.
#[cfg(feature = "mock")]
mod controller;
/// Sensor curves and their inversions.
mod curves;
/// The damage scenarios of `benches/damage/` on the mock's dynamic plant.
#[cfg(feature = "mock")]
mod damage;
/// The host-side drivers against scripted streams.
mod drivers;
/// Published byte vectors for Dynamixel Protocol 2.0 (e-manual examples, CRC check value).
mod dynamixel_golden;
/// Properties of the Dynamixel codec: no panics, round trips, stuffing.
mod dynamixel_props;
/// Published byte vectors for Firmata (protocol documents, StandardFirmata behaviour).
mod firmata_golden;
/// Properties of the Firmata codec: no panics, round trips, resynchronisation.
mod firmata_props;
/// The mock bench and the board emulators, in simulated time.
#[cfg(feature = "mock")]
mod mock;
/// The stop at the IR window's edge, on the mock bench.
#[cfg(feature = "mock")]
mod reset;
/// A two-leg bench: the second leg's calibration, four servos and two FSR sets on the wire,
/// the mock's two-leg plant and the two-leg controller.
#[cfg(feature = "mock")]
mod two_legs;
/// Shared helpers.
mod util;
