//! A two-leg bench: the calibration's second leg (its keys, validated only for two legs, and
//! their clashes), the wire of four servos and two FSR sets over the host drivers and the
//! emulators (Firmata pulses on four pins in one write, one Dynamixel SYNC WRITE of IDs 1–4
//! that the emulator's parser reads back), the mock's two-leg plant, and the two-leg
//! controller: both legs' CPGs stepped as the simulator steps them, limits and stance per
//! leg, and a safe stop that ramps both legs.

use std::io::{Read, Write};
use std::time::Duration;

use bench_io::controller::{
    Action, Controller, ControllerConfig, Cpgs, DeviceOp, End, Inputs, Phase, Step,
    stance_threshold_n,
};
use bench_io::dynamixel::{
    GOAL_POSITION, Instruction, InstructionParser, TORQUE_ENABLE, encode_sync_write,
};
use bench_io::emulator::{DynamixelEmulator, Emulator, EmulatorStream, FirmataEmulator};
use bench_io::firmata::Command;
use bench_io::host::{HostBench, Port};
use bench_io::mock::{MockBench, MockConfig, Plant};
use bench_io::{
    Calibration, CalibrationError, Error as _, Joint, JointActuator, JointAngles, LegId, Legs,
    LinkHealth, ManualClock, Protocol, Sensors,
};
use gait::{Coupling, Genome, InterLeg, Mount, Name, Robot, Settings, Simulator};

use crate::util::encoded;

const MS: Duration = Duration::from_millis(1);
const PERIOD: Duration = Duration::from_millis(10);
const HIPS: [f64; 2] = [0.06, -0.06];

// ---- Calibration ------------------------------------------------------------------------------

fn two_leg_error(toml: &str, protocol: Protocol) -> CalibrationError {
    Calibration::from_toml_str_for_legs(toml, protocol, 2).unwrap_err()
}

#[test]
fn the_stock_calibration_has_a_second_leg_on_its_own_pins_and_ids() {
    let cal = Calibration::default();
    for protocol in Protocol::ALL {
        cal.validate_for_legs(protocol, 2).unwrap();
    }
    let fw = cal.firmata.wiring(LegId::Second);
    assert_eq!((fw.hip_pin, fw.knee_pin, fw.fsr_channels), (11, 12, [3, 4]));
    let dx = cal.dynamixel.wiring(LegId::Second);
    assert_eq!((dx.hip_id, dx.knee_id), (3, 4));
    // The first leg's keys are what they always were.
    let first = cal.firmata.wiring(LegId::First);
    assert_eq!(
        (first.hip_pin, first.knee_pin, first.fsr_channels),
        (9, 10, [1, 2])
    );
    assert_eq!(cal.leg(LegId::First).safe_pose, cal.safe_pose);
    // Five channels at 2 ms would overrun 57600 baud: two legs sample every 4 ms by default.
    assert_eq!(cal.firmata.sampling_interval_ms_for(1), 2);
    assert_eq!(cal.firmata.sampling_interval_ms_for(2), 4);
    assert!(matches!(
        cal.validate_for_legs(Protocol::Firmata, 3),
        Err(CalibrationError::LegCount { legs: 3 })
    ));
}

#[test]
fn a_one_leg_file_is_never_checked_for_the_second_leg() {
    // Pin 11 is the second leg's hip by default: fine for one leg, a clash for two.
    let text = "[firmata]\nhip_pin = 11\n";
    Calibration::from_toml_str_for(text, Protocol::Firmata).unwrap();
    Calibration::from_toml_str_for_legs(text, Protocol::Firmata, 1).unwrap();
    let e = two_leg_error(text, Protocol::Firmata);
    let msg = e.to_string();
    assert!(
        msg.contains("firmata.hip_pin") && msg.contains("firmata.leg2.hip_pin"),
        "{msg}"
    );
    assert!(msg.contains("give each its own"), "{msg}");
}

#[test]
fn the_second_legs_keys_are_read_and_validated_with_their_names() {
    let text = "\
[leg2.hip]
direction = \"reversed\"
min_rad = -1.0
max_rad = 1.0
[leg2.safe_pose]
knee_rad = 0.8
[firmata.leg2]
hip_pin = 5
knee_pin = 6
fsr_channels = [4, 5]
[dynamixel.leg2]
hip_id = 7
knee_id = 8
hip_tick_offset = 12
";
    let cal = Calibration::from_toml_str_for_legs(text, Protocol::Firmata, 2).unwrap();
    Calibration::from_toml_str_for_legs(text, Protocol::Dynamixel, 2).unwrap();
    let leg2 = cal.leg(LegId::Second);
    assert_eq!(leg2.hip.min_rad, -1.0);
    assert_eq!(leg2.safe_pose.knee_rad, 0.8);
    assert_eq!(cal.firmata.leg2.fsr_channels, [4, 5]);
    assert_eq!(cal.dynamixel.wiring(LegId::Second).id(Joint::Knee), 8);
    // A reversed hip: the same angle is the mirrored pulse.
    let centre = cal.firmata.leg2.hip_servo.center_us;
    let first = f64::from(cal.pulse_us(Joint::Hip, 0.3).unwrap()) - centre;
    let second = f64::from(cal.leg_pulse_us(LegId::Second, Joint::Hip, 0.3).unwrap()) - centre;
    assert!((first + second).abs() <= 1.0, "{first} {second}");
    // Out of the second leg's limits, named as its key.
    let e = cal
        .leg_pulse_us(LegId::Second, Joint::Hip, 1.2)
        .unwrap_err();
    assert!(e.to_string().contains("leg2.hip.min_rad/max_rad"), "{e}");
    // The file round-trips.
    let again = cal.to_toml_string().unwrap();
    assert_eq!(
        Calibration::from_toml_str_for_legs(&again, Protocol::Firmata, 2).unwrap(),
        cal
    );

    for (toml, protocol, fields) in [
        (
            "[dynamixel.leg2]\nhip_id = 100\n",
            Protocol::Dynamixel,
            ["dynamixel.leg2.hip_id", "dynamixel.sensor_id"],
        ),
        (
            "[dynamixel.leg2]\nknee_id = 2\n",
            Protocol::Dynamixel,
            ["dynamixel.knee_id", "dynamixel.leg2.knee_id"],
        ),
        (
            "[firmata.leg2]\nfsr_channels = [0, 4]\n",
            Protocol::Firmata,
            ["firmata.proximity_channel", "firmata.leg2.fsr_channels[0]"],
        ),
        (
            "[firmata.leg2]\nknee_pin = 1\n",
            Protocol::Firmata,
            ["firmata.leg2.knee_pin", "serial link"],
        ),
        (
            "[leg2.knee]\nmax_rad = 0.5\n",
            Protocol::Firmata,
            ["leg2.safe_pose.knee_rad", "within the joint limits"],
        ),
        (
            "[leg2.hip]\nmax_rate_rad_s = 0.0\n",
            Protocol::Dynamixel,
            ["leg2.hip.max_rate_rad_s", "greater than 0"],
        ),
        (
            "[firmata]\nsampling_interval_ms = 2\n",
            Protocol::Firmata,
            ["firmata.sampling_interval_ms", "80 % of firmata.baud"],
        ),
        (
            "[firmata.leg2.knee_servo]\nmax_us = 3000\n",
            Protocol::Firmata,
            ["firmata.leg2.knee_servo.max_us", "int8"],
        ),
        (
            "[dynamixel.leg2]\nknee_tick_offset = 3000\n",
            Protocol::Dynamixel,
            ["dynamixel.leg2.knee_tick_offset", "0..=4095"],
        ),
    ] {
        let msg = two_leg_error(toml, protocol).to_string();
        for field in fields {
            assert!(msg.contains(field), "{toml}: {msg}");
        }
        // Each is a two-leg problem only.
        Calibration::from_toml_str_for(toml, protocol).unwrap();
    }
    // The 2 ms refusal says the shortest interval that fits: 4 ms at 57600 baud, 1 ms at 1M.
    let msg = two_leg_error("[firmata]\nsampling_interval_ms = 2\n", Protocol::Firmata);
    assert!(
        matches!(msg, CalibrationError::OutOfRange { min, .. } if min == 4.0),
        "{msg:?}"
    );
    Calibration::from_toml_str_for_legs(
        "[firmata]\nsampling_interval_ms = 2\nbaud = 1000000\n",
        Protocol::Firmata,
        2,
    )
    .unwrap();
}

// ---- The wire: four servos, two FSR sets ------------------------------------------------------

/// A port that records every write on its way to the emulator.
struct Recorder<E> {
    inner: EmulatorStream<E>,
    writes: Vec<Vec<u8>>,
}

impl<E: Emulator> Read for Recorder<E> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.inner.read(buf)
    }
}

impl<E: Emulator> Write for Recorder<E> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writes.push(buf.to_vec());
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl<E: Emulator> Port for Recorder<E> {
    fn set_read_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.inner.set_read_timeout(timeout)
    }
}

fn two_leg_mock(cal: Calibration, config: MockConfig) -> MockBench {
    MockBench::new(cal, config.two_legs(HIPS)).unwrap()
}

/// A two-leg host bench over `emulator`, every write recorded.
fn open_two_legs<E: Emulator>(
    protocol: Protocol,
    emulator: E,
    cal: &Calibration,
) -> HostBench<Recorder<E>, ManualClock> {
    let port = Recorder {
        inner: EmulatorStream::new(emulator, MS),
        writes: Vec::new(),
    };
    let (bench, found) =
        HostBench::open_two_legs(protocol, port, cal, ManualClock::stepping(MS), PERIOD).unwrap();
    assert!(!found.is_empty());
    assert_eq!(bench.leg_count(), 2);
    bench
}

fn emulated_bench<E: Emulator>(bench: &mut HostBench<Recorder<E>, ManualClock>) -> &MockBench {
    bench.port_mut().inner.emulator().bench()
}

const FRONT: JointAngles = JointAngles {
    hip: 0.3,
    knee: 0.9,
};
const REAR: JointAngles = JointAngles {
    hip: -0.2,
    knee: 0.6,
};

#[test]
fn firmata_writes_four_pulses_in_one_write_and_reads_both_fsr_sets() {
    let cal = Calibration::default();
    let emulator = FirmataEmulator::new(two_leg_mock(cal, MockConfig::hobby(3)));
    let mut bench = open_two_legs(Protocol::Firmata, emulator, &cal);
    // The handshake sampled at the two-leg interval and turned on A0-A4.
    let handshake: Vec<u8> = bench.port_mut().writes.concat();
    let interval = encoded(|b| Command::SamplingInterval { ms: 4 }.encode(b));
    assert!(
        handshake.windows(interval.len()).any(|w| w == interval),
        "{handshake:02X?}"
    );
    for channel in 0..5 {
        let on = encoded(|b| {
            Command::ReportAnalog {
                channel,
                enable: true,
            }
            .encode(b)
        });
        assert!(handshake.windows(on.len()).any(|w| w == on), "A{channel}");
    }
    bench.write_legs(Legs::two(FRONT, REAR)).unwrap();
    bench.enable_torque().unwrap();
    bench.port_mut().writes.clear();
    bench.write_legs(Legs::two(FRONT, REAR)).unwrap();
    let writes = std::mem::take(&mut bench.port_mut().writes);
    assert_eq!(writes.len(), 1, "one serial write: {writes:02X?}");
    let mut expected = Vec::new();
    for (leg, pin, joint, angle) in [
        (LegId::First, 9, Joint::Hip, FRONT.hip),
        (LegId::First, 10, Joint::Knee, FRONT.knee),
        (LegId::Second, 11, Joint::Hip, REAR.hip),
        (LegId::Second, 12, Joint::Knee, REAR.knee),
    ] {
        let us = cal.leg_pulse_us(leg, joint, angle).unwrap();
        expected.extend(encoded(|b| {
            Command::servo_write_us(pin, us).unwrap().encode(b)
        }));
    }
    assert_eq!(writes[0], expected);
    // The board moved both legs' servos.
    for _ in 0..500 {
        bench.port_mut().inner.advance(MS);
    }
    let mock = emulated_bench(&mut bench);
    for (leg, want) in [(LegId::First, FRONT), (LegId::Second, REAR)] {
        let got = mock.leg_commanded(leg).unwrap();
        assert!(
            (got.hip - want.hip).abs() < 0.01 && (got.knee - want.knee).abs() < 0.01,
            "{leg}: {got:?}"
        );
        for joint in Joint::ALL {
            assert!(mock.leg_torque(leg, joint), "{leg} {joint} attached");
        }
    }
    // Both legs' FSRs arrive, in the air (zero) or not.
    let reading = bench.read_legs().unwrap();
    let second = reading.second.expect("the second leg's FSRs");
    assert!(second.foot_force_n.iter().all(Result::is_ok));
    assert_eq!(second.joint_angles, None, "hobby servos report nothing");
    // Release detaches all four.
    bench.release().unwrap();
    bench.port_mut().inner.advance(MS);
    let mock = emulated_bench(&mut bench);
    for leg in LegId::ALL {
        for joint in Joint::ALL {
            assert!(!mock.leg_torque(leg, joint), "{leg} {joint} released");
        }
    }
}

#[test]
fn dynamixel_sync_writes_ids_1_to_4_which_the_emulator_reads_back() {
    let cal = Calibration::default();
    let emulator = DynamixelEmulator::new(two_leg_mock(cal, MockConfig::dynamixel(3)));
    let mut bench = open_two_legs(Protocol::Dynamixel, emulator, &cal);
    bench.enable_torque().unwrap();
    let torque = bench.port_mut().writes.pop().unwrap();
    let on = [1u8];
    let four = [(1, &on[..]), (2, &on[..]), (3, &on[..]), (4, &on[..])];
    assert_eq!(
        torque,
        encoded(|b| encode_sync_write(b, TORQUE_ENABLE.address, 1, &four))
    );
    bench.port_mut().writes.clear();
    bench.write_legs(Legs::two(FRONT, REAR)).unwrap();
    let writes = std::mem::take(&mut bench.port_mut().writes);
    assert_eq!(writes.len(), 1, "one SYNC WRITE: {writes:02X?}");
    // The packet, through the device side's parser: four goals, IDs 1-4, in order.
    let mut parser: InstructionParser = InstructionParser::new();
    let mut seen = Vec::new();
    for &b in &writes[0] {
        if let Some(packet) = parser.push(b)
            && let Instruction::SyncWrite(sync) = packet.instruction
        {
            assert_eq!((sync.address, sync.length), (GOAL_POSITION.address, 4));
            for (id, data) in sync.entries() {
                seen.push((id, i32::from_le_bytes(data.try_into().unwrap())));
            }
        }
    }
    let expected: Vec<(u8, i32)> = [
        (1, LegId::First, Joint::Hip, FRONT.hip),
        (2, LegId::First, Joint::Knee, FRONT.knee),
        (3, LegId::Second, Joint::Hip, REAR.hip),
        (4, LegId::Second, Joint::Knee, REAR.knee),
    ]
    .map(|(id, leg, joint, angle)| (id, cal.leg_ticks(leg, joint, angle).unwrap()))
    .to_vec();
    assert_eq!(seen, expected);
    assert_eq!(parser.stats().total(), 0);
    // Both legs follow, and both report their present positions and FSRs.
    for _ in 0..600 {
        bench.port_mut().inner.advance(MS);
    }
    let reading = bench.read_legs().unwrap();
    let first = reading.sample.joint_angles.unwrap();
    let second = reading.second.unwrap().joint_angles.unwrap();
    for (got, want) in [(first, FRONT), (second, REAR)] {
        assert!(
            (got.hip - want.hip).abs() < 0.02 && (got.knee - want.knee).abs() < 0.02,
            "{got:?} vs {want:?}"
        );
    }
}

#[test]
fn a_one_leg_bench_refuses_a_second_legs_references() {
    let cal = Calibration::default();
    let mut mock = MockBench::new(cal, MockConfig::hobby(1)).unwrap();
    assert_eq!(mock.leg_count(), 1);
    let e = mock.write_legs(Legs::two(FRONT, REAR)).unwrap_err();
    assert_eq!(e.kind(), bench_io::ErrorKind::OutOfRange);
    for protocol in Protocol::ALL {
        let emulator = bench_io::emulator::for_protocol(protocol, mock.clone());
        let port = EmulatorStream::new(emulator, MS);
        let (mut host, _) =
            HostBench::open(protocol, port, &cal, ManualClock::stepping(MS), PERIOD).unwrap();
        assert_eq!(host.leg_count(), 1);
        let e = host.write_legs(Legs::two(FRONT, REAR)).unwrap_err();
        assert_eq!(e.kind(), bench_io::ErrorKind::OutOfRange, "{protocol}: {e}");
        host.write_legs(Legs::one(FRONT)).unwrap();
        assert!(host.read_legs().unwrap().second.is_none());
    }
}

// ---- The mock's two-leg plant -----------------------------------------------------------------

#[test]
fn the_two_leg_mock_is_kinematic_and_loads_each_foot_by_its_stance() {
    let cal = Calibration::default();
    // The mock's dynamic plant has one leg.
    let mut dynamic = MockConfig::hobby(1);
    dynamic.hips = Some(HIPS);
    assert!(MockBench::new(cal, dynamic).is_err());
    let config = MockConfig::hobby(1).two_legs(HIPS);
    assert!(!config.plant.is_dynamic());
    assert!(matches!(config.plant, Plant::Kinematic(_)));

    let mut mock = MockBench::new(cal, config).unwrap();
    assert_eq!(mock.leg_count(), 2);
    mock.enable_torque().unwrap();
    let straight = JointAngles::new(0.0, 0.0);
    let lifted = cal.leg2.safe_pose.angles();
    let threshold = stance_threshold_n(&cal);
    for (first, second) in [(straight, lifted), (lifted, straight)] {
        mock.write_legs(Legs::two(first, second)).unwrap();
        mock.advance(Duration::from_millis(600));
        let stance = [LegId::First, LegId::Second].map(|l| mock.leg_pose(l).unwrap().stance);
        assert_eq!(stance, [first == straight, second == straight]);
        let reading = mock.read_legs().unwrap();
        let total = |f: &[Result<f64, bench_io::CurveError>; 2]| -> f64 {
            f.iter().filter_map(|x| x.ok()).sum()
        };
        let loads = [
            total(&reading.sample.foot_force_n),
            total(&reading.second.unwrap().foot_force_n),
        ];
        for (load, down) in loads.into_iter().zip(stance) {
            assert_eq!(load >= threshold, down, "{loads:?} {stance:?}");
        }
    }
    // Both feet down share the body's weight.
    mock.write_legs(Legs::two(straight, straight)).unwrap();
    mock.advance(Duration::from_millis(600));
    let reading = mock.read_legs().unwrap();
    let weight = mock.sensor_model().params().stance_force_n;
    let both: f64 = reading
        .sample
        .foot_force_n
        .iter()
        .chain(&reading.second.unwrap().foot_force_n)
        .filter_map(|x| x.ok())
        .sum();
    assert!(
        (both - weight).abs() < 0.25 * weight,
        "{both} N of {weight} N"
    );
}

// ---- The two-leg controller -------------------------------------------------------------------

/// The two-leg robot's settings and a gait of it: the example CPGs, the rear leg half a
/// period behind, coupled by `w`.
fn two_leg_gait(w: f64) -> (Settings, Genome) {
    // robots/two-legs.toml (the robot file reader is behind gait's `std`).
    let name = |n: &str| Name::new(n).unwrap();
    let legs = [
        Mount {
            name: name("front"),
            hip_x: HIPS[0],
        },
        Mount {
            name: name("rear"),
            hip_x: HIPS[1],
        },
    ];
    let controller = gait::Controller {
        phase: gait::Phase::Evolved,
        coupling: Coupling::Synaptic,
    };
    let settings = Settings {
        robot: Robot::new(name("two-legs"), &legs, controller).unwrap(),
        ..Settings::default()
    };
    let genome = Genome {
        legs: InterLeg {
            phase: 0.5,
            coupling: w,
        },
        ..Genome::EXAMPLE
    };
    (settings, genome)
}

fn cpgs(settings: Settings, genome: &Genome) -> Cpgs {
    let r = Simulator::new(settings)
        .unwrap()
        .robot_cpgs(genome)
        .unwrap();
    Cpgs {
        first: r.first,
        second: r.second,
    }
}

/// Runs a two-leg controller on a two-leg mock, in simulated time, until it stops;
/// `stop_at` is a cycle from which a stop is requested.
fn run_two_legs(
    ctrl: &mut Controller<Cpgs>,
    bench: &mut MockBench,
    stop_at: Option<u64>,
) -> Vec<Step> {
    let pose = ctrl.power_up_legs(0, 0, 0).unwrap();
    assert_eq!(pose.count(), 2);
    bench.write_legs(pose).unwrap();
    bench.enable_torque().unwrap();
    let mut steps = Vec::new();
    for cycle in 0..2000u64 {
        bench.advance(PERIOD);
        let reading = bench.read_legs().map_err(|e| e.kind());
        let (sample, second) = match reading {
            Ok(r) => (Ok(r.sample), r.second),
            Err(e) => (Err(e), None),
        };
        let step = ctrl.step_legs(
            &Inputs {
                t_ns: cycle * 10_000_000,
                skipped: 0,
                sample,
                fresh: bench.fresh_readings(),
                garbage: bench.garbage(),
                stop_requests: u32::from(stop_at.is_some_and(|at| cycle >= at)),
            },
            second.as_ref(),
        );
        steps.push(step);
        match step.references() {
            Some(refs) => bench.write_legs(refs).unwrap(),
            None => {
                if step.action == Action::Release {
                    ctrl.released(bench.release().is_ok());
                }
                break;
            }
        }
    }
    steps
}

#[test]
fn two_legs_walk_with_the_simulators_cpgs_and_their_own_limits_and_stance() {
    let (settings, genome) = two_leg_gait(0.2);
    // The rear leg narrower and slower than the front.
    let mut cal = Calibration::default();
    cal.rail.ir_sensor_x_m = 0.40;
    cal.leg2.knee.max_rad = 1.2;
    cal.leg2.hip.min_rad = -0.6;
    cal.leg2.safe_pose.knee_rad = 1.1;
    cal.leg2.hip.max_rate_rad_s = 5.0;
    cal.validate_for_legs(Protocol::Firmata, 2).unwrap();
    let config = ControllerConfig::new(100.0, settings.dt, 3.0).unwrap();
    let mut ctrl = Controller::new(cal, config, cpgs(settings, &genome), &settings.leg);
    assert_eq!(ctrl.leg_count(), 2);
    assert_ne!(
        ctrl.leg_waypoints(LegId::Second),
        Some(ctrl.waypoints()),
        "each leg's approach has its own limits"
    );
    let mut bench = two_leg_mock(cal, MockConfig::hobby(2));
    let steps = run_two_legs(&mut ctrl, &mut bench, None);
    let summary = ctrl.summary();
    assert_eq!((summary.fault, summary.end), (None, End::SafePose));
    assert_eq!(summary.walk_cycles, 300);

    // The walk's CPG outputs are the simulator's pair, stepped with step_pair by hand.
    let mut hand = cpgs(settings, &genome);
    let (mut a, (mut b, w)) = (hand.first, hand.second.take().unwrap());
    let per = u64::from(config.steps_per_cycle);
    let threshold = stance_threshold_n(&cal);
    let mut stance_seen = [[false; 2]; 2];
    let mut last = Legs::two(cal.safe_pose.angles(), cal.leg2.safe_pose.angles());
    for step in &steps {
        let Some(refs) = step.references() else {
            continue;
        };
        let r = &step.record;
        let legs = r.legs();
        let second = legs.second.unwrap();
        if r.mode == Phase::Walk {
            assert_eq!(legs.first.cpg_rad, a.output(), "cycle {}", r.cycle);
            assert_eq!(second.cpg_rad, b.output(), "cycle {}", r.cycle);
            for _ in 0..per {
                cpg::LegCpg::step_pair(&mut a, &mut b, w, None);
            }
        }
        // Each leg within its own joint and rate limits.
        for (leg, (angles, before)) in [
            (LegId::First, (refs.first, last.first)),
            (LegId::Second, (refs.second.unwrap(), last.second.unwrap())),
        ] {
            let limits = cal.leg(leg);
            for joint in Joint::ALL {
                let j = limits.joint(joint);
                let x = angles[joint];
                assert!(x >= j.min_rad && x <= j.max_rad, "{leg} {joint} {x}");
                let rate = (x - before[joint]).abs() / config.period_s;
                assert!(
                    rate <= j.max_rate_rad_s * (1.0 + 1e-9),
                    "{leg} {joint} {rate}"
                );
            }
        }
        last = refs;
        // Stance from each leg's own FSRs.
        for (i, part) in [legs.first, second].iter().enumerate() {
            let total: f64 = part.fsr_n.iter().filter(|f| f.is_finite()).sum();
            assert_eq!(part.stance, total >= threshold, "{part:?}");
            if r.mode == Phase::Walk {
                stance_seen[i][usize::from(part.stance)] = true;
            }
        }
    }
    assert_eq!(
        stance_seen, [[true; 2]; 2],
        "each foot both in flight and in stance during the walk"
    );
    // The second leg's rear knee was held at its own limit somewhere.
    assert!(
        steps
            .iter()
            .filter_map(|s| s.record.second)
            .any(|l| (l.cmd_rad.knee - 1.2).abs() < 1e-9 || l.cmd_rad.hip == -0.6),
        "the second leg's narrower limits bind"
    );
    // The body moved.
    let x0 = summary.x_walk_start.unwrap();
    let x1 = summary.x_end.unwrap();
    assert!((x1 - x0).abs() > 0.02, "{x0} -> {x1}");
}

#[test]
fn a_stop_ramps_both_legs_to_their_safe_poses() {
    let (settings, genome) = two_leg_gait(0.0);
    let mut cal = Calibration::default();
    cal.leg2.safe_pose.knee_rad = 0.7;
    cal.leg2.knee.max_rate_rad_s = 4.0;
    let config = ControllerConfig::new(100.0, settings.dt, 5.0).unwrap();
    let mut ctrl = Controller::new(cal, config, cpgs(settings, &genome), &settings.leg);
    let mut bench = two_leg_mock(cal, MockConfig::hobby(5));
    let steps = run_two_legs(&mut ctrl, &mut bench, Some(150));
    let summary = ctrl.summary();
    assert_eq!(summary.end, End::SafePose, "{summary:?}");
    assert!(summary.walk_cycles > 0 && summary.walk_cycles < 500);
    let safe: Vec<Legs<JointAngles>> = steps
        .iter()
        .filter(|s| s.record.mode == Phase::Safe)
        .filter_map(Step::references)
        .collect();
    assert!(safe.len() > 5);
    // Rate-limited all the way, each leg by its own rate.
    let mut before = steps
        .iter()
        .rev()
        .find(|s| s.record.mode == Phase::Walk)
        .and_then(Step::references)
        .unwrap();
    for refs in &safe {
        for (leg, angles) in refs.iter() {
            let prev = before.get(leg).unwrap();
            let limits = cal.leg(leg);
            for joint in Joint::ALL {
                let rate = (angles[joint] - prev[joint]).abs() / config.period_s;
                let max = limits.joint(joint).max_rate_rad_s;
                assert!(rate <= max * (1.0 + 1e-9), "{leg} {joint}: {rate} rad/s");
            }
        }
        before = *refs;
    }
    let end = safe.last().unwrap();
    assert_eq!(end.first, cal.safe_pose.angles());
    assert_eq!(end.second, Some(JointAngles::new(0.0, 0.7)));
}

#[test]
fn a_failed_write_releases_every_joint() {
    let (settings, genome) = two_leg_gait(0.0);
    let cal = Calibration::default();
    let config = ControllerConfig::new(100.0, settings.dt, 2.0).unwrap();
    let mut ctrl = Controller::new(cal, config, cpgs(settings, &genome), &settings.leg);
    let mut bench = two_leg_mock(cal, MockConfig::dynamixel(5));
    let pose = ctrl.power_up_legs(0, 0, 0).unwrap();
    bench.write_legs(pose).unwrap();
    bench.enable_torque().unwrap();
    for cycle in 0..100u64 {
        bench.advance(PERIOD);
        let r = bench.read_legs().unwrap();
        let step = ctrl.step_legs(
            &Inputs {
                t_ns: cycle * 10_000_000,
                skipped: 0,
                sample: Ok(r.sample),
                fresh: bench.fresh_readings(),
                garbage: 0,
                stop_requests: 0,
            },
            r.second.as_ref(),
        );
        // The measured angles of both Dynamixel legs are recorded.
        assert!(step.record.measured_rad.hip.is_finite());
        assert!(step.record.second.unwrap().measured_rad.knee.is_finite());
        if cycle == 60 {
            let next = ctrl.device_failed(DeviceOp::Writing, bench_io::ErrorKind::Other);
            assert_eq!(next, Action::Release);
            bench.release().unwrap();
            ctrl.released(true);
            break;
        }
        bench.write_legs(step.references().unwrap()).unwrap();
    }
    assert_eq!(ctrl.summary().end, End::Released);
    for leg in LegId::ALL {
        for joint in Joint::ALL {
            assert!(!bench.leg_torque(leg, joint), "{leg} {joint} released");
        }
    }
}

/// A two-leg controller without the second leg's reading (plain `step`) reads that foot as
/// unloaded, and a one-leg controller ignores one.
#[test]
fn an_unread_second_leg_is_unloaded() {
    let (settings, genome) = two_leg_gait(0.0);
    let cal = Calibration::default();
    let config = ControllerConfig::new(100.0, settings.dt, 1.0).unwrap();
    let mut ctrl = Controller::new(cal, config, cpgs(settings, &genome), &settings.leg);
    let mut bench = two_leg_mock(cal, MockConfig::hobby(5));
    ctrl.power_up_legs(0, 0, 0).unwrap();
    bench.advance(PERIOD);
    let step = ctrl.step(&Inputs {
        t_ns: 0,
        skipped: 0,
        sample: bench.read_sample().map_err(|e| e.kind()),
        fresh: 1,
        garbage: 0,
        stop_requests: 0,
    });
    let second = step.record.second.unwrap();
    assert!(!second.stance && second.fsr_n.iter().all(|f| f.is_nan()));
    assert_eq!(ctrl.leg_senses().second.unwrap().load, 0.0);
}
