//! Helpers shared by the test modules.

/// Encodes with an encoder that writes into a buffer, returning the bytes as a `Vec`.
pub fn encoded<E: std::fmt::Debug>(f: impl FnOnce(&mut [u8]) -> Result<usize, E>) -> Vec<u8> {
    let mut buf = [0u8; 2048];
    let n = f(&mut buf).expect("encoding failed");
    buf[..n].to_vec()
}

/// Parses a space-separated hex string such as `"FF FF FD 00"`.
pub fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("bad hex in test vector"))
        .collect()
}
