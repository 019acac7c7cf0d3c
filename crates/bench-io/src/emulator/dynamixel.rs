//! [`DynamixelEmulator`]: the bench's Dynamixel bus — two XL430-W250 servos (IDs
//! `dynamixel.hip_id`, `dynamixel.knee_id`; on a two-leg bench two more, `dynamixel.leg2`'s)
//! and the sensor node (`dynamixel.sensor_id`, see
//! [`sensor_node`](crate::dynamixel::sensor_node), its second FSR pair the second leg's) — on
//! a [`MockBench`].
//!
//! Each device has a 256-byte control table. It answers PING (also broadcast, in ID order),
//! READ, WRITE, SYNC READ (in the order of the request), SYNC WRITE, REBOOT and FACTORY
//! RESET; any other instruction gets an Instruction error. Errors are the servo's own:
//! a read or write past the table is a Data Length error, an EEPROM write (below 64) with
//! torque on or a write to a read-only item is an Access error. Broadcast instructions other
//! than PING, SYNC READ never answer.
//!
//! Torque Enable (64) and Goal Position (116, clamped to the position limits) drive the
//! bench's servos; Present Position (132) reads the leg's actual angles through the
//! calibration. The sensor node samples the bench's sensors every 2 ms and bumps its counter.

use core::time::Duration;
use std::vec::Vec;

use super::Emulator;
use crate::legs::LegId;
use joints::Joint;

use crate::dynamixel::sensor_node::{self, SensorBlock};
use crate::dynamixel::{
    BAUD_RATE, BROADCAST_ID, FIRMWARE_VERSION, GOAL_POSITION, ID, Instruction, InstructionParser,
    MAX_POSITION_LIMIT, MAX_POSITION_TICK, MIN_POSITION_LIMIT, MODEL_NUMBER, OPERATING_MODE,
    PRESENT_POSITION, PROTOCOL_TYPE, RETURN_DELAY_TIME, Register, STATUS_RETURN_LEVEL, StatusError,
    TORQUE_ENABLE, baud_code, encode_status, model, operating_mode, radians_to_ticks,
};
use crate::mock::MockBench;

const TABLE: usize = 256;
/// Error codes of the status ERR byte.
const ERR_INSTRUCTION: StatusError = StatusError(2);
const ERR_DATA_LENGTH: StatusError = StatusError(5);
const ERR_ACCESS: StatusError = StatusError(7);
/// Where the RAM area starts (items below are EEPROM).
const RAM_START: usize = 64;
/// The sensor node's sampling period.
const SENSOR_PERIOD: Duration = Duration::from_millis(2);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Servo(LegId, Joint),
    SensorNode,
}

#[derive(Debug, Clone)]
struct Device {
    id: u8,
    role: Role,
    table: [u8; TABLE],
}

fn put(table: &mut [u8; TABLE], register: Register, value: u32) {
    let start = usize::from(register.address);
    let bytes = value.to_le_bytes();
    let n = usize::from(register.size).min(4);
    if let Some(dst) = table.get_mut(start..start + n) {
        dst.copy_from_slice(bytes.get(..n).unwrap_or_default());
    }
}

fn get(table: &[u8; TABLE], register: Register) -> u32 {
    let start = usize::from(register.address);
    let n = usize::from(register.size).min(4);
    let mut bytes = [0u8; 4];
    if let (Some(dst), Some(src)) = (bytes.get_mut(..n), table.get(start..start + n)) {
        dst.copy_from_slice(src);
    }
    u32::from_le_bytes(bytes)
}

impl Device {
    fn new(id: u8, role: Role, baud: u32) -> Self {
        let mut table = [0u8; TABLE];
        let (model_number, firmware) = match role {
            Role::Servo(..) => (model::XL430_W250, 46),
            Role::SensorNode => (sensor_node::MODEL_NUMBER_VALUE, 1),
        };
        put(&mut table, MODEL_NUMBER, u32::from(model_number));
        put(&mut table, FIRMWARE_VERSION, firmware);
        put(&mut table, ID, u32::from(id));
        put(
            &mut table,
            BAUD_RATE,
            u32::from(baud_code(baud).unwrap_or(1)),
        );
        put(&mut table, RETURN_DELAY_TIME, 250);
        put(&mut table, PROTOCOL_TYPE, 2);
        put(&mut table, STATUS_RETURN_LEVEL, 2);
        if let Role::Servo(..) = role {
            put(
                &mut table,
                OPERATING_MODE,
                u32::from(operating_mode::POSITION),
            );
            put(&mut table, MAX_POSITION_LIMIT, MAX_POSITION_TICK as u32);
            put(&mut table, MIN_POSITION_LIMIT, 0);
        }
        Self { id, role, table }
    }

    fn torque(&self) -> bool {
        get(&self.table, TORQUE_ENABLE) != 0
    }
}

/// The Dynamixel bus emulator. See the module docs.
#[derive(Debug, Clone)]
pub struct DynamixelEmulator {
    parser: InstructionParser,
    bus: Bus,
}

/// The devices on the bus (apart from the parser, so a parsed packet can be handled while it
/// borrows the parser's buffer).
#[derive(Debug, Clone)]
struct Bus {
    bench: MockBench,
    /// The servos, the first leg's first, then the sensor node.
    devices: Vec<Device>,
    since_sample: Duration,
    block: SensorBlock,
}

impl DynamixelEmulator {
    /// The bus at power-up (torque off), attached to `bench`, whose calibration gives the IDs.
    pub fn new(bench: MockBench) -> Self {
        Self {
            parser: InstructionParser::new(),
            bus: Bus::new(bench),
        }
    }
}

impl Bus {
    fn new(bench: MockBench) -> Self {
        let dx = bench.calibration().dynamixel;
        let legs = LegId::ALL.into_iter().take(bench.leg_count());
        let mut devices: Vec<Device> = legs
            .flat_map(|leg| Joint::ALL.map(|joint| (leg, joint)))
            .map(|(leg, joint)| {
                let id = dx.wiring(leg).id(joint);
                Device::new(id, Role::Servo(leg, joint), dx.baud)
            })
            .collect();
        devices.push(Device::new(dx.sensor_id, Role::SensorNode, dx.baud));
        let mut emulator = Self {
            bench,
            devices,
            since_sample: Duration::ZERO,
            block: SensorBlock::default(),
        };
        for i in 0..emulator.devices.len() {
            if let Some(Role::Servo(leg, joint)) = emulator.devices.get(i).map(|d| d.role) {
                let ticks = emulator.present_ticks(leg, joint);
                if let Some(device) = emulator.devices.get_mut(i) {
                    put(&mut device.table, GOAL_POSITION, ticks as u32);
                }
            }
        }
        emulator.sample_sensors();
        emulator
    }

    /// Present Position of a leg's joint, from the leg's actual angles.
    fn present_ticks(&self, leg: LegId, joint: Joint) -> i32 {
        let cal = self.bench.calibration();
        let angle = self
            .bench
            .leg_pose(leg)
            .map_or(f64::NAN, |pose| pose.angles[joint]);
        let servo = cal.leg(leg).joint(joint).servo_angle(angle);
        radians_to_ticks(servo).saturating_add(cal.dynamixel.wiring(leg).tick_offset(joint))
    }

    fn refresh(&mut self) {
        let block = self.block.to_bytes();
        for i in 0..self.devices.len() {
            let Some(role) = self.devices.get(i).map(|d| d.role) else {
                continue;
            };
            let present = match role {
                Role::Servo(leg, joint) => Some(self.present_ticks(leg, joint)),
                Role::SensorNode => None,
            };
            let Some(device) = self.devices.get_mut(i) else {
                continue;
            };
            match (role, present) {
                (Role::Servo(..), Some(ticks)) => {
                    put(&mut device.table, PRESENT_POSITION, ticks as u32);
                }
                _ => {
                    let start = usize::from(sensor_node::SENSORS_TWO_LEGS.address);
                    if let Some(dst) = device.table.get_mut(start..start + block.len()) {
                        dst.copy_from_slice(&block);
                    }
                }
            }
        }
    }

    fn sample_sensors(&mut self) {
        let (raw, second) = self.bench.raw_legs();
        self.block = SensorBlock {
            proximity: raw.proximity_counts,
            fsr: raw.foot_counts,
            counter: self.block.counter.wrapping_add(1),
            second_fsr: second.unwrap_or_default(),
        };
    }

    fn index_of(&self, id: u8) -> Option<usize> {
        self.devices.iter().position(|d| d.id == id)
    }

    fn status(out: &mut Vec<u8>, id: u8, error: StatusError, params: &[u8]) {
        let mut buf = [0u8; 2 * TABLE + 32];
        if let Ok(n) = encode_status(&mut buf, id, error, params) {
            out.extend_from_slice(buf.get(..n).unwrap_or_default());
        }
    }

    fn read(&self, index: usize, address: u16, length: u16, out: &mut Vec<u8>) {
        let Some(device) = self.devices.get(index) else {
            return;
        };
        let start = usize::from(address);
        match device.table.get(start..start + usize::from(length)) {
            Some(data) => Self::status(out, device.id, StatusError::NONE, data),
            None => Self::status(out, device.id, ERR_DATA_LENGTH, &[]),
        }
    }

    /// Applies a write; returns the status error to answer with.
    fn write(&mut self, index: usize, address: u16, data: &[u8]) -> StatusError {
        let Some(device) = self.devices.get(index) else {
            return ERR_ACCESS;
        };
        let start = usize::from(address);
        let end = start + data.len();
        if end > TABLE {
            return ERR_DATA_LENGTH;
        }
        let read_only = match device.role {
            // Model, firmware, ID and the measured items cannot be written here.
            Role::Servo(..) => start < 8 || end > usize::from(PRESENT_POSITION.address) - 12,
            Role::SensorNode => start < 8 || end > usize::from(sensor_node::SENSORS.address),
        };
        if read_only || (start < RAM_START && device.torque()) {
            return ERR_ACCESS;
        }
        let role = device.role;
        if let Some(device) = self.devices.get_mut(index)
            && let Some(dst) = device.table.get_mut(start..end)
        {
            dst.copy_from_slice(data);
        }
        if let Role::Servo(leg, joint) = role {
            self.apply(index, leg, joint);
        }
        StatusError::NONE
    }

    /// Hands a servo's Torque Enable and Goal Position to the bench.
    fn apply(&mut self, index: usize, leg: LegId, joint: Joint) {
        let Some(device) = self.devices.get(index) else {
            return;
        };
        let torque = device.torque();
        let lo = get(&device.table, MIN_POSITION_LIMIT) as i32;
        let hi = get(&device.table, MAX_POSITION_LIMIT) as i32;
        let goal = (get(&device.table, GOAL_POSITION) as i32).clamp(lo.min(hi), hi.max(lo));
        let angle = self
            .bench
            .calibration()
            .leg_angle_from_ticks(leg, joint, goal);
        self.bench.set_leg_torque(leg, joint, torque);
        if torque {
            self.bench.command_leg(leg, joint, angle);
        }
    }

    fn reboot(&mut self, index: usize) {
        if let Some(device) = self.devices.get_mut(index) {
            put(&mut device.table, TORQUE_ENABLE, 0);
            if let Role::Servo(leg, joint) = device.role {
                self.bench.set_leg_torque(leg, joint, false);
            }
        }
    }

    fn handle(&mut self, id: u8, instruction: Instruction<'_>, out: &mut Vec<u8>) {
        self.refresh();
        let target = self.index_of(id);
        match instruction {
            Instruction::Ping => {
                let answering: Vec<usize> = if id == BROADCAST_ID {
                    let mut all: Vec<usize> = (0..self.devices.len()).collect();
                    all.sort_by_key(|&i| self.devices.get(i).map(|d| d.id));
                    all
                } else {
                    target.into_iter().collect()
                };
                for i in answering {
                    if let Some(d) = self.devices.get(i) {
                        let model = get(&d.table, MODEL_NUMBER) as u16;
                        let [m0, m1] = model.to_le_bytes();
                        let fw = get(&d.table, FIRMWARE_VERSION) as u8;
                        Self::status(out, d.id, StatusError::NONE, &[m0, m1, fw]);
                    }
                }
            }
            Instruction::Read { address, length } => {
                if let Some(i) = target {
                    self.read(i, address, length, out);
                }
            }
            Instruction::Write { address, data } => {
                if id == BROADCAST_ID {
                    for i in 0..self.devices.len() {
                        self.write(i, address, data);
                    }
                } else if let Some(i) = target {
                    let error = self.write(i, address, data);
                    Self::status(out, id, error, &[]);
                }
            }
            Instruction::SyncRead {
                address,
                length,
                ids,
            } => {
                for &each in ids {
                    if let Some(i) = self.index_of(each) {
                        self.read(i, address, length, out);
                    }
                }
            }
            Instruction::SyncWrite(sync) => {
                for (each, data) in sync.entries() {
                    if let Some(i) = self.index_of(each) {
                        self.write(i, sync.address, data);
                    }
                }
            }
            Instruction::Reboot => {
                if id == BROADCAST_ID {
                    for i in 0..self.devices.len() {
                        self.reboot(i);
                    }
                } else if let Some(i) = target {
                    self.reboot(i);
                    Self::status(out, id, StatusError::NONE, &[]);
                }
            }
            Instruction::FactoryReset { .. } => {
                if let Some(i) = target {
                    Self::status(out, id, StatusError::NONE, &[]);
                    self.reboot(i);
                }
            }
            Instruction::RegWrite { .. } | Instruction::Action | Instruction::Other { .. } => {
                if target.is_some() {
                    Self::status(out, id, ERR_INSTRUCTION, &[]);
                }
            }
        }
    }
}

impl Emulator for DynamixelEmulator {
    fn boot(&mut self, _out: &mut Vec<u8>) {}

    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        for &b in bytes {
            if let Some(packet) = self.parser.push(b) {
                self.bus.handle(packet.id, packet.instruction, out);
            }
        }
    }

    fn advance(&mut self, dt: Duration, _out: &mut Vec<u8>) {
        let bus = &mut self.bus;
        bus.bench.advance(dt);
        bus.since_sample = bus.since_sample.saturating_add(dt);
        if bus.since_sample >= SENSOR_PERIOD {
            bus.since_sample = bus
                .since_sample
                .checked_sub(SENSOR_PERIOD)
                .unwrap_or_default()
                .min(SENSOR_PERIOD);
            bus.sample_sensors();
        }
    }

    fn bench(&self) -> &MockBench {
        &self.bus.bench
    }

    fn bench_mut(&mut self) -> &mut MockBench {
        &mut self.bus.bench
    }

    fn rejected_bytes(&self) -> u32 {
        self.parser.stats().total()
    }
}
