//! Firmata golden vectors from the protocol documents and StandardFirmata's behaviour
//! (bench-hardware guide, section 1).

use crate::util::{encoded, hex};
use bench_io::firmata::{
    Command, CommandParser, PinCapability, PinMode, Report, ReportParser, encode_analog,
    encode_analog_mapping, encode_capabilities, encode_firmware, encode_version,
};

fn enc(cmd: Command) -> Vec<u8> {
    encoded(|b| cmd.encode(b))
}

/// Feeds `bytes` and returns a debug rendering of every report.
fn reports(bytes: &[u8]) -> Vec<String> {
    let mut parser: ReportParser = ReportParser::new();
    bytes
        .iter()
        .filter_map(|&b| parser.push(b).map(|r| format!("{r:?}")))
        .collect()
}

#[test]
fn analog_messages_from_the_board() {
    let mut parser: ReportParser = ReportParser::new();
    let mut got = Vec::new();
    for &b in &hex("E0 00 04 E1 7F 07") {
        if let Some(Report::Analog { channel, value }) = parser.push(b) {
            got.push((channel, value));
        }
    }
    assert_eq!(got, vec![(0, 512), (1, 1023)]);
    assert_eq!(encoded(|b| encode_analog(b, 0, 512)), hex("E0 00 04"));
    assert_eq!(encoded(|b| encode_analog(b, 1, 1023)), hex("E1 7F 07"));
}

#[test]
fn servo_writes() {
    assert_eq!(
        enc(Command::servo_write_us(9, 1500).unwrap()),
        hex("E9 5C 0B")
    );
    // 90 degrees, as StandardFirmata would read a value below 544: refused by servo_write_us.
    assert_eq!(
        enc(Command::AnalogWrite { pin: 9, value: 90 }),
        hex("E9 5A 00")
    );
    assert!(Command::servo_write_us(9, 90).is_err());
    // Pins above 15 need EXTENDED_ANALOG.
    assert_eq!(
        Command::servo_write_us(20, 1500).unwrap(),
        Command::ExtendedAnalogWrite {
            pin: 20,
            value: 1500
        }
    );
    assert_eq!(
        enc(Command::servo_write_us(20, 1500).unwrap()),
        hex("F0 6F 14 5C 0B F7")
    );
}

#[test]
fn servo_config_pin_9_default_range() {
    let cmd = Command::ServoConfig {
        pin: 9,
        min_us: 544,
        max_us: 2400,
    };
    assert_eq!(enc(cmd), hex("F0 70 09 20 04 60 12 F7"));
}

#[test]
fn sampling_interval_2_ms() {
    assert_eq!(
        enc(Command::SamplingInterval { ms: 2 }),
        hex("F0 7A 02 00 F7")
    );
}

#[test]
fn queries_and_reset() {
    assert_eq!(enc(Command::ReportVersion), hex("F9"));
    assert_eq!(enc(Command::FirmwareQuery), hex("F0 79 F7"));
    assert_eq!(enc(Command::CapabilityQuery), hex("F0 6B F7"));
    assert_eq!(enc(Command::AnalogMappingQuery), hex("F0 69 F7"));
    assert_eq!(enc(Command::PinStateQuery { pin: 9 }), hex("F0 6D 09 F7"));
    assert_eq!(enc(Command::SystemReset), hex("FF"));
}

#[test]
fn enable_a1_on_an_uno() {
    // A1 is pin 15: SET_PIN_MODE ANALOG, then REPORT_ANALOG channel 1 on.
    assert_eq!(
        enc(Command::SetPinMode {
            pin: 15,
            mode: PinMode::ANALOG
        }),
        hex("F4 0F 02")
    );
    assert_eq!(
        enc(Command::ReportAnalog {
            channel: 1,
            enable: true
        }),
        hex("C1 01")
    );
}

#[test]
fn boot_banner_of_standard_firmata() {
    let mut wire = encoded(|b| encode_version(b, 2, 5));
    assert_eq!(wire, hex("F9 02 05"));
    let firmware = encoded(|b| encode_firmware(b, 2, 5, "StandardFirmata"));
    // "St" = 53 00 74 00
    assert_eq!(&firmware[..8], &hex("F0 79 02 05 53 00 74 00")[..]);
    assert_eq!(firmware.len(), 4 + 2 * "StandardFirmata".len() + 1);
    assert_eq!(*firmware.last().unwrap(), 0xF7);
    wire.extend(&firmware);

    let mut parser: ReportParser = ReportParser::new();
    let mut version = None;
    let mut name = None;
    for &b in &wire {
        match parser.push(b) {
            Some(Report::Version { major, minor }) => version = Some((major, minor)),
            Some(Report::Firmware {
                major,
                minor,
                name: n,
            }) => {
                assert_eq!((major, minor), (2, 5));
                assert!(n.eq_str("StandardFirmata"));
                name = Some(n.to_string());
            }
            _ => {}
        }
    }
    assert_eq!(version, Some((2, 5)));
    assert_eq!(name.as_deref(), Some("StandardFirmata"));
    assert_eq!(parser.stats().total(), 0);
}

#[test]
fn capability_and_analog_mapping_responses() {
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
    ];
    let pins: [&[PinCapability]; 3] = [&[], &digital, &analog];
    let caps = encoded(|b| encode_capabilities(b, &pins));
    assert_eq!(caps, hex("F0 6C 7F 00 01 01 01 04 0E 7F 00 01 02 0A 7F F7"));
    let mut parser: ReportParser = ReportParser::new();
    let mut checked = false;
    for &b in &caps {
        if let Some(Report::Capabilities(c)) = parser.push(b) {
            assert_eq!(c.pin_count(), 3);
            assert!(c.pin(0).unwrap().is_empty());
            assert_eq!(c.resolution(1, PinMode::SERVO), Some(14));
            assert_eq!(c.resolution(2, PinMode::ANALOG), Some(10));
            assert_eq!(c.resolution(2, PinMode::SERVO), None);
            assert_eq!(c.resolution(3, PinMode::SERVO), None);
            checked = true;
        }
    }
    assert!(checked);

    // An Uno: pins 0-13 digital, 14-19 are A0-A5.
    let mut channels = [None; 20];
    for (ch, slot) in channels[14..].iter_mut().enumerate() {
        *slot = Some(ch as u8);
    }
    let mapping = encoded(|b| encode_analog_mapping(b, &channels));
    assert_eq!(&mapping[..2], &[0xF0, 0x6A]);
    assert_eq!(&mapping[2..16], &[0x7F; 14]);
    assert_eq!(&mapping[16..], &hex("00 01 02 03 04 05 F7")[..]);
    let mut parser: ReportParser = ReportParser::new();
    let mut checked = false;
    for &b in &mapping {
        if let Some(Report::AnalogMapping(m)) = parser.push(b) {
            assert_eq!(m.pin_of(0), Some(14));
            assert_eq!(m.pin_of(2), Some(16));
            assert_eq!(m.channel_of(15), Some(1));
            assert_eq!(m.channel_of(9), None);
            assert_eq!(m.pin_count(), 20);
            checked = true;
        }
    }
    assert!(checked);
}

#[test]
fn report_parser_skips_unknown_sysex_and_garbage() {
    let stream = hex("01 02 F0 10 20 30 F7 E0 00 04 F0 79 02 E1 7F 07 F7 F0 F7");
    let got = reports(&stream);
    assert_eq!(
        got,
        vec![
            "Analog { channel: 0, value: 512 }",
            "Analog { channel: 1, value: 1023 }"
        ]
    );
    let mut parser: ReportParser = ReportParser::new();
    stream.iter().for_each(|&b| {
        parser.push(b);
    });
    let stats = parser.stats();
    assert_eq!(stats.stray_bytes, 2);
    assert_eq!(stats.unknown, 1, "{stats:?}");
    assert_eq!(stats.truncated, 2, "{stats:?}"); // the cut F0 79 02 …, then the stray F7
    assert_eq!(stats.malformed, 1, "{stats:?}"); // F0 F7 has no ID
}

#[test]
fn overlong_sysex_is_dropped_whole() {
    let mut parser = ReportParser::<8>::new();
    let mut stream = vec![0xF0, 0x71];
    stream.extend([0x41; 20]);
    stream.extend(hex("F7 E0 00 04"));
    let got: Vec<_> = stream
        .iter()
        .filter_map(|&b| parser.push(b).map(|r| format!("{r:?}")))
        .collect();
    assert_eq!(got, vec!["Analog { channel: 0, value: 512 }"]);
    assert_eq!(parser.stats().overlong_sysex, 1);
}

#[test]
fn command_parser_reads_the_host_handshake() {
    let cmds = [
        Command::ReportVersion,
        Command::FirmwareQuery,
        Command::CapabilityQuery,
        Command::AnalogMappingQuery,
        Command::ServoConfig {
            pin: 9,
            min_us: 544,
            max_us: 2400,
        },
        Command::SetPinMode {
            pin: 14,
            mode: PinMode::ANALOG,
        },
        Command::ReportAnalog {
            channel: 0,
            enable: true,
        },
        Command::SamplingInterval { ms: 2 },
        Command::servo_write_us(9, 1500).unwrap(),
    ];
    let mut wire = Vec::new();
    for c in &cmds {
        wire.extend(enc(*c));
    }
    let mut parser: CommandParser = CommandParser::new();
    let got: Vec<Command> = wire.iter().filter_map(|&b| parser.push(b)).collect();
    assert_eq!(got, cmds);
    assert_eq!(parser.stats().total(), 0);
}
