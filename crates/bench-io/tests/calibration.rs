//! Calibration: TOML round trip, defaults, typed validation errors naming the field, and
//! angle ↔ pulse/tick conversions.

use bench_io::{Calibration, CalibrationError, Direction, Joint, JointAngles, Protocol};
use proptest::prelude::*;

#[test]
fn empty_file_is_the_default_bench() {
    let cal = Calibration::from_toml_str("").unwrap();
    assert_eq!(cal, Calibration::default());
    assert_eq!(cal.firmata.hip_pin, 9);
    assert_eq!(cal.firmata.knee_pin, 10);
    assert_eq!(cal.firmata.proximity_channel, 0);
    assert_eq!(cal.firmata.fsr_channels, [1, 2]);
    assert_eq!(cal.firmata.baud, 57_600);
    assert_eq!((cal.dynamixel.hip_id, cal.dynamixel.knee_id), (1, 2));
    assert_eq!(cal.dynamixel.baud, 57_600);
    assert_eq!(cal.proximity.coefficient, 29.988);
    assert_eq!(cal.proximity.exponent, -1.173);
    assert_eq!(cal.fsr.r_at_1n_ohms, 7_100.0);
    assert_eq!(cal.fsr.exponent, -0.77);
    cal.validate().unwrap();
}

#[test]
fn toml_round_trip() {
    let mut cal = Calibration::default();
    cal.knee.direction = Direction::Reversed;
    cal.knee.zero_offset_rad = 0.25;
    cal.knee.min_rad = -1.2;
    cal.firmata.knee_servo.min_us = 500;
    cal.firmata.knee_servo.max_us = 2500;
    cal.firmata.knee_servo.center_us = 1500.0;
    cal.firmata.knee_servo.us_per_rad = 2000.0 / std::f64::consts::PI;
    cal.dynamixel.hip_tick_offset = -37;
    cal.dynamixel.baud = 1_000_000;
    let text = cal.to_toml_string().unwrap();
    assert!(text.contains("direction = \"reversed\""), "{text}");
    assert_eq!(Calibration::from_toml_str(&text).unwrap(), cal);
}

#[test]
fn partial_tables_keep_the_other_defaults() {
    let cal = Calibration::from_toml_str(
        "[firmata]\nknee_pin = 11\n[knee]\nmax_rad = 1.2\n[proximity]\nmax_cm = 60.0\n",
    )
    .unwrap();
    assert_eq!(cal.firmata.knee_pin, 11);
    assert_eq!(cal.firmata.hip_pin, 9);
    assert_eq!(cal.knee.max_rad, 1.2);
    assert_eq!(cal.knee.min_rad, -1.5);
    assert_eq!(cal.proximity.max_cm, 60.0);
    assert_eq!(cal.proximity.min_cm, 10.0);
}

fn err(text: &str) -> CalibrationError {
    Calibration::from_toml_str(text).unwrap_err()
}

#[test]
fn unknown_fields_are_rejected() {
    let e = err("[firmata]\nhip_pinn = 9\n");
    assert!(matches!(e, CalibrationError::Toml(_)), "{e}");
    assert!(e.to_string().contains("hip_pinn"), "{e}");
    assert!(matches!(err("colour = 3\n"), CalibrationError::Toml(_)));
}

#[test]
fn min_above_max_names_both_fields() {
    let e = err("[hip]\nmin_rad = 1.0\nmax_rad = 0.5\n");
    assert!(
        matches!(
            e,
            CalibrationError::MinNotBelowMax {
                min_field: "hip.min_rad",
                max_field: "hip.max_rad",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[proximity]\nmin_cm = 90.0\n");
    assert!(matches!(
        e,
        CalibrationError::MinNotBelowMax {
            min_field: "proximity.min_cm",
            ..
        }
    ));
}

#[test]
fn non_finite_numbers_are_rejected() {
    let e = err("[knee]\nzero_offset_rad = nan\n");
    assert!(
        matches!(
            e,
            CalibrationError::NotFinite {
                field: "knee.zero_offset_rad",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[fsr]\ndivider_ohms = inf\n");
    assert!(
        matches!(
            e,
            CalibrationError::NotFinite {
                field: "fsr.divider_ohms",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[firmata.hip_servo]\nus_per_rad = 0.0\n");
    assert!(matches!(
        e,
        CalibrationError::NotPositive {
            field: "firmata.hip_servo.us_per_rad",
            ..
        }
    ));
}

#[test]
fn pins_and_ids_out_of_range_or_shared() {
    let e = err("[firmata]\nhip_pin = 1\n");
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "firmata.hip_pin",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[firmata]\nknee_pin = 200\n");
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "firmata.knee_pin",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[firmata]\nknee_pin = 9\n");
    assert!(
        matches!(
            e,
            CalibrationError::Duplicate {
                field: "firmata.hip_pin",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[firmata]\nfsr_channels = [0, 2]\n");
    assert!(
        matches!(
            e,
            CalibrationError::Duplicate {
                field: "firmata.proximity_channel",
                other: "firmata.fsr_channels[0]",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[firmata]\nproximity_channel = 16\n");
    assert!(matches!(
        e,
        CalibrationError::OutOfRange {
            field: "firmata.proximity_channel",
            ..
        }
    ));
    let e = err("[dynamixel]\nknee_id = 253\n");
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "dynamixel.knee_id",
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("[dynamixel]\nbaud = 38400\n");
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "dynamixel.baud",
                ..
            }
        ),
        "{e:?}"
    );
}

/// Each protocol's section is checked against its own hardware only: a Dynamixel's 4096
/// ticks cover ±2.0 rad, which no hobby-servo pulse range does.
#[test]
fn each_protocol_is_validated_against_its_own_hardware() {
    let text = "[hip]\nmin_rad = -2.0\nmax_rad = 2.0\n[dynamixel]\nbaud = 1000000\n";
    let cal = Calibration::from_toml_str_for(text, Protocol::Dynamixel).unwrap();
    assert_eq!((cal.hip.min_rad, cal.hip.max_rad), (-2.0, 2.0));
    for e in [
        Calibration::from_toml_str_for(text, Protocol::Firmata).unwrap_err(),
        Calibration::from_toml_str(text).unwrap_err(),
    ] {
        assert!(
            matches!(
                e,
                CalibrationError::OutOfRange {
                    field: "hip.min_rad",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("hip.min_rad"), "{e}");
        assert!(e.to_string().contains("Firmata"), "{e}");
    }
    // Beyond a Dynamixel's travel is refused for Dynamixel, naming the field.
    let e =
        Calibration::from_toml_str_for("[knee]\nmax_rad = 3.3\n", Protocol::Dynamixel).unwrap_err();
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "knee.max_rad",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("Dynamixel"), "{e}");
    // A hobby-servo bench is not checked against Dynamixel IDs, and the other way round.
    let firmata_only = "[dynamixel]\nhip_id = 2\n";
    assert!(Calibration::from_toml_str_for(firmata_only, Protocol::Firmata).is_ok());
    let e = Calibration::from_toml_str_for(firmata_only, Protocol::Dynamixel).unwrap_err();
    assert!(
        matches!(
            e,
            CalibrationError::Duplicate {
                field: "dynamixel.hip_id",
                ..
            }
        ),
        "{e:?}"
    );
    let dynamixel_only = "[firmata]\nhip_pin = 1\n";
    assert!(Calibration::from_toml_str_for(dynamixel_only, Protocol::Dynamixel).is_ok());
    assert!(Calibration::from_toml_str_for(dynamixel_only, Protocol::Firmata).is_err());
    // What every bench shares is checked for both.
    for protocol in Protocol::ALL {
        let e =
            Calibration::from_toml_str_for("[knee]\nmax_rate_rad_s = 0.0\n", protocol).unwrap_err();
        assert!(
            matches!(
                e,
                CalibrationError::NotPositive {
                    field: "knee.max_rate_rad_s",
                    ..
                }
            ),
            "{e:?}"
        );
    }
}

#[test]
fn servo_limits_follow_standard_firmata() {
    let e = err("[firmata.hip_servo]\nmin_us = 20\n");
    assert!(matches!(
        e,
        CalibrationError::OutOfRange {
            field: "firmata.hip_servo.min_us",
            ..
        }
    ));
    let e = err("[firmata.knee_servo]\nmax_us = 3000\n");
    assert!(matches!(
        e,
        CalibrationError::OutOfRange {
            field: "firmata.knee_servo.max_us",
            ..
        }
    ));
    // A joint limit that needs a pulse the servo range cannot give.
    let e = err("[hip]\nmax_rad = 1.6\n");
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "hip.max_rad",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("hip.max_rad"), "{e}");
    // The safe pose must be reachable.
    let e = err("[safe_pose]\nknee_rad = 1.55\n");
    assert!(
        matches!(
            e,
            CalibrationError::OutOfRange {
                field: "safe_pose.knee_rad",
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn pulses_and_ticks_at_known_angles() {
    let cal = Calibration::default();
    assert_eq!(cal.pulse_us(Joint::Hip, 0.0).unwrap(), 1472);
    // 90 degrees over 544-2400 is 928 µs.
    assert_eq!(
        cal.pulse_us(Joint::Hip, std::f64::consts::FRAC_PI_2 * 0.9)
            .unwrap(),
        1472 + 835
    );
    assert_eq!(cal.ticks(Joint::Knee, 0.0).unwrap(), 2048);
    assert_eq!(
        cal.ticks(Joint::Knee, std::f64::consts::FRAC_PI_2 * 0.5)
            .unwrap(),
        2048 + 512
    );
    assert!(cal.pulse_us(Joint::Hip, 1.6).is_err());
    assert!(cal.ticks(Joint::Knee, f64::NAN).is_err());
    let mut rev = cal;
    rev.knee.direction = Direction::Reversed;
    rev.dynamixel.knee_tick_offset = 10;
    assert_eq!(
        rev.ticks(Joint::Knee, std::f64::consts::FRAC_PI_4).unwrap(),
        2048 - 512 + 10
    );
}

#[test]
fn rate_and_angle_limits() {
    let j = Calibration::default().hip;
    assert_eq!(j.limit(0.0, 1.0, 0.001), 0.008);
    assert_eq!(j.limit(0.0, -1.0, 0.001), -0.008);
    assert_eq!(j.limit(1.495, 3.0, 0.1), 1.5);
    assert_eq!(j.limit(0.2, f64::NAN, 0.001), 0.2);
    assert_eq!(j.limit(0.2, 0.2005, 0.001), 0.2005);
}

#[test]
fn safe_pose_default_lifts_the_foot() {
    let pose = Calibration::default().safe_pose.angles();
    assert_eq!(pose, JointAngles::new(0.0, 1.0));
    // reach = L1 cos(theta2) + L2 cos(theta2 - theta3) with L1 = L2 = 0.1, h = 0.18.
    let reach = 0.1 * pose.hip.cos() + 0.1 * (pose.hip - pose.knee).cos();
    assert!(reach < 0.18);
}

proptest! {
    #[test]
    fn angle_pulse_round_trip(angle in -1.5f64..1.5, reversed in any::<bool>(), zero in -0.05f64..0.05) {
        let mut cal = Calibration::default();
        cal.hip.direction = if reversed { Direction::Reversed } else { Direction::Normal };
        cal.hip.zero_offset_rad = zero;
        cal.hip.min_rad = -1.45 + zero;
        cal.hip.max_rad = 1.45 + zero;
        let angle = angle.clamp(cal.hip.min_rad, cal.hip.max_rad);
        let pulse = cal.pulse_us(Joint::Hip, angle).unwrap();
        let back = cal.angle_from_pulse(Joint::Hip, pulse);
        // Within half a microsecond of pulse.
        prop_assert!((back - angle).abs() <= 0.5 / cal.firmata.hip_servo.us_per_rad + 1e-12);
    }

    #[test]
    fn angle_tick_round_trip(angle in -1.499f64..1.499, offset in -100i32..100, reversed in any::<bool>()) {
        let mut cal = Calibration::default();
        cal.knee.direction = if reversed { Direction::Reversed } else { Direction::Normal };
        cal.dynamixel.knee_tick_offset = offset;
        let ticks = cal.ticks(Joint::Knee, angle).unwrap();
        let back = cal.angle_from_ticks(Joint::Knee, ticks);
        prop_assert!((back - angle).abs() <= std::f64::consts::PI / 4096.0 + 1e-12);
        prop_assert_eq!(cal.ticks(Joint::Knee, back).unwrap(), ticks);
    }

    #[test]
    fn limit_respects_rate_and_range(prev in -1.5f64..1.5, target in -10.0f64..10.0, dt in 0.0f64..0.1) {
        let j = Calibration::default().knee;
        let next = j.limit(prev, target, dt);
        prop_assert!(next >= j.min_rad && next <= j.max_rad);
        prop_assert!((next - prev).abs() <= j.max_rate_rad_s * dt + 1e-12);
    }
}

#[test]
fn the_body_weight_is_positive_and_finite() {
    let cal = Calibration::from_toml_str("[feedback]\nbody_weight_n = 9.5\n").unwrap();
    assert_eq!(cal.feedback.body_weight_n, 9.5);
    for bad in ["0.0", "-1.0", "nan", "inf"] {
        let e = err(&format!("[feedback]\nbody_weight_n = {bad}\n"));
        assert!(e.to_string().contains("feedback.body_weight_n"), "{e}");
    }
    // The load: finite forces only, over the weight; nothing finite is no load.
    let f = cal.feedback;
    assert_eq!(f.load(&[1.9, f64::NAN]), 1.9 / 9.5);
    assert_eq!(f.load(&[f64::NAN, f64::NAN]), 0.0);
}
