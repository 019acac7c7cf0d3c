//! `drive` on the mock bench in simulated time.

use std::sync::atomic::{AtomicU32, Ordering};

use bench_host::{Pacer, SimulatedTime, drive};
use bench_io::Protocol;
use bench_io::controller::{CycleRecord, End, Fault, Phase, ReleaseReason};

use crate::common::{config, controller, mock_bench};

/// A 2 s walk at 100 Hz: every phase in order, the walk's 200 cycles, each written cycle's
/// record seen once and in order, no deadline missed in simulated time, the leg ending at the
/// safe pose, and the simulated clock (and the mock's physics) at the cycle that stopped.
#[test]
fn a_gait_runs_through_every_phase_and_the_stats_count_its_cycles() {
    let mut bench = mock_bench(Protocol::Firmata, 1);
    let mut ctrl = controller(config(2.0));
    let mut time = SimulatedTime::default();
    let interrupts = AtomicU32::new(0);
    let mut records: Vec<CycleRecord> = Vec::new();
    let stats = drive(
        &mut bench,
        &mut time,
        &mut ctrl,
        &mut None,
        &interrupts,
        &mut |r| records.push(*r),
    );
    let summary = ctrl.summary();
    assert_eq!(summary.fault, None);
    assert_eq!(summary.end, End::SafePose);
    assert_eq!(summary.walk_cycles, 200);
    assert_eq!(summary.missed, 0);
    let mut phases: Vec<Phase> = records.iter().map(|r| r.mode).collect();
    phases.dedup();
    assert_eq!(phases, [Phase::Approach, Phase::Walk, Phase::Safe]);
    let walk = records.iter().filter(|r| r.mode == Phase::Walk).count();
    assert_eq!(walk as u64, summary.walk_cycles);
    assert_eq!(stats.stance[0].walk_cycles, summary.walk_cycles);
    assert!(stats.stance[0].stance_cycles <= stats.stance[0].walk_cycles);
    assert_eq!(stats.stance[1].walk_cycles, 0, "one leg");
    // One record per cycle, 10 ms apart, and the histograms hold one wake per cycle.
    assert!(records.windows(2).all(|w| w[1].cycle == w[0].cycle + 1));
    assert!(
        records
            .windows(2)
            .all(|w| w[1].t_ns - w[0].t_ns == 10_000_000)
    );
    assert_eq!(records.len() as u64, summary.cycles);
    assert_eq!(
        stats.latencies.jitter().max_us,
        0.0,
        "simulated time is never late"
    );
    // The cycle after the last written one is the one that stopped.
    let stopped_at = records.last().unwrap().t_ns + 10_000_000;
    assert_eq!(
        Pacer::<bench_io::mock::MockBench>::now_ns(&time),
        stopped_at
    );
    assert!(stats.device_error.is_none() && stats.release.is_none());
    // The mock's physics moved with the clock: the leg walked the body somewhere.
    assert_eq!(bench.time().as_nanos() as u64, stopped_at);
    let x: Vec<f64> = records
        .iter()
        .map(|r| r.x_body_m)
        .filter(|x| x.is_finite())
        .collect();
    assert!(x.len() > 100, "the IR body estimate exists");
}

/// Ctrl-C in the walk (counted from the record callback, as the handler counts it) ends it
/// with the ramp to the safe pose; a second Ctrl-C during that ramp releases the joints.
#[test]
fn ctrl_c_makes_the_leg_safe_and_a_second_one_releases_it() {
    for (presses, end, release) in [
        (1, End::SafePose, None),
        (2, End::Released, Some(ReleaseReason::SecondStop)),
    ] {
        let mut bench = mock_bench(Protocol::Dynamixel, 2);
        let mut ctrl = controller(config(5.0));
        let interrupts = AtomicU32::new(0);
        let mut walk_seen = 0;
        let mut last = None;
        let stats = drive(
            &mut bench,
            &mut SimulatedTime::default(),
            &mut ctrl,
            &mut None,
            &interrupts,
            &mut |r| {
                if r.mode == Phase::Walk {
                    walk_seen += 1;
                    if walk_seen == 50 {
                        interrupts.fetch_add(1, Ordering::Relaxed);
                    }
                }
                if r.mode == Phase::Safe && presses == 2 && interrupts.load(Ordering::Relaxed) == 1
                {
                    interrupts.fetch_add(1, Ordering::Relaxed);
                }
                last = Some(r.mode);
            },
        );
        let summary = ctrl.summary();
        assert_eq!(summary.fault, Some(Fault::Interrupted), "{presses}");
        assert_eq!(summary.end, end, "{presses}");
        assert_eq!(stats.release, release, "{presses}");
        assert!(summary.walk_cycles < 500, "the walk was cut short");
        assert_eq!(last, Some(Phase::Safe));
    }
}

/// A Ctrl-C before the power-up: nothing is written, nothing moves.
#[test]
fn ctrl_c_before_the_start_moves_nothing() {
    let mut bench = mock_bench(Protocol::Firmata, 3);
    let mut ctrl = controller(config(1.0));
    let mut seen = 0;
    let stats = drive(
        &mut bench,
        &mut SimulatedTime::default(),
        &mut ctrl,
        &mut None,
        &AtomicU32::new(1),
        &mut |_| seen += 1,
    );
    assert_eq!(seen, 0);
    assert_eq!(ctrl.summary().end, End::NothingMoved);
    assert_eq!(ctrl.summary().cycles, 0);
    assert_eq!(stats.latencies.jitter().max_us, 0.0);
    assert_eq!(bench.time().as_nanos(), 0, "no time passed on the mock");
}

/// A sensor fault (the IR reading frozen) stops the walk with the safe stop: the ramp to the
/// safe pose, not a release, and the fault says how long the reading was stuck.
#[test]
fn a_stuck_sensor_gives_a_safe_stop() {
    let mut bench = mock_bench(Protocol::Firmata, 4);
    bench.set_proximity_stuck(true);
    let mut ctrl = controller(config(5.0).with_stuck_after(0.5).unwrap());
    let mut modes = Vec::new();
    let stats = drive(
        &mut bench,
        &mut SimulatedTime::default(),
        &mut ctrl,
        &mut None,
        &AtomicU32::new(0),
        &mut |r| modes.push(r.mode),
    );
    let summary = ctrl.summary();
    assert!(
        matches!(summary.fault, Some(Fault::Stuck { .. })),
        "{:?}",
        summary.fault
    );
    assert_eq!(summary.end, End::SafePose);
    assert_eq!(stats.release, None);
    assert_eq!(
        modes.last(),
        Some(&Phase::Safe),
        "ended on the ramp to the safe pose"
    );
    assert!(summary.walk_cycles < 500);
}
