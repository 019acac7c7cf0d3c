//! Sensing: the [`Sensors`] trait and the [`SensorSample`] it returns.
//!
//! A sample carries every reading twice: raw (ADC counts, and the volts they stand for) and
//! converted through the calibration's sensor curves (metres, newtons). A conversion that fails
//! — an IR reading outside the Sharp sensor's 10–80 cm range, a saturated FSR — does not fail
//! the whole sample: it is kept as a typed [`CurveError`] in that field, so the control loop
//! can decide what to do with it while the other readings stay usable.

use joints::JointAngles;

use crate::curves::CurveError;
use crate::error::ErrorType;

/// How many force-sensing resistors sit under the foot.
pub const FOOT_SENSORS: usize = 2;

/// Raw ADC readings, in counts of the calibration's ADC (0–1023 on an Uno).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RawSensors {
    /// The Sharp IR proximity sensor.
    pub proximity_counts: u16,
    /// The foot's force-sensing resistors, in the order of `firmata.fsr_channels`.
    pub foot_counts: [u16; FOOT_SENSORS],
}

/// One reading of every sensor, raw and converted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSample {
    /// The ADC counts as received.
    pub raw: RawSensors,
    /// The IR sensor's output voltage (V), from the counts.
    pub proximity_volts: f64,
    /// The FSR dividers' output voltages (V), from the counts.
    pub foot_volts: [f64; FOOT_SENSORS],
    /// Distance from the IR sensor to the body (m), or why it could not be converted.
    pub proximity_m: Result<f64, CurveError>,
    /// Force on each FSR (N), or why it could not be converted.
    pub foot_force_n: [Result<f64, CurveError>; FOOT_SENSORS],
    /// Measured joint angles (rad, model convention), where the hardware measures them
    /// (Dynamixel present position). `None` for hobby servos, which report nothing.
    pub joint_angles: Option<JointAngles>,
}

/// Something that reads the bench's sensors: a Firmata board streaming analog channels, or
/// the in-process mock bench.
pub trait Sensors: ErrorType {
    /// Read the newest value of every sensor.
    ///
    /// Back-ends that stream (Firmata) drain what has arrived and return the latest values;
    /// they fail with [`ErrorKind::Timeout`](crate::ErrorKind::Timeout) if a channel has not
    /// reported yet.
    fn read_sample(&mut self) -> Result<SensorSample, Self::Error>;
}

impl<T: Sensors + ?Sized> Sensors for &mut T {
    fn read_sample(&mut self) -> Result<SensorSample, Self::Error> {
        T::read_sample(self)
    }
}
