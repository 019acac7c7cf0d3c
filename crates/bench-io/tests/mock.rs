//! The mock bench in simulated time: the dynamic plant (the kinetic model: servo lag,
//! coasting, slip, gravity on a released leg, the FSRs feeling the contact force), the
//! kinematic plant's servo model (frame latch, deadband, slew limit, lag) and hybrid rule,
//! the sensors (seeded noise, the IR's x_b estimate), and the board emulators against the
//! host drivers.

use std::time::Duration;

use bench_io::emulator::{DynamixelEmulator, EmulatorStream, FirmataEmulator};
use bench_io::firmata::{FirmataBoard, FirmataLeg};
use bench_io::mock::{MockBench, MockConfig, Plant, SensorParams, ServoModel, ServoParams};
use bench_io::{
    Calibration, Joint, JointActuator, JointAngles, ManualClock, SensorSample, Sensors,
};

const MS: Duration = Duration::from_millis(1);

fn servo(params: ServoParams) -> ServoModel {
    let mut s = ServoModel::new(params, 0.0, -1.5, 1.5, 0.0);
    s.set_torque(true);
    s
}

#[test]
fn slew_rate_is_never_exceeded() {
    let p = ServoParams::HOBBY;
    let mut s = servo(p);
    s.command(1.2);
    let h = 1e-3;
    let mut prev = s.angle();
    for _ in 0..400 {
        s.step(h);
        let rate = (s.angle() - prev).abs() / h;
        assert!(rate <= p.max_rate_rad_s * (1.0 + 1e-9), "rate {rate} rad/s");
        prev = s.angle();
    }
    assert!(
        (s.angle() - 1.2).abs() < 1e-3,
        "settles at the command: {}",
        s.angle()
    );
}

#[test]
fn a_command_waits_for_the_next_frame() {
    // Phase 0: the first boundary is at once, then every 20 ms.
    let mut s = servo(ServoParams::HOBBY);
    s.step(1e-3); // consumes the boundary at t = 0
    s.command(0.5);
    for _ in 0..18 {
        s.step(1e-3);
        assert_eq!(s.angle(), 0.0, "moved before the next frame");
    }
    for _ in 0..3 {
        s.step(1e-3);
    }
    assert!(s.angle() > 0.0, "moved after the frame boundary");
}

#[test]
fn first_order_lag_reaches_63_percent_after_tau() {
    let p = ServoParams {
        frame_s: 0.0,
        deadband_rad: 0.0,
        max_rate_rad_s: 1e9,
        lag_s: 0.025,
    };
    let mut s = servo(p);
    s.command(1.0);
    for _ in 0..25 {
        s.step(1e-3);
    }
    let expected = 1.0 - (-1.0f64).exp();
    assert!(
        (s.angle() - expected).abs() < 1e-9,
        "{} vs {expected}",
        s.angle()
    );
}

#[test]
fn deadband_ignores_small_changes() {
    let p = ServoParams {
        frame_s: 0.0,
        ..ServoParams::HOBBY
    };
    let mut s = servo(p);
    s.command(0.5 * p.deadband_rad);
    for _ in 0..100 {
        s.step(1e-3);
    }
    assert_eq!(s.angle(), 0.0);
    s.command(2.0 * p.deadband_rad);
    for _ in 0..500 {
        s.step(1e-3);
    }
    assert!((s.angle() - 2.0 * p.deadband_rad).abs() < 1e-6);
}

/// The kinematic plant has no gravity: a released servo holds still.
#[test]
fn released_kinematic_servo_holds_still() {
    let config = MockConfig::hobby(3).kinematic();
    let mut bench = MockBench::new(Calibration::default(), config).unwrap();
    let before = bench.servo_angles();
    bench.write_angles(JointAngles::new(0.5, 0.5)).unwrap();
    bench.advance(Duration::from_millis(300));
    assert_eq!(bench.servo_angles(), before);
}

#[test]
fn out_of_limit_commands_are_refused_and_nothing_moves() {
    for config in [MockConfig::hobby(3), MockConfig::hobby(3).kinematic()] {
        let mut bench = MockBench::new(Calibration::default(), config).unwrap();
        bench.enable_torque().unwrap();
        let commanded = bench.commanded();
        let err = bench.write_angles(JointAngles::new(0.2, 2.0)).unwrap_err();
        assert_eq!(bench_io::Error::kind(&err), bench_io::ErrorKind::OutOfRange);
        let err = bench
            .write_angles(JointAngles::new(f64::NAN, 0.0))
            .unwrap_err();
        assert_eq!(bench_io::Error::kind(&err), bench_io::ErrorKind::OutOfRange);
        assert_eq!(bench.commanded(), commanded, "nothing reached the servos");
        let before = bench.servo_angles();
        bench.advance(Duration::from_millis(100));
        let after = bench.servo_angles();
        if config.plant.is_dynamic() {
            // The servos hold the start pose against gravity (kp = 10 N·m/rad: the leg's
            // weight deflects them by about 2 mrad).
            assert!(
                (after.hip - before.hip).abs() < 0.005 && (after.knee - before.knee).abs() < 0.005,
                "{before:?} -> {after:?}"
            );
        } else {
            assert_eq!(after, before);
        }
    }
}

fn readings(seed: u64, n: usize) -> Vec<bench_io::RawSensors> {
    // The kinematic plant standing: the body's weight loads the FSRs.
    let mut config = MockConfig::hobby(seed).kinematic();
    config.initial_angles = Some(JointAngles::new(0.0, 0.0));
    let mut bench = MockBench::new(Calibration::default(), config).unwrap();
    (0..n)
        .map(|_| {
            bench.advance(Duration::from_millis(10));
            bench.read_sample().unwrap().raw
        })
        .collect()
}

#[test]
fn sensor_noise_is_seeded_and_reproducible() {
    let a = readings(11, 200);
    assert_eq!(a, readings(11, 200), "same seed, same readings");
    assert_ne!(a, readings(12, 200), "another seed, other readings");
    // There is noise: the IR and the FSRs do not read one constant.
    let ir: std::collections::BTreeSet<u16> = a.iter().map(|r| r.proximity_counts).collect();
    let fsr: std::collections::BTreeSet<u16> = a.iter().map(|r| r.foot_counts[0]).collect();
    assert!(ir.len() > 3 && fsr.len() > 3, "{ir:?} {fsr:?}");
    assert!(
        a.iter().all(|r| r.foot_counts.iter().all(|&c| c > 0)),
        "stance loads both FSRs"
    );
}

#[test]
fn ir_holds_its_reading_for_its_measurement_period() {
    let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(5)).unwrap();
    bench.advance(MS);
    let updates = bench.sensor_model().ir_updates();
    bench.advance(Duration::from_millis(383));
    let n = bench.sensor_model().ir_updates() - updates;
    assert!(
        (9..=11).contains(&n),
        "{n} measurements in 383 ms at 38.3 ms"
    );
}

/// The IR estimate of x_b: exact to within one ADC step of the sensor's curve.
#[test]
fn body_x_from_the_ir_is_within_the_sensor_resolution() {
    let cal = Calibration::default();
    // Body positions that put the body 12 to 78 cm from the sensor, inside its 10-80 cm range.
    for d in [0.12, 0.2, 0.35, 0.5, 0.7, 0.78] {
        let x_b = cal.rail.ir_sensor_x_m - d;
        let mut config = MockConfig::hobby(1);
        config.sensors = SensorParams::noiseless();
        config.initial_x_b_m = x_b;
        let mut bench = MockBench::new(cal, config).unwrap();
        bench.advance(Duration::from_millis(50));
        let sample: SensorSample = bench.read_sample().unwrap();
        let estimate = cal.rail.body_x_m(sample.proximity_m.unwrap());
        // dd/dV = exponent · d / V; one LSB is reference / 2^bits volts.
        let d_cm = cal.rail.distance_m(x_b) * 100.0;
        let v = cal.proximity.volts(d_cm).unwrap();
        let lsb = cal.adc.reference_volts / cal.adc.codes();
        let resolution_m = (cal.proximity.exponent * d_cm / v).abs() * lsb / 100.0;
        let err = (estimate - x_b).abs();
        assert!(
            err <= 1.05 * resolution_m,
            "x_b = {x_b}: estimate {estimate}, error {err} > resolution {resolution_m}"
        );
    }
}

#[test]
fn stuck_ir_keeps_its_last_reading() {
    let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(9)).unwrap();
    bench.advance(Duration::from_millis(50));
    bench.set_proximity_stuck(true);
    let stuck = bench.read_sample().unwrap().raw.proximity_counts;
    for _ in 0..50 {
        bench.advance(Duration::from_millis(20));
        assert_eq!(bench.read_sample().unwrap().raw.proximity_counts, stuck);
    }
}

/// On the kinematic plant with ideal servos the mock's body follows `kinematics::Leg` on the
/// same commands.
#[test]
fn ideal_servos_move_the_body_by_the_models_rule() {
    let mut config = MockConfig::hobby(2);
    config.plant = Plant::Kinematic(ServoParams {
        frame_s: 0.0,
        deadband_rad: 0.0,
        max_rate_rad_s: 1e9,
        lag_s: 0.0,
    });
    config.initial_angles = Some(JointAngles::new(0.0, 0.0));
    let cal = Calibration::default();
    let mut bench = MockBench::new(cal, config).unwrap();
    bench.enable_torque().unwrap();
    let mut leg = kinematics::Leg::new(kinematics::LegGeometry::default());
    leg.step(kinematics::JointAngles {
        hip: 0.0,
        knee: 0.0,
    });
    for k in 1..2000 {
        let t = k as f64 * 1e-3;
        let cmd = JointAngles::new(0.3 * (6.0 * t).sin(), 0.4 + 0.4 * (6.0 * t).cos());
        bench.write_angles(cmd).unwrap();
        bench.advance(MS);
        let sent = bench.servo_angles(); // quantised to whole µs
        let pose = leg.step(kinematics::JointAngles {
            hip: sent.hip,
            knee: sent.knee,
        });
        assert!((bench.x_b() - pose.x_b).abs() < 1e-12, "step {k}");
        assert_eq!(bench.pose().stance, pose.stance);
        assert_eq!(bench.foot_slip_m_s(), None, "the stance foot is pinned");
    }
    assert!(bench.x_b().abs() > 0.01, "the body moved: {}", bench.x_b());
}

#[test]
fn firmata_host_drives_the_emulated_board() {
    // The IR 0.40 m ahead, where its noise is about 0.9 cm (2.5 cm at the default 0.70 m).
    let mut cal = Calibration::default();
    cal.rail.ir_sensor_x_m = 0.40;
    let board = FirmataEmulator::new(MockBench::new(cal, MockConfig::hobby(4)).unwrap());
    let port = EmulatorStream::new(board, MS);
    let host = FirmataBoard::with_clock(port, cal.firmata, ManualClock::stepping(MS));
    let mut host = host;
    let info = host.handshake().unwrap();
    assert_eq!(info.protocol, (2, 5));
    assert_eq!(info.analog_pins[0], Some(14));
    let mut leg = FirmataLeg::new(host, cal);
    leg.write_angles(JointAngles::new(0.4, 0.9)).unwrap();
    leg.enable_torque().unwrap();
    for _ in 0..500 {
        leg.board_mut().port_mut().advance(MS);
    }
    let sample = leg.read_sample().unwrap();
    let bench = leg.board_mut().port_mut().emulator().bench_angles();
    assert!(
        (bench.hip - 0.4).abs() < 0.01 && (bench.knee - 0.9).abs() < 0.01,
        "{bench:?}"
    );
    // The body at x_b = 0 reads the sensor's distance from the start, 0.40 m here.
    assert!((sample.proximity_m.unwrap() - 0.40).abs() < 0.03);
    assert_eq!(sample.joint_angles, None);
}

#[test]
fn dynamixel_host_drives_the_emulated_bus() {
    use bench_io::dynamixel::{DynamixelBus, DynamixelLeg, model, sensor_node};
    // The IR 0.40 m ahead, where its noise is about 0.9 cm (2.5 cm at the default 0.70 m).
    let mut cal = Calibration::default();
    cal.rail.ir_sensor_x_m = 0.40;
    let bus = DynamixelEmulator::new(MockBench::new(cal, MockConfig::dynamixel(4)).unwrap());
    let port = EmulatorStream::new(bus, MS);
    let mut host =
        DynamixelBus::with_clock(port, Duration::from_millis(20), ManualClock::stepping(MS));
    assert_eq!(host.ping(1).unwrap().model, model::XL430_W250);
    assert_eq!(host.ping(2).unwrap().model, model::XL430_W250);
    assert_eq!(
        host.ping(100).unwrap().model,
        sensor_node::MODEL_NUMBER_VALUE
    );
    assert!(host.ping(7).is_err(), "no servo 7 on the bus");
    let mut leg = DynamixelLeg::new(host, cal);
    leg.enable_torque().unwrap();
    leg.write_angles(JointAngles::new(0.4, 0.9)).unwrap();
    for _ in 0..600 {
        leg.bus_mut().port_mut().advance(MS);
    }
    let sample = leg.read_sample().unwrap();
    let measured = sample.joint_angles.unwrap();
    assert!(
        (measured.hip - 0.4).abs() < 0.01 && (measured.knee - 0.9).abs() < 0.01,
        "{measured:?}"
    );
    // The body at x_b = 0 reads the sensor's distance from the start, 0.40 m here.
    assert!((sample.proximity_m.unwrap() - 0.40).abs() < 0.03);
    let before = leg.fresh_samples();
    leg.bus_mut().port_mut().advance(Duration::from_millis(10));
    leg.read_sample().unwrap();
    assert!(
        leg.fresh_samples() > before,
        "the sensor node's counter moves"
    );
}

trait BenchAngles {
    fn bench_angles(&self) -> JointAngles;
}

impl<E: bench_io::emulator::Emulator> BenchAngles for E {
    fn bench_angles(&self) -> JointAngles {
        self.bench().servo_angles()
    }
}

// ---- The dynamic plant ------------------------------------------------------------------

/// What driving the mock with commands did, one entry per 1 ms step.
#[derive(Debug, Default, PartialEq)]
struct Drive {
    x_b: Vec<f64>,
    stance: Vec<bool>,
    slip: Vec<f64>,
    normal: Vec<f64>,
    raw: Vec<bench_io::RawSensors>,
}

/// Commands `cmd(t)` written straight to the servos every 1 ms for `seconds` (clamped to the
/// end stops, not quantised), from the first command's pose with torque on; `cmd` is called
/// once per step, at t = 0, 1 ms, 2 ms, ...
fn drive(config: MockConfig, seconds: f64, mut cmd: impl FnMut(f64) -> (f64, f64)) -> Drive {
    let mut config = config;
    let (hip, knee) = cmd(0.0);
    config.initial_angles = Some(JointAngles::new(hip, knee));
    let mut bench = MockBench::new(Calibration::default(), config).unwrap();
    bench.enable_torque().unwrap();
    let mut d = Drive::default();
    let mut next = Some((hip, knee));
    for k in 0..(seconds / 1e-3).round() as u64 {
        let (hip, knee) = next.take().unwrap_or_else(|| cmd(k as f64 * 1e-3));
        bench.command_joint(Joint::Hip, hip);
        bench.command_joint(Joint::Knee, knee);
        bench.advance(MS);
        d.x_b.push(bench.x_b());
        d.stance.push(bench.pose().stance);
        d.slip.push(bench.foot_slip_m_s().unwrap_or(f64::NAN));
        d.normal.push(bench.contact_normal_n().unwrap_or(f64::NAN));
        d.raw.push(bench.raw_sensors());
    }
    d
}

/// `Genome::EXAMPLE`'s commanded angles: the CPG outputs of the simulation, one per 1 ms.
fn example_commands() -> impl FnMut(f64) -> (f64, f64) {
    let sim = gait::Simulator::new(gait::Settings::default()).unwrap();
    let mut walker = sim.walker(&gait::Genome::EXAMPLE).unwrap();
    let mut first = true;
    move |_| {
        if !std::mem::take(&mut first) {
            walker.step();
        }
        let c = walker.sample().commanded;
        (c.hip, c.knee)
    }
}

/// The "push" sinusoids of `docs/dynamics.md` (hip 0.45 ± 0.30, knee 0.50 ± 0.50, 1 Hz, the
/// knee 1.5 rad ahead): a fast gait whose body has speed at lift-off.
fn push(t: f64) -> (f64, f64) {
    let w = std::f64::consts::TAU * t;
    (0.45 + 0.30 * w.sin(), 0.50 + 0.50 * (w + 1.5).sin())
}

/// The mock's dynamic plant is `dynamics::DynamicLeg`: on the same commands from the same
/// state, the same bits; and the example gait walks (0.64 m in 10 s, where the kinematic
/// plant's servo lag leaves 0.44 m and the kinematic simulation walks 0.55 m).
#[test]
fn the_dynamic_plant_walks_the_example_gait_as_the_kinetic_model_does() {
    let d = drive(MockConfig::hobby(1), 10.0, example_commands());
    let bench = dynamics::Bench::NOMINAL;
    let mut leg = dynamics::DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
    let (h0, k0) = example_commands()(0.0);
    // The first command (0, 0) reaches below the ground: the mock starts with the foot on it,
    // in the kinetic model's start pose (to rounding: its own trigonometry).
    assert_eq!((h0, k0), (0.0, 0.0));
    let mut config = MockConfig::hobby(1);
    config.initial_angles = Some(JointAngles::new(h0, k0));
    let q0 = MockBench::new(Calibration::default(), config)
        .unwrap()
        .dynamic_leg()
        .unwrap()
        .q();
    assert!((q0[1] - dynamics::start_hip_angle(&bench)).abs() < 1e-12);
    assert_eq!([q0[0], q0[2]], [0.0, 0.0]);
    leg.set_state(q0, [0.0; 3]);
    let mut cmd = example_commands();
    for (k, x_b) in d.x_b.iter().enumerate() {
        let (hip, knee) = cmd(k as f64 * 1e-3);
        let s = leg.step(hip, knee);
        assert_eq!(s.q[0].to_bits(), x_b.to_bits(), "step {k}");
    }
    let walked = *d.x_b.last().unwrap();
    assert!((0.55..0.75).contains(&walked), "walked {walked} m");
    let kinematic = drive(MockConfig::hobby(1).kinematic(), 10.0, example_commands());
    let k_walked = *kinematic.x_b.last().unwrap();
    assert!(
        (0.3..0.5).contains(&k_walked),
        "kinematic plant: {k_walked} m"
    );
}

/// After lift-off the body coasts: with the foot in the air `x_b` goes on increasing (by
/// 0.29 m per flight of the push gait), which the kinematic plant forbids (`x_b` is constant
/// in flight there).
#[test]
fn the_body_coasts_after_lift_off() {
    /// Per flight after the first stance: how far the body went with the foot in the air.
    fn flights(d: &Drive) -> Vec<f64> {
        let mut out = Vec::new();
        let mut lift = None;
        for k in 1..d.x_b.len() {
            if d.stance[k - 1] && !d.stance[k] {
                lift = Some(d.x_b[k - 1]);
            }
            if !d.stance[k - 1]
                && d.stance[k]
                && let Some(x) = lift.take()
            {
                out.push(d.x_b[k - 1] - x);
            }
        }
        out
    }
    let dynamic = flights(&drive(MockConfig::hobby(1), 5.0, push));
    assert!(dynamic.len() >= 3, "{dynamic:?}");
    assert!(dynamic.iter().all(|&x| x > 0.05), "coasting: {dynamic:?}");
    let kinematic = flights(&drive(MockConfig::hobby(1).kinematic(), 5.0, push));
    assert!(kinematic.len() >= 3, "{kinematic:?}");
    assert!(kinematic.iter().all(|&x| x.abs() < 1e-12), "{kinematic:?}");
}

/// The servos are the model's: a step command (in the air) is followed no faster than the
/// no-load speed (6 rad/s), after the 20 ms frame latch, and then held.
#[test]
fn a_step_command_is_followed_at_no_more_than_the_no_load_speed() {
    let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(2)).unwrap();
    bench.enable_torque().unwrap();
    let start = bench.measured_angles(); // the safe pose (0, 1), foot in the air
    bench.write_angles(JointAngles::new(0.8, 1.0)).unwrap();
    let speed = dynamics::Bench::NOMINAL.servo.no_load_speed;
    let mut fastest = 0.0f64;
    let mut reached = None;
    let mut prev = start.hip;
    for k in 1..=600 {
        bench.advance(MS);
        let hip = bench.measured_angles().hip;
        fastest = fastest.max((hip - prev).abs() / 1e-3);
        prev = hip;
        if reached.is_none() && hip > 0.78 {
            reached = Some(k);
        }
        assert!(!bench.pose().stance, "the foot stays in the air");
    }
    // Gravity adds a little to the motor's speed (the leg's weight, ~0.01 N·m against 1 N·m).
    assert!(fastest <= 1.05 * speed, "{fastest} rad/s");
    assert!(
        fastest > 0.8 * speed,
        "{fastest} rad/s: the servo saturates"
    );
    let reached = reached.expect("the hip reaches its command");
    assert!(
        reached as f64 * 1e-3 >= 0.78 / speed,
        "0.78 rad in {reached} ms"
    );
    assert!((bench.measured_angles().hip - 0.8).abs() < 0.005);
    // The kinematic plant's hobby servo model slews at 10.5 rad/s.
    assert!(bench.servo(Joint::Hip).is_none());
}

/// The foot slips: in stance it slides (well above the friction's 1 cm/s regularisation)
/// at some moments and sticks at others; the kinematic plant's stance foot is pinned.
#[test]
fn the_stance_foot_slips_and_sticks() {
    let d = drive(MockConfig::hobby(1), 5.0, example_commands());
    let stance_slip: Vec<f64> = (0..d.slip.len())
        .filter(|&k| d.stance[k])
        .map(|k| d.slip[k].abs())
        .collect();
    assert!(stance_slip.len() > 1000);
    let sliding = stance_slip.iter().filter(|&&v| v > 0.05).count();
    let sticking = stance_slip.iter().filter(|&&v| v < 0.01).count();
    assert!(
        sliding > 10 && sticking > 1000,
        "{sliding} sliding, {sticking} sticking"
    );
    let kinematic = drive(MockConfig::hobby(1).kinematic(), 0.1, example_commands());
    assert!(
        kinematic.slip.iter().all(|v| v.is_nan()),
        "no slip reported"
    );
}

/// Released, the leg is limp: from the safe pose (foot in the air) it sinks under gravity
/// against the servos' damping until the foot rests on the ground, and stays finite.
#[test]
fn a_released_leg_falls_under_gravity_and_settles() {
    let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(4)).unwrap();
    assert!(!bench.joint_torque(Joint::Hip), "released at power-on");
    let start = bench.measured_angles();
    bench.advance(Duration::from_secs(1));
    let after_1s = bench.measured_angles();
    assert!(
        after_1s.knee < start.knee - 0.01,
        "{start:?} -> {after_1s:?}"
    );
    bench.advance(Duration::from_secs(30));
    let leg = bench.dynamic_leg().unwrap();
    assert!(leg.is_finite());
    let (_, y_f) = leg.foot();
    assert!(
        y_f.abs() < 2e-3,
        "the foot rests on the ground: y_f = {y_f}"
    );
    let v = leg.v();
    assert!(v.iter().all(|v| v.abs() < 1e-3), "settled: {v:?}");
    // Torque on: the servos lift it back to their command (the safe pose).
    bench.enable_torque().unwrap();
    bench.advance(Duration::from_secs(1));
    let held = bench.measured_angles();
    assert!(
        (held.hip - start.hip).abs() < 0.01 && (held.knee - start.knee).abs() < 0.01,
        "{held:?}"
    );
}

/// At power-on the leg rests where it is: a pose that reaches below the ground starts with the
/// foot on it (the hip swung, the knee kept), a pose above it where it is.
#[test]
fn the_dynamic_plant_never_starts_in_the_ground() {
    for (hip, knee) in [(0.0, 0.0), (-0.2, 0.3), (0.3, 0.5), (0.0, 1.0)] {
        let mut config = MockConfig::hobby(1);
        config.initial_angles = Some(JointAngles::new(hip, knee));
        let bench = MockBench::new(Calibration::default(), config).unwrap();
        let (_, y_f) = bench.dynamic_leg().unwrap().foot();
        assert!(y_f >= -1e-12, "({hip}, {knee}): y_f = {y_f}");
        let a = bench.measured_angles();
        assert_eq!(a.knee, knee);
        if y_f > 1e-9 {
            assert_eq!(a.hip, hip, "a pose in the air is kept");
        }
    }
}

/// The FSRs feel the model's contact normal force through the calibration's curve (split
/// between the two, here without noise), so a harder push reads higher.
#[test]
fn the_fsrs_read_the_contact_force() {
    let cal = Calibration::default();
    let mut config = MockConfig::hobby(1);
    config.sensors = SensorParams::noiseless();
    let d = drive(config, 3.0, example_commands());
    let mut levels = std::collections::BTreeSet::new();
    for (raw, normal) in d.raw.iter().zip(&d.normal) {
        let expected = cal.fsr_counts(normal / 2.0).unwrap();
        assert_eq!(raw.foot_counts, [expected; 2], "F_n = {normal} N");
        levels.insert(expected);
    }
    assert!(
        levels.len() > 20,
        "the reading follows the force: {levels:?}"
    );
    assert!(d.normal.iter().any(|&f| f > 10.0), "the servos press");
}

/// Same seed, same bits; the physics has no randomness, so another seed changes only the
/// sensor noise.
#[test]
fn the_dynamic_plant_is_reproducible() {
    let a = drive(MockConfig::hobby(11), 2.0, example_commands());
    assert_eq!(a, drive(MockConfig::hobby(11), 2.0, example_commands()));
    let b = drive(MockConfig::hobby(12), 2.0, example_commands());
    let bits = |d: &Drive| d.x_b.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b), "the same physics");
    assert_ne!(a.raw, b.raw, "other noise");
}

/// `set_dynamics` (the emulator's `--vary-every`) keeps the carriage's and the leg's state
/// and changes what follows: the same commands on a bench with weaker servos end elsewhere;
/// on the same bench, close to where they would have.
#[test]
fn a_new_bench_keeps_the_state_and_changes_the_motion() {
    let walk = |swap: Option<dynamics::Bench>| {
        let mut bench = MockBench::new(Calibration::default(), MockConfig::dynamixel(3)).unwrap();
        bench.enable_torque().unwrap();
        let mut at_swap = (f64::NAN, JointAngles::new(f64::NAN, f64::NAN));
        for k in 0..2000 {
            if k == 1000 {
                at_swap = (bench.x_b(), bench.servo_angles());
                if let Some(b) = swap {
                    bench.set_dynamics(b).unwrap();
                    assert_eq!(bench.x_b(), at_swap.0);
                    assert_eq!(bench.servo_angles(), at_swap.1);
                }
            }
            let t = k as f64 * 1e-3;
            let hip = 0.3 + 0.25 * (6.0 * t).sin();
            let knee = 0.5 + 0.3 * (6.0 * t).cos();
            bench.write_angles(JointAngles::new(hip, knee)).unwrap();
            bench.advance(MS);
        }
        (at_swap, bench.x_b(), bench.servo_angles())
    };
    let (at, x, angles) = walk(None);
    let (same_at, same_x, same_angles) = walk(Some(dynamics::Bench::NOMINAL));
    assert_eq!(at, same_at);
    // The servos' frame latch starts again at the swap, so the same bench ends close, not
    // to the bit.
    assert!((same_x - x).abs() < 0.005, "{same_x} {x}");
    assert!((same_angles.hip - angles.hip).abs() < 0.03);
    assert!((same_angles.knee - angles.knee).abs() < 0.03);
    let weak = dynamics::Bench {
        servo: dynamics::Servo {
            kp: 2.0,
            ..dynamics::Bench::NOMINAL.servo
        },
        ..dynamics::Bench::NOMINAL
    };
    let (weak_at, _, weak_angles) = walk(Some(weak));
    assert_eq!(weak_at, at);
    assert!(
        (weak_angles.hip - angles.hip).abs() > 1e-3,
        "{weak_angles:?} {angles:?}"
    );
    let kinematic = MockConfig::hobby(1).kinematic();
    let mut k = MockBench::new(Calibration::default(), kinematic).unwrap();
    assert!(k.set_dynamics(dynamics::Bench::NOMINAL).is_err());
}
