//! Randomised benches (`BenchRanges::sample`): every draw lies within its ranges, is a valid
//! bench the model steps at the gait's 1 ms (the frames are whole internal steps), changes
//! only the ranged parameters, grows with its uniform number, and is the same for the same
//! numbers.

use dynamics::{Bench, BenchRanges, DRAWS, DynamicLeg, FIRST_DRAWS, substeps_for};
use proptest::prelude::*;

fn draws() -> impl Strategy<Value = [f64; DRAWS]> {
    proptest::array::uniform11(0.0..1.0f64)
}

/// The drawn parameters of a bench, in the order of the draws.
fn ranged(b: &Bench) -> [f64; DRAWS] {
    let mut params = BenchRanges::params();
    core::array::from_fn(|_| params.next().map_or(f64::NAN, |(p, _)| (p.get)(b)))
}

/// Each draw's range in `r`, in the order of the draws.
fn ranges_of(r: &BenchRanges) -> [[f64; 2]; DRAWS] {
    let mut params = BenchRanges::params();
    core::array::from_fn(|_| params.next().map_or([f64::NAN; 2], |(_, d)| (d.range)(r)))
}

fn within(value: f64, [lo, hi]: [f64; 2]) -> bool {
    lo.min(hi) <= value && value <= lo.max(hi)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn a_draw_is_within_its_ranges_and_valid(u in draws()) {
        let r = BenchRanges::DEFAULT;
        let b = r.sample(&Bench::NOMINAL, u).unwrap();
        for (i, (value, range)) in ranged(&b).iter().zip(ranges_of(&r)).enumerate() {
            if i == 4 {
                prop_assert!(r.servo_frame.contains(value));
            } else {
                prop_assert!(within(*value, range), "draw {i}: {value} outside {range:?}");
            }
        }
        prop_assert!(b.validate().is_ok());
        // The model takes it at the gait's step: the frame is a whole number of internal steps.
        prop_assert!(DynamicLeg::new((), &b, 1e-3, substeps_for(1e-3)).is_ok());
        // The same numbers, the same bench, to the bit.
        prop_assert_eq!(r.sample(&Bench::NOMINAL, u).unwrap(), b);
        // Only the ranged parameters differ from the nominal bench.
        let mut back = b;
        for (p, _) in BenchRanges::params() {
            (p.set)(&mut back, (p.get)(&Bench::NOMINAL));
        }
        prop_assert_eq!(back, Bench::NOMINAL);
    }

    /// Issue 29's draws come after issue 15's five: whatever the later numbers, the first
    /// five parameters are the ones issue 15's ranges drew from the first five numbers, and
    /// with the later ranges fixed at the nominal values the bench is issue 15's to the bit.
    #[test]
    fn the_later_draws_leave_the_first_five_alone(u in draws(), v in draws()) {
        let r = BenchRanges::DEFAULT;
        let mut w = v;
        w[..FIRST_DRAWS].copy_from_slice(&u[..FIRST_DRAWS]);
        let (a, b) = (r.sample(&Bench::NOMINAL, u).unwrap(), r.sample(&Bench::NOMINAL, w).unwrap());
        prop_assert_eq!(ranged(&a)[..FIRST_DRAWS].to_vec(), ranged(&b)[..FIRST_DRAWS].to_vec());
        let old = r.first_five_only(&Bench::NOMINAL);
        let (a, b) = (old.sample(&Bench::NOMINAL, u).unwrap(), old.sample(&Bench::NOMINAL, w).unwrap());
        prop_assert_eq!(a, b);
        let mut five = a;
        for (p, d) in BenchRanges::params() {
            if d.draw >= FIRST_DRAWS {
                (p.set)(&mut five, (p.get)(&Bench::NOMINAL));
            }
        }
        prop_assert_eq!(five, a);
    }

    #[test]
    fn each_parameter_grows_with_its_draw(u in draws(), v in draws()) {
        let r = BenchRanges::DEFAULT;
        let a = ranged(&r.sample(&Bench::NOMINAL, u).unwrap());
        let b = ranged(&r.sample(&Bench::NOMINAL, v).unwrap());
        for i in 0..DRAWS {
            if u[i] <= v[i] {
                prop_assert!(a[i] <= b[i], "parameter {i}: {} > {}", a[i], b[i]);
            }
        }
    }

    #[test]
    fn any_valid_ranges_sample_within_themselves(
        lo in proptest::array::uniform4(0.01..5.0f64),
        width in proptest::array::uniform4(0.0..5.0f64),
        u in draws(),
    ) {
        let r = BenchRanges {
            servo_kp: [lo[0], lo[0] + width[0]],
            contact_friction: [lo[1], lo[1] + width[1]],
            carriage_viscous: [lo[2], lo[2] + width[2]],
            carriage_mass: [lo[3], lo[3] + width[3]],
            servo_frame: [0.002, 0.010],
            contact_stiffness: [lo[0] * 1e3, (lo[0] + width[0]) * 1e4],
            contact_damping: [lo[1], lo[1] + width[1]],
            contact_slip_speed: [lo[2] * 1e-3, (lo[2] + width[2]) * 1e-3],
            servo_frame_phase: [lo[3] / 10.0, (lo[3] + width[3]) / 10.0],
            start_hip_lift: [lo[0] / 100.0, (lo[0] + width[0]) / 100.0],
            start_knee: [lo[1] / 100.0, (lo[1] + width[1]) / 100.0],
        };
        prop_assert!(r.validate().is_ok());
        let b = r.sample(&Bench::NOMINAL, u).unwrap();
        for (i, (value, range)) in ranged(&b).iter().zip(ranges_of(&r)).enumerate() {
            if i != 4 {
                prop_assert!(within(*value, range), "draw {i}: {value} outside {range:?}");
            }
        }
        prop_assert!(b.validate().is_ok());
    }
}

#[test]
fn both_ends_are_exact_for_the_default_ranges() {
    let r = BenchRanges::DEFAULT;
    let lo = ranged(&r.sample(&Bench::NOMINAL, [0.0; DRAWS]).unwrap());
    let hi = ranged(&r.sample(&Bench::NOMINAL, [1.0; DRAWS]).unwrap());
    assert_eq!(
        lo,
        [3.0, 0.6, 0.2, 0.5, 0.001, 4e3, 1.0, 3e-3, 0.0, 0.0, 0.0]
    );
    assert_eq!(
        hi,
        [30.0, 1.0, 2.0, 1.0, 0.020, 5e4, 6.0, 3e-2, 1.0, 0.05, 0.05]
    );
    // Just below 1 is within a rounding of the top.
    let below = ranged(
        &r.sample(&Bench::NOMINAL, [1.0 - f64::EPSILON; DRAWS])
            .unwrap(),
    );
    assert!((below[0] - 30.0).abs() < 1e-12 && below[0] <= 30.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Any ranges at all (inverted, NaN, infinite, huge, negative): `sample` returns a valid
    /// bench within them or an error naming a range, and never panics; whatever `validate`
    /// admits samples to a valid bench.
    #[test]
    fn any_ranges_sample_or_refuse_without_panicking(
        ends in proptest::array::uniform22(prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(0.0), Just(1e308),
            0.0..50.0f64,
        ]),
        u in draws(),
    ) {
        let r = BenchRanges {
            servo_kp: [ends[0], ends[1]],
            contact_friction: [ends[2], ends[3]],
            carriage_viscous: [ends[4], ends[5]],
            carriage_mass: [ends[6], ends[7]],
            servo_frame: [ends[8], ends[9]],
            contact_stiffness: [ends[10], ends[11]],
            contact_damping: [ends[12], ends[13]],
            contact_slip_speed: [ends[14], ends[15]],
            servo_frame_phase: [ends[16], ends[17]],
            start_hip_lift: [ends[18], ends[19]],
            start_knee: [ends[20], ends[21]],
        };
        match r.sample(&Bench::NOMINAL, u) {
            Ok(b) => {
                prop_assert!(r.validate().is_ok());
                prop_assert!(b.validate().is_ok());
            }
            Err(e) => {
                prop_assert!(e.field.starts_with("randomize."), "{e}");
                let v = r.validate().unwrap_err();
                prop_assert_eq!(v.to_string(), e.to_string());
            }
        }
    }
}

#[test]
fn inverted_nan_and_unbounded_ranges_name_the_range() {
    let r = BenchRanges::DEFAULT;
    for (field, bad) in [
        (
            "randomize.servo_kp",
            BenchRanges {
                servo_kp: [30.0, 3.0],
                ..r
            },
        ),
        (
            "randomize.carriage_viscous",
            BenchRanges {
                carriage_viscous: [f64::NAN, 1.0],
                ..r
            },
        ),
        (
            "randomize.contact_friction",
            BenchRanges {
                contact_friction: [0.0, 1e308],
                ..r
            },
        ),
        (
            "randomize.carriage_mass",
            BenchRanges {
                carriage_mass: [0.5, 1e3],
                ..r
            },
        ),
    ] {
        let e = bad.validate().unwrap_err();
        assert_eq!(e.field, field, "{e}");
        // `sample` refuses them the same way (it clamped into an inverted range before).
        let s = bad.sample(&Bench::NOMINAL, [0.5; DRAWS]).unwrap_err();
        assert_eq!(s.to_string(), e.to_string());
    }
    let e = BenchRanges {
        contact_friction: [0.0, 1e308],
        ..r
    }
    .validate()
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("bench.randomize.contact_friction = 1e308 must be within [0, 10]"),
        "{e}"
    );
}

#[test]
fn a_range_of_three_numbers_is_refused() {
    let e =
        Bench::from_toml_with_ranges("[randomize]\nservo_kp = [3.0, 10.0, 30.0]\n").unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("servo_kp") && e.contains("invalid length 3"),
        "{e}"
    );
    assert!(e.contains("exactly two numbers"), "{e}");
}
