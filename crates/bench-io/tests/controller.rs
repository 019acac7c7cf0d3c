//! The I/O-free controller in simulated time against the mock bench: every phase, every
//! fault path and how each run ends, and a property test that no command sequence it emits
//! exceeds the joint and rate limits, whatever the readings.

use std::time::Duration;

use bench_io::controller::{
    Action, Controller, ControllerConfig, DeviceOp, End, Event, Fault, Inputs, Phase,
    ReleaseReason, Step, Summary, approach_waypoints, stance_threshold_n,
};
use bench_io::emulator::{DynamixelEmulator, EmulatorStream, FirmataEmulator};
use bench_io::host::HostBench;
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{
    Calibration, CurveError, Error as _, ErrorKind, JointActuator, JointAngles, LinkHealth,
    ManualClock, Protocol, RawSensors, SensorSample, Sensors,
};
use gait::{Genome, Settings, Simulator};
use proptest::prelude::*;

const PERIOD: Duration = Duration::from_millis(10);

fn controller(cal: Calibration, config: ControllerConfig) -> Controller {
    let settings = Settings::default();
    let cpg = Simulator::new(settings)
        .unwrap()
        .cpg(&Genome::EXAMPLE)
        .unwrap();
    Controller::new(cal, config, cpg, &settings.leg)
}

/// 100 Hz over the gait's 1 ms steps, walking for `seconds`.
fn config(seconds: f64) -> ControllerConfig {
    ControllerConfig::new(100.0, 1e-3, seconds).unwrap()
}

/// What a run did.
struct Run {
    steps: Vec<Step>,
    /// Every pose written, the power-up pose first.
    written: Vec<JointAngles>,
    released: bool,
    summary: Summary,
}

impl Run {
    fn phases(&self) -> Vec<Phase> {
        let mut phases: Vec<Phase> = Vec::new();
        for step in &self.steps {
            if matches!(step.action, Action::Write(_)) && phases.last() != Some(&step.record.mode) {
                phases.push(step.record.mode);
            }
        }
        phases
    }

    fn events(&self) -> Vec<Event> {
        self.steps.iter().filter_map(|s| s.event).collect()
    }

    fn walk_records(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s.action, Action::Write(_)) && s.record.mode == Phase::Walk)
            .count()
    }
}

/// Runs a controller on a mock bench in simulated time, at most `max` cycles: `tamper` may
/// change each cycle's inputs (and the bench) before the step, `write_error` makes a write
/// fail.
fn run(
    ctrl: &mut Controller,
    bench: &mut MockBench,
    max: u64,
    mut tamper: impl FnMut(u64, &mut Inputs, &mut MockBench),
    mut write_error: impl FnMut(u64) -> Option<ErrorKind>,
) -> Run {
    let pose = ctrl
        .power_up(0, bench.fresh_readings(), bench.garbage())
        .expect("the run starts");
    bench.write_angles(pose).unwrap();
    bench.enable_torque().unwrap();
    let mut out = Run {
        steps: Vec::new(),
        written: vec![pose],
        released: false,
        summary: ctrl.summary(),
    };
    let period_ns = PERIOD.as_nanos() as u64;
    for cycle in 0..max {
        bench.advance(PERIOD);
        let mut inputs = Inputs {
            t_ns: cycle * period_ns,
            skipped: 0,
            sample: bench.read_sample().map_err(|e| e.kind()),
            fresh: bench.fresh_readings(),
            garbage: bench.garbage(),
            stop_requests: 0,
        };
        tamper(cycle, &mut inputs, bench);
        let step = ctrl.step(&inputs);
        out.steps.push(step);
        let action = match step.action {
            Action::Write(angles) => match write_error(cycle) {
                Some(kind) => ctrl.device_failed(DeviceOp::Writing, kind),
                None => {
                    bench.write_angles(angles).unwrap();
                    out.written.push(angles);
                    continue;
                }
            },
            other => other,
        };
        if action == Action::Release {
            bench.release().unwrap();
            ctrl.released(true);
            out.released = true;
        }
        break;
    }
    out.summary = ctrl.summary();
    out
}

fn plain(ctrl: &mut Controller, bench: &mut MockBench, max: u64) -> Run {
    run(ctrl, bench, max, |_, _, _| {}, |_| None)
}

fn mock(cal: &Calibration) -> MockBench {
    MockBench::new(*cal, MockConfig::hobby(3)).unwrap()
}

/// Every written pose is within the joint limits and at most one period's rate step from
/// the one before.
fn assert_limited(written: &[JointAngles], cal: &Calibration, period_s: f64) {
    for pair in written.windows(2) {
        for (joint, a, b) in [
            (&cal.hip, pair[0].hip, pair[1].hip),
            (&cal.knee, pair[0].knee, pair[1].knee),
        ] {
            assert!(
                b >= joint.min_rad && b <= joint.max_rad,
                "{b} outside limits"
            );
            let step = joint.max_rate_rad_s * period_s;
            assert!((b - a).abs() <= step + 1e-12, "jump {a} -> {b}");
        }
    }
}

fn at_safe_pose(pose: JointAngles, cal: &Calibration) -> bool {
    let safe = cal.safe_pose.angles();
    (pose.hip - safe.hip).abs() < 1e-9 && (pose.knee - safe.knee).abs() < 1e-9
}

// ---- Phases ----------------------------------------------------------------------------------

#[test]
fn a_run_goes_through_approach_walk_and_safe_and_ends_at_the_safe_pose() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(2.0));
    let mut bench = mock(&cal);
    let r = plain(&mut ctrl, &mut bench, 1000);
    assert_eq!(r.phases(), [Phase::Approach, Phase::Walk, Phase::Safe]);
    assert_eq!(r.events(), [Event::Walk, Event::WalkOver]);
    assert_eq!(r.walk_records(), 200);
    assert_eq!(r.summary.walk_cycles, 200);
    assert_eq!(r.summary.fault, None);
    assert_eq!(r.summary.end, End::SafePose);
    assert!(!r.released);
    assert!(at_safe_pose(*r.written.last().unwrap(), &cal));
    assert_limited(&r.written, &cal, 0.01);
    // The CPGs ran 10 RK4 steps per walk cycle.
    assert_eq!(ctrl.cpg().steps(), 2000);
    // The body estimate moved forward over the walk, and stance came and went.
    let (x0, x1) = (r.summary.x_walk_start.unwrap(), r.summary.x_end.unwrap());
    assert!(x1 > x0 + 0.02, "walked from {x0} to {x1}");
    let walk: Vec<&Step> = r
        .steps
        .iter()
        .filter(|s| s.record.mode == Phase::Walk)
        .collect();
    assert!(walk.iter().any(|s| s.record.stance));
    assert!(walk.iter().any(|s| !s.record.stance));
    for s in &walk {
        let total: f64 = s.record.fsr_n.iter().filter(|f| f.is_finite()).sum();
        assert_eq!(s.record.stance, total >= stance_threshold_n(&cal));
        assert!(s.record.cpg_rad.hip.is_finite() && s.record.sensors_ok);
    }
    // After the end the controller only says stop.
    let again = ctrl.step(&Inputs {
        t_ns: 0,
        skipped: 0,
        sample: Err(ErrorKind::Timeout),
        fresh: 0,
        garbage: 0,
        stop_requests: 0,
    });
    assert_eq!(again.action, Action::Stop);
}

#[test]
fn the_approach_touches_down_ahead_of_the_hip() {
    // Replay the approach through the model's contact rule at fine steps: it must end in
    // stance with the foot ahead (side +1), as the simulation starts.
    let cal = Calibration::default();
    let geom = kinematics::LegGeometry::default();
    let wps = approach_waypoints(&cal, &geom, JointAngles::new(0.0, 0.0));
    let mut leg = kinematics::Leg::new(geom);
    let mut refs = wps[0];
    for wp in &wps {
        while (refs.hip - wp.hip).abs() > 1e-9 || (refs.knee - wp.knee).abs() > 1e-9 {
            refs = JointAngles::new(
                cal.hip.limit(refs.hip, wp.hip, 1e-3),
                cal.knee.limit(refs.knee, wp.knee, 1e-3),
            );
            leg.step(kinematics::JointAngles {
                hip: refs.hip,
                knee: refs.knee,
            });
        }
    }
    match leg.contact() {
        kinematics::Contact::Stance(s) => assert_eq!(s.side, 1.0),
        other => panic!("not in stance: {other:?}"),
    }
}

#[test]
fn the_walk_starts_from_the_cpgs_first_command() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(1.0));
    let first = ctrl.waypoints()[3];
    let v0 = ctrl.cpg().output();
    assert_eq!(first, JointAngles::new(v0.hip, v0.knee));
    let mut bench = mock(&cal);
    let r = plain(&mut ctrl, &mut bench, 1000);
    let first_walk = r
        .steps
        .iter()
        .find(|s| s.record.mode == Phase::Walk)
        .unwrap();
    assert_eq!(first_walk.record.cpg_rad.hip, v0.hip);
    // The approach held the first pose for the settle time before the walk.
    let held = r
        .steps
        .iter()
        .take_while(|s| s.record.mode == Phase::Approach)
        .filter(|s| at(s, first))
        .count() as u64;
    assert!(held > ctrl.config().settle_cycles, "held {held}");
}

fn at(step: &Step, pose: JointAngles) -> bool {
    (step.record.cmd_rad.hip - pose.hip).abs() < 1e-9
        && (step.record.cmd_rad.knee - pose.knee).abs() < 1e-9
}

#[test]
fn skipped_deadlines_are_counted_and_the_gait_keeps_time() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(2.0));
    let mut bench = mock(&cal);
    // Five deadlines missed once, in the middle of the walk.
    let r = run(
        &mut ctrl,
        &mut bench,
        1000,
        |c, inputs, _| inputs.skipped = if c == 150 { 5 } else { 0 },
        |_| None,
    );
    assert_eq!(r.steps[150].record.mode, Phase::Walk);
    assert_eq!(r.summary.missed, 5);
    assert_eq!(r.walk_records(), 195);
    assert_eq!(r.summary.walk_cycles, 200);
    assert_eq!(
        ctrl.cpg().steps(),
        2000,
        "the CPGs ran through the skipped deadlines"
    );
    assert_eq!(r.summary.end, End::SafePose);
    assert_limited(&r.written, &cal, 0.01);
}

// ---- Stop requests ---------------------------------------------------------------------------

#[test]
fn ctrl_c_in_the_approach_or_the_walk_ramps_to_the_safe_pose() {
    let cal = Calibration::default();
    for stop_at in [3u64, 20, 150] {
        let mut ctrl = controller(cal, config(5.0));
        let mut bench = mock(&cal);
        let r = run(
            &mut ctrl,
            &mut bench,
            2000,
            |c, i, _| i.stop_requests = u32::from(c >= stop_at),
            |_| None,
        );
        assert_eq!(
            r.summary.fault,
            Some(Fault::Interrupted),
            "stop at {stop_at}"
        );
        assert_eq!(r.summary.end, End::SafePose);
        assert_eq!(r.steps[stop_at as usize].record.mode, Phase::Safe);
        assert!(at_safe_pose(*r.written.last().unwrap(), &cal));
        assert_limited(&r.written, &cal, 0.01);
    }
}

#[test]
fn a_stop_requested_during_the_set_up_moves_nothing() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(1.0));
    assert_eq!(ctrl.power_up(1, 0, 0), None);
    let s = ctrl.summary();
    assert_eq!(s.fault, Some(Fault::Interrupted));
    assert_eq!(s.end, End::NothingMoved);
    let step = ctrl.step(&Inputs {
        t_ns: 0,
        skipped: 0,
        sample: Err(ErrorKind::Timeout),
        fresh: 0,
        garbage: 0,
        stop_requests: 1,
    });
    assert_eq!(step.action, Action::Stop);
}

#[test]
fn a_second_ctrl_c_releases_the_joints_instead_of_jumping() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(5.0));
    let mut bench = mock(&cal);
    let r = run(
        &mut ctrl,
        &mut bench,
        2000,
        |c, i, _| {
            i.stop_requests = match c {
                0..150 => 0,
                150..152 => 1,
                _ => 2,
            }
        },
        |_| None,
    );
    assert_eq!(r.summary.fault, Some(Fault::Interrupted));
    assert_eq!(r.summary.end, End::Released);
    assert!(r.released);
    assert_eq!(
        r.events().last(),
        Some(&Event::Releasing(ReleaseReason::SecondStop))
    );
    assert!(!at_safe_pose(*r.written.last().unwrap(), &cal), "no jump");
    assert_limited(&r.written, &cal, 0.01);
}

#[test]
fn a_safe_ramp_that_takes_too_long_releases_the_joints() {
    let cal = Calibration::default();
    let mut cfg = config(5.0);
    cfg.safe_timeout_cycles = 2;
    let mut ctrl = controller(cal, cfg);
    let mut bench = mock(&cal);
    let r = run(
        &mut ctrl,
        &mut bench,
        2000,
        |c, i, _| i.stop_requests = u32::from(c >= 150),
        |_| None,
    );
    assert_eq!(r.summary.end, End::Released);
    assert_eq!(
        r.events().last(),
        Some(&Event::Releasing(ReleaseReason::SafeTimeout))
    );
    assert_limited(&r.written, &cal, 0.01);
}

// ---- Device faults ---------------------------------------------------------------------------

#[test]
fn a_failed_write_releases_the_joints() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(5.0));
    let mut bench = mock(&cal);
    let r = run(
        &mut ctrl,
        &mut bench,
        2000,
        |_, _, _| {},
        |c| (c == 120).then_some(ErrorKind::Disconnected),
    );
    assert_eq!(
        r.summary.fault,
        Some(Fault::Device {
            op: DeviceOp::Writing,
            kind: ErrorKind::Disconnected
        })
    );
    assert!(!r.summary.fault.unwrap().device_usable());
    assert_eq!(r.summary.end, End::Released);
    assert_limited(&r.written, &cal, 0.01);
}

#[test]
fn a_failed_enable_releases_the_joints() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(1.0));
    assert!(ctrl.power_up(0, 0, 0).is_some());
    assert_eq!(
        ctrl.device_failed(DeviceOp::Enabling, ErrorKind::Protocol),
        Action::Release
    );
    ctrl.released(false);
    assert_eq!(ctrl.summary().end, End::Unreachable);
}

#[test]
fn a_failed_read_releases_the_joints_but_a_timeout_does_not() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(5.0));
    let mut bench = mock(&cal);
    let r = run(
        &mut ctrl,
        &mut bench,
        2000,
        |c, i, _| match c {
            100..110 => i.sample = Err(ErrorKind::Timeout),
            200.. => i.sample = Err(ErrorKind::Protocol),
            _ => {}
        },
        |_| None,
    );
    assert_eq!(
        r.summary.fault,
        Some(Fault::Device {
            op: DeviceOp::Reading,
            kind: ErrorKind::Protocol
        })
    );
    assert_eq!(r.steps.len(), 201, "released in the cycle the read failed");
    assert_eq!(r.summary.end, End::Released);
    assert_eq!(
        r.events().last(),
        Some(&Event::Releasing(ReleaseReason::DeviceFault))
    );
}

// ---- Watchdogs -------------------------------------------------------------------------------

#[test]
fn stale_data_trips_the_watchdog() {
    let cal = Calibration::default();
    for timeouts in [false, true] {
        let mut ctrl = controller(cal, config(5.0));
        let mut bench = mock(&cal);
        let mut frozen = None;
        let r = run(
            &mut ctrl,
            &mut bench,
            2000,
            |c, i, _| {
                if c >= 150 {
                    i.fresh = *frozen.get_or_insert(i.fresh);
                    if timeouts {
                        i.sample = Err(ErrorKind::Timeout);
                    }
                }
            },
            |_| None,
        );
        let periods = ctrl.config().watchdog_periods + 1;
        assert_eq!(r.summary.fault, Some(Fault::Watchdog { periods }));
        assert_eq!(r.steps[149 + periods as usize].record.mode, Phase::Walk);
        assert_eq!(r.steps[150 + periods as usize].record.mode, Phase::Safe);
        assert_eq!(r.summary.end, End::SafePose);
        assert_limited(&r.written, &cal, 0.01);
    }
}

fn out_of_range() -> CurveError {
    CurveError::OutOfRange {
        quantity: "IR output (V)",
        value: 0.1,
        min: 0.4,
        max: 2.6,
    }
}

#[test]
fn an_ir_reading_out_of_range_for_the_watchdog_time_stops_the_run() {
    let cal = Calibration::default();
    // A short burst is tolerated; a long one is not.
    for (until, faults) in [(160u64, false), (u64::MAX, true)] {
        let mut ctrl = controller(cal, config(3.0));
        let mut bench = mock(&cal);
        let r = run(
            &mut ctrl,
            &mut bench,
            2000,
            |c, i, _| {
                if (150..until).contains(&c)
                    && let Ok(s) = &mut i.sample
                {
                    s.proximity_m = if c % 2 == 0 {
                        Err(out_of_range())
                    } else {
                        Ok(f64::NAN)
                    };
                }
            },
            |_| None,
        );
        if faults {
            let periods = ctrl.config().watchdog_periods + 1;
            assert!(
                matches!(r.summary.fault, Some(Fault::OutOfRange { periods: p, .. }) if p == periods),
                "{:?}",
                r.summary.fault
            );
            assert_eq!(r.summary.end, End::SafePose);
        } else {
            assert_eq!(r.summary.fault, None);
        }
    }
}

#[test]
fn a_stuck_ir_stops_the_run_unless_the_check_is_off() {
    let cal = Calibration::default();
    for (stuck_after, faults) in [(0.5, true), (0.0, false)] {
        let cfg = config(3.0).with_stuck_after(stuck_after).unwrap();
        let mut ctrl = controller(cal, cfg);
        let mut bench = mock(&cal);
        let r = run(
            &mut ctrl,
            &mut bench,
            2000,
            |c, _, b| {
                if c == 100 {
                    b.set_proximity_stuck(true);
                }
            },
            |_| None,
        );
        if faults {
            assert!(
                matches!(r.summary.fault, Some(Fault::Stuck { cycles, .. }) if cycles == 51),
                "{:?}",
                r.summary.fault
            );
            assert_eq!(r.summary.end, End::SafePose);
        } else {
            assert_eq!(r.summary.fault, None);
            assert_eq!(r.summary.end, End::SafePose);
        }
    }
}

#[test]
fn garbage_bytes_stop_the_run_above_the_limit() {
    let cal = Calibration::default();
    // 50 bytes a second are tolerated, 100 are not.
    for (per_cycle_x2, faults) in [(1u64, false), (2, true)] {
        let mut ctrl = controller(cal, config(3.0));
        let mut bench = mock(&cal);
        let r = run(
            &mut ctrl,
            &mut bench,
            2000,
            |c, i, _| i.garbage = c * per_cycle_x2 / 2,
            |_| None,
        );
        if faults {
            assert!(
                matches!(r.summary.fault, Some(Fault::Garbage { count }) if count == 65),
                "{:?}",
                r.summary.fault
            );
            assert_eq!(r.summary.end, End::SafePose);
        } else {
            assert_eq!(r.summary.fault, None);
        }
    }
}

#[test]
fn the_config_refuses_what_cannot_run() {
    assert!(ControllerConfig::new(0.0, 1e-3, 1.0).is_err());
    assert!(ControllerConfig::new(f64::NAN, 1e-3, 1.0).is_err());
    assert!(ControllerConfig::new(300.0, 1e-3, 1.0).is_err());
    assert!(ControllerConfig::new(100.0, f64::NAN, 1.0).is_err());
    assert!(ControllerConfig::new(100.0, 1e-3, -1.0).is_err());
    assert!(ControllerConfig::new(100.0, 1e-3, 1e9).is_err());
    let c = config(1.0);
    assert!(c.with_watchdog_periods(0).is_err());
    assert!(c.with_stuck_after(-1.0).is_err());
    assert_eq!(c.with_watchdog_periods(7).unwrap().watchdog_periods, 7);
    assert_eq!(c.steps_per_cycle, 10);
    assert_eq!(c.walk_cycles, 100);
    assert_eq!(c.watchdog_periods, 25);
}

// ---- On the host drivers ----------------------------------------------------------------------

/// The same controller over the host drivers and the byte-level emulators, opened through
/// `HostBench::open`, for each protocol: the generic path `cpgwalk run` takes.
fn walk_on_host<E: bench_io::emulator::Emulator>(protocol: Protocol, emulator: E) {
    let cal = Calibration::default();
    let port = EmulatorStream::new(emulator, Duration::from_millis(1));
    let clock = ManualClock::stepping(Duration::from_millis(1));
    let (mut bench, found) = HostBench::open(protocol, port, &cal, clock, PERIOD).unwrap();
    assert_eq!(bench.protocol(), protocol);
    assert!(!found.is_empty());
    let mut ctrl = controller(cal, config(1.0));
    let pose = ctrl
        .power_up(0, bench.fresh_readings(), bench.garbage())
        .unwrap();
    bench.write_angles(pose).unwrap();
    bench.enable_torque().unwrap();
    let mut written = vec![pose];
    let mut walk = 0;
    for cycle in 0..1000u64 {
        bench.port_mut().advance(PERIOD);
        let step = ctrl.step(&Inputs {
            t_ns: cycle * 10_000_000,
            skipped: 0,
            sample: bench.read_sample().map_err(|e| e.kind()),
            fresh: bench.fresh_readings(),
            garbage: bench.garbage(),
            stop_requests: 0,
        });
        match step.action {
            Action::Write(a) => {
                bench.write_angles(a).unwrap();
                written.push(a);
                walk += usize::from(step.record.mode == Phase::Walk);
            }
            _ => break,
        }
    }
    let s = ctrl.summary();
    assert_eq!((s.fault, s.end), (None, End::SafePose), "{protocol}");
    assert_eq!(walk, 100);
    assert_limited(&written, &cal, 0.01);
}

#[test]
fn the_controller_walks_over_each_host_driver() {
    let cal = Calibration::default();
    walk_on_host(
        Protocol::Firmata,
        FirmataEmulator::new(MockBench::new(cal, MockConfig::hobby(2)).unwrap()),
    );
    walk_on_host(
        Protocol::Dynamixel,
        DynamixelEmulator::new(MockBench::new(cal, MockConfig::dynamixel(2)).unwrap()),
    );
}

// ---- Any input -------------------------------------------------------------------------------

fn float() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

fn converted() -> impl Strategy<Value = Result<f64, CurveError>> {
    prop_oneof![
        3 => float().prop_map(Ok),
        1 => Just(Err(out_of_range())),
    ]
}

fn sample() -> impl Strategy<Value = SensorSample> {
    (
        any::<u16>(),
        [any::<u16>(), any::<u16>()],
        float(),
        [float(), float()],
        converted(),
        [converted(), converted()],
        proptest::option::of((float(), float())),
    )
        .prop_map(|(ir, fsr, v, fv, d, f, angles)| SensorSample {
            raw: RawSensors {
                proximity_counts: ir,
                foot_counts: fsr,
            },
            proximity_volts: v,
            foot_volts: fv,
            proximity_m: d,
            foot_force_n: f,
            joint_angles: angles.map(|(h, k)| JointAngles::new(h, k)),
        })
}

fn inputs() -> impl Strategy<Value = Inputs> {
    (
        any::<u64>(),
        prop_oneof![8 => Just(0u64), 1 => 0u64..4],
        prop_oneof![
            6 => sample().prop_map(Ok),
            1 => prop_oneof![
                Just(ErrorKind::Timeout),
                Just(ErrorKind::Disconnected),
                Just(ErrorKind::Protocol),
                Just(ErrorKind::OutOfRange),
                Just(ErrorKind::Other),
            ]
            .prop_map(Err),
        ],
        any::<u64>(),
        prop_oneof![3 => Just(0u64), 1 => any::<u64>()],
        prop_oneof![20 => Just(0u32), 1 => any::<u32>()],
    )
        .prop_map(
            |(t_ns, skipped, sample, fresh, garbage, stop_requests)| Inputs {
                t_ns,
                skipped,
                sample,
                fresh,
                garbage,
                stop_requests,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// No command sequence exceeds the joint and rate limits, for any readings, counters and
    /// stop requests; after a release or a stop nothing more is written.
    #[test]
    fn commands_never_exceed_the_joint_and_rate_limits(
        cycles in proptest::collection::vec(inputs(), 1..600),
        tight in any::<bool>(),
        write_fails in proptest::option::of(0usize..600),
        benign in any::<bool>(),
    ) {
        let mut cal = Calibration::default();
        if tight {
            cal.hip.min_rad = -0.3;
            cal.hip.max_rad = 0.4;
            cal.hip.max_rate_rad_s = 2.0;
            cal.knee.min_rad = 0.1;
            cal.knee.max_rate_rad_s = 3.0;
        }
        prop_assert!(cal.validate().is_ok());
        let mut ctrl = controller(cal, config(1.0));
        let mut written = vec![ctrl.power_up(0, 0, 0).unwrap()];
        let mut over = false;
        let mut walked = false;
        for (i, input) in cycles.iter().enumerate() {
            let mut input = *input;
            if benign {
                // A healthy link (fresh data, no garbage, no Ctrl-C, no failed reads) with any
                // readings, so the run gets into the walk and the CPGs drive the commands.
                input.fresh = i as u64;
                input.garbage = 0;
                input.stop_requests = 0;
                input.skipped = 0;
                if input.sample.is_err() {
                    input.sample = Err(ErrorKind::Timeout);
                }
            }
            let step = ctrl.step(&input);
            walked |= step.record.mode == Phase::Walk;
            if over {
                prop_assert_eq!(step.action, Action::Stop);
                continue;
            }
            match step.action {
                Action::Write(a) if write_fails == Some(i) => {
                    let next = ctrl.device_failed(DeviceOp::Writing, ErrorKind::Other);
                    prop_assert_eq!(next, Action::Release);
                    ctrl.released(true);
                    written.push(a);
                    over = true;
                }
                Action::Write(a) => {
                    prop_assert_eq!(a.hip, step.record.cmd_rad.hip);
                    written.push(a);
                }
                Action::Release => {
                    ctrl.released(i % 2 == 0);
                    over = true;
                }
                Action::Stop => over = true,
            }
        }
        assert_limited(&written, &cal, 0.01);
        if benign && cycles.len() > 150 && write_fails.is_none_or(|i| i > 150) {
            prop_assert!(walked, "a healthy link reaches the walk: {:?}", ctrl.summary());
        }
    }
}

// ---- Sensory feedback ------------------------------------------------------------------------

/// `Genome::EXAMPLE` with feedback: hip gating, knee load and stretch, a reset at touchdown.
fn fed_genome() -> Genome {
    use cpg::{Feedback, JointFeedback, Joints};
    let mut genome = Genome::EXAMPLE;
    genome.feedback = Feedback {
        joints: Joints {
            hip: JointFeedback {
                gate: 0.5,
                ..JointFeedback::NONE
            },
            knee: JointFeedback {
                load: 0.3,
                stretch: 2.0,
                speed: 0.5,
                ..JointFeedback::NONE
            },
        },
        reset: Some(0.0),
    };
    genome
}

fn controller_of(genome: &Genome, cal: Calibration, config: ControllerConfig) -> Controller {
    let settings = Settings::default();
    let cpg = Simulator::new(settings).unwrap().cpg(genome).unwrap();
    Controller::new(cal, config, cpg, &settings.leg)
}

/// Replays a run's walk on a `LegCpg` stepped by hand — `step_fed` on the logged senses
/// (each cycle's, and the cycle before's for missed deadlines), or `step` without feedback —
/// and checks every cycle's output and the final state bit for bit.
fn replay(genome: &Genome, r: &Run, ctrl: &Controller) -> usize {
    let mut hand = Simulator::new(Settings::default())
        .unwrap()
        .cpg(genome)
        .unwrap();
    let fed = hand.has_feedback();
    let steps = u64::from(ctrl.config().steps_per_cycle);
    let mut last = None;
    let mut missed = 0;
    let mut walked = 0;
    for s in &r.steps {
        let rec = &s.record;
        if rec.mode != Phase::Walk {
            assert!(!rec.feedback && rec.fed_load.is_nan(), "{rec:?}");
            missed = rec.missed;
            continue;
        }
        // Missed deadlines: the last senses, held.
        for _ in 0..(rec.missed - missed) * steps {
            match last {
                Some(senses) => hand.step_fed(&senses),
                None => hand.step(),
            }
        }
        missed = rec.missed;
        assert_eq!(rec.cpg_rad, hand.output(), "cycle {}", rec.cycle);
        assert_eq!(rec.feedback, fed);
        if fed {
            let senses = cpg::Senses {
                load: rec.fed_load,
                angles: rec.fed_rad,
                speed: rec.fed_speed_mps,
            };
            for _ in 0..steps {
                hand.step_fed(&senses);
            }
            last = Some(senses);
        } else {
            assert!(rec.fed_load.is_nan() && rec.fed_rad.hip.is_nan());
            for _ in 0..steps {
                hand.step();
            }
        }
        walked += 1;
    }
    assert_eq!(ctrl.cpg(), &hand);
    assert_eq!(format!("{:?}", ctrl.cpg()), format!("{hand:?}"));
    walked
}

#[test]
fn with_feedback_the_cpgs_are_fed_this_cycles_senses() {
    let cal = Calibration::default();
    let genome = fed_genome();
    let mut ctrl = controller_of(&genome, cal, config(2.0));
    assert!(ctrl.cpg().has_feedback());
    let mut bench = mock(&cal);
    // Two deadlines missed mid-walk: the CPGs run through them on the last senses.
    let r = run(
        &mut ctrl,
        &mut bench,
        1000,
        |cycle, inputs, _| {
            if cycle == 150 {
                inputs.skipped = 2;
            }
        },
        |_| None,
    );
    assert_eq!(r.summary.end, End::SafePose);
    assert_eq!(r.summary.missed, 2);
    assert_eq!(replay(&genome, &r, &ctrl), 198);
    assert_eq!(ctrl.cpg().steps(), 2000);
    let walk: Vec<&Step> = r
        .steps
        .iter()
        .filter(|s| s.record.mode == Phase::Walk)
        .collect();
    let mut refs = None;
    for s in &r.steps {
        let rec = &s.record;
        if rec.mode == Phase::Walk {
            assert!(rec.feedback);
            // The load is the finite FSR forces over the body's weight; the angles, as hobby
            // servos measure nothing, the references last written.
            let total: f64 = rec.fsr_n.iter().filter(|f| f.is_finite()).sum();
            assert_eq!(rec.fed_load, total / cal.feedback.body_weight_n);
            assert_eq!(Some(rec.fed_rad), refs);
        }
        refs = Some(rec.cmd_rad);
    }
    // The speed is the IR estimate's change over the median window (0 until it is full).
    let w = ctrl.config().median_window;
    let span = (w - 1) as f64 * ctrl.config().period_s;
    let x: Vec<f64> = r.steps.iter().map(|s| s.record.x_body_m).collect();
    for (j, s) in r.steps.iter().enumerate() {
        if s.record.mode == Phase::Walk {
            let change = j
                .checked_sub(w - 1)
                .map_or(f64::NAN, |i| (x[j] - x[i]) / span);
            let expected = if change.is_finite() { change } else { 0.0 };
            assert_eq!(s.record.fed_speed_mps, expected, "record {j}");
        }
    }
    assert!(walk.iter().any(|s| s.record.fed_speed_mps.abs() > 0.01));
    // Loaded in stance, unloaded in flight.
    assert!(
        walk.iter()
            .any(|s| s.record.stance && s.record.fed_load > 0.2)
    );
    assert!(
        walk.iter()
            .any(|s| !s.record.stance && s.record.fed_load == 0.0)
    );
}

#[test]
fn with_feedback_measured_angles_are_fed_where_the_bench_has_them() {
    let cal = Calibration::default();
    let genome = fed_genome();
    let mut ctrl = controller_of(&genome, cal, config(1.0));
    let mut bench = MockBench::new(cal, MockConfig::dynamixel(3)).unwrap();
    let r = plain(&mut ctrl, &mut bench, 1000);
    assert_eq!(r.summary.end, End::SafePose);
    assert_eq!(replay(&genome, &r, &ctrl), 100);
    for s in r.steps.iter().filter(|s| s.record.mode == Phase::Walk) {
        assert!(s.record.measured_rad.hip.is_finite());
        assert_eq!(s.record.fed_rad, s.record.measured_rad);
    }
}

#[test]
fn without_feedback_the_cpgs_step_open_loop() {
    let cal = Calibration::default();
    let mut ctrl = controller(cal, config(1.0));
    assert!(!ctrl.cpg().has_feedback());
    let mut bench = mock(&cal);
    let r = run(
        &mut ctrl,
        &mut bench,
        1000,
        |cycle, inputs, _| {
            if cycle == 100 {
                inputs.skipped = 3;
            }
        },
        |_| None,
    );
    assert_eq!(r.summary.end, End::SafePose);
    assert_eq!(replay(&Genome::EXAMPLE, &r, &ctrl), 97);
}

#[test]
fn invalid_fsrs_feed_no_load_and_unmeasured_angles_the_references() {
    let cal = Calibration::default();
    let genome = fed_genome();
    let mut ctrl = controller_of(&genome, cal, config(1.0));
    let mut bench = MockBench::new(cal, MockConfig::dynamixel(3)).unwrap();
    let bad = CurveError::NotFinite {
        quantity: "FSR divider output (V)",
        value: f64::NAN,
    };
    let r = run(
        &mut ctrl,
        &mut bench,
        1000,
        |cycle, inputs, _| {
            if let Ok(s) = &mut inputs.sample {
                if cycle % 2 == 0 {
                    s.foot_force_n = [Err(bad); 2];
                }
                if cycle % 3 == 0
                    && let Some(a) = &mut s.joint_angles
                {
                    a.knee = f64::NAN;
                }
            }
        },
        |_| None,
    );
    assert_eq!(r.summary.end, End::SafePose);
    replay(&genome, &r, &ctrl);
    let mut refs = JointAngles::new(f64::NAN, f64::NAN);
    for s in &r.steps {
        let rec = &s.record;
        if rec.mode == Phase::Walk {
            assert!(rec.fed_load.is_finite() && rec.fed_rad.knee.is_finite());
            if rec.fsr_n.iter().all(|f| f.is_nan()) {
                assert_eq!(rec.fed_load, 0.0);
            }
            if rec.measured_rad.knee.is_nan() {
                assert_eq!(rec.fed_rad.knee, refs.knee);
            } else {
                assert_eq!(rec.fed_rad.knee, rec.measured_rad.knee);
            }
        }
        refs = rec.cmd_rad;
    }
}

#[test]
fn the_default_body_weight_is_the_nominal_benchs() {
    assert_eq!(
        bench_io::NOMINAL_BODY_WEIGHT_N.to_bits(),
        dynamics::Bench::NOMINAL.weight().to_bits()
    );
    assert_eq!(
        Calibration::default().feedback.body_weight_n,
        bench_io::NOMINAL_BODY_WEIGHT_N
    );
}
