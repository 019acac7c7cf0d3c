//! Invariants over random commanded-angle sequences (a new random reference every servo
//! frame, including ones beyond the knee stop and the hip range): the foot never sinks
//! deeper than `PENETRATION`, the joints never pass their stops by more than `OVERTRAVEL`,
//! the contact force is one-sided and friction within its cone, and nothing diverges.

use dynamics::{Bench, DynamicLeg};
use proptest::prelude::*;

/// The deepest the foot may sink (m): the documented bound (`docs/dynamics.md`).
const PENETRATION: f64 = 0.006;
/// The furthest a joint may pass its stop (rad).
const OVERTRAVEL: f64 = 0.01;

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
