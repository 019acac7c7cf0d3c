//! The properties cpgwalk's parsers of untrusted input must keep for *any* bytes, one
//! function per fuzz target (`fuzz_targets/*.rs` call them under libFuzzer;
//! `crates/cli/tests/fuzz_corpus.rs` replays the saved corpus `corpus/<target>/` through
//! them on every test run, compiling this file as one of its modules).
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
