//! The Dynamixel Protocol 2.0 CRC-16.
//!
//! Polynomial `0x8005`, initial value 0, no reflection, no final XOR (the CRC-16/BUYPASS
//! parameters; the check value for `"123456789"` is `0xFEE8`). It covers every byte from the
//! header through the last (stuffed) parameter and is sent low byte first.

const POLY: u16 = 0x8005;

const TABLE: [u16; 256] = make_table();

const fn make_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = (i as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ POLY
            } else {
                crc << 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

/// An incremental CRC-16 computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Crc16 {
    value: u16,
}

impl Crc16 {
    /// A CRC over no bytes (value 0).
    pub const fn new() -> Self {
        Self { value: 0 }
    }

    /// Adds one byte.
    pub fn update_byte(&mut self, byte: u8) {
        let index = ((self.value >> 8) as u8) ^ byte;
        self.value = (self.value << 8) ^ TABLE[usize::from(index)];
    }

    /// Adds several bytes.
    pub fn update(&mut self, bytes: &[u8]) {
        bytes.iter().for_each(|&b| self.update_byte(b));
    }

    /// The CRC of the bytes so far.
    pub const fn value(&self) -> u16 {
        self.value
    }
}

/// The CRC-16 of `bytes`.
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc = Crc16::new();
    crc.update(bytes);
    crc.value()
}
