//! Every backend gives, lane for lane, the bits of the scalar (`f64`) functions: over
//! random inputs of the model's ranges and the special values, at every width this machine
//! runs.

use lanes::{Lane, LaneMask, Lanes};
use proptest::prelude::*;

/// Inputs: ordinary model values, wide values, and the special ones.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -4.0..4.0f64,
        2 => -1e4..1e4f64,
        1 => prop::sample::select(vec![
            0.0, -0.0, 1.0, -1.0, 20.0, -40.0, 1e-300, 5e-324, f64::MAX, f64::INFINITY,
            f64::NEG_INFINITY, f64::NAN, 0.4375, 0.6875, 1.1875,
        ]),
    ]
}

/// Applies each function to `L` built from `xs`/`ys` and to each lane alone, and compares.
fn check<L: Lane>(token: L::Token, xs: &[f64], ys: &[f64]) -> Result<(), TestCaseError> {
    let x = L::from_fn(token, |i| xs[i]);
    let y = L::from_fn(token, |i| ys[i]);
    let (s, c) = lanes::sin_cos(x);
    let sum = x + y * 0.5 - y / x;
    let picked = L::select(x.lt(y) | y.sign_bit(), x, y);
    let results = [
        lanes::tanh(x),
        lanes::exp(x),
        s,
        c,
        lanes::atan2(y, x),
        lanes::sqrt(x.abs()),
        sum,
        picked,
        x.copysign(y),
        -x,
    ];
    for i in 0..L::LANES {
        let (a, b) = (xs[i], ys[i]);
        let (s1, c1) = lanes::sin_cos(a);
        let expect = [
            lanes::tanh(a),
            lanes::exp(a),
            s1,
            c1,
            lanes::atan2(b, a),
            lanes::sqrt(a.abs()),
            a + b * 0.5 - b / a,
            if a < b || b.is_sign_negative() { a } else { b },
            a.copysign(b),
            -a,
        ];
        for (k, (got, want)) in results.iter().zip(expect).enumerate() {
            let got = got.lane(i);
            prop_assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{} lanes, function {}, lane {}: {} vs {} at x = {}, y = {}",
                L::LANES,
                k,
                i,
                got,
                want,
                a,
                b
            );
        }
        prop_assert_eq!(x.is_finite().lane(i), a.is_finite());
        prop_assert_eq!(x.le(y).lane(i), a <= b);
        prop_assert_eq!(x.ge(y).lane(i), a >= b);
        prop_assert_eq!(x.eq(y).lane(i), a == b);
        prop_assert_eq!(
            (!x.gt(y)).lane(i),
            a.partial_cmp(&b) != Some(core::cmp::Ordering::Greater)
        );
        prop_assert_eq!((x.gt(y) & y.gt(x)).lane(i), false);
    }
    let gt = x.gt(y);
    prop_assert_eq!(gt.any(), (0..L::LANES).any(|i| xs[i] > ys[i]));
    prop_assert_eq!(gt.all(), (0..L::LANES).all(|i| xs[i] > ys[i]));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn every_backend_gives_the_scalar_bits(
        xs in proptest::collection::vec(value(), 32),
        ys in proptest::collection::vec(value(), 32),
    ) {
        check::<Lanes<1>>((), &xs, &ys)?;
        check::<Lanes<2>>((), &xs, &ys)?;
        check::<Lanes<4>>((), &xs, &ys)?;
        check::<Lanes<8>>((), &xs, &ys)?;
        check::<Lanes<16>>((), &xs, &ys)?;
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(t) = lanes::Avx2Token::detect() {
                check::<lanes::Avx2<1>>(t, &xs, &ys)?;
                check::<lanes::Avx2<2>>(t, &xs, &ys)?;
                check::<lanes::Avx2<4>>(t, &xs, &ys)?;
            }
            if let Some(t) = lanes::Avx512Token::detect() {
                check::<lanes::Avx512<1>>(t, &xs, &ys)?;
                check::<lanes::Avx512<2>>(t, &xs, &ys)?;
                check::<lanes::Avx512<4>>(t, &xs, &ys)?;
            }
        }
    }
}

#[test]
fn this_machine_reports_its_instruction_sets() {
    #[cfg(target_arch = "x86_64")]
    println!(
        "avx2: {}, avx512f: {}",
        lanes::Avx2Token::detect().is_some(),
        lanes::Avx512Token::detect().is_some()
    );
}
