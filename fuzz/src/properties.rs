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
//!   round-trips through its writer to the same value;
//! - the bench file, the robot file and the calibration never panic, and what they accept
//!   validates, builds the model or drives the bench without a panic (a refusal is a typed
//!   error) and prints back to itself.

use bench_io::dynamixel::{
    DEFAULT_PACKET_CAPACITY, InstructionParser, StatusError, StatusParser, encode_ping,
    encode_status,
};
use bench_io::firmata::{CommandParser, ReportParser, encode_analog};
use bench_io::{Calibration, Joint, LegId, Protocol, RawSensors};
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
    // The configured genes: the 12 CPG genes, the searched feedback gains, the legs' genes.
    let genes = run.config.search_box.layout().len();
    assert_eq!(run.strategy.bounds().len(), genes);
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

/// The bench file (`--bench FILE`, `--plant`, TOML; `dynamics::Bench` and its optional
/// `[randomize]` ranges, `dynamics::BenchRanges`): what loads validates, builds the kinetic
/// leg at `dt` = 1 ms or is refused with a typed error, and a short rollout of it ends
/// finite or says it did not through `is_finite` (no panic); so do the benches its ranges
/// draw at their ends and middle. The bench and its ranges print back to themselves.
pub fn bench_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok((bench, ranges)) = dynamics::Bench::from_toml_with_ranges(text) else {
        return;
    };
    bench.validate().expect("a loaded bench validates");
    roll_out(&bench);
    if let Some(ranges) = &ranges {
        ranges.validate().expect("loaded ranges validate");
        for u in [0.0, 0.5, 1.0] {
            if let Ok(drawn) = ranges.sample(&bench, [u; dynamics::DRAWS]) {
                drawn.validate().expect("a drawn bench validates");
                roll_out(&drawn);
            }
        }
    }
    let mut printed = toml::Table::try_from(bench).expect("a bench prints as a table");
    if let Some(ranges) = ranges {
        let table = toml::Value::try_from(ranges).expect("ranges print");
        printed.insert("randomize".into(), table);
    }
    let printed = printed.to_string();
    let again = dynamics::Bench::from_toml_with_ranges(&printed)
        .unwrap_or_else(|e| panic!("the printed bench does not load: {e}\n{printed}"));
    assert_eq!(again, (bench, ranges), "the bench does not round-trip");
    assert_eq!(
        dynamics::Bench::from_toml(&bench.to_toml()).expect("Bench::to_toml loads"),
        bench
    );
}

/// 100 steps of 1 ms of the kinetic leg on `bench`, the hip and knee swinging through
/// their ranges: no panic, and the state is finite or `is_finite` says it is not.
fn roll_out(bench: &dynamics::Bench) {
    let dt = 1e-3;
    let Ok(mut leg) = dynamics::DynamicLeg::new((), bench, dt, dynamics::substeps_for(dt)) else {
        return;
    };
    let [hip_lo, hip_hi] = bench.links.hip_range;
    let [knee_lo, knee_hi] = bench.links.knee_range;
    for k in 0..100 {
        let s = (f64::from(k) * 0.1).sin() * 0.5 + 0.5;
        let out = leg.step(
            hip_lo + s * (hip_hi - hip_lo),
            knee_lo + s * (knee_hi - knee_lo),
        );
        let finite = out.q.iter().chain(&out.v).all(|x| x.is_finite());
        assert!(
            finite || !leg.is_finite(),
            "step {k}: a non-finite state that is_finite does not report"
        );
        if !leg.is_finite() {
            return;
        }
    }
}

/// The robot file (`--robot FILE`, TOML, `gait::RobotFile`): what loads validates, and a
/// simulator of that robot on the kinematic and the kinetic model builds or is refused
/// with a typed error, and scores a genome for 0.1 s without a panic. The robot and its
/// geometry print back to themselves.
pub fn robot_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(file) = gait::RobotFile::parse(text) else {
        return;
    };
    file.robot.validate().expect("a loaded robot validates");
    let mut settings = gait::Settings {
        duration: 0.1,
        robot: file.robot,
        ..gait::Settings::default()
    };
    if let Some(geometry) = file.geometry {
        settings.leg = geometry;
    }
    let mut bench = dynamics::Bench::NOMINAL;
    bench.links.l1 = settings.leg.l1;
    bench.links.l2 = settings.leg.l2;
    bench.links.hip_height = settings.leg.hip_height;
    let dynamic = gait::Settings {
        model: gait::Model::Dynamic,
        ..settings
    }
    .with_bench(bench);
    let genome = gait::Genome {
        legs: gait::InterLeg {
            phase: 0.25,
            coupling: 0.5,
        },
        ..gait::Genome::EXAMPLE
    };
    for settings in [settings, dynamic] {
        if let Ok(sim) = gait::Simulator::new(settings) {
            let _ = sim.score(&genome);
        }
    }
    let mut printed = toml::Table::try_from(file.robot).expect("a robot prints as a table");
    if let Some(geometry) = file.geometry {
        let table = toml::Value::try_from(geometry).expect("a geometry prints");
        printed.insert("geometry".into(), table);
    }
    let printed = printed.to_string();
    let again = gait::RobotFile::parse(&printed)
        .unwrap_or_else(|e| panic!("the printed robot does not load: {e}\n{printed}"));
    assert_eq!(again, file, "the robot file does not round-trip");
}

/// The bench calibration (`--calibration FILE`, TOML, `bench_io::Calibration`), for each
/// protocol and one or two legs (`validate_for_legs`): what validates gives the drivers
/// in-range values only: distinct pins, channels and IDs within the wire's ranges, positive
/// intervals and timeouts, joint limits and the safe pose that map onto commands the
/// servos accept, commands that map back to finite angles, rate limits within the joint
/// limits, and sensor conversions without a panic. What parses prints back to the same
/// text, and what validates to the same value.
pub fn calibration(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(cal) = toml::from_str::<Calibration>(text) else {
        return;
    };
    let mut valid = false;
    for protocol in Protocol::ALL {
        for legs in 1..=bench_io::MAX_LEGS {
            if cal.validate_for_legs(protocol, legs).is_ok() {
                valid = true;
                calibration_in_range(&cal, protocol, legs);
            }
        }
    }
    let printed = cal.to_toml_string().expect("a calibration prints");
    let again: Calibration = toml::from_str(&printed)
        .unwrap_or_else(|e| panic!("the printed calibration does not parse: {e}\n{printed}"));
    assert_eq!(
        again.to_toml_string().expect("prints"),
        printed,
        "the calibration does not print back to itself"
    );
    if valid {
        let loaded = Calibration::from_toml_str_for_legs(&printed, Protocol::Firmata, 1)
            .or_else(|_| Calibration::from_toml_str_for_legs(&printed, Protocol::Dynamixel, 1));
        assert_eq!(loaded.expect("the printed calibration validates"), cal);
    }
}

/// The values the drivers and emulators take from a calibration validated for `protocol`
/// and `legs` legs.
fn calibration_in_range(cal: &Calibration, protocol: Protocol, legs: usize) {
    let leg_ids = &[LegId::First, LegId::Second][..legs];
    for &leg in leg_ids {
        let lc = cal.leg(leg);
        for joint in Joint::ALL {
            let j = lc.joint(joint);
            assert!(j.min_rad.is_finite() && j.max_rad.is_finite() && j.min_rad < j.max_rad);
            assert!(j.max_rate_rad_s.is_finite() && j.max_rate_rad_s > 0.0);
            let safe = lc.safe_pose.angles()[joint];
            assert!(
                (j.min_rad..=j.max_rad).contains(&safe),
                "{leg:?} {joint}: safe pose"
            );
            for (previous, target) in [(safe, j.max_rad), (safe, f64::NAN), (f64::NAN, j.min_rad)] {
                let next = j.limit(previous, target, 0.02);
                assert!(
                    (j.min_rad..=j.max_rad).contains(&next),
                    "{leg:?} {joint}: limit"
                );
            }
            let mid = 0.5 * j.min_rad + 0.5 * j.max_rad;
            for angle in [j.min_rad, j.max_rad, safe, mid] {
                match protocol {
                    Protocol::Firmata => {
                        let servo = *cal.firmata.wiring(leg).servo(joint);
                        let (lo, hi) = servo.writable_range();
                        assert!(lo <= hi, "{leg:?} {joint}: writable range");
                        let pulse = cal
                            .leg_pulse_us(leg, joint, angle)
                            .unwrap_or_else(|e| panic!("{leg:?} {joint} at {angle}: {e}"));
                        assert!((lo..=hi).contains(&pulse), "{leg:?} {joint}: pulse {pulse}");
                        let back = cal.leg_angle_from_pulse(leg, joint, pulse);
                        assert!(back.is_finite(), "{leg:?} {joint}: pulse {pulse} → {back}");
                    }
                    Protocol::Dynamixel => {
                        let ticks = cal
                            .leg_ticks(leg, joint, angle)
                            .unwrap_or_else(|e| panic!("{leg:?} {joint} at {angle}: {e}"));
                        assert!(
                            (0..=bench_io::dynamixel::MAX_POSITION_TICK).contains(&ticks),
                            "{leg:?} {joint}: {ticks} ticks"
                        );
                        let back = cal.leg_angle_from_ticks(leg, joint, ticks);
                        assert!(back.is_finite(), "{leg:?} {joint}: {ticks} ticks → {back}");
                    }
                }
            }
        }
    }
    match protocol {
        Protocol::Firmata => {
            let fw = &cal.firmata;
            assert!(fw.baud > 0 && fw.handshake_timeout_ms > 0);
            let interval = fw.sampling_interval_ms_for(legs);
            assert!((1..=bench_io::firmata::MAX_14BIT).contains(&interval));
            let mut pins = Vec::new();
            let mut channels = vec![fw.proximity_channel];
            for &leg in leg_ids {
                let w = fw.wiring(leg);
                pins.extend(Joint::ALL.map(|j| w.pin(j)));
                channels.extend(w.fsr_channels);
            }
            assert!(pins.iter().all(|p| (2..=127).contains(p)), "pins {pins:?}");
            assert!(channels.iter().all(|&c| c <= 15), "channels {channels:?}");
            assert!(all_distinct(&pins), "pins {pins:?}");
            assert!(all_distinct(&channels), "channels {channels:?}");
        }
        Protocol::Dynamixel => {
            let dx = &cal.dynamixel;
            assert!(bench_io::dynamixel::baud_code(dx.baud).is_some());
            assert!(dx.timeout_ms > 0);
            let mut ids = vec![dx.sensor_id];
            for &leg in leg_ids {
                let w = dx.wiring(leg);
                ids.extend(Joint::ALL.map(|j| w.id(j)));
            }
            assert!(
                ids.iter().all(|&id| id <= bench_io::dynamixel::MAX_ID),
                "{ids:?}"
            );
            assert!(all_distinct(&ids), "ids {ids:?}");
        }
    }
    // The sensor conversions: any counts, any distance or force, no panic.
    let max = cal.adc.max_counts();
    for counts in [0, 1, max / 2, max, u16::MAX] {
        let raw = RawSensors {
            proximity_counts: counts,
            foot_counts: [counts; bench_io::FOOT_SENSORS],
        };
        let sample = cal.sample(raw, None);
        assert!(sample.proximity_volts.is_finite());
        let _ = cal.leg_sample(raw.foot_counts, None);
    }
    for x in [0.0, 0.1, 1.0, -1.0, f64::NAN] {
        let _ = cal.proximity_counts(cal.rail.distance_m(x));
        let _ = cal.fsr_counts(x);
        let _ = cal.rail.body_x_m(x);
        let _ = cal.feedback.load(&[x, 1.0]);
    }
}

fn all_distinct<T: PartialEq>(values: &[T]) -> bool {
    values
        .iter()
        .enumerate()
        .all(|(i, v)| !values[i + 1..].contains(v))
}
