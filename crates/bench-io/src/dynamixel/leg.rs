//! [`DynamixelLeg`]: the leg on two Dynamixel X-series servos in position mode — a
//! [`JointActuator`] that can also read the joints' measured angles.
//!
//! Dynamixels carry no IR or FSR inputs, so [`Sensors`] reads those from the bench's sensor
//! node on the same bus ([`sensor_node`](super::sensor_node), ID `dynamixel.sensor_id`) and
//! fills [`SensorSample::joint_angles`] from the servos' Present Positions
//! ([`DynamixelLeg::read_angles`]).

use std::io::{Read, Write};

use super::bus::{DynamixelBus, DynamixelError};
use super::sensor_node::{SENSORS, SensorBlock};
use super::{GOAL_POSITION, PRESENT_POSITION, TORQUE_ENABLE};
use crate::ErrorType;
use joints::{Joint, JointAngles};

use crate::actuator::JointActuator;
use crate::calibration::Calibration;
use crate::clock::Clock;
use crate::sensors::{RawSensors, SensorSample, Sensors};

/// Hip and knee Dynamixels on one bus.
#[derive(Debug)]
pub struct DynamixelLeg<T, C = crate::clock::SystemClock> {
    bus: DynamixelBus<T, C>,
    calibration: Calibration,
    last_counter: Option<u16>,
    fresh_samples: u64,
}

impl<T: Read + Write, C: Clock> DynamixelLeg<T, C> {
    /// A leg on `bus`, with IDs and tick offsets from `calibration.dynamixel`.
    pub fn new(bus: DynamixelBus<T, C>, calibration: Calibration) -> Self {
        Self {
            bus,
            calibration,
            last_counter: None,
            fresh_samples: 0,
        }
    }

    /// How many new sensor-node samples [`Sensors::read_sample`] has seen (the node's counter
    /// moved): a value that stops growing means the node has stopped sampling.
    pub fn fresh_samples(&self) -> u64 {
        self.fresh_samples
    }

    /// Reads the sensor node's counts and counter (one READ of eight bytes).
    pub fn read_sensor_block(&mut self) -> Result<SensorBlock, DynamixelError> {
        let mut buf = [0u8; 8];
        let id = self.calibration.dynamixel.sensor_id;
        self.bus.read(id, SENSORS.address, &mut buf)?;
        let block = SensorBlock::from_bytes(buf);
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

    fn ids(&self) -> [u8; 2] {
        Joint::ALL.map(|j| self.calibration.dynamixel.id(j))
    }

    fn set_torque(&mut self, on: bool) -> Result<(), DynamixelError> {
        let value = [u8::from(on)];
        let [hip, knee] = self.ids();
        self.bus.sync_write(
            TORQUE_ENABLE.address,
            TORQUE_ENABLE.size,
            &[(hip, &value), (knee, &value)],
        )
    }

    /// Reads both Present Positions with one SYNC READ and converts them to joint angles.
    pub fn read_angles(&mut self) -> Result<JointAngles, DynamixelError> {
        let ids = self.ids();
        let mut buf = [0u8; 8];
        self.bus.sync_read(
            PRESENT_POSITION.address,
            PRESENT_POSITION.size,
            &ids,
            &mut buf,
        )?;
        let [h0, h1, h2, h3, k0, k1, k2, k3] = buf;
        let hip = i32::from_le_bytes([h0, h1, h2, h3]);
        let knee = i32::from_le_bytes([k0, k1, k2, k3]);
        Ok(JointAngles {
            hip: self.calibration.angle_from_ticks(Joint::Hip, hip),
            knee: self.calibration.angle_from_ticks(Joint::Knee, knee),
        })
    }
}

impl<T, C> ErrorType for DynamixelLeg<T, C> {
    type Error = DynamixelError;
}

impl<T: Read + Write, C: Clock> JointActuator for DynamixelLeg<T, C> {
    /// One SYNC WRITE of both Goal Positions.
    fn write_angles(&mut self, angles: JointAngles) -> Result<(), DynamixelError> {
        let hip = self
            .calibration
            .ticks(Joint::Hip, angles.hip)?
            .to_le_bytes();
        let knee = self
            .calibration
            .ticks(Joint::Knee, angles.knee)?
            .to_le_bytes();
        let [hip_id, knee_id] = self.ids();
        self.bus.sync_write(
            GOAL_POSITION.address,
            GOAL_POSITION.size,
            &[(hip_id, &hip), (knee_id, &knee)],
        )
    }

    /// Torque Enable = 1 on both servos (one SYNC WRITE). They hold their present position
    /// until the first goal arrives.
    fn enable_torque(&mut self) -> Result<(), DynamixelError> {
        self.set_torque(true)
    }

    /// Torque Enable = 0 on both servos.
    fn release(&mut self) -> Result<(), DynamixelError> {
        self.set_torque(false)
    }

    /// Enables torque and writes the safe pose as the goal (the servos move at their profile
    /// velocity; 0 = as fast as they can).
    fn move_to_safe_pose(&mut self) -> Result<(), DynamixelError> {
        self.set_torque(true)?;
        self.write_angles(self.calibration.safe_pose.angles())
    }
}

impl<T: Read + Write, C: Clock> Sensors for DynamixelLeg<T, C> {
    /// One SYNC READ of both Present Positions, then one READ of the sensor node.
    fn read_sample(&mut self) -> Result<SensorSample, DynamixelError> {
        let angles = self.read_angles()?;
        let block = self.read_sensor_block()?;
        let raw = RawSensors {
            proximity_counts: block.proximity,
            foot_counts: block.fsr,
        };
        Ok(self.calibration.sample(raw, Some(angles)))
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
