//! Invariants over random commanded-angle sequences (a new random reference every servo
//! frame, including ones beyond the knee stop and the hip range): the foot never sinks
//! deeper than `PENETRATION`, the joints never pass their stops by more than `OVERTRAVEL`,
//! the contact force is one-sided and friction within its cone, and nothing diverges.

use dynamics::{Bench, DynamicLeg};
use proptest::prelude::*;

/// The deepest the foot may sink (m): the documented bound (`docs/dynamics.md`).
const PENETRATION: f64 = 0.006;
/// The furthest a joint may pass its stop (rad).
const OVERTRAVEL: f64 = dynamics::MAX_STOP_OVERTRAVEL;

fn references() -> impl Strategy<Value = Vec<(f64, f64)>> {
    proptest::collection::vec((-2.0..2.0f64, -0.8..2.8f64), 100)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn the_foot_and_the_joints_respect_their_bounds(
        refs in references(),
        substeps in prop_oneof![Just(1u32), Just(8)],
        one_sided in any::<bool>(),
    ) {
        let mut bench = Bench::NOMINAL;
        bench.carriage.one_sided = one_sided;
        let [hip_lo, hip_hi] = bench.links.hip_range;
        let [knee_lo, knee_hi] = bench.links.knee_range;
        let mut leg = DynamicLeg::new((), &bench, 1e-3, substeps).unwrap();
        let (mut deepest, mut over) = (0.0f64, 0.0f64);
        for k in 0..2000 {
            let (hip, knee) = refs[k / 20];
            let s = leg.step(hip, knee);
            let (_, y) = leg.foot();
            deepest = deepest.max(-y);
            over = over
                .max(hip_lo - s.q[1])
                .max(s.q[1] - hip_hi)
                .max(knee_lo - s.q[2])
                .max(s.q[2] - knee_hi);
            prop_assert!(s.normal >= 0.0);
            prop_assert!(s.tangential.abs() <= bench.contact.friction * s.normal * (1.0 + 1e-12));
            prop_assert!(s.q.iter().chain(&s.v).all(|x| x.is_finite()));
        }
        prop_assert!(deepest < PENETRATION, "penetration {deepest} m");
        prop_assert!(over < OVERTRAVEL, "overtravel {over} rad");
    }
}

/// A released servo exerts only its damping, the other one still drives, and a batch with
/// servos released gives every lane the scalar bits.
#[test]
fn a_released_servo_exerts_only_its_damping() {
    use lanes::{Lane, Lanes};
    let bench = Bench::NOMINAL;
    let damping = bench.servo_damping();
    let mut one = DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
    let mut four = dynamics::DynamicsLanes::<Lanes<4>>::new((), &bench, 1e-3, 8).unwrap();
    // Lift the foot clear: the knee bent, the hip vertical.
    one.set_state([0.0, 0.0, 1.2], [0.0; 3]);
    four.set_state(
        [Lanes([0.0; 4]), Lanes([0.0; 4]), Lanes([1.2; 4])],
        [Lanes([0.0; 4]); 3],
    );
    one.set_torque_enabled([false, true]);
    four.set_torque_enabled([false, true]);
    assert_eq!(one.torque_enabled(), [false, true]);
    for _ in 0..200 {
        let s = one.step(0.8, 1.2);
        let b = four.step(Lanes([0.8; 4]), Lanes([1.2; 4]));
        // Only damping: a small torque against the hip's motion (the torque is taken at the
        // last internal step's start, the speed at its end); a driving hip would give 1 N·m.
        assert!(
            s.torque[0].abs() <= (2.0 * s.v[1] * damping).abs() + 1e-3,
            "hip: {} N·m at {} rad/s",
            s.torque[0],
            s.v[1]
        );
        for i in 0..4 {
            assert_eq!(s.q[1].to_bits(), b.q[1].lane(i).to_bits());
            assert_eq!(s.q[2].to_bits(), b.q[2].lane(i).to_bits());
        }
    }
    // The hip did not go to its 0.8 rad reference (it only swings under the shank's weight
    // and the knee's reaction); the knee held its 1.2 rad.
    let q = one.q();
    assert!(q[1].abs() < 0.3, "hip {}", q[1]);
    assert!((q[2] - 1.2).abs() < 0.02, "knee {}", q[2]);
    // Driving again: the hip goes to its reference.
    one.set_torque_enabled([true, true]);
    for _ in 0..500 {
        one.step(0.8, 1.2);
    }
    assert!((one.q()[1] - 0.8).abs() < 0.02, "hip {}", one.q()[1]);
}
