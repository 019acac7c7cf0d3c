//! The bench's sensor node on the Dynamixel bus: the register map that serves the IR and FSR
//! counts next to the servos.
//!
//! Dynamixel servos carry no analog inputs, so a Dynamixel bench reads the Sharp IR and the
//! foot FSRs through a small board on the same bus that answers Protocol 2.0 like a servo —
//! an OpenRB-150 or an Arduino with a half-duplex transceiver running ROBOTIS's
//! Dynamixel2Arduino `Slave` class — with this control table (little-endian, read-only
//! above 127):
//!
//! | address | size | item |
//! |---|---|---|
//! | 0 | 2 | model number, [`MODEL_NUMBER_VALUE`] |
//! | 6 | 1 | firmware version |
//! | 7 | 1 | ID (`dynamixel.sensor_id`, default 100) |
//! | 128 | 2 | IR proximity counts (`analogRead(A0)`) |
//! | 130 | 2 | FSR 0 counts (A1) |
//! | 132 | 2 | FSR 1 counts (A2) |
//! | 134 | 2 | sample counter: +1 per ADC scan, wraps at 65535 |
//! | 136 | 2 | a two-leg bench's second leg: FSR 2 counts (A3) |
//! | 138 | 2 | a two-leg bench's second leg: FSR 3 counts (A4) |
//!
//! The host reads [`SENSORS`] (the first eight bytes) in one READ per control period, or
//! [`SENSORS_TWO_LEGS`] (all twelve) on a two-leg bench; a counter that stops moving means
//! the node has stopped sampling.

use super::control_table::Register;

/// The model number the sensor node reports (ASCII `"CP"`, not a ROBOTIS model).
pub const MODEL_NUMBER_VALUE: u16 = 0x5043;

/// IR proximity sensor counts.
pub const PROXIMITY_COUNTS: Register = Register {
    address: 128,
    size: 2,
};

/// FSR 0 counts.
pub const FSR0_COUNTS: Register = Register {
    address: 130,
    size: 2,
};

/// FSR 1 counts.
pub const FSR1_COUNTS: Register = Register {
    address: 132,
    size: 2,
};

/// The sample counter.
pub const SAMPLE_COUNTER: Register = Register {
    address: 134,
    size: 2,
};

/// FSR 2 counts: a two-leg bench's second leg's first FSR.
pub const FSR2_COUNTS: Register = Register {
    address: 136,
    size: 2,
};

/// FSR 3 counts: a two-leg bench's second leg's second FSR.
pub const FSR3_COUNTS: Register = Register {
    address: 138,
    size: 2,
};

/// Everything a one-leg host reads each period: the three counts and the counter.
pub const SENSORS: Register = Register {
    address: 128,
    size: 8,
};

/// Everything a two-leg host reads each period: [`SENSORS`] and the second leg's FSRs.
pub const SENSORS_TWO_LEGS: Register = Register {
    address: 128,
    size: 12,
};

/// The sensor block as read from [`SENSORS`] or [`SENSORS_TWO_LEGS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SensorBlock {
    /// IR counts.
    pub proximity: u16,
    /// FSR counts, in the order of the calibration's `fsr_channels`.
    pub fsr: [u16; 2],
    /// The sample counter.
    pub counter: u16,
    /// A two-leg bench's second leg's FSR counts (0 when read from [`SENSORS`]).
    pub second_fsr: [u16; 2],
}

impl SensorBlock {
    /// Decodes the eight bytes of [`SENSORS`].
    pub fn from_bytes(b: [u8; 8]) -> Self {
        let [p0, p1, a0, a1, b0, b1, c0, c1] = b;
        Self {
            proximity: u16::from_le_bytes([p0, p1]),
            fsr: [u16::from_le_bytes([a0, a1]), u16::from_le_bytes([b0, b1])],
            counter: u16::from_le_bytes([c0, c1]),
            second_fsr: [0; 2],
        }
    }

    /// Decodes the twelve bytes of [`SENSORS_TWO_LEGS`].
    pub fn from_bytes_two_legs(b: [u8; 12]) -> Self {
        let [p0, p1, a0, a1, b0, b1, c0, c1, d0, d1, e0, e1] = b;
        Self {
            second_fsr: [u16::from_le_bytes([d0, d1]), u16::from_le_bytes([e0, e1])],
            ..Self::from_bytes([p0, p1, a0, a1, b0, b1, c0, c1])
        }
    }

    /// Encodes the block as the twelve bytes of [`SENSORS_TWO_LEGS`] (whose first eight are
    /// [`SENSORS`]).
    pub fn to_bytes(&self) -> [u8; 12] {
        let [p0, p1] = self.proximity.to_le_bytes();
        let [a0, a1] = self.fsr[0].to_le_bytes();
        let [b0, b1] = self.fsr[1].to_le_bytes();
        let [c0, c1] = self.counter.to_le_bytes();
        let [d0, d1] = self.second_fsr[0].to_le_bytes();
        let [e0, e1] = self.second_fsr[1].to_le_bytes();
        [p0, p1, a0, a1, b0, b1, c0, c1, d0, d1, e0, e1]
    }
}
