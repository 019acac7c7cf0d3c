//! Randomised benches: ranges for the kinetic model's uncertain parameters and the map from
//! uniform numbers to a bench ([`BenchRanges::sample`]).
//!
//! The random numbers come from the caller, so this stays `no_std` and allocation-free and a
//! seeded generator outside (the CLI's ChaCha) makes the draws reproducible.

use crate::bench::{BENCH_PARAMS, Bench, BenchError, BenchParam, Randomized, Spread};

/// How many uniform numbers one draw takes ([`BenchRanges::sample`]'s `u`), in this order:
/// servo gain, foot friction, rail viscous damping, carriage mass, servo frame (issue 15's
/// five, [`FIRST_DRAWS`]), then contact stiffness, contact damping, the friction law's
/// regularisation speed, the servo frame's phase, the start hip lift and the start knee
/// (issue 29's, appended so that the first five of a seed's draws are the same as before).
//
// Issue 29's command latency (the `effects` helper's `servo.latency`) is the next draw,
// 11: its registry entry takes `draw: 11` and a `BenchRanges` range with its default, and
// `DRAWS` becomes 12; the draws before it stay as they are.
pub const DRAWS: usize = 11;

/// The draws issue 15 had (gain, friction, rail damping, carriage mass, frame): a seed's
/// first [`FIRST_DRAWS`] numbers of each bench are drawn as they were then
/// (`gait::robust::draw_benches`), the later ones from a stream of their own.
pub const FIRST_DRAWS: usize = 5;

/// The ranges a randomised bench's parameters are drawn from; every other parameter is the
/// nominal bench's. In a bench file it is the `[randomize]` table (every field optional, a
/// missing one takes its default, an unknown one is an error). A range `[lo, hi]` with
/// `lo == hi` fixes the parameter.
///
/// The first five defaults span issue 15's grid of plausible benches: servo gain 3–30
/// N·m/rad, foot friction 0.6–1.0, rail viscous damping 0.2–2.0 N·s/m, carriage 0.5–1.0 kg,
/// 1 or 20 ms servo frames. The rest are issue 29's, what a gait must not lean on
/// (`docs/dynamics.md`, "What a robust gait must not lean on"): the foot's contact
/// stiffness 4·10³–5·10⁴ N/m (Hertz's sphere of rubber, `E` = 1–10 MPa, radius 1 cm, on a
/// rigid floor, linearised at 0.5–10 N of load), its Hunt–Crossley damping 1–6 s/m (a
/// restitution of 0.5–0.8 at touchdowns of 0.1–0.5 m/s), the friction law's regularisation
/// speed 3–30 mm/s (a numerical choice around the nominal 10 mm/s), the frame's phase
/// anywhere in the frame, and a start pose up to 0.05 rad (2.9°) of hip lift and of knee
/// bend. Setting a range to the nominal value (`contact_stiffness = [1e4, 1e4]`,
/// `servo_frame_phase = [0, 0]`, ...) fixes it and gives issue 15's benches to the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct BenchRanges {
    /// `servo.kp` (N·m/rad), log-uniform in `[lo, hi]` (a gain is a scale: 3–10 is as
    /// likely as 10–30); `lo > 0`.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub servo_kp: [f64; 2],
    /// `contact.friction` (μ), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub contact_friction: [f64; 2],
    /// `carriage.viscous` (N·s/m), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub carriage_viscous: [f64; 2],
    /// `carriage.mass` (kg), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub carriage_mass: [f64; 2],
    /// `servo.frame` (s): one of the two, each with probability ½ (the same value twice fixes
    /// it). Each must be a whole number of the model's internal steps (1/8 ms at `dt` = 1 ms).
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub servo_frame: [f64; 2],
    /// `contact.stiffness` (N/m), log-uniform; `lo > 0`.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub contact_stiffness: [f64; 2],
    /// `contact.damping` (s/m), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub contact_damping: [f64; 2],
    /// `contact.slip_speed` (m/s), the friction law's regularisation, log-uniform; `lo > 0`.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub contact_slip_speed: [f64; 2],
    /// `servo.frame_phase` (a fraction of the frame), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub servo_frame_phase: [f64; 2],
    /// `start.hip_lift` (rad), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub start_hip_lift: [f64; 2],
    /// `start.knee` (rad), uniform.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::bench::range_pair")
    )]
    pub start_knee: [f64; 2],
}

impl Default for BenchRanges {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl BenchRanges {
    /// The default ranges (issue 15's grid and issue 29's perturbations).
    pub const DEFAULT: BenchRanges = BenchRanges {
        servo_kp: [3.0, 30.0],
        contact_friction: [0.6, 1.0],
        carriage_viscous: [0.2, 2.0],
        carriage_mass: [0.5, 1.0],
        servo_frame: [0.001, 0.020],
        contact_stiffness: [4e3, 5e4],
        contact_damping: [1.0, 6.0],
        contact_slip_speed: [3e-3, 3e-2],
        servo_frame_phase: [0.0, 1.0],
        start_hip_lift: [0.0, 0.05],
        start_knee: [0.0, 0.05],
    };

    /// The ranges that draw issue 15's five parameters only: every later one fixed at the
    /// `nominal` bench's value, so [`sample`](Self::sample) gives the benches issue 15's
    /// ranges gave, to the bit.
    pub fn first_five_only(&self, nominal: &Bench) -> BenchRanges {
        let mut r = *self;
        let n = nominal;
        r.contact_stiffness = [n.contact.stiffness; 2];
        r.contact_damping = [n.contact.damping; 2];
        r.contact_slip_speed = [n.contact.slip_speed; 2];
        r.servo_frame_phase = [n.servo.frame_phase; 2];
        r.start_hip_lift = [n.start.hip_lift; 2];
        r.start_knee = [n.start.knee; 2];
        r
    }

    /// The registry's randomised parameters with how each is drawn, in the order of the
    /// draws (`servo.kp`, `contact.friction`, `carriage.viscous`, `carriage.mass`,
    /// `servo.frame`, `contact.stiffness`, `contact.damping`, `contact.slip_speed`,
    /// `servo.frame_phase`, `start.hip_lift`, `start.knee`).
    pub fn params() -> impl Iterator<Item = (&'static BenchParam, Randomized)> {
        (0..DRAWS).filter_map(|draw| {
            BENCH_PARAMS
                .iter()
                .find_map(|p| p.randomized.filter(|r| r.draw == draw).map(|r| (p, r)))
        })
    }

    /// Checks every range: each end within its bench field's limit
    /// ([`BENCH_PARAMS`](crate::BENCH_PARAMS): finite, and e.g. `contact.friction` within
    /// `[0, 10]`), `lo <= hi` (a choice's two values in any order), and positive for a
    /// log-uniform one (the gain, the contact stiffness and slip speed). Every drawn bench is then valid but for the frame, which must also be a
    /// whole number of the model's internal steps (the model checks that).
    ///
    /// # Errors
    /// A [`BenchError`] naming the range (`randomize.servo_kp`, ...).
    pub fn validate(&self) -> Result<(), BenchError> {
        for (param, r) in Self::params() {
            let (field, [lo, hi], spread) = (r.field, (r.range)(self), r.spread);
            for value in [lo, hi] {
                param.check(field, value)?;
                if spread == Spread::LogUniform && value <= 0.0 {
                    return Err(BenchError {
                        field,
                        value,
                        expected: "must be positive (it is drawn log-uniformly)",
                    });
                }
            }
            if spread != Spread::Choice && lo > hi {
                return Err(BenchError {
                    field,
                    value: hi,
                    expected: "must be at least the range's lower end",
                });
            }
        }
        Ok(())
    }

    /// The nominal bench with the ranged parameters drawn from uniform numbers `u` in
    /// `[0, 1)` (one per range, in [`DRAWS`]' order): `u = 0` gives each range's `lo` and
    /// `u = 1` its `hi` exactly (for the frame: below ½ the first value, else the second).
    /// The same `u` always give the same bench.
    ///
    /// # Errors
    /// A [`BenchError`] naming the range that is invalid ([`validate`](Self::validate)) or
    /// whose `u` is not in `[0, 1]`, or the first invalid field of the drawn bench
    /// ([`Bench::validate`]).
    pub fn sample(&self, nominal: &Bench, u: [f64; DRAWS]) -> Result<Bench, BenchError> {
        self.validate()?;
        let mut bench = *nominal;
        for (param, r) in Self::params() {
            let (field, [lo, hi], spread) = (r.field, (r.range)(self), r.spread);
            let ui = u[r.draw];
            if !(0.0..=1.0).contains(&ui) {
                return Err(BenchError {
                    field,
                    value: ui,
                    expected: "needs a uniform number in [0, 1]",
                });
            }
            let value = match spread {
                Spread::Choice if ui < 0.5 => lo,
                Spread::Choice => hi,
                _ if ui == 0.0 || lo == hi => lo,
                _ if ui == 1.0 => hi,
                Spread::Uniform => ((1.0 - ui) * lo + ui * hi).clamp(lo, hi),
                Spread::LogUniform => (lo * libm::pow(hi / lo, ui)).clamp(lo, hi),
            };
            (param.set)(&mut bench, value);
        }
        bench.validate()?;
        Ok(bench)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_nominal_rest() {
        let r = BenchRanges::DEFAULT;
        let n = Bench::NOMINAL;
        let lo = r.sample(&n, [0.0; DRAWS]).unwrap();
        let hi = r.sample(&n, [1.0; DRAWS]).unwrap();
        assert_eq!(
            [
                lo.servo.kp,
                lo.contact.friction,
                lo.carriage.viscous,
                lo.carriage.mass,
                lo.servo.frame
            ],
            [3.0, 0.6, 0.2, 0.5, 0.001]
        );
        assert_eq!(
            [
                hi.servo.kp,
                hi.contact.friction,
                hi.carriage.viscous,
                hi.carriage.mass,
                hi.servo.frame
            ],
            [30.0, 1.0, 2.0, 1.0, 0.020]
        );
        assert_eq!(
            [
                lo.contact.stiffness,
                lo.contact.damping,
                lo.contact.slip_speed,
                lo.servo.frame_phase,
                lo.start.hip_lift,
                lo.start.knee
            ],
            [4e3, 1.0, 3e-3, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            [
                hi.contact.stiffness,
                hi.contact.damping,
                hi.contact.slip_speed,
                hi.servo.frame_phase,
                hi.start.hip_lift,
                hi.start.knee
            ],
            [5e4, 6.0, 3e-2, 1.0, 0.05, 0.05]
        );
        // Everything else is the nominal bench's.
        let mut back = lo;
        for (p, _) in BenchRanges::params() {
            (p.set)(&mut back, (p.get)(&n));
        }
        assert_eq!(back, n);
    }

    #[test]
    fn the_registry_names_every_draw_once_and_its_setters_write_their_own_field() {
        let drawn: [&str; DRAWS] = core::array::from_fn(|i| {
            BenchRanges::params().nth(i).map_or("", |(p, r)| {
                assert_eq!(r.draw, i);
                p.name
            })
        });
        assert_eq!(
            drawn,
            [
                "servo.kp",
                "contact.friction",
                "carriage.viscous",
                "carriage.mass",
                "servo.frame",
                "contact.stiffness",
                "contact.damping",
                "contact.slip_speed",
                "servo.frame_phase",
                "start.hip_lift",
                "start.knee"
            ]
        );
        assert_eq!(
            crate::BenchParam::of("servo.kp").and_then(|p| p.default_range()),
            Some([3.0, 30.0])
        );
        assert_eq!(
            crate::BenchParam::of("servo.armature").and_then(|p| p.default_range()),
            None
        );
        for (i, p) in crate::BENCH_PARAMS.iter().enumerate() {
            // Names are unique and each setter writes only its own field.
            assert!(crate::BENCH_PARAMS[..i].iter().all(|q| q.name != p.name));
            let mut b = Bench::NOMINAL;
            (p.set)(&mut b, 0.0025);
            assert_eq!((p.get)(&b), 0.0025, "{}", p.name);
            (p.set)(&mut b, (p.get)(&Bench::NOMINAL));
            assert_eq!(b, Bench::NOMINAL, "{}", p.name);
        }
    }

    #[test]
    fn log_uniform_gain_has_its_geometric_midpoint_at_one_half() {
        let b = BenchRanges::DEFAULT
            .sample(&Bench::NOMINAL, [0.5; DRAWS])
            .unwrap();
        assert!((b.servo.kp - libm::sqrt(90.0)).abs() < 1e-12);
        assert!((b.contact.friction - 0.8).abs() < 1e-15);
        assert_eq!(b.servo.frame, 0.020);
    }

    #[test]
    fn bad_draws_and_ranges_name_the_field() {
        let r = BenchRanges::DEFAULT;
        let with = |i: usize, x: f64| {
            let mut u = [0.5; DRAWS];
            u[i] = x;
            u
        };
        let e = r.sample(&Bench::NOMINAL, with(1, f64::NAN)).unwrap_err();
        assert_eq!(e.field, "randomize.contact_friction");
        let e = r.sample(&Bench::NOMINAL, with(4, 1.5)).unwrap_err();
        assert_eq!(e.field, "randomize.servo_frame");
        let e = r.sample(&Bench::NOMINAL, with(10, -0.1)).unwrap_err();
        assert_eq!(e.field, "randomize.start_knee");
        let bad = BenchRanges {
            contact_stiffness: [0.0, 1e4],
            ..r
        };
        assert_eq!(
            bad.validate().unwrap_err().field,
            "randomize.contact_stiffness"
        );
        let bad = BenchRanges {
            servo_frame_phase: [0.0, 1.5],
            ..r
        };
        assert_eq!(
            bad.validate().unwrap_err().field,
            "randomize.servo_frame_phase"
        );
        let bad = BenchRanges {
            servo_kp: [0.0, 30.0],
            ..r
        };
        assert_eq!(bad.validate().unwrap_err().field, "randomize.servo_kp");
        let bad = BenchRanges {
            contact_friction: [1.0, 0.6],
            ..r
        };
        assert_eq!(
            bad.validate().unwrap_err().field,
            "randomize.contact_friction"
        );
        let bad = BenchRanges {
            carriage_mass: [0.0, 1.0],
            ..r
        };
        assert_eq!(bad.validate().unwrap_err().field, "randomize.carriage_mass");
        let bad = BenchRanges {
            carriage_viscous: [-0.1, 1.0],
            ..r
        };
        assert_eq!(
            bad.validate().unwrap_err().field,
            "randomize.carriage_viscous"
        );
        let bad = BenchRanges {
            servo_frame: [f64::INFINITY, 0.02],
            ..r
        };
        assert_eq!(bad.validate().unwrap_err().field, "randomize.servo_frame");
        // A choice's values may come in either order; a fixed range is fine.
        let ok = BenchRanges {
            servo_frame: [0.02, 0.001],
            carriage_mass: [0.7, 0.7],
            ..r
        };
        ok.validate().unwrap();
        let b = ok.sample(&Bench::NOMINAL, [0.3; DRAWS]).unwrap();
        assert_eq!((b.servo.frame, b.carriage.mass), (0.02, 0.7));
    }
}
