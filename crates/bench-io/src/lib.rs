#![doc = include_str!("../README.md")]
#![no_std]

#[cfg(feature = "std")]
extern crate std;

mod actuator;
mod calibration;
mod curves;
mod error;
mod sensors;
mod wire;

pub mod dynamixel;
pub mod firmata;

pub use actuator::{Joint, JointActuator, JointAngles};
pub use calibration::{
    AngleError, Calibration, CalibrationError, Direction, DynamixelCalibration, FirmataCalibration,
    JointCalibration, SafePose, ServoPulse,
};
pub use curves::{Adc, CurveError, FsrCurve, SharpCurve};
pub use error::{Error, ErrorKind, ErrorType};
pub use sensors::{FOOT_SENSORS, RawSensors, SensorSample, Sensors};
pub use wire::EncodeError;
