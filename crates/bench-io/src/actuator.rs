//! Joint actuation: the [`JointActuator`] trait and the [`JointAngles`] it takes (the
//! `joints` crate's `Joints<f64>`, the type the model's angles have).
//!
//! Angles are in radians in the model's convention (`docs/model.md`):
//! the hip angle `theta2` is the thigh's angle from the downward vertical, positive forward;
//! the knee angle `theta3` is the flexion, `0` for a straight leg. Turning those into servo
//! pulses or Dynamixel ticks is the back-end's job, through the [`Calibration`](crate::Calibration).

use joints::JointAngles;

use crate::error::ErrorType;
use crate::legs::Legs;

/// Something that moves the hip and knee of each leg: hobby servos on a Firmata board,
/// Dynamixel servos, or the in-process mock bench.
///
/// Every method is fallible: a serial write can time out, a command can be outside the
/// calibrated joint limits ([`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange)).
/// Back-ends check the angle limits but do not rate-limit: the
/// [`Controller`](crate::controller::Controller) applies
/// [`JointCalibration::limit`](crate::JointCalibration::limit) to every reference it emits.
pub trait JointActuator: ErrorType {
    /// Command both joint angles (rad, model convention) of the first leg (on a two-leg
    /// bench the second keeps its command; [`write_legs`](Self::write_legs) commands both).
    ///
    /// Returns an [`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange) error, and sends
    /// nothing, when an angle is not finite or is outside its calibrated limits.
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), Self::Error>;

    /// Command every leg's joint angles at once, in one serial write where the protocol
    /// allows (four pulses in one Firmata write, one Dynamixel SYNC WRITE of four goals).
    /// With `refs.second` absent it is [`write_angles`](Self::write_angles) of the first leg.
    ///
    /// Returns an [`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange) error, and sends
    /// nothing, when an angle is not finite or outside its limits, or when `refs.second` is
    /// given to a one-leg bench.
    fn write_legs(&mut self, refs: Legs<JointAngles>) -> Result<(), Self::Error>;

    /// Turn holding torque on, every leg's: hobby servos get their pulses again, Dynamixels get Torque
    /// Enable = 1. Call before the first [`write_angles`](Self::write_angles).
    fn enable_torque(&mut self) -> Result<(), Self::Error>;

    /// Release every leg's joints: stop driving them so the leg goes limp (hobby servos get no more
    /// pulses, Dynamixels get Torque Enable = 0).
    fn release(&mut self) -> Result<(), Self::Error>;

    /// Drive every leg's joints to its calibrated safe pose (foot lifted, see
    /// [`Calibration::safe_pose`](crate::Calibration::safe_pose)) at once, with no rate
    /// limit: for tools and tests. The controller never calls it; its safe stop is a
    /// rate-limited ramp of [`write_angles`](Self::write_angles), or a
    /// [`release`](Self::release).
    fn move_to_safe_pose(&mut self) -> Result<(), Self::Error>;
}

impl<T: JointActuator + ?Sized> JointActuator for &mut T {
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), Self::Error> {
        T::write_angles(self, angles)
    }

    fn write_legs(&mut self, refs: Legs<JointAngles>) -> Result<(), Self::Error> {
        T::write_legs(self, refs)
    }

    fn enable_torque(&mut self) -> Result<(), Self::Error> {
        T::enable_torque(self)
    }

    fn release(&mut self) -> Result<(), Self::Error> {
        T::release(self)
    }

    fn move_to_safe_pose(&mut self) -> Result<(), Self::Error> {
        T::move_to_safe_pose(self)
    }
}
