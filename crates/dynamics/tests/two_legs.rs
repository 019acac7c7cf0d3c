//! Two legs on one carriage (`TwoLegDynamicsLanes`): the block-arrowhead mass matrix is
//! symmetric positive definite and its Schur solve inverts it; the bias forces are the
//! Lagrangian's; two identical legs at one hip are the one-leg model with half the carriage
//! (its mass and rail friction halved); swapping the legs swaps the result to the bit; energy
//! is conserved to first order without actuation; contact and stops keep the one-leg bounds;
//! every lane width gives the scalar bits.

use dynamics::{Bench, DynamicLeg, DynamicTwoLegs, DynamicsError, TwoLegDynamicsLanes};
use lanes::{Lane, Lanes};
use proptest::prelude::*;

const HIPS: [f64; 2] = [0.06, -0.06];

fn legs_at(bench: &Bench, q: [f64; 5], v: [f64; 5]) -> DynamicTwoLegs {
    let mut legs = DynamicTwoLegs::new((), bench, HIPS, 1e-3, 8).unwrap();
    legs.set_state(q, v);
    legs
}

fn states() -> impl Strategy<Value = ([f64; 5], [f64; 5])> {
    (
        proptest::array::uniform5(-3.2..3.2f64),
        proptest::array::uniform5(-8.0..8.0f64),
    )
}

fn dense_mul(m: &[[f64; 5]; 5], x: &[f64; 5]) -> [f64; 5] {
    core::array::from_fn(|i| (0..5).map(|j| m[i][j] * x[j]).sum())
}

/// `L = T − V`, for the finite differences.
fn kinetic(bench: &Bench, q: [f64; 5], v: [f64; 5]) -> f64 {
    let m = legs_at(bench, q, v).mass_matrix().dense();
    0.5 * (0..5).map(|i| v[i] * dense_mul(&m, &v)[i]).sum::<f64>()
}

proptest! {
    /// `M(q)` is symmetric positive definite, the one-leg model's blocks, and the Schur
    /// solve inverts it.
    #[test]
    fn the_mass_matrix_is_the_one_leg_blocks_and_its_solve_inverts_it(
        (q, x) in states(),
    ) {
        let bench = Bench::NOMINAL;
        let m = legs_at(&bench, q, [0.0; 5]).mass_matrix();
        let dense = m.dense();
        let one = dynamics::Inertia::of(&bench);
        for (i, (a, b)) in [(q[1], q[2]), (q[3], q[4])].into_iter().enumerate() {
            let leg = one.mass_matrix(&dynamics::Trig::new(a, b));
            prop_assert_eq!(m.columns[i], [leg[1], leg[2]]);
            prop_assert_eq!(m.blocks[i], [leg[3], leg[4], leg[5]]);
        }
        let l = &bench.links;
        let legs = l.thigh_mass + l.knee_mass + l.shank_mass + l.foot_mass;
        prop_assert!((m.corner - (bench.carriage.mass + 2.0 * legs)).abs() < 1e-15);
        // No direct coupling between the legs.
        for (i, j) in [(1, 3), (1, 4), (2, 3), (2, 4)] {
            prop_assert_eq!(dense[i][j], 0.0);
        }
        let quad: f64 = (0..5).map(|i| x[i] * dense_mul(&dense, &x)[i]).sum();
        prop_assert!(quad > 0.0);
        let y = m.solve(&x);
        let back = m.mul(&y);
        for k in 0..5 {
            prop_assert!((back[k] - x[k]).abs() <= 1e-9 * (1.0 + x[k].abs()), "{back:?} {x:?}");
        }
    }

    /// The bias is `Ṁ q̇ − ∂T/∂q + ∂V/∂q` (central differences; `V = m g y` of each body
    /// through `energy − T`).
    #[test]
    fn the_bias_is_the_lagrangian_one((q, v) in states()) {
        let bench = Bench::NOMINAL;
        let bias = legs_at(&bench, q, v).bias();
        let e = 1e-6;
        let shifted = |i: usize, d: f64| {
            let mut p = q;
            p[i] += d;
            p
        };
        let potential = |q: [f64; 5]| {
            let legs = legs_at(&bench, q, [0.0; 5]);
            legs.energy()
        };
        let m = |q: [f64; 5]| legs_at(&bench, q, v).mass_matrix().dense();
        // Ṁ q̇ = Σ_k ∂M/∂q_k q̇_k q̇.
        let mut mdot_v = [0.0; 5];
        for k in 0..5 {
            let (hi, lo) = (m(shifted(k, e)), m(shifted(k, -e)));
            for i in 0..5 {
                for j in 0..5 {
                    mdot_v[i] += (hi[i][j] - lo[i][j]) / (2.0 * e) * v[k] * v[j];
                }
            }
        }
        for i in 0..5 {
            let dt = (kinetic(&bench, shifted(i, e), v) - kinetic(&bench, shifted(i, -e), v))
                / (2.0 * e);
            let dv = (potential(shifted(i, e)) - potential(shifted(i, -e))) / (2.0 * e);
            let want = mdot_v[i] - dt + dv;
            prop_assert!((bias[i] - want).abs() <= 1e-6 * (1.0 + want.abs()), "row {i}: {} vs {want}", bias[i]);
        }
    }
}

/// Hip and knee sinusoids, two phases, for 2 s.
fn command(k: usize, phase: f64) -> (f64, f64) {
    let w = 2.0 * core::f64::consts::PI * 1.3 * (k as f64 * 1e-3) + phase;
    (0.45 + 0.3 * w.sin(), 0.5 + 0.5 * (w + 1.5).sin())
}

/// Two identical legs at one hip, commanded alike, are the one-leg model with half the
/// carriage: `T = ½ m_c ẋ² + 2 T_leg`, so each leg moves as one leg on a carriage of
/// `m_c / 2` with half the rail's viscous and Coulomb friction. With contact, over 2 s.
///
/// With the servo and rail effects on too (the stiction halved with the rest of the rail's
/// friction): they are the one-leg model's per leg.
#[test]
fn two_identical_legs_are_one_leg_on_half_the_carriage() {
    one_leg_on_half_the_carriage(Bench::NOMINAL);
    one_leg_on_half_the_carriage(with_effects());
}

/// The nominal bench with every servo and rail effect on.
fn with_effects() -> Bench {
    let mut bench = Bench::NOMINAL;
    bench.servo.latency = 2.0 * bench.servo.frame;
    bench.servo.deadband = 0.02;
    bench.servo.backlash = 0.05;
    bench.carriage.static_friction = 0.4;
    bench.carriage.stribeck_speed = 0.01;
    bench
}

fn one_leg_on_half_the_carriage(bench: Bench) {
    let mut half = bench;
    half.carriage.mass /= 2.0;
    half.carriage.viscous /= 2.0;
    half.carriage.coulomb /= 2.0;
    half.carriage.static_friction /= 2.0;
    for hip_x in [0.0, 0.04] {
        let mut two = DynamicTwoLegs::new((), &bench, [hip_x; 2], 1e-3, 8).unwrap();
        let mut one = DynamicLeg::new((), &half, 1e-3, 8).unwrap();
        let mut worst = 0.0f64;
        let mut stance = 0;
        for k in 0..2000 {
            let (hip, knee) = command(k, 0.0);
            let [a, b] = two.step([(hip, knee); 2]);
            let s = one.step(hip, knee);
            // The legs stay identical to the bit (the same arithmetic on the same numbers).
            assert_eq!(a.q.map(f64::to_bits), b.q.map(f64::to_bits));
            for i in 0..3 {
                worst = worst.max((a.q[i] - s.q[i]).abs());
            }
            assert!((a.normal - s.normal).abs() <= 1e-6 * (1.0 + s.normal));
            stance += usize::from(s.stance);
            // The foot where the one-leg foot is, offset by the hip.
            let [(x, y), _] = two.feet();
            let (x1, y1) = one.foot();
            assert!((x - hip_x - x1).abs() < 1e-9 && (y - y1).abs() < 1e-9);
        }
        assert!(
            stance > 500,
            "the gait must be in contact: {stance} stance steps"
        );
        assert!(
            one.q()[0].abs() > 0.05,
            "the gait must walk: {}",
            one.q()[0]
        );
        eprintln!(
            "hip_x {hip_x}: largest difference {worst:e}, x_b {}",
            one.q()[0]
        );
        assert!(worst < 1e-9, "hip_x {hip_x}: largest difference {worst}");
    }
}

/// Swapping the legs (their hips and commands) swaps the trajectories to the bit: the
/// carriage's row and the Schur solve take both legs symmetrically.
#[test]
fn swapping_the_legs_swaps_the_result_to_the_bit() {
    let bench = Bench::NOMINAL;
    let mut ab = DynamicTwoLegs::new((), &bench, [0.06, -0.06], 1e-3, 8).unwrap();
    let mut ba = DynamicTwoLegs::new((), &bench, [-0.06, 0.06], 1e-3, 8).unwrap();
    for k in 0..2000 {
        let (a, b) = (command(k, 0.0), command(k, 2.0));
        let [a1, b1] = ab.step([a, b]);
        let [b2, a2] = ba.step([b, a]);
        assert_eq!(a1.q.map(f64::to_bits), a2.q.map(f64::to_bits), "step {k}");
        assert_eq!(b1.v.map(f64::to_bits), b2.v.map(f64::to_bits), "step {k}");
        assert_eq!(a1.normal.to_bits(), a2.normal.to_bits());
    }
    let [(xa, _), (xb, _)] = ab.feet();
    let [(xb2, _), (xa2, _)] = ba.feet();
    assert_eq!((xa, xb), (xa2, xb2));
    // Out of phase, the legs move differently and the carriage moves.
    assert!((ab.q()[1] - ab.q()[3]).abs() > 1e-3 && ab.q()[0].abs() > 1e-2);
}

/// No actuation, damping, friction, stops or contact: a free carriage with two double
/// pendulums.
fn conservative() -> Bench {
    let mut b = Bench::NOMINAL;
    b.servo.kp = 0.0;
    b.servo.torque_limit = 0.0;
    b.carriage.viscous = 0.0;
    b.carriage.coulomb = 0.0;
    b.links.hip_height = 1.0;
    b.links.hip_range = [-100.0, 100.0];
    b.links.knee_range = [-100.0, 100.0];
    b.stops.stiffness = 0.0;
    b
}

fn energy_error(q: [f64; 5], v: [f64; 5], substeps: u32) -> f64 {
    let mut legs = DynamicTwoLegs::new((), &conservative(), HIPS, 1e-3, substeps).unwrap();
    legs.set_state(q, v);
    let e0 = legs.energy();
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        legs.step([(0.0, 0.0); 2]);
        worst = worst.max((legs.energy() - e0).abs());
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// The energy error over 1 s halves (ratio 1.6–2.6) when the step halves, and at
    /// 0.125 ms it is below 1 % of the motion's energy scale.
    #[test]
    fn energy_is_conserved_to_the_integrators_order(
        q in proptest::array::uniform5(-1.5..1.5f64),
        v in proptest::array::uniform5(-4.0..4.0f64),
    ) {
        let mut v = v;
        v[0] *= 0.05;
        let legs = legs_at(&conservative(), q, v);
        let i = dynamics::Inertia::of(&conservative());
        let kinetic = legs.energy() + i.gravity * (i.p * (q[1].cos() + q[3].cos())
            + i.s * ((q[1] - q[2]).cos() + (q[3] - q[4]).cos()));
        let scale = kinetic + 4.0 * i.gravity * (i.p + i.s);
        let errors: Vec<f64> = [2, 4, 8].iter().map(|&n| energy_error(q, v, n)).collect();
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            prop_assert!((1.6..2.6).contains(&ratio), "errors {errors:?}, ratio {ratio}");
        }
        prop_assert!(errors[2] < 0.01 * scale, "errors {errors:?} scale {scale}");
    }

    /// Random references every servo frame (past the stops too): the one-leg model's
    /// penetration and overtravel bounds hold for both feet, the contact force is one-sided
    /// and friction within its cone.
    #[test]
    fn both_feet_and_all_joints_respect_their_bounds(
        refs in proptest::collection::vec(
            ((-2.0..2.0f64, -0.8..2.8f64), (-2.0..2.0f64, -0.8..2.8f64)), 100),
    ) {
        let bench = Bench::NOMINAL;
        let ranges = [bench.links.hip_range, bench.links.knee_range];
        let mut legs = DynamicTwoLegs::new((), &bench, HIPS, 1e-3, 8).unwrap();
        let (mut deepest, mut over) = (0.0f64, 0.0f64);
        for k in 0..2000 {
            let (a, b) = refs[k / 20];
            let out = legs.step([a, b]);
            for (s, (_, y)) in out.iter().zip(legs.feet()) {
                deepest = deepest.max(-y);
                for (j, [lo, hi]) in ranges.iter().enumerate() {
                    over = over.max(lo - s.q[j + 1]).max(s.q[j + 1] - hi);
                }
                prop_assert!(s.normal >= 0.0);
                prop_assert!(s.tangential.abs() <= bench.contact.friction * s.normal * (1.0 + 1e-12));
            }
            prop_assert!(legs.q().iter().chain(&legs.v()).all(|x| x.is_finite()));
        }
        prop_assert!(deepest < 0.006, "penetration {deepest} m");
        prop_assert!(over < dynamics::MAX_STOP_OVERTRAVEL, "overtravel {over} rad");
    }
}

/// Every lane of a batch gives the scalar bits, on the nominal bench and with the servo
/// frame's phase and the start pose perturbed, and with the servo and rail effects on
/// (issue 29).
#[test]
fn a_batch_gives_every_lane_the_scalar_bits() {
    let mut perturbed = Bench::NOMINAL;
    perturbed.servo.frame_phase = 0.37;
    perturbed.start.hip_lift = 0.03;
    perturbed.start.knee = 0.04;
    for bench in [Bench::NOMINAL, perturbed, with_effects()] {
        a_batch_on(&bench);
    }
}

fn a_batch_on(bench: &Bench) {
    let bench = *bench;
    let mut one = DynamicTwoLegs::new((), &bench, HIPS, 1e-3, 8).unwrap();
    let mut four = TwoLegDynamicsLanes::<Lanes<4>>::new((), &bench, HIPS, 1e-3, 8).unwrap();
    for k in 0..1000 {
        let (a, b) = (command(k, 0.0), command(k, 1.0));
        let s = one.step([a, b]);
        let splat = |(h, n): (f64, f64)| (Lanes([h; 4]), Lanes([n; 4]));
        let l = four.step([splat(a), splat(b)]);
        for i in 0..2 {
            for j in 0..3 {
                assert_eq!(s[i].q[j].to_bits(), l[i].q[j].lane(2).to_bits());
                assert_eq!(s[i].v[j].to_bits(), l[i].v[j].lane(3).to_bits());
            }
            assert_eq!(s[i].normal.to_bits(), l[i].normal.lane(0).to_bits());
        }
    }
}

/// The start pose is the one-leg one for both legs, and what the model cannot do is refused
/// by a typed error.
#[test]
fn the_start_pose_and_the_refusals() {
    let bench = Bench::NOMINAL;
    let legs = DynamicTwoLegs::new((), &bench, HIPS, 1e-3, 8).unwrap();
    let one = DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
    let [(xa, ya), (xb, yb)] = legs.feet();
    let (x, y) = one.foot();
    assert_eq!((xa - HIPS[0], ya), (x, y));
    assert!((xb - HIPS[1] - x).abs() < 1e-15 && yb == y);
    let l = &bench.links;
    let legs_mass = l.thigh_mass + l.knee_mass + l.shank_mass + l.foot_mass;
    assert!((legs.weight() - bench.weight() - legs_mass * bench.gravity).abs() < 1e-12);
    let mut one_sided = bench;
    one_sided.carriage.one_sided = true;
    assert_eq!(
        DynamicTwoLegs::new((), &one_sided, HIPS, 1e-3, 8).unwrap_err(),
        DynamicsError::OneSidedTwoLegs
    );
    assert!(matches!(
        DynamicTwoLegs::new((), &bench, [0.0, f64::NAN], 1e-3, 8),
        Err(DynamicsError::HipX { .. })
    ));
    assert!(matches!(
        DynamicTwoLegs::new((), &bench, HIPS, 0.7e-3, 1),
        Err(DynamicsError::Frame { .. })
    ));
}
