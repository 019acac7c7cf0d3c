//! Accuracy of the lane math against libm over the ranges the model uses, and its special
//! values. Run with `--nocapture` to see the measured maximum errors.

use lanes::{Lane, Lanes};

fn tanh1(x: f64) -> f64 {
    lanes::tanh(x)
}
fn exp1(x: f64) -> f64 {
    lanes::exp(x)
}
fn sin_cos1(x: f64) -> (f64, f64) {
    lanes::sin_cos(x)
}
fn atan2_1(y: f64, x: f64) -> f64 {
    lanes::atan2(y, x)
}
fn sqrt1(x: f64) -> f64 {
    lanes::sqrt(x)
}

/// The distance in units in the last place between two finite floats of the same sign, or
/// the distance across zero counted through both sides.
fn ulps(a: f64, b: f64) -> u64 {
    let key = |x: f64| {
        let bits = x.to_bits() as i64;
        if bits < 0 { i64::MIN - bits } else { bits }
    };
    key(a).abs_diff(key(b))
}

/// A deterministic sweep: `n` points evenly over `[lo, hi]` plus `n` pseudo-random ones.
fn sweep(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let even = (0..=n).map(move |i| lo + (hi - lo) * i as f64 / n as f64);
    let random = (0..n).map(move |_| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
    });
    even.chain(random)
}

fn worst(name: &str, points: impl Iterator<Item = (f64, f64, f64)>) -> u64 {
    let mut max = 0;
    let mut at = 0.0;
    for (x, ours, reference) in points {
        let e = ulps(ours, reference);
        if e > max {
            max = e;
            at = x;
        }
    }
    println!("{name}: max {max} ulp (at {at:e})");
    max
}

#[test]
fn tanh_is_within_3_ulp_of_libm() {
    // The neuron's argument sigma_f V / A_f: small near rest, large in saturation.
    let mut max = 0;
    for (lo, hi) in [(-1e-6, 1e-6), (-1.0, 1.0), (-25.0, 25.0), (-1e3, 1e3)] {
        let e = worst(
            &format!("tanh [{lo}, {hi}]"),
            sweep(lo, hi, 500_000).map(|x| (x, tanh1(x), libm::tanh(x))),
        );
        max = max.max(e);
    }
    assert!(max <= 3, "tanh: {max} ulp");
}

#[test]
fn tanh_special_values() {
    assert_eq!(tanh1(0.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(tanh1(-0.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(tanh1(30.0), 1.0);
    assert_eq!(tanh1(-1e300), -1.0);
    assert_eq!(tanh1(f64::INFINITY), 1.0);
    assert_eq!(tanh1(f64::NEG_INFINITY), -1.0);
    assert!(tanh1(f64::NAN).is_nan());
    assert_eq!(tanh1(1e-300), 1e-300);
    for x in sweep(-20.0, 20.0, 10_000) {
        assert_eq!(tanh1(-x).to_bits(), (-tanh1(x)).to_bits(), "odd at {x}");
        assert!(tanh1(x).abs() <= 1.0);
    }
}

#[test]
fn exp_is_within_1_ulp_of_libm() {
    // The Stribeck rail friction's exp(-(v/v_s)^2): from 1 down to nothing; the whole range.
    let mut max = 0;
    for (lo, hi) in [(-1e-6, 1e-6), (-40.0, 0.0), (-708.0, 709.0)] {
        let e = worst(
            &format!("exp [{lo}, {hi}]"),
            sweep(lo, hi, 500_000).map(|x| (x, exp1(x), libm::exp(x))),
        );
        max = max.max(e);
    }
    assert!(max <= 1, "exp: {max} ulp");
}

#[test]
fn exp_special_values() {
    assert_eq!(exp1(0.0), 1.0);
    assert_eq!(exp1(-0.0), 1.0);
    assert!(ulps(exp1(1.0), core::f64::consts::E) <= 1);
    assert_eq!(exp1(-709.0), 0.0);
    assert_eq!(exp1(f64::NEG_INFINITY), 0.0);
    assert_eq!(exp1(710.0), f64::INFINITY);
    assert_eq!(exp1(f64::INFINITY), f64::INFINITY);
    assert!(exp1(f64::NAN).is_nan());
    for x in sweep(-700.0, 700.0, 10_000) {
        assert!(exp1(x) > 0.0 && exp1(x).is_finite());
    }
}

#[test]
fn sin_cos_are_within_2_ulp_of_libm() {
    // Joint angles and their difference: within a few turns; the accuracy range up to 1e5.
    let mut max = 0;
    for (lo, hi) in [(-1e-6, 1e-6), (-4.0, 4.0), (-100.0, 100.0), (-1e5, 1e5)] {
        for (which, f) in [("sin", 0), ("cos", 1)] {
            let e = worst(
                &format!("{which} [{lo}, {hi}]"),
                sweep(lo, hi, 300_000).map(|x| {
                    let (s, c) = sin_cos1(x);
                    if f == 0 {
                        (x, s, libm::sin(x))
                    } else {
                        (x, c, libm::cos(x))
                    }
                }),
            );
            max = max.max(e);
        }
    }
    assert!(max <= 2, "sin/cos: {max} ulp");
}

#[test]
fn sin_cos_special_values() {
    assert_eq!(sin_cos1(0.0), (0.0, 1.0));
    assert_eq!(sin_cos1(-0.0).0.to_bits(), (-0.0f64).to_bits());
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos1(x);
        assert!(s.is_nan() && c.is_nan(), "{x}");
    }
    for x in sweep(-10.0, 10.0, 10_000) {
        let (s, c) = sin_cos1(x);
        assert!((s * s + c * c - 1.0).abs() < 4.0 * f64::EPSILON, "{x}");
        assert_eq!(sin_cos1(-x).0.to_bits(), (-s).to_bits(), "sin odd at {x}");
        assert_eq!(sin_cos1(-x).1.to_bits(), c.to_bits(), "cos even at {x}");
    }
}

#[test]
fn atan2_is_within_2_ulp_of_libm() {
    // The stance hip angle: atan2(foot - hip, h) and atan2(L2 sin, L1 + L2 cos), every
    // quadrant, and wide ratios.
    let mut max = 0;
    let mut state = 1_u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let points: Vec<(f64, f64)> = (0..1_000_000)
        .map(|_| {
            let y = (next() * 2.0 - 1.0) * 10f64.powf(next() * 8.0 - 4.0);
            let x = (next() * 2.0 - 1.0) * 10f64.powf(next() * 8.0 - 4.0);
            (y, x)
        })
        .collect();
    max = max.max(worst(
        "atan2",
        points
            .iter()
            .map(|&(y, x)| (y / x, atan2_1(y, x), libm::atan2(y, x))),
    ));
    max = max.max(worst(
        "atan2(y, 0.18)",
        sweep(-0.3, 0.3, 200_000).map(|y| (y, atan2_1(y, 0.18), libm::atan2(y, 0.18))),
    ));
    assert!(max <= 2, "atan2: {max} ulp");
}

#[test]
fn atan2_special_values() {
    use core::f64::consts::PI;
    assert_eq!(atan2_1(0.0, 1.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(atan2_1(-0.0, 1.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(atan2_1(0.0, 0.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(atan2_1(0.0, -0.0), PI);
    assert_eq!(atan2_1(-0.0, -0.0), -PI);
    assert_eq!(atan2_1(0.0, -1.0), PI);
    assert_eq!(atan2_1(1.0, 0.0), PI / 2.0);
    assert_eq!(atan2_1(-1.0, 0.0), -PI / 2.0);
    assert_eq!(atan2_1(1.0, 1.0), PI / 4.0);
    assert!(atan2_1(f64::NAN, 1.0).is_nan());
    assert!(atan2_1(1.0, f64::NAN).is_nan());
}

#[test]
fn sqrt_is_correctly_rounded() {
    for x in sweep(0.0, 0.1, 200_000).chain([0.0, -0.0, 1e-310, f64::MAX]) {
        assert_eq!(sqrt1(x).to_bits(), libm::sqrt(x).to_bits(), "{x}");
    }
    assert!(sqrt1(-1.0).is_nan());
    let odd = lanes::sqrt(Lanes([4.0, 9.0, 16.0]));
    assert_eq!(odd.0, [2.0, 3.0, 4.0]);
    assert_eq!(odd.lane(1), 3.0);
}
