//! [`DynamixelLeg`]: the leg on two Dynamixel X-series servos in position mode (or two legs
//! on four, [`DynamixelLeg::two_legs`]) — a [`JointActuator`] that can also read the joints'
//! measured angles.
//!
//! Dynamixels carry no IR or FSR inputs, so [`Sensors`] reads those from the bench's sensor
//! node on the same bus ([`sensor_node`](super::sensor_node), ID `dynamixel.sensor_id`) and
//! fills [`SensorSample::joint_angles`] from the servos' Present Positions
//! ([`DynamixelLeg::read_angles`]). Every transaction covers every servo at once: one SYNC
//! WRITE of the goals (IDs 1–4 on a two-leg bench), one SYNC READ of the positions, one READ
//! of the sensor node (eight bytes, or twelve with the second leg's FSRs).

use std::io::{Read, Write};

use super::bus::{DynamixelBus, DynamixelError};
use super::sensor_node::{SENSORS, SENSORS_TWO_LEGS, SensorBlock};
use super::{GOAL_POSITION, PRESENT_POSITION, TORQUE_ENABLE};
use crate::ErrorType;
use joints::{Joint, JointAngles};

use crate::actuator::JointActuator;
use crate::calibration::Calibration;
use crate::clock::Clock;
use crate::legs::{LegId, Legs};
use crate::sensors::{BenchSample, RawSensors, SensorSample, Sensors};

/// Hip and knee Dynamixels on one bus — of one leg, or of two.
#[derive(Debug)]
pub struct DynamixelLeg<T, C = crate::clock::SystemClock> {
    bus: DynamixelBus<T, C>,
    calibration: Calibration,
    second_leg: bool,
    last_counter: Option<u16>,
    fresh_samples: u64,
}

/// The most servos on the bus: two legs' hips and knees.
const MAX_SERVOS: usize = 4;

impl<T: Read + Write, C: Clock> DynamixelLeg<T, C> {
    /// A leg on `bus`, with IDs and tick offsets from `calibration.dynamixel`.
    pub fn new(bus: DynamixelBus<T, C>, calibration: Calibration) -> Self {
        Self {
            bus,
            calibration,
            second_leg: false,
            last_counter: None,
            fresh_samples: 0,
        }
    }

    /// Two legs on `bus`: the first leg's servos and the second's (`dynamixel.leg2`), and
    /// the sensor node's second FSR pair.
    pub fn two_legs(bus: DynamixelBus<T, C>, calibration: Calibration) -> Self {
        Self {
            second_leg: true,
            ..Self::new(bus, calibration)
        }
    }

    /// How many legs (1 or 2).
    pub fn leg_count(&self) -> usize {
        if self.second_leg { 2 } else { 1 }
    }

    /// How many new sensor-node samples [`Sensors::read_sample`] has seen (the node's counter
    /// moved): a value that stops growing means the node has stopped sampling.
    pub fn fresh_samples(&self) -> u64 {
        self.fresh_samples
    }

    /// Reads the sensor node's counts and counter (one READ of eight bytes, or of twelve
    /// with the second leg's FSRs).
    pub fn read_sensor_block(&mut self) -> Result<SensorBlock, DynamixelError> {
        let id = self.calibration.dynamixel.sensor_id;
        let block = if self.second_leg {
            let mut buf = [0u8; SENSORS_TWO_LEGS.size as usize];
            self.bus.read(id, SENSORS_TWO_LEGS.address, &mut buf)?;
            SensorBlock::from_bytes_two_legs(buf)
        } else {
            let mut buf = [0u8; SENSORS.size as usize];
            self.bus.read(id, SENSORS.address, &mut buf)?;
            SensorBlock::from_bytes(buf)
        };
        if self.last_counter != Some(block.counter) {
            self.fresh_samples = self.fresh_samples.saturating_add(1);
            self.last_counter = Some(block.counter);
        }
        Ok(block)
    }

    /// The bus driver.
    pub fn bus_mut(&mut self) -> &mut DynamixelBus<T, C> {
        &mut self.bus
    }

    /// Gives the bus back.
    pub fn into_bus(self) -> DynamixelBus<T, C> {
        self.bus
    }

    /// Every servo's ID, the first leg's hip and knee first; how many there are.
    fn ids(&self) -> ([u8; MAX_SERVOS], usize) {
        let dx = &self.calibration.dynamixel;
        let ids = [dx.hip_id, dx.knee_id, dx.leg2.hip_id, dx.leg2.knee_id];
        (ids, 2 * self.leg_count())
    }

    fn set_torque(&mut self, on: bool) -> Result<(), DynamixelError> {
        let value = [u8::from(on)];
        let (ids, n) = self.ids();
        let entries = ids.map(|id| (id, &value[..]));
        self.bus.sync_write(
            TORQUE_ENABLE.address,
            TORQUE_ENABLE.size,
            entries.get(..n).unwrap_or_default(),
        )
    }

    /// Reads every leg's Present Positions with one SYNC READ and converts them to joint
    /// angles.
    pub fn read_leg_angles(&mut self) -> Result<Legs<JointAngles>, DynamixelError> {
        let (ids, n) = self.ids();
        let mut buf = [0u8; 4 * MAX_SERVOS];
        self.bus.sync_read(
            PRESENT_POSITION.address,
            PRESENT_POSITION.size,
            ids.get(..n).unwrap_or_default(),
            buf.get_mut(..4 * n).unwrap_or_default(),
        )?;
        let ticks = |i: usize| {
            let mut b = [0u8; 4];
            b.copy_from_slice(buf.get(4 * i..4 * i + 4).unwrap_or(&[0; 4]));
            i32::from_le_bytes(b)
        };
        let cal = &self.calibration;
        let angles = |leg: LegId| {
            let i = 2 * leg.index();
            JointAngles {
                hip: cal.leg_angle_from_ticks(leg, Joint::Hip, ticks(i)),
                knee: cal.leg_angle_from_ticks(leg, Joint::Knee, ticks(i + 1)),
            }
        };
        Ok(Legs {
            first: angles(LegId::First),
            second: self.second_leg.then(|| angles(LegId::Second)),
        })
    }

    /// Reads the first leg's Present Positions (every leg's, with one SYNC READ) and
    /// converts them to joint angles.
    pub fn read_angles(&mut self) -> Result<JointAngles, DynamixelError> {
        Ok(self.read_leg_angles()?.first)
    }

    /// A leg's two goal positions, little-endian, checked against its limits.
    fn goals(&self, leg: LegId, angles: JointAngles) -> Result<[[u8; 4]; 2], DynamixelError> {
        let cal = &self.calibration;
        Ok([
            cal.leg_ticks(leg, Joint::Hip, angles.hip)?.to_le_bytes(),
            cal.leg_ticks(leg, Joint::Knee, angles.knee)?.to_le_bytes(),
        ])
    }
}

impl<T, C> ErrorType for DynamixelLeg<T, C> {
    type Error = DynamixelError;
}

impl<T: Read + Write, C: Clock> JointActuator for DynamixelLeg<T, C> {
    /// One SYNC WRITE of the first leg's two Goal Positions.
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), DynamixelError> {
        let [hip, knee] = self.goals(LegId::First, angles)?;
        let dx = &self.calibration.dynamixel;
        let (hip_id, knee_id) = (dx.hip_id, dx.knee_id);
        self.bus.sync_write(
            GOAL_POSITION.address,
            GOAL_POSITION.size,
            &[(hip_id, &hip), (knee_id, &knee)],
        )
    }

    /// One SYNC WRITE of every leg's Goal Positions (IDs 1–4 on the stock two-leg bench).
    fn write_legs(&mut self, refs: Legs<JointAngles>) -> Result<(), DynamixelError> {
        let Some(second) = refs.second else {
            return self.write_angles(refs.first);
        };
        if !self.second_leg {
            return Err(DynamixelError::NoSecondLeg);
        }
        let [hip, knee] = self.goals(LegId::First, refs.first)?;
        let [hip2, knee2] = self.goals(LegId::Second, second)?;
        let (ids, _) = self.ids();
        let [a, b, c, d] = ids;
        self.bus.sync_write(
            GOAL_POSITION.address,
            GOAL_POSITION.size,
            &[(a, &hip), (b, &knee), (c, &hip2), (d, &knee2)],
        )
    }

    /// Torque Enable = 1 on every servo (one SYNC WRITE). They hold their present position
    /// until the first goal arrives.
    fn enable_torque(&mut self) -> Result<(), DynamixelError> {
        self.set_torque(true)
    }

    /// Torque Enable = 0 on every servo.
    fn release(&mut self) -> Result<(), DynamixelError> {
        self.set_torque(false)
    }

    /// Enables torque and writes every leg's safe pose as the goal (the servos move at their
    /// profile velocity; 0 = as fast as they can).
    fn move_to_safe_pose(&mut self) -> Result<(), DynamixelError> {
        self.set_torque(true)?;
        let cal = &self.calibration;
        let safe = Legs {
            first: cal.safe_pose.angles(),
            second: self.second_leg.then(|| cal.leg2.safe_pose.angles()),
        };
        self.write_legs(safe)
    }
}

impl<T: Read + Write, C: Clock> Sensors for DynamixelLeg<T, C> {
    /// One SYNC READ of the Present Positions, then one READ of the sensor node.
    fn read_sample(&mut self) -> Result<SensorSample, DynamixelError> {
        Ok(self.read_legs()?.sample)
    }

    /// One SYNC READ of every Present Position, then one READ of the sensor node.
    fn read_legs(&mut self) -> Result<BenchSample, DynamixelError> {
        let angles = self.read_leg_angles()?;
        let block = self.read_sensor_block()?;
        let raw = RawSensors {
            proximity_counts: block.proximity,
            foot_counts: block.fsr,
        };
        let sample = self.calibration.sample(raw, Some(angles.first));
        let second = angles
            .second
            .map(|a| self.calibration.leg_sample(block.second_fsr, Some(a)));
        Ok(BenchSample { sample, second })
    }
}

impl<T: Read + Write, C: Clock> crate::LinkHealth for DynamixelLeg<T, C> {
    /// Sensor-node samples seen with a new counter ([`DynamixelLeg::fresh_samples`]).
    fn fresh_readings(&self) -> u64 {
        self.fresh_samples
    }

    /// Bytes the status parser skipped and packets it rejected.
    fn garbage(&self) -> u64 {
        u64::from(self.bus.parser_stats().total())
    }
}
