//! The properties cpgwalk's parsers of untrusted input must keep for *any* bytes, one
//! function per fuzz target (`fuzz_targets/*.rs` call them under libFuzzer; this crate's
//! tests replay the saved corpus `corpus/<target>/` through them on every CI run).
//!
//! Each function panics when a property fails, which is what libFuzzer reports:
//! - the wire parsers (Firmata both ways, Dynamixel both ways) never panic, and garbage
//!   never wedges them: a valid frame sent after any prefix is decoded again (at once for
//!   Firmata, whose command bytes resynchronise; within a packet-buffer of repetitions for
//!   Dynamixel, whose length field can swallow the bytes after a false header); a decoded
//!   Firmata command re-encodes to bytes that decode to the same command;
//! - the file loaders (gait file, evolve configuration, checkpoint) never panic, and what
//!   they accept is within every limit of `gait::limits` and `ga::MAX_POPULATION` and
//!   round-trips through its writer to the same value.

use bench_io::dynamixel::{
    DEFAULT_PACKET_CAPACITY, InstructionParser, StatusError, StatusParser, encode_ping,
    encode_status,
};
use bench_io::firmata::{CommandParser, ReportParser, encode_analog};
use ga::Strategy as _;
use gait::limits::{MAX_GENERATIONS, MAX_STEPS};

/// Firmata board → host reports ([`ReportParser`], the host side).
pub fn firmata_report(data: &[u8]) {
    let mut parser: ReportParser = ReportParser::new();
    for &b in data {
        let _ = parser.push(b);
    }
    let mut frame = [0u8; 8];
    let n = encode_analog(&mut frame, 3, 517).expect("a valid analog report");
    let mut decoded = None;
    for &b in &frame[..n] {
        if let Some(r) = parser.push(b) {
            decoded = Some(format!("{r:?}"));
        }
    }
    assert_eq!(
        decoded.as_deref(),
        Some("Analog { channel: 3, value: 517 }"),
        "the report parser did not recover after {data:02x?}"
    );
}

/// Firmata host → board commands ([`CommandParser`], the emulator's side): every decoded
/// command re-encodes to bytes that decode to the same command.
pub fn firmata_command(data: &[u8]) {
    let mut parser: CommandParser = CommandParser::new();
    for &b in data {
        if let Some(command) = parser.push(b) {
            let mut out = [0u8; 64];
            let n = command
                .encode(&mut out)
                .unwrap_or_else(|e| panic!("{command:?} decoded but does not encode: {e}"));
            let mut again: CommandParser = CommandParser::new();
            let back: Vec<_> = out[..n].iter().filter_map(|&b| again.push(b)).collect();
            assert_eq!(back, [command], "{command:?} does not round-trip");
        }
    }
}

/// Dynamixel status packets ([`StatusParser`], the host side).
pub fn dynamixel_status(data: &[u8]) {
    let mut parser: StatusParser = StatusParser::new();
    for &b in data {
        let _ = parser.push(b);
    }
    let mut packet = [0u8; 32];
    let n = encode_status(&mut packet, 2, StatusError(0), &[0x06, 0x04, 0x2A])
        .expect("a valid status packet");
    assert!(
        resynchronises(n, |b| parser.push(b).is_some(), &packet[..n]),
        "the status parser did not recover after {data:02x?}"
    );
}

/// Dynamixel instruction packets ([`InstructionParser`], the emulator's side).
pub fn dynamixel_instruction(data: &[u8]) {
    let mut parser: InstructionParser = InstructionParser::new();
    for &b in data {
        let _ = parser.push(b);
    }
    let mut packet = [0u8; 16];
    let n = encode_ping(&mut packet, 1).expect("a valid ping");
    assert!(
        resynchronises(n, |b| parser.push(b).is_some(), &packet[..n]),
        "the instruction parser did not recover after {data:02x?}"
    );
}

/// Sends `packet` again and again, as many times as a full packet buffer holds and two
/// more, and says whether one of them was decoded.
fn resynchronises(len: usize, mut push: impl FnMut(u8) -> bool, packet: &[u8]) -> bool {
    let repeats = DEFAULT_PACKET_CAPACITY / len + 2;
    let mut decoded = false;
    for _ in 0..repeats {
        for &b in packet {
            decoded |= push(b);
        }
    }
    decoded
}

/// A gait file (`best.json`, `--params`): what loads has valid settings within
/// [`MAX_STEPS`] and a genome the simulator accepts, and prints back to itself.
pub fn gait_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(gait) = gait::file::GaitFile::from_json(text) else {
        return;
    };
    let steps = gait
        .settings
        .validate()
        .expect("a loaded gait has valid settings");
    assert!(steps <= MAX_STEPS);
    let sim = gait::Simulator::new(gait.settings).expect("valid settings");
    sim.cpg(&gait.genome)
        .expect("a loaded gait has a valid genome");
    let again = gait::file::GaitFile::from_json(&gait.to_json()).expect("printed gait loads");
    assert_eq!(again, gait);
}

/// The evolve configuration (`--config FILE`, TOML): what parses and validates asks for at
/// most [`ga::MAX_POPULATION`] genomes per generation, [`MAX_GENERATIONS`] generations and
/// [`MAX_STEPS`] steps per rollout, and prints back to itself.
pub fn evolve_config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(config) = toml::from_str::<gait::EvolveConfig>(text) else {
        return;
    };
    if config.validate().is_err() {
        return;
    }
    within_limits(&config);
    let printed = toml::to_string_pretty(&config).expect("a valid configuration prints");
    let again: gait::EvolveConfig = toml::from_str(&printed).expect("printed config parses");
    assert_eq!(again, config);
}

/// The run checkpoint (`checkpoint.json`, `--resume`, `Optimizer.from_json`): what parses
/// and validates is within the limits, its optimiser belongs to its configuration and asks
/// for at most [`ga::MAX_POPULATION`] genomes of the configured genes.
pub fn checkpoint(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(state) = gait::RunCheckpoint::from_json(text) else {
        return;
    };
    let Ok(mut run) = state.validate() else {
        return;
    };
    within_limits(&run.config);
    let genes = run.strategy.bounds().len();
    assert_eq!(genes, gait::GENE_NAMES.len());
    let asked = run.strategy.ask();
    assert!(asked.len() <= ga::MAX_POPULATION);
    assert!(asked.iter().all(|g| g.len() == genes));
}

fn within_limits(config: &gait::EvolveConfig) {
    let steps = config.settings.validate().expect("validated settings");
    assert!(steps <= MAX_STEPS);
    assert!(
        config
            .stop
            .max_generations
            .is_some_and(|g| g <= MAX_GENERATIONS)
    );
    let mut strategy = config.strategy(0).expect("a validated strategy builds");
    assert!(strategy.ask().len() <= ga::MAX_POPULATION);
}

#[cfg(test)]
mod replay {
    //! Every input of the saved corpus through its target's properties.

    use std::path::Path;

    fn replay(target: &str, check: fn(&[u8])) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("corpus")
            .join(target);
        let entries = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("no corpus for {target} at {}: {e}", dir.display()));
        let mut count = 0;
        for entry in entries {
            let path = entry.unwrap().path();
            let data = std::fs::read(&path).unwrap();
            let result = std::panic::catch_unwind(|| check(&data));
            assert!(result.is_ok(), "{target}: {} fails", path.display());
            count += 1;
        }
        assert!(count > 0, "the {target} corpus is empty");
    }

    #[test]
    fn firmata_report() {
        replay("firmata_report", super::firmata_report);
    }
    #[test]
    fn firmata_command() {
        replay("firmata_command", super::firmata_command);
    }
    #[test]
    fn dynamixel_status() {
        replay("dynamixel_status", super::dynamixel_status);
    }
    #[test]
    fn dynamixel_instruction() {
        replay("dynamixel_instruction", super::dynamixel_instruction);
    }
    #[test]
    fn gait_file() {
        replay("gait_file", super::gait_file);
    }
    #[test]
    fn evolve_config() {
        replay("evolve_config", super::evolve_config);
    }
    #[test]
    fn checkpoint() {
        replay("checkpoint", super::checkpoint);
    }
}

#[cfg(test)]
mod seeds {
    //! `cargo test -- --ignored write_wire_seeds` writes the wire targets' seed inputs
    //! (valid frames of every kind, from the encoders) into `corpus/`; `fuzz/run.sh`
    //! adds the file targets' seeds from the CLI.

    use bench_io::dynamixel as dxl;
    use bench_io::firmata::{self as fm, Command, PinCapability, PinMode};

    fn write(target: &str, name: &str, bytes: &[u8]) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("corpus")
            .join(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(format!("seed-{name}")), bytes).unwrap();
    }

    fn encoded(f: impl FnOnce(&mut [u8]) -> Result<usize, bench_io::EncodeError>) -> Vec<u8> {
        let mut buf = [0u8; 600];
        let n = f(&mut buf).unwrap();
        buf[..n].to_vec()
    }

    #[test]
    #[ignore = "writes the seed corpus"]
    fn write_wire_seeds() {
        let servo = [PinCapability {
            mode: PinMode::SERVO,
            resolution: 14,
        }];
        let analog = [PinCapability {
            mode: PinMode::ANALOG,
            resolution: 10,
        }];
        let reports = [
            ("version", encoded(|b| fm::encode_version(b, 2, 5))),
            (
                "firmware",
                encoded(|b| fm::encode_firmware(b, 2, 5, "StandardFirmata")),
            ),
            ("analog", encoded(|b| fm::encode_analog(b, 0, 1023))),
            ("digital", encoded(|b| fm::encode_digital(b, 1, 0x55))),
            (
                "pin-state",
                encoded(|b| fm::encode_pin_state(b, 9, PinMode::SERVO, 1500)),
            ),
            ("string", encoded(|b| fm::encode_string(b, "low battery"))),
            (
                "capabilities",
                encoded(|b| fm::encode_capabilities(b, &[&servo, &analog, &[]])),
            ),
            (
                "mapping",
                encoded(|b| fm::encode_analog_mapping(b, &[None, None, Some(0), Some(1)])),
            ),
        ];
        let mut all = Vec::new();
        for (name, bytes) in &reports {
            write("firmata_report", name, bytes);
            all.extend_from_slice(bytes);
        }
        write("firmata_report", "all", &all);

        let commands = [
            Command::ReportVersion,
            Command::FirmwareQuery,
            Command::CapabilityQuery,
            Command::AnalogMappingQuery,
            Command::PinStateQuery { pin: 9 },
            Command::SetPinMode {
                pin: 9,
                mode: PinMode::SERVO,
            },
            Command::SetDigitalPinValue { pin: 4, high: true },
            Command::ReportAnalog {
                channel: 0,
                enable: true,
            },
            Command::ReportDigital {
                port: 0,
                enable: false,
            },
            Command::DigitalPortWrite { port: 1, pins: 3 },
            Command::AnalogWrite {
                pin: 9,
                value: 1500,
            },
            Command::ExtendedAnalogWrite {
                pin: 40,
                value: 1_000_000,
            },
            Command::ServoConfig {
                pin: 10,
                min_us: 544,
                max_us: 2400,
            },
            Command::SamplingInterval { ms: 10 },
            Command::SystemReset,
        ];
        let mut all = Vec::new();
        for (i, c) in commands.iter().enumerate() {
            let bytes = encoded(|b| c.encode(b));
            write("firmata_command", &format!("{i:02}"), &bytes);
            all.extend_from_slice(&bytes);
        }
        write("firmata_command", "all", &all);

        let statuses = [
            (
                "ping",
                encoded(|b| dxl::encode_status(b, 1, dxl::StatusError(0), &[0x06, 0x04, 0x26])),
            ),
            (
                "read",
                encoded(|b| {
                    dxl::encode_status(b, 2, dxl::StatusError(0), &[0xFF, 0xFF, 0xFD, 0x00, 7])
                }),
            ),
            (
                "error",
                encoded(|b| dxl::encode_status(b, 1, dxl::StatusError(0x80 | 7), &[])),
            ),
        ];
        for (name, bytes) in &statuses {
            write("dynamixel_status", name, bytes);
        }
        let instructions = [
            ("ping", encoded(|b| dxl::encode_ping(b, 1))),
            ("read", encoded(|b| dxl::encode_read(b, 1, 132, 4))),
            (
                "write",
                encoded(|b| dxl::encode_write(b, 2, 116, &[0xFF, 0xFF, 0xFD, 0x00])),
            ),
            (
                "sync-read",
                encoded(|b| dxl::encode_sync_read(b, 132, 4, &[1, 2])),
            ),
            (
                "sync-write",
                encoded(|b| {
                    dxl::encode_sync_write(b, 116, 4, &[(1, &[0, 8, 0, 0]), (2, &[0, 4, 0, 0])])
                }),
            ),
            ("reboot", encoded(|b| dxl::encode_reboot(b, 1))),
        ];
        for (name, bytes) in &instructions {
            write("dynamixel_instruction", name, bytes);
        }
    }
}
