//! Opening a bench on a host serial port, whatever its protocol: [`HostBench::open`].
//!
//! The one place that lists the host drivers: it brings the device up (the Firmata
//! handshake, or a ping of both Dynamixels and the sensor node), sets the port's timeout for
//! the loop, and hands back a [`HostBench`], which is a [`Bench`](crate::Bench) like each
//! driver. A caller (the CLI) then needs no code per protocol: it opens the port at
//! [`Calibration::baud`] and drives the result. [`HostBench::open_two_legs`] brings up a
//! two-leg bench: four servos and both legs' FSRs.

use std::io::{Read, Write};
use std::string::String;
use std::time::Duration;
use std::vec::Vec;

use joints::JointAngles;

use crate::actuator::JointActuator;
use crate::calibration::{Calibration, Protocol};
use crate::clock::Clock;
use crate::device::LinkHealth;
use crate::dynamixel::{DynamixelBus, DynamixelError, DynamixelLeg};
use crate::error::{ErrorKind, ErrorType};
use crate::firmata::{FirmataBoard, FirmataError, FirmataLeg};
use crate::legs::Legs;
use crate::sensors::{BenchSample, SensorSample, Sensors};

/// A serial port whose read timeout can be changed (the handshake waits; the loop must not).
pub trait Port: Read + Write {
    /// Sets how long a read waits for the first byte (`Duration::ZERO`: not at all).
    fn set_read_timeout(&mut self, timeout: Duration) -> std::io::Result<()>;
}

/// A bench opened on a host port: one variant per host driver.
#[derive(Debug)]
#[expect(
    clippy::large_enum_variant,
    reason = "one bench per run, which callers box; the variants hold their drivers inline"
)]
pub enum HostBench<T, C> {
    /// Hobby servos on a StandardFirmata board.
    Firmata(FirmataLeg<T, C>),
    /// Dynamixel servos and the sensor node on one bus.
    Dynamixel(DynamixelLeg<T, C>),
}

/// An error of a host bench: its driver's.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// From the Firmata driver.
    #[error(transparent)]
    Firmata(#[from] FirmataError),
    /// From the Dynamixel driver.
    #[error(transparent)]
    Dynamixel(#[from] DynamixelError),
    /// The port's timeout could not be set.
    #[error("setting the port's timeout: {0}")]
    Port(std::io::Error),
    /// A device on the bus did not answer its ping.
    #[error(
        "no answer from the {what} (ID {id}) at {baud} baud: check its power, its ID and the \
         baud rate (dynamixel.baud): {error}"
    )]
    NoAnswer {
        /// What was pinged ("hip servo", "knee servo", "second leg's hip servo", …, "sensor
        /// node").
        what: &'static str,
        /// Its ID.
        id: u8,
        /// The bus's baud rate.
        baud: u32,
        /// The bus error.
        error: DynamixelError,
    },
}

impl crate::error::Error for HostError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Firmata(e) => e.kind(),
            Self::Dynamixel(e) | Self::NoAnswer { error: e, .. } => e.kind(),
            Self::Port(_) => ErrorKind::Other,
        }
    }
}

impl Calibration {
    /// The serial rate of a protocol's section.
    pub const fn baud(&self, protocol: Protocol) -> u32 {
        match protocol {
            Protocol::Firmata => self.firmata.baud,
            Protocol::Dynamixel => self.dynamixel.baud,
        }
    }
}

impl<T: Port, C: Clock> HostBench<T, C> {
    /// Brings up the one-leg bench of `protocol` on `port` (opened at
    /// [`Calibration::baud`]): the Firmata handshake, or pings of both servos and the sensor
    /// node. `period` is the loop's, which bounds how long a status may take in the loop.
    /// Returns the bench and one line per device found, for the user.
    pub fn open(
        protocol: Protocol,
        port: T,
        calibration: &Calibration,
        clock: C,
        period: Duration,
    ) -> Result<(Self, Vec<String>), HostError> {
        Self::open_legs(protocol, false, port, calibration, clock, period)
    }

    /// [`open`](Self::open) for a two-leg bench: the handshake also checks and turns on the
    /// second leg's pins and FSR channels (`[firmata.leg2]`), or the pings include its two
    /// servos (`[dynamixel.leg2]`).
    pub fn open_two_legs(
        protocol: Protocol,
        port: T,
        calibration: &Calibration,
        clock: C,
        period: Duration,
    ) -> Result<(Self, Vec<String>), HostError> {
        Self::open_legs(protocol, true, port, calibration, clock, period)
    }

    fn open_legs(
        protocol: Protocol,
        second_leg: bool,
        mut port: T,
        calibration: &Calibration,
        clock: C,
        period: Duration,
    ) -> Result<(Self, Vec<String>), HostError> {
        let mut found = Vec::new();
        match protocol {
            Protocol::Firmata => {
                port.set_read_timeout(Duration::from_millis(1))
                    .map_err(HostError::Port)?;
                let mut board = FirmataBoard::with_clock(port, calibration.firmata, clock);
                if second_leg {
                    board = board.with_second_leg();
                }
                let info = board.handshake()?;
                found.push(std::format!(
                    "board: {} {}.{}, Firmata protocol {}.{}, {} pins",
                    info.firmware_name,
                    info.firmware_version.0,
                    info.firmware_version.1,
                    info.protocol.0,
                    info.protocol.1,
                    info.pin_count
                ));
                // From now on, polling must not wait: the loop reads what has arrived.
                board
                    .port_mut()
                    .set_read_timeout(Duration::ZERO)
                    .map_err(HostError::Port)?;
                Ok((Self::Firmata(FirmataLeg::new(board, *calibration)), found))
            }
            Protocol::Dynamixel => {
                port.set_read_timeout(Duration::from_millis(1))
                    .map_err(HostError::Port)?;
                let dx = calibration.dynamixel;
                let timeout = Duration::from_millis(u64::from(dx.timeout_ms));
                let mut bus = DynamixelBus::with_clock(port, timeout, clock);
                let first = [("hip servo", dx.hip_id), ("knee servo", dx.knee_id)];
                let second = [
                    ("second leg's hip servo", dx.leg2.hip_id),
                    ("second leg's knee servo", dx.leg2.knee_id),
                ];
                let devices = first
                    .into_iter()
                    .chain(second.into_iter().filter(|_| second_leg))
                    .chain([("sensor node", dx.sensor_id)]);
                for (what, id) in devices {
                    let info = bus.ping(id).map_err(|error| HostError::NoAnswer {
                        what,
                        id,
                        baud: dx.baud,
                        error,
                    })?;
                    found.push(std::format!(
                        "bus: {what} ID {id}, model {}, firmware {}",
                        info.model,
                        info.firmware
                    ));
                }
                // In the loop a status may take at most half a period.
                bus.set_timeout(timeout.min(period / 2).max(Duration::from_millis(1)));
                let leg = if second_leg {
                    DynamixelLeg::two_legs(bus, *calibration)
                } else {
                    DynamixelLeg::new(bus, *calibration)
                };
                Ok((Self::Dynamixel(leg), found))
            }
        }
    }
}

impl<T: Read + Write, C: Clock> HostBench<T, C> {
    /// The protocol.
    pub const fn protocol(&self) -> Protocol {
        match self {
            Self::Firmata(_) => Protocol::Firmata,
            Self::Dynamixel(_) => Protocol::Dynamixel,
        }
    }

    /// How many legs (1 or 2).
    pub fn leg_count(&self) -> usize {
        match self {
            Self::Firmata(leg) => leg.leg_count(),
            Self::Dynamixel(leg) => leg.leg_count(),
        }
    }

    /// The port under the driver.
    pub fn port_mut(&mut self) -> &mut T {
        match self {
            Self::Firmata(leg) => leg.board_mut().port_mut(),
            Self::Dynamixel(leg) => leg.bus_mut().port_mut(),
        }
    }
}

impl<T, C> ErrorType for HostBench<T, C> {
    type Error = HostError;
}

impl<T: Read + Write, C: Clock> JointActuator for HostBench<T, C> {
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), HostError> {
        match self {
            Self::Firmata(leg) => Ok(leg.write_angles(angles)?),
            Self::Dynamixel(leg) => Ok(leg.write_angles(angles)?),
        }
    }

    fn write_legs(&mut self, refs: Legs<JointAngles>) -> Result<(), HostError> {
        match self {
            Self::Firmata(leg) => Ok(leg.write_legs(refs)?),
            Self::Dynamixel(leg) => Ok(leg.write_legs(refs)?),
        }
    }

    fn enable_torque(&mut self) -> Result<(), HostError> {
        match self {
            Self::Firmata(leg) => Ok(leg.enable_torque()?),
            Self::Dynamixel(leg) => Ok(leg.enable_torque()?),
        }
    }

    fn release(&mut self) -> Result<(), HostError> {
        match self {
            Self::Firmata(leg) => Ok(JointActuator::release(leg)?),
            Self::Dynamixel(leg) => Ok(JointActuator::release(leg)?),
        }
    }

    fn move_to_safe_pose(&mut self) -> Result<(), HostError> {
        match self {
            Self::Firmata(leg) => Ok(leg.move_to_safe_pose()?),
            Self::Dynamixel(leg) => Ok(leg.move_to_safe_pose()?),
        }
    }
}

impl<T: Read + Write, C: Clock> Sensors for HostBench<T, C> {
    fn read_sample(&mut self) -> Result<SensorSample, HostError> {
        match self {
            Self::Firmata(leg) => Ok(leg.read_sample()?),
            Self::Dynamixel(leg) => Ok(leg.read_sample()?),
        }
    }

    fn read_legs(&mut self) -> Result<BenchSample, HostError> {
        match self {
            Self::Firmata(leg) => Ok(leg.read_legs()?),
            Self::Dynamixel(leg) => Ok(leg.read_legs()?),
        }
    }
}

impl<T: Read + Write, C: Clock> LinkHealth for HostBench<T, C> {
    fn fresh_readings(&self) -> u64 {
        match self {
            Self::Firmata(leg) => leg.fresh_readings(),
            Self::Dynamixel(leg) => leg.fresh_readings(),
        }
    }

    fn garbage(&self) -> u64 {
        match self {
            Self::Firmata(leg) => leg.garbage(),
            Self::Dynamixel(leg) => leg.garbage(),
        }
    }
}
