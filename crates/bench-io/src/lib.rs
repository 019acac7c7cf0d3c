#![doc = include_str!("../README.md")]
#![no_std]

#[cfg(feature = "std")]
extern crate std;

mod actuator;
mod calibration;
mod clock;
pub mod controller;
mod curves;
mod device;
#[cfg(feature = "mock")]
pub mod emulator;
mod error;
#[cfg(feature = "std")]
pub mod host;
mod legs;
#[cfg(feature = "mock")]
pub mod mock;
#[cfg(feature = "std")]
pub mod reset;
#[cfg(feature = "std")]
mod scripted;
mod sensors;
#[cfg(feature = "std")]
mod stream;
mod window;
mod wire;

pub mod dynamixel;
pub mod firmata;

pub use actuator::JointActuator;
pub use calibration::{
    AngleError, Calibration, CalibrationError, Direction, DynamixelCalibration, DynamixelLegWiring,
    FeedbackCalibration, FirmataCalibration, FirmataLegWiring, JointCalibration, LegCalibration,
    NOMINAL_BODY_WEIGHT_N, Protocol, ProtocolSection, RailCalibration, SafePose, ServoPulse,
};
#[cfg(feature = "std")]
pub use clock::SystemClock;
pub use clock::{Clock, ManualClock};
pub use curves::{Adc, CurveError, FsrCurve, SharpCurve};
pub use device::{Bench, LinkHealth};
pub use error::{Error, ErrorKind, ErrorType};
pub use joints::{Joint, JointAngles, Joints};
pub use legs::{LegId, Legs, MAX_LEGS};
#[cfg(feature = "std")]
pub use scripted::{ScriptError, ScriptedStream, Transaction};
pub use sensors::{BenchSample, FOOT_SENSORS, LegSample, RawSensors, SensorSample, Sensors};
pub use window::{EdgeReached, EdgeStop, IrWindow};
pub use wire::EncodeError;
