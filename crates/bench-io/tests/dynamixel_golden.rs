//! Dynamixel Protocol 2.0 golden vectors from the ROBOTIS e-manual and the CRC-16/BUYPASS
//! check value (bench-hardware guide, section 2.1 and 2.3).

use crate::util::{encoded, hex};
use bench_io::dynamixel::{
    self, GOAL_POSITION, StatusError, StatusErrorKind, StatusParser, crc16, encode_ping,
    encode_read, encode_status, encode_sync_write, model,
};

fn parse_statuses(bytes: &[u8]) -> Vec<(u8, u8, Vec<u8>)> {
    let mut parser: StatusParser = StatusParser::new();
    bytes
        .iter()
        .filter_map(|&b| parser.push(b).map(|s| (s.id, s.error.0, s.params.to_vec())))
        .collect()
}

#[test]
fn crc_check_value() {
    assert_eq!(crc16(b"123456789"), 0xFEE8);
}

#[test]
fn crc_of_emanual_packets() {
    assert_eq!(crc16(&hex("FF FF FD 00 01 03 00 01")), 0x4E19);
    assert_eq!(crc16(&hex("FF FF FD 00 01 07 00 55 00 06 04 26")), 0x5D65);
    assert_eq!(crc16(&hex("FF FF FD 00 01 07 00 02 84 00 04 00")), 0x151D);
}

#[test]
fn ping_id_1() {
    assert_eq!(
        encoded(|b| encode_ping(b, 1)),
        hex("FF FF FD 00 01 03 00 01 19 4E")
    );
}

#[test]
fn read_present_position() {
    let bytes = encoded(|b| encode_read(b, 1, dynamixel::PRESENT_POSITION.address, 4));
    assert_eq!(bytes, hex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"));
}

#[test]
fn ping_status_of_an_xm430_w210() {
    let wire = hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D");
    assert_eq!(parse_statuses(&wire), vec![(1, 0, vec![0x06, 0x04, 0x26])]);
    let [lo, hi] = model::XM430_W210.to_le_bytes();
    let bytes = encoded(|b| encode_status(b, 1, StatusError::NONE, &[lo, hi, 38]));
    assert_eq!(bytes, wire);
}

#[test]
fn emanual_sync_write_goal_positions() {
    let goal_1 = 150u32.to_le_bytes();
    let goal_2 = 170u32.to_le_bytes();
    let bytes =
        encoded(|b| encode_sync_write(b, GOAL_POSITION.address, 4, &[(1, &goal_1), (2, &goal_2)]));
    assert_eq!(
        bytes,
        hex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87")
    );
}

#[test]
fn stuffing_in_a_write_is_counted_in_len_and_crc() {
    // Writing FF FF FD at address 116 must go out as FF FF FD FD.
    let bytes = encoded(|b| dynamixel::encode_write(b, 1, 116, &[0xFF, 0xFF, 0xFD, 0x00]));
    let body = &bytes[7..bytes.len() - 2];
    assert_eq!(body, &hex("03 74 00 FF FF FD FD 00")[..]);
    assert_eq!(
        u16::from_le_bytes([bytes[5], bytes[6]]) as usize,
        body.len() + 2
    );
    let crc = crc16(&bytes[..bytes.len() - 2]);
    assert_eq!(&bytes[bytes.len() - 2..], &crc.to_le_bytes());
}

#[test]
fn status_error_byte() {
    let e = StatusError(0x80 | 7);
    assert!(e.alert());
    assert_eq!(e.code(), 7);
    assert_eq!(e.kind(), Some(StatusErrorKind::Access));
    assert_eq!(StatusError(0x80).kind(), None);
    assert!(StatusError(0x80).alert());
}

#[test]
fn status_parser_resyncs_after_garbage_and_bad_crc() {
    let good = hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D");
    let mut bad = good.clone();
    bad[10] ^= 0x01; // corrupt a parameter: CRC mismatch
    let mut stream = hex("00 FF 12 FF FF FD FD 42");
    stream.extend(&bad);
    stream.extend(&good);
    let mut parser: StatusParser = StatusParser::new();
    let mut found = Vec::new();
    for &b in &stream {
        if let Some(s) = parser.push(b) {
            found.push((s.id, s.params.to_vec()));
        }
    }
    assert_eq!(found, vec![(1, vec![0x06, 0x04, 0x26])]);
    let stats = parser.stats();
    assert_eq!(stats.crc_errors, 1);
    assert!(stats.skipped_bytes >= 5, "{stats:?}");
}

#[test]
fn baud_codes() {
    assert_eq!(dynamixel::baud_rate(1), Some(57_600));
    assert_eq!(dynamixel::baud_rate(3), Some(1_000_000));
    assert_eq!(dynamixel::baud_code(57_600), Some(1));
    assert_eq!(dynamixel::baud_rate(8), None);
}

#[test]
fn ticks_and_radians() {
    assert_eq!(dynamixel::radians_to_ticks(0.0), 2048);
    assert_eq!(dynamixel::radians_to_ticks(std::f64::consts::PI), 4096);
    assert!((dynamixel::ticks_to_radians(1024) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(dynamixel::radians_to_ticks(f64::NAN), 2048);
    assert!(dynamixel::ticks_to_radians(i32::MIN).is_finite());
}
