//! A batch of lanes gives lane for lane the bits of the scalar model, at every lane type this
//! machine has (portable arrays; AVX2 and AVX-512 through their detection tokens).

use dynamics::{Bench, DynamicLeg, DynamicsLanes};
use lanes::Lane;
use proptest::prelude::*;

/// Per lane a random gait: hip and knee sinusoids (offset, amplitude, frequency, phase).
type Gait = [f64; 6];

fn command(g: &Gait, t: f64) -> (f64, f64) {
    let w = 2.0 * core::f64::consts::PI * g[4] * t;
    (g[0] + g[1] * w.sin(), g[2] + g[3] * (w + g[5]).sin())
}

fn gaits(n: usize) -> impl Strategy<Value = Vec<Gait>> {
    proptest::collection::vec(
        (
            -0.3..0.9f64,
            0.0..0.6f64,
            -0.2..1.5f64,
            0.0..1.0f64,
            0.2..3.0f64,
            -3.2..3.2f64,
        )
            .prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f]),
        n,
    )
}

const STEPS: usize = 1500;

/// Every output of every step as bits, per lane.
fn scalar_trace(bench: &Bench, g: &Gait) -> Vec<[u64; 12]> {
    let mut leg = DynamicLeg::new((), bench, 1e-3, 2).unwrap();
    (0..STEPS)
        .map(|k| {
            let (hip, knee) = command(g, k as f64 * 1e-3);
            let s = leg.step(hip, knee);
            [
                s.q[0],
                s.q[1],
                s.q[2],
                s.v[0],
                s.v[1],
                s.v[2],
                s.normal,
                s.tangential,
                s.torque[0],
                s.torque[1],
                s.reference[0],
                if s.stance { 1.0 } else { 0.0 },
            ]
            .map(f64::to_bits)
        })
        .collect()
}

fn check<L: Lane>(token: L::Token, bench: &Bench, gs: &[Gait]) -> Result<(), TestCaseError> {
    for chunk in gs.chunks(L::LANES) {
        let mut legs = DynamicsLanes::<L>::new(token, bench, 1e-3, 2).unwrap();
        let expected: Vec<_> = chunk.iter().map(|g| scalar_trace(bench, g)).collect();
        for k in 0..STEPS {
            let t = k as f64 * 1e-3;
            let hip = L::from_fn(token, |i| command(&chunk[i % chunk.len()], t).0);
            let knee = L::from_fn(token, |i| command(&chunk[i % chunk.len()], t).1);
            let s = legs.step(hip, knee);
            for (i, want) in expected.iter().enumerate() {
                let got = [
                    s.q[0].lane(i),
                    s.q[1].lane(i),
                    s.q[2].lane(i),
                    s.v[0].lane(i),
                    s.v[1].lane(i),
                    s.v[2].lane(i),
                    s.normal.lane(i),
                    s.tangential.lane(i),
                    s.torque[0].lane(i),
                    s.torque[1].lane(i),
                    s.reference[0].lane(i),
                    if lanes::LaneMask::lane(s.stance, i) {
                        1.0
                    } else {
                        0.0
                    },
                ]
                .map(f64::to_bits);
                prop_assert_eq!(got, want[k], "{} lanes, lane {}, step {}", L::LANES, i, k);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// Random gaits with contact, stops and friction, the servo frame at a random phase and
    /// a random start pose: every lane type gives the scalar bits.
    #[test]
    fn every_lane_type_gives_the_scalar_bits(
        gs in gaits(8),
        one_sided in any::<bool>(),
        frame_phase in 0.0..=1.0f64,
        start in proptest::array::uniform2(0.0..0.05f64),
    ) {
        let mut bench = Bench::NOMINAL;
        bench.carriage.one_sided = one_sided;
        bench.servo.frame_phase = frame_phase;
        [bench.start.hip_lift, bench.start.knee] = start;
        check::<lanes::Lanes<4>>((), &bench, &gs)?;
        check::<lanes::Lanes<8>>((), &bench, &gs)?;
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(t) = lanes::Avx2Token::detect() {
                check::<lanes::Avx2<1>>(t, &bench, &gs)?;
                check::<lanes::Avx2<2>>(t, &bench, &gs)?;
            }
            if let Some(t) = lanes::Avx512Token::detect() {
                check::<lanes::Avx512<1>>(t, &bench, &gs)?;
            }
        }
    }
}

/// The nominal bench with every servo and rail effect on.
fn with_effects(one_sided: bool) -> Bench {
    let mut bench = Bench::NOMINAL;
    bench.carriage.one_sided = one_sided;
    bench.servo.latency = 2.0 * bench.servo.frame;
    bench.servo.deadband = 0.02;
    bench.servo.backlash = 0.05;
    bench.carriage.static_friction = 0.4;
    bench.carriage.stribeck_speed = 0.01;
    bench
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, ..ProptestConfig::default() })]

    /// With latency, deadband, backlash and stiction on, every lane type gives the scalar
    /// bits too (their masks and selects are per lane, their flags the same for all).
    #[test]
    fn every_lane_type_gives_the_scalar_bits_with_the_effects_on(
        gs in gaits(8),
        one_sided in any::<bool>(),
    ) {
        let bench = with_effects(one_sided);
        check::<lanes::Lanes<4>>((), &bench, &gs)?;
        check::<lanes::Lanes<8>>((), &bench, &gs)?;
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(t) = lanes::Avx2Token::detect() {
                check::<lanes::Avx2<1>>(t, &bench, &gs)?;
                check::<lanes::Avx2<2>>(t, &bench, &gs)?;
            }
            if let Some(t) = lanes::Avx512Token::detect() {
                check::<lanes::Avx512<1>>(t, &bench, &gs)?;
            }
        }
    }
}

#[test]
fn non_finite_commands_propagate_as_nan_in_their_lane_only() {
    let bench = Bench::NOMINAL;
    let mut legs = DynamicsLanes::<lanes::Lanes<2>>::new((), &bench, 1e-3, 1).unwrap();
    let mut one = DynamicLeg::new((), &bench, 1e-3, 1).unwrap();
    for _ in 0..50 {
        legs.step(lanes::Lanes([0.5, f64::NAN]), lanes::Lanes([0.4, 0.4]));
        one.step(0.5, 0.4);
    }
    let finite = legs.is_finite();
    assert!(lanes::LaneMask::lane(finite, 0) && !lanes::LaneMask::lane(finite, 1));
    assert_eq!(legs.q()[1].lane(0).to_bits(), one.q()[1].to_bits());
}
