//! Properties of the Firmata codec: the parsers never panic, whatever the bytes; every
//! message kind survives encode → parse in both directions; any garbage before a message is
//! skipped.

use bench_io::firmata::{
    Command, CommandParser, MAX_14BIT, MAX_21BIT, PinCapability, PinMode, Report, ReportParser,
    encode_analog, encode_analog_mapping, encode_capabilities, encode_digital, encode_firmware,
    encode_pin_state, encode_string, encode_version,
};
use proptest::prelude::*;

fn any_command() -> impl Strategy<Value = Command> {
    let pin = 0..=127u8;
    let nibble = 0..=15u8;
    prop_oneof![
        Just(Command::ReportVersion),
        Just(Command::FirmwareQuery),
        Just(Command::CapabilityQuery),
        Just(Command::AnalogMappingQuery),
        Just(Command::SystemReset),
        pin.clone().prop_map(|pin| Command::PinStateQuery { pin }),
        (pin.clone(), 0..=127u8).prop_map(|(pin, m)| Command::SetPinMode {
            pin,
            mode: PinMode(m)
        }),
        (pin.clone(), any::<bool>())
            .prop_map(|(pin, high)| Command::SetDigitalPinValue { pin, high }),
        (nibble.clone(), any::<bool>())
            .prop_map(|(channel, enable)| Command::ReportAnalog { channel, enable }),
        (nibble.clone(), any::<bool>())
            .prop_map(|(port, enable)| Command::ReportDigital { port, enable }),
        (nibble.clone(), any::<u8>())
            .prop_map(|(port, pins)| Command::DigitalPortWrite { port, pins }),
        (nibble, 0..=MAX_14BIT).prop_map(|(pin, value)| Command::AnalogWrite { pin, value }),
        (pin.clone(), 0..=MAX_21BIT)
            .prop_map(|(pin, value)| Command::ExtendedAnalogWrite { pin, value }),
        (pin, 0..=MAX_14BIT, 0..=MAX_14BIT).prop_map(|(pin, min_us, max_us)| {
            Command::ServoConfig {
                pin,
                min_us,
                max_us,
            }
        }),
        (0..=MAX_14BIT).prop_map(|ms| Command::SamplingInterval { ms }),
    ]
}

/// An owned copy of a [`Report`], to compare with what was encoded.
#[derive(Debug, Clone, PartialEq)]
enum Owned {
    Version(u8, u8),
    Firmware(u8, u8, String),
    Capabilities(Vec<Vec<(u8, u8)>>),
    AnalogMapping(Vec<Option<u8>>),
    PinState(u8, u8, u32),
    Analog(u8, u16),
    Digital(u8, u8),
    String(String),
}

fn own(r: Report<'_>) -> Owned {
    match r {
        Report::Version { major, minor } => Owned::Version(major, minor),
        Report::Firmware { major, minor, name } => Owned::Firmware(major, minor, name.to_string()),
        Report::Capabilities(c) => Owned::Capabilities(
            c.pins()
                .map(|p| p.iter().map(|c| (c.mode.0, c.resolution)).collect())
                .collect(),
        ),
        Report::AnalogMapping(m) => Owned::AnalogMapping(m.channels().collect()),
        Report::PinState { pin, mode, state } => Owned::PinState(pin, mode.0, state),
        Report::Analog { channel, value } => Owned::Analog(channel, value),
        Report::Digital { port, pins } => Owned::Digital(port, pins),
        Report::String(t) => Owned::String(t.to_string()),
    }
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof!["[ -~]{0,24}", "[\u{0}-\u{3fff}]{0,8}"]
}

fn any_report() -> impl Strategy<Value = Owned> {
    let b7 = 0..=127u8;
    prop_oneof![
        (b7.clone(), b7.clone()).prop_map(|(a, b)| Owned::Version(a, b)),
        (b7.clone(), b7.clone(), text()).prop_map(|(a, b, s)| Owned::Firmware(a, b, s)),
        prop::collection::vec(prop::collection::vec((0..=126u8, b7.clone()), 0..6), 0..24)
            .prop_map(Owned::Capabilities),
        prop::collection::vec(prop::option::of(0..=126u8), 0..80).prop_map(Owned::AnalogMapping),
        (b7.clone(), b7, 0..(1u32 << 28)).prop_map(|(p, m, s)| Owned::PinState(p, m, s)),
        (0..=15u8, 0..=MAX_14BIT).prop_map(|(c, v)| Owned::Analog(c, v)),
        (0..=15u8, any::<u8>()).prop_map(|(p, v)| Owned::Digital(p, v)),
        text().prop_map(Owned::String),
    ]
}

fn encode_report(r: &Owned) -> Vec<u8> {
    let mut buf = vec![0u8; 4096];
    let n = match r {
        Owned::Version(a, b) => encode_version(&mut buf, *a, *b),
        Owned::Firmware(a, b, s) => encode_firmware(&mut buf, *a, *b, s),
        Owned::Capabilities(pins) => {
            let caps: Vec<Vec<PinCapability>> = pins
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|&(m, r)| PinCapability {
                            mode: PinMode(m),
                            resolution: r,
                        })
                        .collect()
                })
                .collect();
            let slices: Vec<&[PinCapability]> = caps.iter().map(Vec::as_slice).collect();
            encode_capabilities(&mut buf, &slices)
        }
        Owned::AnalogMapping(m) => encode_analog_mapping(&mut buf, m),
        Owned::PinState(p, m, s) => encode_pin_state(&mut buf, *p, PinMode(*m), *s),
        Owned::Analog(c, v) => encode_analog(&mut buf, *c, *v),
        Owned::Digital(p, v) => encode_digital(&mut buf, *p, *v),
        Owned::String(s) => encode_string(&mut buf, s),
    }
    .expect("valid report must encode");
    buf.truncate(n);
    buf
}

fn parse_reports(parser: &mut ReportParser, bytes: &[u8]) -> Vec<Owned> {
    bytes
        .iter()
        .filter_map(|&b| parser.push(b).map(own))
        .collect()
}

proptest! {
    #[test]
    fn parsers_never_panic_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let mut small = ReportParser::<4>::new();
        let mut big: ReportParser = ReportParser::new();
        let mut cmd_small = CommandParser::<2>::new();
        let mut cmd: CommandParser = CommandParser::new();
        for &b in &bytes {
            let _ = small.push(b).map(own);
            let _ = big.push(b).map(own);
            let _ = cmd_small.push(b);
            let _ = cmd.push(b);
        }
    }

    #[test]
    fn biased_bytes_never_panic(
        bytes in prop::collection::vec(
            prop_oneof![Just(0xF0u8), Just(0xF7), Just(0x7F), Just(0x6C), Just(0x79), 0xE0..=0xFFu8, any::<u8>()],
            0..400,
        )
    ) {
        let mut parser: ReportParser = ReportParser::new();
        let mut cmd: CommandParser = CommandParser::new();
        for &b in &bytes {
            let _ = parser.push(b).map(own);
            let _ = cmd.push(b);
        }
    }

    #[test]
    fn commands_round_trip(cmds in prop::collection::vec(any_command(), 1..20)) {
        let mut wire = Vec::new();
        for c in &cmds {
            let mut buf = [0u8; bench_io::firmata::MAX_COMMAND_LEN];
            let n = c.encode(&mut buf).expect("valid command must encode");
            wire.extend_from_slice(&buf[..n]);
        }
        let mut parser: CommandParser = CommandParser::new();
        let got: Vec<Command> = wire.iter().filter_map(|&b| parser.push(b)).collect();
        prop_assert_eq!(got, cmds);
        prop_assert_eq!(parser.stats().total(), 0);
    }

    #[test]
    fn reports_round_trip(reports in prop::collection::vec(any_report(), 1..10)) {
        let wire: Vec<u8> = reports.iter().flat_map(encode_report).collect();
        let mut parser: ReportParser = ReportParser::new();
        prop_assert_eq!(parse_reports(&mut parser, &wire), reports);
        prop_assert_eq!(parser.stats().total(), 0);
    }

    #[test]
    fn any_garbage_before_a_report_is_skipped(
        garbage in prop::collection::vec(any::<u8>(), 0..64),
        report in any_report(),
    ) {
        let mut wire = garbage;
        wire.extend(encode_report(&report));
        let mut parser: ReportParser = ReportParser::new();
        let got = parse_reports(&mut parser, &wire);
        prop_assert_eq!(got.last(), Some(&report));
    }

    #[test]
    fn any_garbage_before_a_command_is_skipped(
        garbage in prop::collection::vec(any::<u8>(), 0..64),
        cmd in any_command(),
    ) {
        let mut wire = garbage;
        let mut buf = [0u8; 8];
        let n = cmd.encode(&mut buf).expect("valid command must encode");
        wire.extend_from_slice(&buf[..n]);
        let mut parser: CommandParser = CommandParser::new();
        let got: Vec<Command> = wire.iter().filter_map(|&b| parser.push(b)).collect();
        prop_assert_eq!(got.last(), Some(&cmd));
    }

    #[test]
    fn truncated_reports_yield_nothing_and_do_not_block_the_next(
        report in any_report(),
        next in (0..=15u8, 0..=MAX_14BIT),
        cut in any::<prop::sample::Index>(),
    ) {
        let wire = encode_report(&report);
        let cut = cut.index(wire.len()); // strictly shorter than the message
        let mut stream = wire[..cut].to_vec();
        stream.extend(encode_report(&Owned::Analog(next.0, next.1)));
        let mut parser: ReportParser = ReportParser::new();
        prop_assert_eq!(parse_reports(&mut parser, &stream), vec![Owned::Analog(next.0, next.1)]);
    }

    #[test]
    fn encoders_reject_small_buffers_without_panicking(cmd in any_command(), cap in 0usize..8) {
        let mut buf = vec![0u8; cap];
        let _ = cmd.encode(&mut buf);
    }
}
