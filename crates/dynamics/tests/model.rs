//! The equations of motion: the mass matrix is symmetric positive definite, the bias forces
//! are the Lagrangian's (checked by finite differences), the closed-form solve inverts `M`,
//! and without actuation, damping and contact the energy is conserved to the integrator's
//! order (first: halving the step halves the error).

use dynamics::{Bench, DynamicLeg, Inertia, Trig, sym_mul, sym_solve};
use proptest::prelude::*;

fn full(m: &[f64; 6]) -> [[f64; 3]; 3] {
    [[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]]
}

fn mass(inertia: &Inertia, q: [f64; 3]) -> [[f64; 3]; 3] {
    full(&inertia.mass_matrix(&Trig::new(q[1], q[2])))
}

fn quad(m: &[[f64; 3]; 3], x: &[f64; 3]) -> f64 {
    (0..3)
        .map(|i| (0..3).map(|j| x[i] * m[i][j] * x[j]).sum::<f64>())
        .sum()
}

/// `L = ½ vᵀ M v − V`; the potential `V = −g (p cos θ2 + s cos φ)`.
fn potential(i: &Inertia, q: [f64; 3]) -> f64 {
    -i.gravity * (i.p * q[1].cos() + i.s * (q[1] - q[2]).cos())
}

fn angles() -> impl Strategy<Value = [f64; 3]> {
    (-1.0..1.0f64, -3.2..3.2f64, -3.2..3.2f64).prop_map(|(a, b, c)| [a, b, c])
}

fn speeds() -> impl Strategy<Value = [f64; 3]> {
    (-2.0..2.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(a, b, c)| [a, b, c])
}

proptest! {
    /// `M(q)` is symmetric positive definite: its `L·D·Lᵀ` pivots and `xᵀMx` are positive,
    /// with and without armature.
    #[test]
    fn mass_matrix_is_symmetric_positive_definite(q in angles(), x in speeds()) {
        for armature in [0.0, 1e-3] {
            let mut bench = Bench::NOMINAL;
            bench.servo.armature = armature;
            let i = Inertia::of(&bench);
            let m = i.mass_matrix(&Trig::new(q[1], q[2]));
            let d0 = m[0];
            let d1 = m[3] - m[1] * m[1] / d0;
            let det = m[0] * (m[3] * m[5] - m[4] * m[4]) - m[1] * (m[1] * m[5] - m[4] * m[2])
                + m[2] * (m[1] * m[4] - m[3] * m[2]);
            prop_assert!(d0 > 0.0 && d1 > 0.0 && det > 0.0, "pivots {d0} {d1} det {det}");
            prop_assert!(quad(&full(&m), &x) > 0.0);
            // The solve inverts it.
            let y = sym_solve(&m, &x);
            let back = sym_mul(&m, &y);
            for k in 0..3 {
                prop_assert!((back[k] - x[k]).abs() <= 1e-9 * (1.0 + x[k].abs()));
            }
        }
    }

    /// `bias = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q + ∂V/∂q`, by central differences.
    #[test]
    fn bias_is_the_lagrangian_one(q in angles(), v in speeds()) {
        let i = Inertia::of(&Bench::NOMINAL);
        let got = i.bias(&Trig::new(q[1], q[2]), &v);
        let eps = 1e-6;
        let mut want = [0.0; 3];
        for k in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += eps;
            qm[k] -= eps;
            let (mp, mm) = (mass(&i, qp), mass(&i, qm));
            // Ṁ v: d/dq_k M · v_k summed over k.
            for r in 0..3 {
                want[r] += (0..3).map(|c| (mp[r][c] - mm[r][c]) / (2.0 * eps) * v[c]).sum::<f64>() * v[k];
            }
            want[k] -= 0.5 * (quad(&mp, &v) - quad(&mm, &v)) / (2.0 * eps);
            want[k] += (potential(&i, qp) - potential(&i, qm)) / (2.0 * eps);
        }
        for k in 0..3 {
            prop_assert!((got[k] - want[k]).abs() <= 1e-6 * (1.0 + want[k].abs()), "{k}: {got:?} vs {want:?}");
        }
    }
}

/// A bench with no actuation, no damping, no friction, no stops and the hip too high for
/// contact: a free, conservative triple (carriage + double pendulum).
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

/// The largest energy error over `seconds` at internal step `1 ms / substeps`.
fn energy_error(q: [f64; 3], v: [f64; 3], substeps: u32, seconds: f64) -> f64 {
    let mut leg = DynamicLeg::new((), &conservative(), 1e-3, substeps).unwrap();
    leg.set_state(q, v);
    let e0 = leg.energy();
    let mut worst = 0.0f64;
    for _ in 0..(seconds * 1e3) as usize {
        leg.step(0.0, 0.0);
        worst = worst.max((leg.energy() - e0).abs());
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Energy is conserved to first order: the error over 1 s halves (ratio 1.6–2.6) when the
    /// step halves, and at 0.125 ms it is below 1 % of the motion's energy scale.
    #[test]
    fn energy_is_conserved_to_the_integrators_order(
        q in (-0.5..0.5f64, -1.5..1.5f64, -1.5..1.5f64).prop_map(|(a, b, c)| [a, b, c]),
        v in (-0.2..0.2f64, -4.0..4.0f64, -4.0..4.0f64).prop_map(|(a, b, c)| [a, b, c]),
    ) {
        let i = Inertia::of(&conservative());
        // Kinetic energy plus the pendulum's potential range.
        let scale = quad(&mass(&i, q), &v) / 2.0 + 2.0 * i.gravity * (i.p + i.s);
        let errors: Vec<f64> = [2, 4, 8].iter().map(|&n| energy_error(q, v, n, 1.0)).collect();
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            prop_assert!((1.6..2.6).contains(&ratio), "errors {errors:?}, ratio {ratio}");
        }
        prop_assert!(errors[2] < 0.01 * scale, "errors {errors:?} scale {scale}");
    }
}

#[test]
fn the_start_pose_is_the_kinematic_one_at_rest_on_the_ground() {
    let leg = DynamicLeg::new((), &Bench::NOMINAL, 1e-3, 1).unwrap();
    let q = leg.q();
    assert_eq!(q[0], 0.0);
    assert!((q[1] - 0.9f64.acos()).abs() < 1e-15);
    assert_eq!(q[2], 0.0);
    assert_eq!(leg.v(), [0.0; 3]);
    assert!(leg.foot().1.abs() < 1e-15);
}

#[test]
fn the_bench_validates_and_round_trips_through_toml() {
    assert_eq!(Bench::NOMINAL.validate(), Ok(()));
    assert_eq!(Bench::default(), Bench::NOMINAL);
    let text = Bench::NOMINAL.to_toml();
    assert_eq!(Bench::from_toml(&text).unwrap(), Bench::NOMINAL);
    assert_eq!(Bench::from_toml("").unwrap(), Bench::NOMINAL);
    let mut odd = Bench::NOMINAL;
    odd.carriage.mass = 0.1 + 0.2;
    odd.contact.friction = 1.0 / 3.0;
    assert_eq!(Bench::from_toml(&odd.to_toml()).unwrap(), odd);
    assert!(matches!(
        Bench::from_toml("[links]\nl3 = 1.0\n"),
        Err(dynamics::BenchFileError::Parse(_))
    ));
    type Spoil = (&'static str, fn(&mut Bench));
    let cases: [Spoil; 6] = [
        ("links.l1", |b| b.links.l1 = -0.1),
        ("carriage.mass", |b| b.carriage.mass = f64::NAN),
        ("servo.kp", |b| b.servo.kp = -1.0),
        ("links.knee_range", |b| b.links.knee_range = [0.5, 0.1]),
        ("links.hip_range", |b| {
            b.links.hip_range = [f64::NEG_INFINITY, 0.0]
        }),
        ("contact.slip_speed", |b| b.contact.slip_speed = 0.0),
    ];
    for (field, spoil) in cases {
        let mut b = Bench::NOMINAL;
        spoil(&mut b);
        let err = b.validate().unwrap_err();
        assert_eq!(err.field, field);
        assert!(
            err.to_string().starts_with(&format!("bench.{field} = ")),
            "{err}"
        );
        assert!(matches!(
            Bench::from_toml(&b.to_toml()),
            Err(dynamics::BenchFileError::Invalid(_))
        ));
    }
}

#[test]
fn bad_steps_and_frames_are_refused() {
    use dynamics::DynamicsError;
    let b = Bench::NOMINAL;
    for (dt, n) in [(0.0, 1), (f64::NAN, 1), (-1e-3, 1), (1e-3, 0)] {
        assert!(matches!(
            DynamicLeg::new((), &b, dt, n),
            Err(DynamicsError::Step { .. })
        ));
    }
    assert!(matches!(
        DynamicLeg::new((), &b, 3e-3, 1),
        Err(DynamicsError::Frame { .. })
    ));
    let mut bad = b;
    bad.links.l2 = 0.0;
    assert!(matches!(
        DynamicLeg::new((), &bad, 1e-3, 1),
        Err(DynamicsError::Bench(_))
    ));
    // 20 ms frames at 0.25 ms: 80 internal steps; the reference changes only at frame edges.
    let mut leg = DynamicLeg::new((), &b, 1e-3, 4).unwrap();
    for k in 0..60 {
        let s = leg.step(0.1 * f64::from(k), 0.2);
        let latched = 0.1 * f64::from(k - k % 20);
        assert_eq!(s.reference, [latched, 0.2], "step {k}");
    }
    assert_eq!(leg.internal_steps(), 240);
}

/// The one-sided rail: the mass matrix with the carriage height is positive definite, the
/// energy of a falling, unactuated robot is conserved to first order, and the carriage lifts
/// when the servos press the foot harder than the robot weighs.
#[test]
fn the_one_sided_rail_conserves_energy_and_lets_the_carriage_lift() {
    let mut b = conservative();
    b.carriage.one_sided = true;
    let errors: Vec<f64> = [2u32, 4, 8]
        .iter()
        .map(|&n| {
            let mut leg = DynamicLeg::new((), &b, 1e-3, n).unwrap();
            leg.set_state([0.0, 0.8, 0.6], [0.1, 3.0, -2.0]);
            leg.set_lift(0.4, 0.5);
            let e0 = leg.energy();
            let mut worst = 0.0f64;
            // 0.3 s: the carriage rises and falls but stays above its rails.
            for _ in 0..300 {
                leg.step(0.0, 0.0);
                assert!(leg.lift()[0] > 0.0);
                worst = worst.max((leg.energy() - e0).abs());
            }
            worst
        })
        .collect();
    for w in errors.windows(2) {
        assert!((1.6..2.6).contains(&(w[0] / w[1])), "{errors:?}");
    }
    // At rest on its rails, a straight leg commanded down presses the carriage up.
    let mut b = Bench::NOMINAL;
    b.carriage.one_sided = true;
    let mut leg = DynamicLeg::new((), &b, 1e-3, 8).unwrap();
    let mut highest = 0.0f64;
    for _ in 0..500 {
        let s = leg.step(0.0, 0.0);
        highest = highest.max(s.lift[0]);
    }
    assert!(highest > 1e-3, "the carriage never lifted: {highest}");
    let mut fixed = DynamicLeg::new((), &Bench::NOMINAL, 1e-3, 8).unwrap();
    for _ in 0..500 {
        assert_eq!(fixed.step(0.0, 0.0).lift, [0.0, 0.0]);
    }
}

/// The nominal bench file with `field` (`table.key`, or `gravity`) set to `value`.
fn with_field(field: &str, value: f64) -> String {
    let (table, key) = field.split_once('.').unwrap_or(("", field));
    let number = if value.is_nan() {
        "nan".to_string()
    } else {
        format!("{value:?}")
    };
    let mut current = String::new();
    let mut out = String::new();
    for line in Bench::NOMINAL.to_toml().lines() {
        if let Some(name) = line.strip_prefix('[') {
            current = name.trim_end_matches(']').to_string();
        }
        if current == table && line.split(" = ").next() == Some(key) {
            out += &format!("{key} = {number}\n");
        } else {
            out += line;
            out.push('\n');
        }
    }
    out
}

/// Every scalar field at either end of its limit (the others nominal) steps 2 s of a swinging
/// gait at the gait's 1 ms with a finite state: the bounds admit nothing the step cannot
/// integrate on its own. Just past either end the bench is refused, naming the field.
#[test]
fn each_bench_limit_is_simulable_at_its_ends_and_refused_past_them() {
    use dynamics::{BENCH_PARAMS, Shortest, substeps_for};
    for limit in &BENCH_PARAMS {
        let set = |value: f64| Bench::from_toml(&with_field(limit.name, value));
        let low = if limit.min_included {
            limit.min
        } else {
            limit.min + limit.max * 1e-9
        };
        // The frame must be a whole number of internal steps.
        let low = if limit.name == "servo.frame" {
            1.25e-4
        } else {
            low
        };
        for value in [low, limit.max] {
            let bench = set(value).unwrap_or_else(|e| panic!("{}: {e}", limit.name));
            assert_eq!((limit.get)(&bench), value);
            let mut leg = DynamicLeg::new((), &bench, 1e-3, substeps_for(1e-3)).unwrap();
            for k in 0..2000 {
                let t = k as f64 * 1e-3;
                let s = (std::f64::consts::TAU * 2.0 * t).sin();
                leg.step(0.6 * s, 0.8 + 0.7 * s);
                let finite = leg.q().iter().chain(&leg.v()).all(|x| x.is_finite());
                assert!(finite, "{} = {value}: diverged at step {k}", limit.name);
            }
        }
        for value in [limit.max * 1.001, 1e308, f64::NAN, limit.min - 1.0] {
            if value >= limit.min && value <= limit.max {
                continue;
            }
            let e = set(value).unwrap_err().to_string();
            let want = format!("bench.{} = {} must be within", limit.name, Shortest(value));
            assert!(e.starts_with(&want), "{e}");
        }
        // The message states the range as the table has it: "must be within [lo, hi] …".
        let range = limit.expected.strip_prefix("must be within ").unwrap();
        let (lo, rest) = range[1..].split_once(", ").unwrap();
        let hi = rest.split_once(']').unwrap().0;
        assert_eq!(lo.parse::<f64>(), Ok(limit.min), "{}", limit.expected);
        assert_eq!(hi.parse::<f64>(), Ok(limit.max), "{}", limit.expected);
        assert_eq!(
            range.starts_with('['),
            limit.min_included,
            "{}",
            limit.expected
        );
    }
}

#[test]
fn a_joint_range_of_three_numbers_or_beyond_100_rad_is_refused() {
    let e = Bench::from_toml("[links]\nhip_range = [-1.0, 1.0, 2.0]\n").unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("hip_range") && e.contains("invalid length 3"),
        "{e}"
    );
    let e = Bench::from_toml("[links]\nknee_range = [0.0]\n").unwrap_err();
    assert!(e.to_string().contains("invalid length 1"), "{e}");
    let mut b = Bench::NOMINAL;
    b.links.knee_range = [0.0, 1e308];
    let e = b.validate().unwrap_err();
    assert_eq!(e.field, "links.knee_range");
    assert!(e.to_string().contains("= 1e308 "), "{e}");
}

#[test]
fn errors_print_floats_in_their_shortest_form() {
    use dynamics::Shortest;
    for (v, s) in [
        (1e308, "1e308"),
        (-1e308, "-1e308"),
        (0.1, "0.1"),
        (2.5e-7, "2.5e-7"),
        (12345.5, "12345.5"),
        (0.0, "0"),
        (f64::NAN, "NaN"),
        (f64::INFINITY, "inf"),
        (1e16, "1e16"),
        (9.81, "9.81"),
    ] {
        assert_eq!(Shortest(v).to_string(), s);
        assert_eq!(
            Shortest(v).to_string().parse::<f64>().map(f64::to_bits),
            v.to_string().parse::<f64>().map(f64::to_bits)
        );
    }
}
