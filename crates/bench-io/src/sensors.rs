//! Sensing: the [`Sensors`] trait and the [`SensorSample`] it returns.
//!
//! A sample carries every reading twice: raw (ADC counts, and the volts they stand for) and
//! converted through the calibration's sensor curves (metres, newtons). A conversion that fails
//! — an IR reading outside the Sharp sensor's 10–80 cm range, a saturated FSR — does not fail
//! the whole sample: it is kept as a typed [`CurveError`] in that field, so the control loop
//! can decide what to do with it while the other readings stay usable.
//!
//! A [`SensorSample`] is the IR and the first leg's foot and angles: all of a one-leg bench.
//! A two-leg bench's reading adds the second leg's [`LegSample`] ([`BenchSample`],
//! [`Sensors::read_legs`]).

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

impl SensorSample {
    /// The first leg's part of the sample: its FSRs and measured angles.
    pub fn leg(&self) -> LegSample {
        LegSample {
            foot_counts: self.raw.foot_counts,
            foot_volts: self.foot_volts,
            foot_force_n: self.foot_force_n,
            joint_angles: self.joint_angles,
        }
    }
}

/// One leg's foot sensors and measured angles, raw and converted: a two-leg bench's second
/// leg in a [`BenchSample`] (the IR, one per bench, is in the [`SensorSample`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSample {
    /// The FSRs' ADC counts, in the order of the leg's `fsr_channels`.
    pub foot_counts: [u16; FOOT_SENSORS],
    /// The FSR dividers' output voltages (V).
    pub foot_volts: [f64; FOOT_SENSORS],
    /// Force on each FSR (N), or why it could not be converted.
    pub foot_force_n: [Result<f64, CurveError>; FOOT_SENSORS],
    /// Measured joint angles (rad), where the hardware measures them (Dynamixel).
    pub joint_angles: Option<JointAngles>,
}

/// One reading of a whole bench: the [`SensorSample`] (the IR and the first leg) and, on a
/// two-leg bench, the second leg's [`LegSample`], taken together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchSample {
    /// The IR and the first leg.
    pub sample: SensorSample,
    /// The second leg (`None` on a one-leg bench).
    pub second: Option<LegSample>,
}

/// Something that reads the bench's sensors: a Firmata board streaming analog channels, or
/// the in-process mock bench.
pub trait Sensors: ErrorType {
    /// Read the newest value of every sensor (on a two-leg bench: the IR and the first leg's;
    /// [`read_legs`](Self::read_legs) reads both legs).
    ///
    /// Back-ends that stream (Firmata) drain what has arrived and return the latest values;
    /// they fail with [`ErrorKind::Timeout`](crate::ErrorKind::Timeout) if a channel has not
    /// reported yet.
    fn read_sample(&mut self) -> Result<SensorSample, Self::Error>;

    /// Read every sensor of every leg in one go: [`read_sample`](Self::read_sample)'s values
    /// and, on a two-leg bench, the second leg's FSRs and angles from the same reading. The
    /// default is a one-leg bench's.
    fn read_legs(&mut self) -> Result<BenchSample, Self::Error> {
        Ok(BenchSample {
            sample: self.read_sample()?,
            second: None,
        })
    }
}

impl<T: Sensors + ?Sized> Sensors for &mut T {
    fn read_sample(&mut self) -> Result<SensorSample, Self::Error> {
        T::read_sample(self)
    }

    fn read_legs(&mut self) -> Result<BenchSample, Self::Error> {
        T::read_legs(self)
    }
}
