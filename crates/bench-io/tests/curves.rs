//! Sensor curves: the published points, range errors, and inversions that round-trip.

use bench_io::{Adc, Calibration, CurveError, FsrCurve, RawSensors, SharpCurve};
use proptest::prelude::*;

#[test]
fn sharp_fit_near_the_published_points() {
    let s = SharpCurve::default();
    // GP2Y0A21YK typical points (volts at cm); the power fit is within a few cm there.
    for (v, cm) in [
        (2.1, 12.0),
        (1.39, 20.0),
        (0.98, 30.0),
        (0.75, 40.0),
        (0.61, 50.0),
        (0.5, 65.0),
    ] {
        let d = s.distance_cm(v).unwrap();
        assert!(
            (d - cm).abs() < 0.12 * cm,
            "{v} V gave {d} cm, expected about {cm}"
        );
    }
    let (lo, hi) = s.volts_range();
    assert!((lo - 0.433).abs() < 0.01, "{lo}");
    assert!((hi - 2.55).abs() < 0.01, "{hi}");
}

#[test]
fn sharp_out_of_range_is_a_typed_error() {
    let s = SharpCurve::default();
    assert!(matches!(
        s.distance_cm(0.2),
        Err(CurveError::OutOfRange { .. })
    ));
    assert!(matches!(
        s.distance_cm(3.0),
        Err(CurveError::OutOfRange { .. })
    ));
    assert!(matches!(
        s.distance_cm(f64::NAN),
        Err(CurveError::NotFinite { .. })
    ));
    assert!(matches!(s.volts(5.0), Err(CurveError::OutOfRange { .. })));
    assert!(matches!(s.volts(81.0), Err(CurveError::OutOfRange { .. })));
    assert_eq!(s.distance_cm(s.volts(10.0).unwrap()).unwrap(), 10.0);
    assert_eq!(s.distance_cm(s.volts(80.0).unwrap()).unwrap(), 80.0);
}

#[test]
fn fsr_matches_the_adafruit_table_roughly() {
    let f = FsrCurve::default();
    // (force N, V_out) at R_M = 10 kΩ, 5 V.
    for (n, v) in [(1.0, 3.1), (10.0, 4.5), (100.0, 4.9)] {
        let got = f.volts(n).unwrap();
        assert!((got - v).abs() < 0.25, "{n} N gave {got} V, table says {v}");
    }
    assert_eq!(f.volts(0.0).unwrap(), 0.0);
    assert_eq!(f.volts(0.1).unwrap(), 0.0); // below actuation: open
    assert_eq!(f.force_n(0.0).unwrap(), 0.0);
    assert!(f.force_n(5.0).is_err()); // saturated divider
    assert!(f.force_n(-0.1).is_err());
    assert!(f.volts(-1.0).is_err());
}

#[test]
fn adc_counts_and_volts() {
    let adc = Adc::default();
    assert_eq!(adc.max_counts(), 1023);
    assert_eq!(adc.volts(512), 2.5);
    assert_eq!(adc.counts(2.5).unwrap(), 512);
    assert_eq!(adc.counts(7.0).unwrap(), 1023);
    assert_eq!(adc.counts(-1.0).unwrap(), 0);
    assert!(adc.counts(f64::NAN).is_err());
}

#[test]
fn sample_converts_raw_counts() {
    let cal = Calibration::default();
    let raw = RawSensors {
        proximity_counts: cal.proximity_counts(0.30).unwrap(),
        foot_counts: [0, cal.fsr_counts(5.0).unwrap()],
    };
    let s = cal.sample(raw, None);
    let d = s.proximity_m.unwrap();
    assert!((d - 0.30).abs() < 0.005, "{d}");
    assert_eq!(s.foot_force_n[0], Ok(0.0));
    let f = s.foot_force_n[1].unwrap();
    assert!((f - 5.0).abs() < 0.3, "{f}");
    assert!(s.joint_angles.is_none());
    // An IR reading of 0 counts (nothing in range) is an error in that field only.
    let far = cal.sample(
        RawSensors {
            proximity_counts: 0,
            foot_counts: [0, 0],
        },
        None,
    );
    assert!(far.proximity_m.is_err());
    assert_eq!(far.foot_force_n, [Ok(0.0), Ok(0.0)]);
}

proptest! {
    #[test]
    fn sharp_inverts(cm in 10.0f64..=80.0) {
        let s = SharpCurve::default();
        let back = s.distance_cm(s.volts(cm).unwrap()).unwrap();
        prop_assert!((back - cm).abs() < 1e-9 * cm);
    }

    #[test]
    fn fsr_inverts(n in 0.2f64..200.0) {
        let f = FsrCurve::default();
        let back = f.force_n(f.volts(n).unwrap()).unwrap();
        prop_assert!((back - n).abs() < 1e-6 * n, "{n} -> {back}");
    }

    #[test]
    fn adc_inverts(c in 0u16..=1023) {
        let adc = Adc::default();
        prop_assert_eq!(adc.counts(adc.volts(c)).unwrap(), c);
    }

    #[test]
    fn volts_to_counts_truncates(v in 0.0f64..5.0) {
        let adc = Adc::default();
        let c = adc.counts(v).unwrap();
        prop_assert!(adc.volts(c) <= v + 1e-9);
        prop_assert!(c == 1023 || adc.volts(c + 1) > v - 1e-9);
    }

    #[test]
    fn curves_never_panic(x in any::<f64>()) {
        let _ = SharpCurve::default().distance_cm(x);
        let _ = SharpCurve::default().volts(x);
        let _ = FsrCurve::default().force_n(x);
        let _ = FsrCurve::default().volts(x);
        let _ = Adc::default().counts(x);
    }
}
