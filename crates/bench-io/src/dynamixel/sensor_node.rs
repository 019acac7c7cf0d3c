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
//!
//! The host reads [`SENSORS`] (all eight bytes) in one READ per control period; a counter
//! that stops moving means the node has stopped sampling.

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

/// Everything the host reads each period: the three counts and the counter.
pub const SENSORS: Register = Register {
    address: 128,
    size: 8,
};

/// The sensor block as read from [`SENSORS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SensorBlock {
    /// IR counts.
    pub proximity: u16,
    /// FSR counts, in the order of the calibration's `fsr_channels`.
    pub fsr: [u16; 2],
    /// The sample counter.
    pub counter: u16,
}

impl SensorBlock {
    /// Decodes the eight bytes of [`SENSORS`].
    pub fn from_bytes(b: [u8; 8]) -> Self {
        let [p0, p1, a0, a1, b0, b1, c0, c1] = b;
        Self {
            proximity: u16::from_le_bytes([p0, p1]),
            fsr: [u16::from_le_bytes([a0, a1]), u16::from_le_bytes([b0, b1])],
            counter: u16::from_le_bytes([c0, c1]),
        }
    }

    /// Encodes the block as the eight bytes of [`SENSORS`].
    pub fn to_bytes(&self) -> [u8; 8] {
        let [p0, p1] = self.proximity.to_le_bytes();
        let [a0, a1] = self.fsr[0].to_le_bytes();
        let [b0, b1] = self.fsr[1].to_le_bytes();
        let [c0, c1] = self.counter.to_le_bytes();
        [p0, p1, a0, a1, b0, b1, c0, c1]
    }
}
