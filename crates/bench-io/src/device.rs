//! The whole bench as generic code sees it: [`LinkHealth`] (is fresh data arriving, are
//! bytes breaking the protocol) and [`Bench`], the three traits together.
//!
//! A control loop written over [`Bench`] runs on every back-end: the Firmata and Dynamixel
//! host drivers and the mock bench implement all three traits. A new protocol is its driver
//! implementing [`JointActuator`], [`Sensors`] and [`LinkHealth`], plus its calibration
//! section ([`ProtocolSection`](crate::ProtocolSection)).

use crate::actuator::JointActuator;
use crate::sensors::Sensors;

/// Counters of a link's health, for the control loop's watchdogs. Both only ever grow; the
/// loop compares them from cycle to cycle.
pub trait LinkHealth {
    /// A count that grows with every fresh sensor reading the device has delivered (analog
    /// reports on Firmata, a moved sample counter on the Dynamixel sensor node, physics
    /// steps on the mock). A count that stops growing means the device stopped sampling or
    /// answering, even if [`Sensors::read_sample`] still returns the last values.
    fn fresh_readings(&self) -> u64;

    /// A count that grows with every byte or frame received that broke the protocol (bytes
    /// skipped while resynchronising, bad checksums). `0` for a device that cannot receive
    /// garbage.
    fn garbage(&self) -> u64;
}

impl<T: LinkHealth + ?Sized> LinkHealth for &mut T {
    fn fresh_readings(&self) -> u64 {
        T::fresh_readings(self)
    }

    fn garbage(&self) -> u64 {
        T::garbage(self)
    }
}

/// A whole bench: joints to drive, sensors to read and a link to watch. Implemented for
/// everything that implements the three traits.
pub trait Bench: JointActuator + Sensors + LinkHealth {}

impl<T: JointActuator + Sensors + LinkHealth + ?Sized> Bench for T {}
