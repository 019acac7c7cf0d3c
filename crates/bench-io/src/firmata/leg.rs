//! [`FirmataLeg`]: the bench's hobby-servo leg (or two legs) on a StandardFirmata board —
//! the [`JointActuator`] and [`Sensors`] back-end built on [`FirmataBoard`] and a
//! [`Calibration`].

use std::io::{Read, Write};

use super::board::{FirmataBoard, FirmataError};
use crate::ErrorType;
use joints::{Joint, JointAngles};

use crate::actuator::JointActuator;
use crate::calibration::Calibration;
use crate::clock::Clock;
use crate::legs::{LegId, Legs};
use crate::sensors::{BenchSample, RawSensors, SensorSample, Sensors};

/// A leg of two hobby servos and its sensors on a StandardFirmata board — or two legs, four
/// servos, when the board drives a second leg ([`FirmataBoard::with_second_leg`]).
///
/// Hobby servos report nothing, so [`SensorSample::joint_angles`] is always `None`.
#[derive(Debug)]
pub struct FirmataLeg<T, C = crate::clock::SystemClock> {
    board: FirmataBoard<T, C>,
    calibration: Calibration,
    last_command: Option<Legs<JointAngles>>,
    torque: bool,
}

impl<T: Read + Write, C: Clock> FirmataLeg<T, C> {
    /// The bench's legs on a board whose [`handshake`](FirmataBoard::handshake) has
    /// succeeded: one, or two if the board drives a second leg. The board's wiring should be
    /// `calibration.firmata`.
    pub fn new(board: FirmataBoard<T, C>, calibration: Calibration) -> Self {
        Self {
            board,
            calibration,
            last_command: None,
            torque: false,
        }
    }

    /// How many legs (1 or 2).
    pub fn leg_count(&self) -> usize {
        self.board.leg_count()
    }

    /// The legs the bench has, each with `f`'s value.
    fn legs<U>(&self, mut f: impl FnMut(LegId) -> U) -> Legs<U> {
        Legs {
            first: f(LegId::First),
            second: (self.leg_count() > 1).then(|| f(LegId::Second)),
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

    /// The last angles written to the first leg, if any.
    pub fn last_command(&self) -> Option<JointAngles> {
        self.last_command.map(|l| l.first)
    }

    /// Gives the board back.
    pub fn into_board(self) -> FirmataBoard<T, C> {
        self.board
    }

    /// The `(pin, µs)` of a leg's hip and knee.
    fn pulses(&self, leg: LegId, angles: JointAngles) -> Result<[(u8, u16); 2], FirmataError> {
        let cal = &self.calibration;
        let wiring = cal.firmata.wiring(leg);
        Ok([
            (
                wiring.hip_pin,
                cal.leg_pulse_us(leg, Joint::Hip, angles.hip)?,
            ),
            (
                wiring.knee_pin,
                cal.leg_pulse_us(leg, Joint::Knee, angles.knee)?,
            ),
        ])
    }

    /// Every leg's `(pin, µs)`, the first leg's first; all checked before any is sent.
    fn leg_pulses(&self, refs: Legs<JointAngles>) -> Result<([(u8, u16); 4], usize), FirmataError> {
        if refs.second.is_some() && self.leg_count() < 2 {
            return Err(FirmataError::NoSecondLeg);
        }
        let [a, b] = self.pulses(LegId::First, refs.first)?;
        match refs.second {
            None => Ok(([a, b, a, b], 2)),
            Some(second) => {
                let [c, d] = self.pulses(LegId::Second, second)?;
                Ok(([a, b, c, d], 4))
            }
        }
    }

    /// Every leg's last command, the first leg's replaced by `first`.
    fn with_first(&self, first: JointAngles) -> Legs<JointAngles> {
        let safe = self.legs(|leg| self.calibration.leg(leg).safe_pose.angles());
        let previous = self.last_command.unwrap_or(safe);
        Legs {
            first,
            second: previous.second,
        }
    }
}

impl<T, C> ErrorType for FirmataLeg<T, C> {
    type Error = FirmataError;
}

impl<T: Read + Write, C: Clock> JointActuator for FirmataLeg<T, C> {
    /// Two ANALOG_MESSAGE pulse writes in one serial write (the first leg's). While the
    /// servos are released the angles are only remembered: they become the first pulses of
    /// [`enable_torque`](JointActuator::enable_torque).
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), FirmataError> {
        let pulses = self.pulses(LegId::First, angles)?;
        if self.torque {
            self.board.write_servos_us(&pulses)?;
        }
        self.last_command = Some(self.with_first(angles));
        Ok(())
    }

    /// Every leg's ANALOG_MESSAGE pulse writes in one serial write (four on a two-leg bench),
    /// or remembered while released, as [`write_angles`](JointActuator::write_angles).
    fn write_legs(&mut self, refs: Legs<JointAngles>) -> Result<(), FirmataError> {
        let (pulses, n) = self.leg_pulses(refs)?;
        if self.torque {
            self.board
                .write_servos_us(pulses.get(..n).unwrap_or_default())?;
        }
        self.last_command = Some(match refs.second {
            Some(_) => refs,
            None => self.with_first(refs.first),
        });
        Ok(())
    }

    /// Attaches every leg's servos (SERVO_CONFIG with the calibrated pulse range), the
    /// first leg's first, each with the last commanded angle — or its leg's safe pose if
    /// nothing was commanded yet — as its first pulse.
    fn enable_torque(&mut self) -> Result<(), FirmataError> {
        let safe = self.legs(|leg| self.calibration.leg(leg).safe_pose.angles());
        let target = self.last_command.unwrap_or(safe);
        for (leg, angles) in target.iter() {
            let pulses = self.pulses(leg, *angles)?;
            let wiring = self.calibration.firmata.wiring(leg);
            for (joint, (pin, first)) in Joint::ALL.into_iter().zip(pulses) {
                let servo = wiring.servo(joint);
                self.board
                    .attach_servo(pin, servo.min_us, servo.max_us, first)?;
            }
        }
        self.torque = true;
        self.last_command = Some(target);
        Ok(())
    }

    /// Detaches every leg's servos, the first leg's first.
    fn release(&mut self) -> Result<(), FirmataError> {
        let pins = self.legs(|leg| self.calibration.firmata.wiring(leg));
        for (_, wiring) in pins.iter() {
            for joint in Joint::ALL {
                self.board.detach_servo(wiring.pin(joint))?;
            }
        }
        self.torque = false;
        Ok(())
    }

    /// Commands every leg's safe pose at once (no ramp: hobby servos move at their own
    /// speed), after enabling torque if needed.
    fn move_to_safe_pose(&mut self) -> Result<(), FirmataError> {
        let pose = self.legs(|leg| self.calibration.leg(leg).safe_pose.angles());
        self.last_command = Some(pose);
        if self.torque {
            self.write_legs(pose)
        } else {
            self.enable_torque()
        }
    }
}

impl<T: Read + Write, C: Clock> FirmataLeg<T, C> {
    /// The newest value of a channel.
    fn channel(&self, channel: u8) -> Result<u16, FirmataError> {
        self.board
            .analog(channel)
            .ok_or(FirmataError::NoReading { channel })
    }

    /// The IR and the first leg's FSRs, from what has been polled.
    fn first_sample(&self) -> Result<SensorSample, FirmataError> {
        let fw = &self.calibration.firmata;
        let [a, b] = fw.fsr_channels;
        let raw = RawSensors {
            proximity_counts: self.channel(fw.proximity_channel)?,
            foot_counts: [self.channel(a)?, self.channel(b)?],
        };
        Ok(self.calibration.sample(raw, None))
    }
}

impl<T: Read + Write, C: Clock> Sensors for FirmataLeg<T, C> {
    fn read_sample(&mut self) -> Result<SensorSample, FirmataError> {
        self.board.poll()?;
        self.first_sample()
    }

    /// One poll, then the IR's and every leg's FSR channels.
    fn read_legs(&mut self) -> Result<BenchSample, FirmataError> {
        self.board.poll()?;
        let sample = self.first_sample()?;
        let second = if self.leg_count() > 1 {
            let [c, d] = self.calibration.firmata.leg2.fsr_channels;
            let counts = [self.channel(c)?, self.channel(d)?];
            Some(self.calibration.leg_sample(counts, None))
        } else {
            None
        };
        Ok(BenchSample { sample, second })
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
