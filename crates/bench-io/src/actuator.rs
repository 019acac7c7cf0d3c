//! Joint actuation: the [`JointActuator`] trait and the [`JointAngles`] it takes (the
//! `joints` crate's `Joints<f64>`, the type the model's angles have).
//!
//! Angles are in radians in the model's convention (`docs/model.md`):
//! the hip angle `theta2` is the thigh's angle from the downward vertical, positive forward;
//! the knee angle `theta3` is the flexion, `0` for a straight leg. Turning those into servo
//! pulses or Dynamixel ticks is the back-end's job, through the [`Calibration`](crate::Calibration).

use joints::JointAngles;

use crate::error::ErrorType;

/// Something that moves the hip and knee: hobby servos on a Firmata board, Dynamixel servos,
/// or the in-process mock bench.
///
/// Every method is fallible: a serial write can time out, a command can be outside the
/// calibrated joint limits ([`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange)).
/// Back-ends check the angle limits but do not rate-limit: the
/// [`Controller`](crate::controller::Controller) applies
/// [`JointCalibration::limit`](crate::JointCalibration::limit) to every reference it emits.
pub trait JointActuator: ErrorType {
    /// Command both joint angles (rad, model convention).
    ///
    /// Returns an [`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange) error, and sends
    /// nothing, when an angle is not finite or is outside its calibrated limits.
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), Self::Error>;

    /// Turn holding torque on: hobby servos get their pulses again, Dynamixels get Torque
    /// Enable = 1. Call before the first [`write_angles`](Self::write_angles).
    fn enable_torque(&mut self) -> Result<(), Self::Error>;

    /// Release the joints: stop driving them so the leg goes limp (hobby servos get no more
    /// pulses, Dynamixels get Torque Enable = 0).
    fn release(&mut self) -> Result<(), Self::Error>;

    /// Drive the joints to the calibration's safe pose (foot lifted, see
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
