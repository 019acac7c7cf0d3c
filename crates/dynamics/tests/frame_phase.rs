//! The servo frame's phase and the start pose (issue 29): the phase delays the servos' first
//! latch and nothing else, and the start pose puts the foot on the ground (or lifts it) at
//! the bent knee. At both defaults the model is today's to the bit (`tests/pinned.rs`).

use dynamics::{Bench, DynamicLeg, DynamicTwoLegs, StepLanes, start_hip_angle};
use proptest::prelude::*;

/// Hip and knee sinusoids far from the start pose.
fn command(k: usize) -> (f64, f64) {
    let w = 2.0 * core::f64::consts::PI * 1.7 * k as f64 * 1e-3;
    (0.4 + 0.3 * w.sin(), 0.6 + 0.4 * (w + 1.0).sin())
}

/// Every output of one step as bits.
fn bits(s: &StepLanes<f64>) -> Vec<u64> {
    s.q.iter()
        .chain(&s.v)
        .chain(&s.torque)
        .chain(&s.reference)
        .chain([&s.normal, &s.tangential])
        .map(|x| x.to_bits())
        .collect()
}

/// The 20 ms frame at 1 ms steps of 8 internal steps: 20 steps.
const FRAME_STEPS: usize = 20;

/// A phase of one whole frame is phase 0 whose first frame holds the start pose: the same
/// bits at every step, the one leg and the two legs alike.
#[test]
fn a_phase_of_one_frame_is_phase_zero_a_frame_later() {
    let late = Bench {
        servo: dynamics::Servo {
            frame_phase: 1.0,
            ..Bench::NOMINAL.servo
        },
        ..Bench::NOMINAL
    };
    let [hip0, knee0] = Bench::NOMINAL.start_pose();
    let held = |k: usize| {
        if k < FRAME_STEPS {
            (hip0, knee0)
        } else {
            command(k)
        }
    };
    let mut a = DynamicLeg::new((), &late, 1e-3, 8).unwrap();
    let mut b = DynamicLeg::new((), &Bench::NOMINAL, 1e-3, 8).unwrap();
    for k in 0..1500 {
        let (sa, sb) = (
            a.step(command(k).0, command(k).1),
            b.step(held(k).0, held(k).1),
        );
        assert_eq!(bits(&sa), bits(&sb), "step {k}");
    }
    let hips = [0.05, -0.05];
    let mut a = DynamicTwoLegs::new((), &late, hips, 1e-3, 8).unwrap();
    let mut b = DynamicTwoLegs::new((), &Bench::NOMINAL, hips, 1e-3, 8).unwrap();
    for k in 0..1500 {
        let back = command(k + 300);
        let la = a.step([command(k), back]);
        let first = held(k);
        let second = if k < FRAME_STEPS { first } else { back };
        let lb = b.step([first, second]);
        for (x, y) in la.iter().zip(&lb) {
            assert_eq!(bits(x), bits(y), "two legs, step {k}");
        }
    }
    // And it is not phase 0 with the same commands.
    let mut a = DynamicLeg::new((), &late, 1e-3, 8).unwrap();
    let mut b = DynamicLeg::new((), &Bench::NOMINAL, 1e-3, 8).unwrap();
    let differ = (0..200).any(|k| {
        bits(&a.step(command(k).0, command(k).1)) != bits(&b.step(command(k).0, command(k).1))
    });
    assert!(differ);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The servos hold the start pose until internal step `⌊phase · frame/h⌋` and latch the
    /// command there: the reference after each 1 ms step is the start pose before the step
    /// holding that internal step, the step's command from it on.
    #[test]
    fn the_first_latch_is_at_the_phase(phase in 0.0..=1.0f64) {
        let mut bench = Bench::NOMINAL;
        bench.servo.frame_phase = phase;
        let mut leg = DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
        let first = (phase * 160.0) as usize; // internal steps of 1/8 ms in 20 ms
        let start = bench.start_pose();
        for k in 0..60 {
            let s = leg.step(command(k).0, command(k).1);
            // Internal steps 8k..8k+7 are in step k; the first latch after it in force.
            let latched = (k + 1) * 8 > first;
            let want = if latched {
                // The latch at `first`, or a later one (every 160 internal steps).
                let last = first + (((k + 1) * 8 - 1 - first) / 160) * 160;
                let c = command(last / 8);
                [c.0, c.1]
            } else {
                start
            };
            prop_assert_eq!(s.reference.map(f64::to_bits), want.map(f64::to_bits), "step {}", k);
        }
    }

    /// With the knee bent the hip puts the foot on the ground; a hip lift raises it; the leg
    /// starts at that pose, at rest.
    #[test]
    fn the_start_pose_touches_or_lifts(knee in 0.0..0.5f64, lift in 0.0..0.5f64) {
        let mut bench = Bench::NOMINAL;
        bench.start.knee = knee;
        let [hip, k] = bench.start_pose();
        prop_assert_eq!(k, knee);
        let l = &bench.links;
        let height = |hip: f64| l.hip_height - l.l1 * hip.cos() - l.l2 * (hip - knee).cos();
        prop_assert!(height(hip).abs() < 1e-12, "foot at {}", height(hip));
        bench.start.hip_lift = lift;
        let [lifted, _] = bench.start_pose();
        prop_assert_eq!(lifted, hip + lift);
        prop_assert!(height(lifted) >= height(hip) - 1e-15);
        let leg = DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
        prop_assert_eq!(leg.q(), [0.0, lifted, knee]);
        prop_assert_eq!(leg.v(), [0.0; 3]);
    }
}

#[test]
fn the_default_start_pose_is_the_straight_leg_to_the_bit() {
    let n = Bench::NOMINAL;
    assert_eq!(
        n.start_pose().map(f64::to_bits),
        [start_hip_angle(&n).to_bits(), 0.0f64.to_bits()]
    );
    let e = Bench::from_toml("[servo]\nframe_phase = 1.5\n").unwrap_err();
    assert!(
        e.to_string().contains("bench.servo.frame_phase = 1.5"),
        "{e}"
    );
    let e = Bench::from_toml("[start]\nknee = -0.1\n").unwrap_err();
    assert!(e.to_string().contains("bench.start.knee = -0.1"), "{e}");
    let b = Bench::from_toml("[start]\nhip_lift = 0.02\n").unwrap();
    assert_eq!((b.start.hip_lift, b.start.knee), (0.02, 0.0));
}
