//! The trial's stop at the IR window's edge on the mock bench (the kinetic plant, the default
//! calibration: the sensor at 0.70 m, the window −0.10…0.60 m) in simulated time: a fast gait
//! (the dynamic model's seed-2 gait, 5 m in 10 s) walks out of the window without the stop,
//! unseen by the IR (its estimate pinned at the edge), and with it (and the brake) is stopped
//! before the edge, on both protocols' servos, with no fault and the walk inside the window.

use std::time::Duration;

use bench_io::controller::{Action, Controller, ControllerConfig, Inputs, Pattern, Summary};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::{
    Calibration, EdgeStop, Error as _, IrWindow, JointActuator, LinkHealth, Protocol, Sensors,
};
use gait::file::GaitFile;
use gait::{Settings, Simulator};

const PERIOD: Duration = Duration::from_millis(10);

/// The dynamic model's seed-2 gait (`cpgwalk evolve --model dynamic --pop 50 --seed 2`).
fn fast_gait() -> GaitFile {
    GaitFile::from_json(include_str!(
        "../../../docs/bench-evolution/dynamic-seed2.json"
    ))
    .unwrap()
}

/// What a controller run did on the mock: its summary and the true body position every cycle.
struct Drive {
    summary: Summary,
    true_x: Vec<f64>,
}

/// Runs `ctrl` to its end on `bench` in simulated time (at most 60 s).
fn drive<P: Pattern>(mut ctrl: Controller<P>, bench: &mut MockBench) -> Drive {
    let pose = ctrl
        .power_up(0, bench.fresh_readings(), bench.garbage())
        .expect("the run starts");
    bench.write_angles(pose).unwrap();
    bench.enable_torque().unwrap();
    let mut true_x = Vec::new();
    let period_ns = PERIOD.as_nanos() as u64;
    for cycle in 0..6000 {
        bench.advance(PERIOD);
        true_x.push(bench.x_b());
        let inputs = Inputs {
            t_ns: cycle * period_ns,
            skipped: 0,
            sample: bench.read_sample().map_err(|e| e.kind()),
            fresh: bench.fresh_readings(),
            garbage: bench.garbage(),
            stop_requests: 0,
        };
        match ctrl.step(&inputs).action {
            Action::Write(refs) => bench.write_angles(refs).unwrap(),
            Action::Release => {
                bench.release().unwrap();
                ctrl.released(true);
                break;
            }
            Action::Stop => break,
        }
    }
    Drive {
        summary: ctrl.summary(),
        true_x,
    }
}

fn trial_config(settings: &Settings, seconds: f64) -> ControllerConfig {
    ControllerConfig::new(100.0, settings.dt, seconds).unwrap()
}

/// The seed-2 gait for `seconds`, with or without the edge stop, from the mock's start.
fn fast_trial(protocol: Protocol, edge: bool, seconds: f64) -> (MockBench, Drive) {
    let cal = Calibration::default();
    let gait = fast_gait();
    let cpg = Simulator::new(gait.settings)
        .unwrap()
        .cpg(&gait.genome)
        .unwrap();
    let mut bench = MockBench::new(cal, MockConfig::for_protocol(protocol, 7)).unwrap();
    // As the bench evolution drives a trial: the approach in the air, the brake at the walk's
    // end, the foot lifted before the safe ramp.
    let mut ctrl = Controller::new(
        cal,
        trial_config(&gait.settings, seconds),
        cpg,
        &gait.settings.leg,
    )
    .with_approach_in_the_air()
    .with_brake()
    .with_lift_before_safe();
    if edge {
        ctrl = ctrl.with_edge_stop(EdgeStop::of(&cal).braked());
    }
    let run = drive(ctrl, &mut bench);
    (bench, run)
}

/// Without the stop the fast gait walks the carriage out of the window ahead (to about
/// 0.82 m), and the IR does not see it: below the sensor's 10 cm the Sharp reading stays at its
/// near end, so the estimate stays pinned at the window's edge and no out-of-range fault comes.
/// What the IR reads cannot tell a carriage at the edge from one beyond it: the stop must come
/// before.
#[test]
fn without_the_edge_stop_the_fast_gait_walks_out_of_the_window_unseen() {
    let (_, run) = fast_trial(Protocol::Dynamixel, false, 2.0);
    let window = IrWindow::of(&Calibration::default());
    let max = run.true_x.iter().copied().fold(f64::MIN, f64::max);
    assert!(max > window.max_x_m + 0.1, "{max}");
    let x_end = run.summary.x_end.expect("an estimate");
    assert!(
        (x_end - window.max_x_m).abs() < 0.01,
        "the estimate {x_end} at the window's edge {}",
        window.max_x_m
    );
    assert_eq!(run.summary.fault, None, "{:?}", run.summary);
}

#[test]
fn the_fast_gait_stops_at_the_edge_inside_the_window_and_is_scored() {
    for protocol in Protocol::ALL {
        let (_, run) = fast_trial(protocol, true, 2.0);
        let s = run.summary;
        assert_eq!(s.fault, None, "{protocol}: {s:?}");
        let edge = s.edge.expect("stopped at the edge");
        // Not in the grace at the walk's start, and before its end.
        assert!(
            edge.walk_s >= bench_io::controller::EDGE_GRACE_S && edge.walk_s < 2.0,
            "{protocol}: {edge:?}"
        );
        assert!(s.walk_cycles < 200 && s.walk_cycles == edge.walk_cycles);
        assert!(edge.speed_mps > EdgeStop::MIN_SPEED, "{protocol}: {edge:?}");
        // The walk and the ramp out stayed inside the window.
        let window = IrWindow::of(&Calibration::default());
        assert!(
            run.true_x
                .iter()
                .all(|&x| x > window.min_x_m && x < window.max_x_m),
            "{protocol}: the carriage left the window: max {}",
            run.true_x.iter().copied().fold(f64::MIN, f64::max)
        );
    }
}

/// `gait` for `seconds` from the mock's start with `seed`, with or without the edge stop.
fn trial_of(gait: &GaitFile, protocol: Protocol, seed: u64, edge: bool, seconds: f64) -> Drive {
    let cal = Calibration::default();
    let cpg = Simulator::new(gait.settings)
        .unwrap()
        .cpg(&gait.genome)
        .unwrap();
    let mut bench = MockBench::new(cal, MockConfig::for_protocol(protocol, seed)).unwrap();
    let mut ctrl = Controller::new(
        cal,
        trial_config(&gait.settings, seconds),
        cpg,
        &gait.settings.leg,
    )
    .with_approach_in_the_air()
    .with_brake()
    .with_lift_before_safe();
    if edge {
        ctrl = ctrl.with_edge_stop(EdgeStop::of(&cal).braked());
    }
    drive(ctrl, &mut bench)
}

/// No false alarm: the example gait from the mock's start (near the far end of the IR's
/// range, where its reading is noisiest) is stopped at the edge only on seeds where, run
/// without the stop, the carriage truly left the window's inner part. Before the stop
/// looked past the speed estimate's noise, seeds 1 and 3 stopped within 1 s.
#[test]
fn the_edge_stop_does_not_stop_a_walk_that_stays_inside_the_window() {
    let gait = GaitFile::new(gait::Genome::EXAMPLE, Settings::default());
    let window = IrWindow::of(&Calibration::default());
    let (lo, hi) = window.inner(EdgeStop::MARGIN_M);
    for protocol in Protocol::ALL {
        for seed in 1..=8 {
            let free = trial_of(&gait, protocol, seed, false, 3.0);
            let min = free.true_x.iter().copied().fold(f64::MAX, f64::min);
            let max = free.true_x.iter().copied().fold(f64::MIN, f64::max);
            let stopped = trial_of(&gait, protocol, seed, true, 3.0).summary.edge;
            if min > lo && max < hi {
                assert_eq!(
                    stopped, None,
                    "{protocol} seed {seed}: the carriage stayed in {min:.3}…{max:.3} m, inside \
                     {lo:.3}…{hi:.3} m, but the walk was stopped"
                );
            }
        }
    }
}
