//! The mock bench in simulated time: the servo model (frame latch, deadband, slew limit,
//! lag), the sensors (seeded noise, the IR's x_b estimate), the leg's hybrid rule, and the
//! board emulators against the host drivers.

use std::time::Duration;

use bench_io::emulator::{DynamixelEmulator, EmulatorStream, FirmataEmulator};
use bench_io::firmata::{FirmataBoard, FirmataLeg};
use bench_io::mock::{MockBench, MockConfig, SensorParams, ServoModel, ServoParams};
use bench_io::{Calibration, JointActuator, JointAngles, ManualClock, SensorSample, Sensors};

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

#[test]
fn released_servo_holds_still() {
    let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(3)).unwrap();
    let before = bench.servo_angles();
    bench.write_angles(JointAngles::new(0.5, 0.5)).unwrap();
    bench.advance(Duration::from_millis(300));
    assert_eq!(bench.servo_angles(), before);
}

#[test]
fn out_of_limit_commands_are_refused_and_nothing_moves() {
    let mut bench = MockBench::new(Calibration::default(), MockConfig::hobby(3)).unwrap();
    bench.enable_torque().unwrap();
    let err = bench.write_angles(JointAngles::new(0.2, 2.0)).unwrap_err();
    assert_eq!(bench_io::Error::kind(&err), bench_io::ErrorKind::OutOfRange);
    let err = bench
        .write_angles(JointAngles::new(f64::NAN, 0.0))
        .unwrap_err();
    assert_eq!(bench_io::Error::kind(&err), bench_io::ErrorKind::OutOfRange);
    let before = bench.servo_angles();
    bench.advance(Duration::from_millis(100));
    assert_eq!(bench.servo_angles(), before);
}

fn readings(seed: u64, n: usize) -> Vec<bench_io::RawSensors> {
    let mut config = MockConfig::hobby(seed);
    config.initial_angles = Some(JointAngles::new(0.0, 0.0)); // standing: FSRs loaded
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

/// With ideal servos the mock's body follows `kinematics::Leg` on the same commands.
#[test]
fn ideal_servos_move_the_body_by_the_models_rule() {
    let mut config = MockConfig::hobby(2);
    config.servo = ServoParams {
        frame_s: 0.0,
        deadband_rad: 0.0,
        max_rate_rad_s: 1e9,
        lag_s: 0.0,
    };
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
