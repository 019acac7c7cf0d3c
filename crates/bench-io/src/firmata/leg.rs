//! [`FirmataLeg`]: the bench's hobby-servo leg on a StandardFirmata board — the
//! [`JointActuator`] and [`Sensors`] back-end built on [`FirmataBoard`] and a
//! [`Calibration`].

use std::io::{Read, Write};

use super::board::{FirmataBoard, FirmataError};
use crate::ErrorType;
use joints::{Joint, JointAngles};

use crate::actuator::JointActuator;
use crate::calibration::Calibration;
use crate::clock::Clock;
use crate::sensors::{RawSensors, SensorSample, Sensors};

/// A leg of two hobby servos and its sensors on a StandardFirmata board.
///
/// Hobby servos report nothing, so [`SensorSample::joint_angles`] is always `None`.
#[derive(Debug)]
pub struct FirmataLeg<T, C = crate::clock::SystemClock> {
    board: FirmataBoard<T, C>,
    calibration: Calibration,
    last_command: Option<JointAngles>,
    torque: bool,
}

impl<T: Read + Write, C: Clock> FirmataLeg<T, C> {
    /// A leg on a board whose [`handshake`](FirmataBoard::handshake) has succeeded. The
    /// board's wiring should be `calibration.firmata`.
    pub fn new(board: FirmataBoard<T, C>, calibration: Calibration) -> Self {
        Self {
            board,
            calibration,
            last_command: None,
            torque: false,
        }
    }

    /// The board driver.
    pub fn board_mut(&mut self) -> &mut FirmataBoard<T, C> {
        &mut self.board
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The last angles written, if any.
    pub fn last_command(&self) -> Option<JointAngles> {
        self.last_command
    }

    /// Gives the board back.
    pub fn into_board(self) -> FirmataBoard<T, C> {
        self.board
    }

    fn pulses(&self, angles: JointAngles) -> Result<[(u8, u16); 2], FirmataError> {
        let cal = &self.calibration;
        Ok([
            (cal.firmata.hip_pin, cal.pulse_us(Joint::Hip, angles.hip)?),
            (
                cal.firmata.knee_pin,
                cal.pulse_us(Joint::Knee, angles.knee)?,
            ),
        ])
    }
}

impl<T, C> ErrorType for FirmataLeg<T, C> {
    type Error = FirmataError;
}

impl<T: Read + Write, C: Clock> JointActuator for FirmataLeg<T, C> {
    /// Two ANALOG_MESSAGE pulse writes in one serial write. While the servos are released
    /// the angles are only remembered: they become the first pulses of
    /// [`enable_torque`](JointActuator::enable_torque).
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), FirmataError> {
        let pulses = self.pulses(angles)?;
        if self.torque {
            self.board.write_servos_us(&pulses)?;
        }
        self.last_command = Some(angles);
        Ok(())
    }

    /// Attaches both servos (SERVO_CONFIG with the calibrated pulse range), each with the
    /// last commanded angle — or the safe pose if nothing was commanded yet — as its first
    /// pulse.
    fn enable_torque(&mut self) -> Result<(), FirmataError> {
        let target = self
            .last_command
            .unwrap_or(self.calibration.safe_pose.angles());
        let pulses = self.pulses(target)?;
        for (joint, (pin, first)) in Joint::ALL.into_iter().zip(pulses) {
            let servo = self.calibration.firmata.servo(joint);
            self.board
                .attach_servo(pin, servo.min_us, servo.max_us, first)?;
        }
        self.torque = true;
        self.last_command = Some(target);
        Ok(())
    }

    fn release(&mut self) -> Result<(), FirmataError> {
        for joint in Joint::ALL {
            self.board
                .detach_servo(self.calibration.firmata.pin(joint))?;
        }
        self.torque = false;
        Ok(())
    }

    /// Commands the safe pose at once (no ramp: hobby servos move at their own speed), after
    /// enabling torque if needed.
    fn move_to_safe_pose(&mut self) -> Result<(), FirmataError> {
        let pose = self.calibration.safe_pose.angles();
        self.last_command = Some(pose);
        if self.torque {
            self.write_angles(pose)
        } else {
            self.enable_torque()
        }
    }
}

impl<T: Read + Write, C: Clock> Sensors for FirmataLeg<T, C> {
    fn read_sample(&mut self) -> Result<SensorSample, FirmataError> {
        self.board.poll()?;
        let fw = &self.calibration.firmata;
        let read = |channel: u8| {
            self.board
                .analog(channel)
                .ok_or(FirmataError::NoReading { channel })
        };
        let [a, b] = fw.fsr_channels;
        let raw = RawSensors {
            proximity_counts: read(fw.proximity_channel)?,
            foot_counts: [read(a)?, read(b)?],
        };
        Ok(self.calibration.sample(raw, None))
    }
}

impl<T: Read + Write, C: Clock> crate::LinkHealth for FirmataLeg<T, C> {
    /// Analog reports received (every enabled channel reports every sampling interval).
    fn fresh_readings(&self) -> u64 {
        self.board.analog_reports()
    }

    /// Bytes and messages the report parser skipped or rejected.
    fn garbage(&self) -> u64 {
        u64::from(self.board.parser_stats().total())
    }
}
