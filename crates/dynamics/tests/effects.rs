//! The servo and rail effects (`servo.latency`, `servo.deadband`, `servo.backlash`,
//! `carriage.static` with `carriage.stribeck_speed`), each against what it means: a latency
//! shifts the joint trajectory by itself, the deadband drives nothing within it, backlash moves
//! the output only once the motor has crossed its play, stiction holds the carriage below the
//! breakaway force (to the regularisation's creep) and lets it slide above. Off, the step is
//! today's (`tests/pinned.rs`, and here a bench whose stiction is at Coulomb's). Any valid
//! bench with the effects stays finite on random commands.

use dynamics::{Bench, DynamicLeg, DynamicsError};
use proptest::prelude::*;

/// Hip and knee sinusoids at time `t` (s).
fn command(t: f64) -> (f64, f64) {
    let w = 2.0 * core::f64::consts::PI * 1.3 * t;
    (0.45 + 0.3 * w.sin(), 0.5 + 0.5 * (w + 1.5).sin())
}

/// A bench without gravity whose leg hangs straight down with its foot clear of the ground:
/// at rest nothing but the servos moves it.
fn floating() -> Bench {
    let mut b = Bench::NOMINAL;
    b.gravity = 0.0;
    b.links.hip_height = 0.25;
    b
}

#[test]
fn stiction_at_or_below_coulomb_is_off_to_the_bit() {
    let mut at_coulomb = Bench::NOMINAL;
    at_coulomb.carriage.static_friction = at_coulomb.carriage.coulomb;
    at_coulomb.carriage.stribeck_speed = 0.5;
    let mut a = DynamicLeg::new((), &Bench::NOMINAL, 1e-3, 8).unwrap();
    let mut b = DynamicLeg::new((), &at_coulomb, 1e-3, 8).unwrap();
    for k in 0..1000 {
        let (hip, knee) = command(k as f64 * 1e-3);
        let (s, t) = (a.step(hip, knee), b.step(hip, knee));
        assert_eq!(s.q.map(f64::to_bits), t.q.map(f64::to_bits));
        assert_eq!(s.v.map(f64::to_bits), t.v.map(f64::to_bits));
    }
}

/// A latency of whole frames delays the whole motion by itself: on a bench at rest in its
/// start pose (no gravity, so holding it needs no torque), the joint trajectory with latency
/// `L` is the one without, `L` later.
#[test]
fn latency_shifts_the_joint_trajectory_by_itself() {
    let mut bench = Bench::NOMINAL;
    bench.gravity = 0.0;
    for frames in [1u32, 3] {
        let mut late = bench;
        late.servo.latency = f64::from(frames) * bench.servo.frame;
        let shift = (frames * 20) as usize; // 20 ms frames of 1 ms steps
        let mut now = DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
        let mut later = DynamicLeg::new((), &late, 1e-3, 8).unwrap();
        let now_q: Vec<[f64; 3]> = (0..1500)
            .map(|k| {
                let (hip, knee) = command(k as f64 * 1e-3);
                now.step(hip, knee).q
            })
            .collect();
        let mut worst = 0.0f64;
        for k in 0..1500 + shift {
            let (hip, knee) = command(k as f64 * 1e-3);
            let s = later.step(hip, knee);
            if k >= shift {
                for (a, b) in s.q.iter().zip(now_q[k - shift]) {
                    worst = worst.max((a - b).abs());
                }
            } else {
                // Still the start pose's references.
                assert_eq!(s.reference, [dynamics::start_hip_angle(&bench), 0.0]);
            }
        }
        eprintln!("latency {frames} frames: largest difference {worst:e}");
        assert!(worst < 1e-12, "latency {frames} frames: {worst}");
        // The motion is real: the hip swings.
        let start = dynamics::start_hip_angle(&bench);
        let swing = now_q
            .iter()
            .map(|q| (q[1] - start).abs())
            .fold(0.0, f64::max);
        assert!(swing > 0.1, "{swing}");
    }
}

/// A latency that is not a whole number of internal steps, or more than
/// `MAX_LATENCY_FRAMES` frames, is refused when the model is built.
#[test]
fn a_latency_off_the_step_or_beyond_the_ring_is_refused() {
    let mut bench = Bench::NOMINAL;
    bench.servo.latency = 1.3e-4;
    let e = DynamicLeg::new((), &bench, 1e-3, 8).unwrap_err();
    assert!(matches!(e, DynamicsError::Latency { .. }), "{e}");
    assert!(
        e.to_string().starts_with("servo.latency = 0.00013 s"),
        "{e}"
    );
    bench.servo.frame = 1e-3;
    bench.servo.latency = 0.015;
    assert!(DynamicLeg::new((), &bench, 1e-3, 8).is_ok());
    bench.servo.latency = 0.016;
    let e = DynamicLeg::new((), &bench, 1e-3, 8).unwrap_err();
    assert!(e.to_string().contains("at most 15 servo frames"), "{e}");
}

/// Within the deadband the servo drives nothing: its torque is only its back-EMF damping,
/// at every internal step (one internal step per step, so each step's torque is taken at the
/// state the previous step left); a held reference within the band of the leg at rest moves
/// nothing; just outside it, the servo drives `kp·e`.
#[test]
fn the_deadband_drives_nothing_within_it() {
    let mut bench = Bench::NOMINAL;
    bench.servo.deadband = 0.05;
    let damping = bench.servo_damping();
    let mut leg = DynamicLeg::new((), &bench, 1.25e-4, 1).unwrap();
    let (mut within, mut outside) = (0, 0);
    for k in 0..16000 {
        let (q, v) = (leg.q(), leg.v());
        let (hip, knee) = command(k as f64 * 1.25e-4);
        let s = leg.step(hip, knee);
        for j in 0..2 {
            if (s.reference[j] - q[j + 1]).abs() <= 0.05 {
                within += 1;
                assert_eq!(s.torque[j], -(v[j + 1] * damping), "step {k}, joint {j}");
            } else {
                outside += 1;
            }
        }
    }
    assert!(within > 1000 && outside > 1000, "{within} {outside}");

    let floating = Bench {
        servo: bench.servo,
        ..floating()
    };
    let mut leg = DynamicLeg::new((), &floating, 1.25e-4, 1).unwrap();
    let start = leg.q();
    for _ in 0..4000 {
        let s = leg.step(start[1] + 0.049, start[2] + 0.049);
        assert_eq!(s.torque, [0.0, 0.0]);
    }
    assert_eq!(leg.q(), start);
    let s = leg.step(start[1] + 0.051, start[2]);
    assert_eq!(s.torque[0], 0.051 * bench.servo.kp);
}

/// With backlash the motor first crosses its play, running free at the no-load speed while
/// the stall torque pushes it (`no_load_speed · τ/τ_max`), before the output moves: from
/// rest (the play centred) half of it, after a reversal all of it. Without backlash the
/// output moves at once.
#[test]
fn backlash_moves_the_output_only_after_the_play_is_crossed() {
    let play = 0.1;
    let free_speed = Bench::NOMINAL.servo.no_load_speed; // the drive saturates at ±τ_max
    let h = 1.25e-4;
    let steps_for = |angle: f64| (angle / free_speed / h) as usize;
    let mut rigid = DynamicLeg::new((), &floating(), h, 1).unwrap();
    let mut bench = floating();
    bench.servo.backlash = play;
    let mut leg = DynamicLeg::new((), &bench, h, 1).unwrap();
    let start = leg.q()[1];
    // The command latches at the first internal step: the motor crosses half the play.
    let half = steps_for(play / 2.0);
    for k in 0..half + 400 {
        let s = leg.step(start + 0.5, 0.0);
        let r = rigid.step(start + 0.5, 0.0);
        if k + 1 < half {
            assert_eq!(s.q[1], start, "step {k}");
            assert_eq!(s.torque, [0.0, 0.0]);
        }
        if k == 10 {
            assert!(r.q[1] > start + 1e-6, "the rigid servo moves at once");
        }
    }
    assert!(
        leg.q()[1] > start + 0.01,
        "engaged, it moves: {}",
        leg.q()[1]
    );
    // Settle at the reference, engaged on the side the motor pushed.
    for _ in 0..16000 {
        leg.step(start + 0.5, 0.0);
    }
    let held = leg.q()[1];
    let from = leg.play()[0];
    assert!((held - (start + 0.5)).abs() < 0.01, "{held}");
    assert!(leg.v()[1].abs() < 1e-9, "{}", leg.v()[1]);
    // Reverse: the motor crosses the play from where it is to the other side first. The
    // frame latches the new command at the next 20 ms boundary.
    while !leg.internal_steps().is_multiple_of(160) {
        leg.step(start + 0.5, 0.0);
    }
    let crossing = steps_for(from + play / 2.0);
    assert!(crossing > 50, "{crossing} steps");
    for k in 0..crossing + 400 {
        let s = leg.step(start - 0.5, 0.0);
        if k + 1 < crossing {
            assert!(
                (s.q[1] - held).abs() < 1e-9,
                "step {k}: {} moved",
                s.q[1] - held
            );
        }
    }
    assert!(
        leg.q()[1] < held - 0.01,
        "engaged, it moves back: {}",
        leg.q()[1]
    );
}

/// Stiction: a steady push on the carriage between `coulomb` and `static` leaves it at the
/// regularised friction's creep (`F·v/√(v² + v_r²) = P` at `F ≈ F_s`: `v` a fraction of the
/// slip speed), where without stiction it slides; above `static` it breaks away and slides.
#[test]
fn stiction_holds_the_carriage_below_the_breakaway_force() {
    let mut plain = floating();
    plain.carriage.coulomb = 0.1;
    let mut sticky = plain;
    sticky.carriage.static_friction = 0.5;
    sticky.carriage.stribeck_speed = 0.01;
    let slide = |bench: &Bench, push: f64| {
        let mut leg = DynamicLeg::new((), bench, 1e-3, 8).unwrap();
        leg.set_carriage_force(Some(push));
        let hold = leg.q();
        for _ in 0..1000 {
            leg.step(hold[1], hold[2]);
        }
        (leg.q()[0], leg.v()[0])
    };
    let (push, v_r) = (0.3, sticky.carriage.slip_speed);
    let ratio: f64 = push / sticky.carriage.static_friction;
    let creep = v_r * ratio / (1.0 - ratio * ratio).sqrt();
    let (x, v) = slide(&sticky, push);
    eprintln!("stuck: {x} m, {v} m/s (creep {creep} m/s)");
    assert!(v > 0.0 && v < 1.02 * creep, "{v} m/s, creep {creep}");
    // At most the creep speed for the 1 s.
    assert!(x < 1.1 * creep * 1.0, "{x} m");
    // Without stiction the carriage slides toward (P − F_c)/c = 0.4 m/s (time constant
    // 1.4 s); above static, toward 1 m/s.
    let (x, v) = slide(&plain, push);
    eprintln!("no stiction: {x} m, {v} m/s");
    assert!(x > 0.05 && v > 0.1, "{x} m, {v} m/s");
    let (x, v) = slide(&sticky, 0.6);
    eprintln!("above static: {x} m, {v} m/s");
    assert!(x > 0.15 && v > 0.3, "{x} m, {v} m/s");
}

/// A bench with every effect somewhere in its range.
fn effects_bench() -> impl Strategy<Value = Bench> {
    (
        0u32..=5,
        0.0..0.35f64,
        0.0..0.35f64,
        0.0..5.0f64,
        1e-6..10.0f64,
        prop_oneof![Just(1e-3), Just(0.02)],
        any::<bool>(),
    )
        .prop_map(
            |(frames, deadband, backlash, stiction, stribeck, frame, one_sided)| {
                let mut b = Bench::NOMINAL;
                b.servo.frame = frame;
                b.servo.latency = f64::from(frames) * frame;
                b.servo.deadband = deadband;
                b.servo.backlash = backlash;
                b.carriage.static_friction = b.carriage.coulomb + stiction;
                b.carriage.stribeck_speed = stribeck;
                b.carriage.one_sided = one_sided;
                b
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Any valid bench with the effects on stays finite on random commands (a new random
    /// reference every 20 ms, beyond the joints' ranges too), one leg and two.
    #[test]
    fn any_bench_with_effects_stays_finite(
        bench in effects_bench(),
        refs in proptest::collection::vec((-2.0..2.0f64, -0.8..2.8f64), 50),
    ) {
        prop_assert!(bench.validate().is_ok());
        let mut leg = DynamicLeg::new((), &bench, 1e-3, 8).unwrap();
        for k in 0..1000 {
            let (hip, knee) = refs[k / 20];
            let s = leg.step(hip, knee);
            prop_assert!(s.q.iter().chain(&s.v).chain(&s.torque).all(|x| x.is_finite()));
            prop_assert!(leg.play().iter().all(|p| p.abs() <= bench.servo.backlash / 2.0));
        }
        if !bench.carriage.one_sided {
            let mut two =
                dynamics::DynamicTwoLegs::new((), &bench, [0.06, -0.06], 1e-3, 8).unwrap();
            for k in 0..1000 {
                let (hip, knee) = refs[k / 20];
                let [a, b] = two.step([(hip, knee), (knee - 0.8, hip)]);
                prop_assert!(a.q.iter().chain(&b.q).chain(&a.v).chain(&b.v).all(|x| x.is_finite()));
            }
        }
    }
}

/// The MuJoCo export carries what MuJoCo can express: the latency as each actuator's
/// `delay`; the rail keeps its Coulomb `frictionloss` (no Stribeck curve in MuJoCo), and
/// nothing of the deadband or the backlash. Without latency the export is unchanged.
#[test]
fn the_mjcf_carries_the_latency_and_only_it() {
    let mut bench = Bench::NOMINAL;
    bench.servo.latency = 0.04;
    bench.servo.deadband = 0.02;
    bench.servo.backlash = 0.05;
    bench.carriage.static_friction = 0.4;
    let xml = dynamics::mjcf(&bench);
    let delay = r#"forcerange="-1.0 1.0" delay="0.04" nsample="42"/>"#;
    assert_eq!(xml.matches(delay).count(), 2, "{xml}");
    assert!(xml.contains(r#"frictionloss="0.1""#), "{xml}");
    let without = Bench {
        servo: Bench::NOMINAL.servo,
        ..bench
    };
    assert_eq!(dynamics::mjcf(&without), dynamics::mjcf(&Bench::NOMINAL));
    let two = dynamics::mjcf_two_legs(&bench, [0.06, -0.06]).unwrap();
    assert_eq!(two.matches(delay).count(), 4, "{two}");
}
