//! The trial's stop at the IR window's edge and the automatic reset, on the mock bench (the
//! kinetic plant, the default calibration: the sensor at 0.70 m, the window −0.10…0.60 m) in
//! simulated time: a fast gait (the dynamic model's seed-2 gait, 5 m in 10 s) walks to the
//! edge and is stopped before it, inside the window; without the stop it walks out of the
//! window and faults; and the reset, planned on the IR reading, brings the carriage home from
//! there on both protocols' servos without the carriage ever leaving the window.

use std::time::Duration;

use bench_io::controller::{Action, Controller, ControllerConfig, Fault, Inputs, Pattern, Summary};
use bench_io::mock::{MockBench, MockConfig};
use bench_io::reset::{
    RESET_ATTEMPTS, Replay, ResetMove, ResetPlan, StepEffect, StepsMove, scripted_steps,
};
use bench_io::{
    Calibration, EdgeStop, Error as _, IrWindow, JointActuator, LinkHealth, Protocol, Sensors,
};
use gait::file::GaitFile;
use gait::{Genome, Settings, Simulator};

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

/// Lets the carriage come to rest (3 s, the true position recorded) and reads it as the health
/// check does: the median of 25 IR readings, `None` when most are out of range.
fn at_rest(bench: &mut MockBench, cal: &Calibration, true_x: &mut Vec<f64>) -> Option<f64> {
    for _ in 0..300 {
        bench.advance(PERIOD);
        true_x.push(bench.x_b());
    }
    let mut xs: Vec<f64> = (0..25)
        .filter_map(|_| {
            bench.advance(Duration::from_millis(20));
            true_x.push(bench.x_b());
            bench.read_sample().ok()?.proximity_m.ok()
        })
        .map(|d| cal.rail.body_x_m(d))
        .collect();
    if xs.len() < 13 {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    Some(xs[xs.len() / 2])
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
    let mut ctrl = Controller::new(
        cal,
        trial_config(&gait.settings, seconds),
        cpg,
        &gait.settings.leg,
    );
    if edge {
        ctrl = ctrl
            .with_edge_stop(EdgeStop::of(&cal))
            .with_lift_before_safe();
    }
    let run = drive(ctrl, &mut bench);
    (bench, run)
}

#[test]
fn without_the_edge_stop_the_fast_gait_walks_out_of_the_window() {
    let (_, run) = fast_trial(Protocol::Dynamixel, false, 2.0);
    assert!(
        matches!(run.summary.fault, Some(Fault::OutOfRange { .. })),
        "{:?}",
        run.summary
    );
    let window = IrWindow::of(&Calibration::default());
    assert!(run.true_x.iter().any(|&x| x > window.max_x_m));
}

#[test]
fn the_fast_gait_stops_at_the_edge_inside_the_window_and_is_scored() {
    for protocol in Protocol::ALL {
        let (mut bench, mut run) = fast_trial(protocol, true, 2.0);
        let s = run.summary;
        assert_eq!(s.fault, None, "{protocol}: {s:?}");
        let edge = s.edge.expect("stopped at the edge");
        assert!(
            edge.walk_s > 0.2 && edge.walk_s < 2.0,
            "{protocol}: {edge:?}"
        );
        assert!(s.walk_cycles < 200 && s.walk_cycles == edge.walk_cycles);
        // It walked most of the way (home is near 0), and it comes to rest inside.
        assert!(edge.x_m > 0.3, "{protocol}: {edge:?}");
        let cal = Calibration::default();
        let x = at_rest(&mut bench, &cal, &mut run.true_x).expect("the IR sees the carriage");
        let window = IrWindow::of(&cal);
        assert!(
            run.true_x
                .iter()
                .all(|&x| x > window.min_x_m && x < window.max_x_m),
            "{protocol}: the carriage left the window: max {}",
            run.true_x.iter().copied().fold(f64::MIN, f64::max)
        );
        assert!(x > 0.3 && x < window.max_x_m, "{protocol}: at rest at {x}");
    }
}

/// A short walk (no edge) is not stopped: the stop changes nothing for a gait that stays in.
#[test]
fn a_walk_inside_the_window_is_not_stopped() {
    let cal = Calibration::default();
    let settings = Settings::default();
    let cpg = Simulator::new(settings)
        .unwrap()
        .cpg(&Genome::EXAMPLE)
        .unwrap();
    let mut bench = MockBench::new(cal, MockConfig::for_protocol(Protocol::Firmata, 3)).unwrap();
    let ctrl = Controller::new(cal, trial_config(&settings, 2.0), cpg, &settings.leg)
        .with_edge_stop(EdgeStop::of(&cal));
    let run = drive(ctrl, &mut bench);
    assert_eq!(run.summary.fault, None);
    assert_eq!(run.summary.edge, None, "{:?}", run.summary);
    assert_eq!(run.summary.walk_cycles, 200);
}

/// The reset loop as `cpgwalk evolve --reset auto` runs it: read at rest, plan, play the
/// steps, book what they did; returns the attempts it took and the true positions.
fn reset_home(
    bench: &mut MockBench,
    home: f64,
    mut last_seen: Option<f64>,
    true_x: &mut Vec<f64>,
) -> (Option<u32>, f64) {
    let cal = Calibration::default();
    let settings = Settings::default();
    let plan = ResetPlan::new(home, 0.05, &cal);
    let (mut back, mut forward) = (StepEffect::default(), StepEffect::default());
    let mut pending: Option<(f64, StepsMove)> = None;
    for attempt in 1..=RESET_ATTEMPTS {
        let x = at_rest(bench, &cal, true_x);
        if let Some(x) = x {
            if let Some((x0, done)) = pending.take() {
                let effect = if done.forwards {
                    &mut forward
                } else {
                    &mut back
                };
                effect.observe(done.units(), x - x0);
            }
            last_seen = Some(x);
        }
        pending = None;
        let step = match plan.next(x, last_seen, &back, &forward).unwrap() {
            ResetMove::Home => return (Some(attempt), x.unwrap()),
            ResetMove::Steps(s) => s,
        };
        let refs = scripted_steps(&settings.leg, step, 100.0);
        let config = ControllerConfig {
            walk_cycles: refs.len() as u64,
            ..trial_config(&settings, 1.0)
        };
        let ctrl = Controller::new(
            cal,
            config,
            Replay::new(refs, config.steps_per_cycle),
            &settings.leg,
        )
        .with_edge_stop(EdgeStop::of(&cal).starting_at(x, step.forwards))
        .with_lift_before_safe();
        let run = drive(ctrl, bench);
        assert_eq!(
            run.summary.fault, None,
            "attempt {attempt}: {:?}",
            run.summary
        );
        true_x.extend(run.true_x);
        if let Some(x) = x {
            pending = Some((x, step));
        }
    }
    (None, at_rest(bench, &cal, true_x).unwrap_or(f64::NAN))
}

#[test]
fn the_reset_brings_the_carriage_home_from_the_edge_without_leaving_the_window() {
    let cal = Calibration::default();
    let window = IrWindow::of(&cal);
    for protocol in Protocol::ALL {
        // Home: where the mock's carriage rests at the start.
        let mut start = MockBench::new(cal, MockConfig::for_protocol(protocol, 7)).unwrap();
        let home = at_rest(&mut start, &cal, &mut Vec::new()).unwrap();
        let (mut bench, mut run) = fast_trial(protocol, true, 2.0);
        let last = run.summary.x_end;
        let (attempts, x) = reset_home(&mut bench, home, last, &mut run.true_x);
        assert!(
            attempts.is_some(),
            "{protocol}: not home after {RESET_ATTEMPTS} attempts: at {x}, home {home}"
        );
        assert!((x - home).abs() <= 0.05, "{protocol}: {x} vs {home}");
        let (lo, hi) = run
            .true_x
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(
            lo > window.min_x_m && hi < window.max_x_m,
            "{protocol}: the carriage went {lo}…{hi}, out of the window {window:?}"
        );
    }
}
