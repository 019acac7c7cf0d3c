//! The host-side drivers against scripted byte streams: the Firmata handshake and the leg on
//! top of it, the Dynamixel bus and leg, and the scripted stream itself.

use std::io::{ErrorKind as IoKind, Read, Write};
use std::time::Duration;

use crate::util::{encoded, hex};
use bench_io::dynamixel::{
    self, DynamixelBus, DynamixelError, DynamixelLeg, StatusError, StatusErrorKind, encode_status,
    encode_sync_read, encode_sync_write,
};
use bench_io::firmata::{
    Command, FirmataBoard, FirmataError, FirmataLeg, PinCapability, PinMode, encode_analog,
    encode_analog_mapping, encode_capabilities, encode_firmware, encode_version,
};
use bench_io::{
    Calibration, Error as _, ErrorKind, JointActuator, JointAngles, ManualClock, ScriptError,
    ScriptedStream, Sensors, Transaction,
};

const MS: Duration = Duration::from_millis(1);

fn cmds(list: &[Command]) -> Vec<u8> {
    list.iter().flat_map(|c| encoded(|b| c.encode(b))).collect()
}

/// What StandardFirmata on an Uno sends at boot and to a version + firmware query.
fn banner(minor: u8) -> Vec<u8> {
    let mut v = encoded(|b| encode_version(b, 2, minor));
    v.extend(encoded(|b| encode_firmware(b, 2, 5, "StandardFirmata")));
    v
}

/// An Uno's capability response (servo on every digital pin, 10-bit ADC on 14-19) and
/// analog mapping, optionally without SERVO on one pin.
fn uno_capabilities(no_servo_on: Option<usize>) -> Vec<u8> {
    let digital = [
        PinCapability {
            mode: PinMode::INPUT,
            resolution: 1,
        },
        PinCapability {
            mode: PinMode::OUTPUT,
            resolution: 1,
        },
        PinCapability {
            mode: PinMode::SERVO,
            resolution: 14,
        },
    ];
    let analog = [
        PinCapability {
            mode: PinMode::INPUT,
            resolution: 1,
        },
        PinCapability {
            mode: PinMode::ANALOG,
            resolution: 10,
        },
        PinCapability {
            mode: PinMode::SERVO,
            resolution: 14,
        },
    ];
    let no_servo = &digital[..2];
    let pins: Vec<&[PinCapability]> = (0..20)
        .map(|p| match p {
            0 | 1 => &digital[..2],
            p if Some(p) == no_servo_on => no_servo,
            14..=19 => &analog[..],
            _ => &digital[..],
        })
        .collect();
    let mut v = encoded(|b| encode_capabilities(b, &pins));
    let channels: Vec<Option<u8>> = (0..20)
        .map(|p| if p >= 14 { Some(p as u8 - 14) } else { None })
        .collect();
    v.extend(encoded(|b| encode_analog_mapping(b, &channels)));
    v
}

fn handshake_script() -> Vec<Transaction> {
    vec![
        Transaction::read(banner(5)),
        Transaction::write(hex("F9 F0 79 F7")),
        Transaction::read(banner(5)),
        Transaction::write(hex("F0 6B F7 F0 69 F7")),
        Transaction::read(uno_capabilities(None)),
        Transaction::write(hex(
            "F0 7A 02 00 F7  F4 0E 02 C0 01  F4 0F 02 C1 01  F4 10 02 C2 01",
        )),
    ]
}

fn board(script: Vec<Transaction>) -> FirmataBoard<ScriptedStream, ManualClock> {
    let cal = Calibration::default();
    FirmataBoard::with_clock(
        ScriptedStream::new(script),
        cal.firmata,
        ManualClock::stepping(MS),
    )
}

#[test]
fn firmata_handshake_configures_reporting() {
    let mut b = board(handshake_script());
    let info = b.handshake().unwrap();
    assert_eq!(info.protocol, (2, 5));
    assert_eq!(info.firmware_name, "StandardFirmata");
    assert_eq!(info.pin_count, 20);
    assert_eq!(info.analog_pins[0], Some(14));
    assert_eq!(info.analog_pins[2], Some(16));
    assert_eq!(info.analog_pins[6], None);
    assert_eq!(b.parser_stats().total(), 0);
    b.port_mut().done().unwrap();
}

#[test]
fn firmata_handshake_without_a_reset_banner_waits_then_asks() {
    let mut script = handshake_script();
    script.remove(0);
    let mut b = board(script);
    b.handshake().unwrap();
    // The boot wait timed out on the simulated clock (5000 ms at 1 ms per reading).
    assert!(b.clock_mut().peek() >= Duration::from_millis(5000));
    b.port_mut().done().unwrap();
}

#[test]
fn firmata_handshake_rejects_old_protocol_and_missing_servo() {
    let mut b = board(vec![
        Transaction::read(banner(3)),
        Transaction::write(hex("F9 F0 79 F7")),
        Transaction::read(banner(3)),
    ]);
    let e = b.handshake().unwrap_err();
    assert!(
        matches!(e, FirmataError::UnsupportedVersion { major: 2, minor: 3 }),
        "{e}"
    );
    assert_eq!(e.kind(), ErrorKind::Protocol);
    b.port_mut().done().unwrap();

    let mut script = handshake_script();
    script.truncate(4);
    script.push(Transaction::read(uno_capabilities(Some(10))));
    let mut b = board(script);
    let e = b.handshake().unwrap_err();
    assert!(
        matches!(
            e,
            FirmataError::MissingCapability {
                field: "firmata.knee_pin",
                pin: 10,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("firmata.knee_pin"), "{e}");
    b.port_mut().done().unwrap();
}

#[test]
fn firmata_handshake_times_out_without_answers() {
    let mut b = board(vec![Transaction::write(hex("F9 F0 79 F7"))]);
    let e = b.handshake().unwrap_err();
    assert!(matches!(e, FirmataError::Timeout { .. }), "{e}");
    assert_eq!(e.kind(), ErrorKind::Timeout);
    b.port_mut().done().unwrap();
}

#[test]
fn firmata_leg_reads_sensors_and_drives_servos() {
    let cal = Calibration::default();
    let mut b = board(handshake_script());
    b.handshake().unwrap();
    let mut leg = FirmataLeg::new(b, cal);

    // Nothing reported yet: a timeout-kind error.
    let e = leg.read_sample().unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Timeout);

    let ir = cal.proximity_counts(0.25).unwrap();
    let fsr = cal.fsr_counts(3.0).unwrap();
    let mut stream = encoded(|b| encode_analog(b, 0, ir));
    stream.extend(encoded(|b| encode_analog(b, 1, fsr)));
    stream.extend(encoded(|b| encode_analog(b, 2, 0)));
    leg.board_mut()
        .port_mut()
        .expect([Transaction::read(stream)]);
    let s = leg.read_sample().unwrap();
    assert_eq!(s.raw.proximity_counts, ir);
    assert!((s.proximity_m.unwrap() - 0.25).abs() < 0.005);
    assert!((s.foot_force_n[0].unwrap() - 3.0).abs() < 0.2);
    assert_eq!(s.foot_force_n[1], Ok(0.0));
    assert_eq!(s.joint_angles, None);

    // Torque on: attach with the calibrated range and the safe pose as first pulse.
    let safe = cal.safe_pose.angles();
    let hip_us = cal.pulse_us(bench_io::Joint::Hip, safe.hip).unwrap();
    let knee_us = cal.pulse_us(bench_io::Joint::Knee, safe.knee).unwrap();
    leg.board_mut().port_mut().expect([
        Transaction::write(cmds(&[
            Command::ServoConfig {
                pin: 9,
                min_us: 544,
                max_us: 2400,
            },
            Command::servo_write_us(9, hip_us).unwrap(),
        ])),
        Transaction::write(cmds(&[
            Command::ServoConfig {
                pin: 10,
                min_us: 544,
                max_us: 2400,
            },
            Command::servo_write_us(10, knee_us).unwrap(),
        ])),
        Transaction::write(hex("E9 40 0B EA 40 0B")), // 1472 µs on both
        Transaction::write(hex("F4 09 01 F5 09 00")),
        Transaction::write(hex("F4 0A 01 F5 0A 00")),
    ]);
    leg.enable_torque().unwrap();
    leg.write_angles(JointAngles::new(0.0, 0.0)).unwrap();
    // Outside the limits: refused, nothing sent.
    let e = leg.write_angles(JointAngles::new(2.0, 0.0)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::OutOfRange);
    leg.release().unwrap();
    leg.into_board().port_mut().done().unwrap();
}

fn bus(script: Vec<Transaction>) -> DynamixelBus<ScriptedStream, ManualClock> {
    DynamixelBus::with_clock(
        ScriptedStream::new(script),
        100 * MS,
        ManualClock::stepping(MS),
    )
}

fn status(id: u8, err: u8, params: &[u8]) -> Vec<u8> {
    encoded(|b| encode_status(b, id, StatusError(err), params))
}

/// A status left on the line by a previous process (here servo 1's 4-byte Present Position,
/// as after a Ctrl-C in mid-transaction) is not taken for the answer to the next PING.
#[test]
fn dynamixel_ping_discards_a_stale_status_of_the_same_id() {
    let mut b = bus(vec![
        Transaction::read(status(1, 0, &2100i32.to_le_bytes())),
        Transaction::write(hex("FF FF FD 00 01 03 00 01 19 4E")),
        Transaction::read(hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")),
    ]);
    let info = b.ping(1).unwrap();
    assert_eq!(
        (info.model, info.firmware),
        (dynamixel::model::XM430_W210, 38)
    );
    b.into_inner().done().unwrap();
}

#[test]
fn dynamixel_ping_and_read() {
    let mut b = bus(vec![
        Transaction::write(hex("FF FF FD 00 01 03 00 01 19 4E")),
        Transaction::read(hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")),
        Transaction::write(hex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15")),
        Transaction::read(status(1, 0, &2100i32.to_le_bytes())),
    ]);
    let info = b.ping(1).unwrap();
    assert_eq!(
        (info.model, info.firmware),
        (dynamixel::model::XM430_W210, 38)
    );
    assert_eq!(
        b.read_register(1, dynamixel::PRESENT_POSITION).unwrap(),
        2100
    );
    b.port_mut().done().unwrap();
}

#[test]
fn dynamixel_errors_have_kinds() {
    let mut b = bus(vec![
        Transaction::write(hex("FF FF FD 00 01 03 00 01 19 4E")),
        // silence: timeout
        Transaction::write(encoded(|t| dynamixel::encode_write(t, 2, 64, &[1]))),
        Transaction::read(status(2, 0x80 | 7, &[])),
        Transaction::write(hex("FF FF FD 00 01 03 00 01 19 4E")),
        Transaction::ReadError(IoKind::BrokenPipe),
    ]);
    let e = b.ping(1).unwrap_err();
    assert!(matches!(e, DynamixelError::Timeout { id: 1, .. }), "{e}");
    assert_eq!(e.kind(), ErrorKind::Timeout);
    let e = b
        .write_register(2, dynamixel::TORQUE_ENABLE, 1)
        .unwrap_err();
    assert!(
        matches!(
            e,
            DynamixelError::Status {
                id: 2,
                kind: StatusErrorKind::Access,
                alert: true
            }
        ),
        "{e}"
    );
    assert_eq!(e.kind(), ErrorKind::Protocol);
    let e = b.ping(1).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Disconnected);
    b.port_mut().done().unwrap();
}

#[test]
fn dynamixel_leg_sync_writes_and_sync_reads() {
    let cal = Calibration::default();
    let angles = JointAngles::new(0.3, 0.9);
    let hip = cal
        .ticks(bench_io::Joint::Hip, angles.hip)
        .unwrap()
        .to_le_bytes();
    let knee = cal
        .ticks(bench_io::Joint::Knee, angles.knee)
        .unwrap()
        .to_le_bytes();
    let mut replies = status(1, 0, &hip);
    replies.extend(status(2, 0, &knee)); // both answers in one read: buffered
    let script = vec![
        Transaction::write(encoded(|t| {
            encode_sync_write(t, 64, 1, &[(1, &[1]), (2, &[1])])
        })),
        Transaction::write(encoded(|t| {
            encode_sync_write(t, 116, 4, &[(1, &hip), (2, &knee)])
        })),
        Transaction::write(encoded(|t| encode_sync_read(t, 132, 4, &[1, 2]))),
        Transaction::read(replies),
        Transaction::write(encoded(|t| {
            encode_sync_write(t, 64, 1, &[(1, &[0]), (2, &[0])])
        })),
    ];
    let mut leg = DynamixelLeg::new(bus(script), cal);
    leg.enable_torque().unwrap();
    leg.write_angles(angles).unwrap();
    let measured = leg.read_angles().unwrap();
    assert!((measured.hip - angles.hip).abs() < 2e-3);
    assert!((measured.knee - angles.knee).abs() < 2e-3);
    leg.release().unwrap();
    leg.into_bus().port_mut().done().unwrap();
}

#[test]
fn scripted_stream_reports_mismatches_and_leftovers() {
    let mut s = ScriptedStream::new([Transaction::write([1, 2, 3]), Transaction::read([9])]);
    s.write_all(&[1]).unwrap();
    s.write_all(&[2, 3]).unwrap();
    let mut buf = [0u8; 4];
    assert_eq!(s.read(&mut buf).unwrap(), 1);
    assert_eq!(s.read(&mut buf).unwrap_err().kind(), IoKind::TimedOut);
    s.done().unwrap();

    let mut s = ScriptedStream::new([Transaction::write([1, 2]), Transaction::read([9])]);
    assert_eq!(s.write(&[1, 5]).unwrap_err().kind(), IoKind::InvalidData);
    assert!(matches!(s.done(), Err(ScriptError::UnexpectedWrite { .. })));
    let e = s.done().unwrap_err();
    assert!(
        matches!(e, ScriptError::Unfinished { remaining: 2, .. }),
        "{e}"
    );
}

#[test]
#[should_panic(expected = "without calling done()")]
fn scripted_stream_panics_if_done_is_forgotten() {
    let _s = ScriptedStream::new([Transaction::read([1])]);
}
