//! cpgwalk's fuzz targets: the properties each target checks are [`properties`]'s functions,
//! re-exported here for `fuzz_targets/*.rs`.
//!
//! The saved corpus is replayed through them by the main workspace's tests
//! (`crates/cli/tests/fuzz_corpus.rs` compiles `src/properties.rs` as a module), so CI
//! replays it without building this crate, its own workspace for cargo-fuzz, a second
//! time.

pub mod properties;

pub use properties::*;

#[cfg(test)]
mod seeds {
    //! `cargo test -- --ignored write_wire_seeds` writes the wire targets' seed inputs
    //! (valid frames of every kind, from the encoders) into `corpus/`; `fuzz/seeds.sh`
    //! writes the file targets' seeds from the real files.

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
