//! The bench description: every physical parameter of the carriage, the leg, the servos and
//! the contacts, with the nominal values of the bench (`Bench::NOMINAL`), and the registry of its
//! scalar parameters ([`BENCH_PARAMS`]).

use crate::randomize::BenchRanges;

/// The carriage on its rail.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Carriage {
    /// Carriage mass (kg), the hip's mount; it moves along x only (two-sided rail).
    pub mass: f64,
    /// Viscous rail friction (N·s/m).
    pub viscous: f64,
    /// Coulomb rail friction (N), regularised as `−F·v/√(v² + v_s²)`.
    pub coulomb: f64,
    /// The Coulomb regularisation speed `v_s` (m/s).
    pub slip_speed: f64,
    /// Breakaway (static) rail friction `F_s` (N; `static` in the bench file). At or below
    /// `coulomb` (the default 0) there is no stiction; above it the friction falls from `F_s`
    /// at rest to `coulomb` as `F_c + (F_s − F_c)·exp(−(v/v_st)²)` with `v_st` the
    /// [`stribeck_speed`](Self::stribeck_speed), through the same regularised term.
    #[cfg_attr(feature = "serde", serde(rename = "static"))]
    pub static_friction: f64,
    /// The Stribeck speed `v_st` (m/s): how fast the rail friction falls from `static` to
    /// `coulomb`.
    pub stribeck_speed: f64,
    /// One-sided rail: the carriage rests on the rails and may lift (a fourth coordinate,
    /// its height `y_b` above the rest height). `false` (default): the rail holds the hip at
    /// `h`.
    pub one_sided: bool,
    /// One-sided rail: the rails' stiffness under the carriage (N/m), a Hunt–Crossley
    /// penalty like the foot's.
    pub rail_stiffness: f64,
    /// One-sided rail: the rails' Hunt–Crossley damping (s/m).
    pub rail_damping: f64,
}

/// The leg's links, masses and joint ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Links {
    /// Thigh length `L1` (m), hip to knee.
    pub l1: f64,
    /// Shank length `L2` (m), knee to the foot sphere's centre.
    pub l2: f64,
    /// Hip height `h` (m) above `y = 0`, where the foot sphere's centre touches the ground.
    pub hip_height: f64,
    /// Thigh mass (kg), a uniform rod from hip to knee.
    pub thigh_mass: f64,
    /// Knee servo mass (kg), a point mass at the knee.
    pub knee_mass: f64,
    /// Shank mass (kg), a uniform rod from knee to foot centre.
    pub shank_mass: f64,
    /// Foot mass (kg), a uniform sphere centred at the shank's end.
    pub foot_mass: f64,
    /// Foot sphere radius `r` (m); the ground is the plane `y = −r`.
    pub foot_radius: f64,
    /// The hip's mechanical range `[lo, hi]` of `θ2` (rad).
    #[cfg_attr(feature = "serde", serde(deserialize_with = "range_pair"))]
    pub hip_range: [f64; 2],
    /// The knee's mechanical range `[lo, hi]` of `θ3` (rad); `lo = 0` is the knee stop.
    #[cfg_attr(feature = "serde", serde(deserialize_with = "range_pair"))]
    pub knee_range: [f64; 2],
}

/// Reads a range `[lo, hi]`: exactly two numbers (serde's own `[f64; 2]` lets TOML's reader
/// drop a third silently).
#[cfg(feature = "serde")]
pub(crate) fn range_pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    use serde::de::{Error, IgnoredAny, SeqAccess, Visitor};
    struct Pair;
    impl<'de> Visitor<'de> for Pair {
        type Value = [f64; 2];
        fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            f.write_str("a range [lo, hi] of exactly two numbers")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; 2], A::Error> {
            let lo = seq
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(0, &self))?;
            let hi = seq
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(1, &self))?;
            let mut n = 2;
            while seq.next_element::<IgnoredAny>()?.is_some() {
                n += 1;
            }
            if n != 2 {
                return Err(A::Error::invalid_length(n, &self));
            }
            Ok([lo, hi])
        }
    }
    d.deserialize_seq(Pair)
}

/// The two position servos (hip and knee): the same servo model, each joint's at its own
/// strength (`hip_strength`, `knee_strength`: 1 for both on the nominal bench).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Servo {
    /// Position gain `kp` (N·m/rad).
    pub kp: f64,
    /// Stall torque `τ_max` (N·m): the proportional torque is clipped to `±τ_max`.
    pub torque_limit: f64,
    /// No-load speed `ω0` (rad/s): back-EMF damping `τ_max/ω0`.
    pub no_load_speed: f64,
    /// Rotor armature (kg·m²), added to the joint's diagonal of the mass matrix.
    pub armature: f64,
    /// Servo frame (s): the reference is latched at frame boundaries and held in between.
    pub frame: f64,
    /// Where the first frame boundary falls, as a fraction of the frame in `[0, 1]`: the
    /// servos first latch the commanded angles after `⌊frame_phase · frame/h⌋` internal
    /// steps of `h` and hold the start pose until then (0, the default: at the first
    /// internal step; 1: after one whole frame). The commands and the servo's frame clock
    /// are not synchronised on a bench, so a robust gait must not depend on it.
    pub frame_phase: f64,
    /// The hip servo's strength: the fraction of `kp` and `torque_limit` it has (1: all).
    /// The back-EMF damping `torque_limit/no_load_speed` stays that of the full servo, so a
    /// weak servo is one at a fraction of its supply voltage: its stall torque and no-load
    /// speed both fall by the factor (`benches/damage/weak-knee.toml`).
    pub hip_strength: f64,
    /// The knee servo's strength, as [`hip_strength`](Self::hip_strength).
    pub knee_strength: f64,
    /// Internal latency (s): a reference latched at a frame boundary acts on the motor this
    /// much later (0, the default: at once). A whole number of internal steps, at most
    /// [`MAX_LATENCY_FRAMES`](crate::MAX_LATENCY_FRAMES) frames.
    pub latency: f64,
    /// Deadband (rad): no drive while the error `|reference − angle|` is within it (0, the
    /// default: none).
    pub deadband: f64,
    /// Backlash (rad, the total play): the motor's side of the gears has this much play
    /// around the output. Out of contact the motor runs free at `no_load_speed·τ/τ_max` and
    /// passes no torque; in contact on the side it pushes, the output gets its torque (0,
    /// the default: rigid gears).
    pub backlash: f64,
}

/// The foot-ground contact: a compliant one-sided penalty with regularised Coulomb friction.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FootContact {
    /// Friction coefficient `μ`.
    pub friction: f64,
    /// Normal stiffness `k` (N/m).
    pub stiffness: f64,
    /// Hunt–Crossley damping `d` (s/m): `F_n = max(0, k·δ·(1 + d·δ̇))`.
    pub damping: f64,
    /// Friction regularisation speed `v_s` (m/s): `F_t = −μ·F_n·v_t/√(v_t² + v_s²)`.
    pub slip_speed: f64,
    /// Stance is a normal force above this (N).
    pub stance_force: f64,
    /// The fraction of the normal force the foot's force sensors (the FSRs) read: 1 as
    /// calibrated, 0 a dead sensor (`benches/damage/dead-fsr.toml`). It changes what is
    /// sensed, never the contact: the mock bench's FSRs and the simulated feedback's foot
    /// load ([`Bench::load_per_newton`]) read `fsr_gain` times the force.
    pub fsr_gain: f64,
}

/// The leg's pose at rest at the start (`DynamicsLanes::new`, [`Bench::start_pose`]): the
/// knee bent by `knee`, the hip at the angle that puts the foot on the ground at that knee
/// plus `hip_lift`, which lifts the foot off it. Both 0 (the default) is the straight leg
/// with its foot on the ground, [`start_hip_angle`](crate::start_hip_angle).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct StartPose {
    /// The hip's angle beyond the foot's touch of the ground (rad, `≥ 0`: the foot never
    /// starts in the ground).
    pub hip_lift: f64,
    /// The knee's bend `θ3` (rad, `≥ 0`: from its stop).
    pub knee: f64,
}

/// The joint stops at the ends of the hip and knee ranges: stiff one-sided penalties of the
/// same Hunt–Crossley form as the foot, in torque per radian of overtravel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Stops {
    /// Stiffness (N·m/rad).
    pub stiffness: f64,
    /// Hunt–Crossley damping (s/rad).
    pub damping: f64,
}

/// The whole bench: what the dynamic model simulates and `mjcf` exports.
///
/// In a bench file (TOML, [`Bench::from_toml`]) every field is optional (a missing one takes
/// its nominal value) and an unknown one is an error.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Bench {
    /// Gravity (m/s²), pointing toward −y.
    pub gravity: f64,
    /// The carriage and rail.
    pub carriage: Carriage,
    /// The leg.
    pub links: Links,
    /// The servos.
    pub servo: Servo,
    /// The foot contact.
    pub contact: FootContact,
    /// The joint stops.
    pub stops: Stops,
    /// The leg's pose at the start.
    pub start: StartPose,
}

impl Default for Carriage {
    fn default() -> Self {
        Bench::NOMINAL.carriage
    }
}
impl Default for Links {
    fn default() -> Self {
        Bench::NOMINAL.links
    }
}
impl Default for Servo {
    fn default() -> Self {
        Bench::NOMINAL.servo
    }
}
impl Default for FootContact {
    fn default() -> Self {
        Bench::NOMINAL.contact
    }
}
impl Default for Stops {
    fn default() -> Self {
        Bench::NOMINAL.stops
    }
}
impl Default for StartPose {
    fn default() -> Self {
        Bench::NOMINAL.start
    }
}
impl Default for Bench {
    fn default() -> Self {
        Bench::NOMINAL
    }
}

/// A bench parameter the model cannot use.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("bench.{field} = {} {expected}", Shortest(*value))]
pub struct BenchError {
    /// The field's path in the bench file, e.g. `links.l1`.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What would be valid.
    pub expected: &'static str,
}

/// A float as errors print it: Rust's shortest round-trip digits, in exponent form for
/// magnitudes from `1e16` up and below `1e-5` (`1e308`, not 309 digits; `0.001`, `2.5e-7`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shortest(pub f64);

impl core::fmt::Display for Shortest {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let magnitude = libm::fabs(self.0);
        if magnitude.is_finite() && magnitude != 0.0 && !(1e-5..1e16).contains(&magnitude) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// One scalar parameter of the bench: the registry entry every user of the bench's
/// parameters reads (the bench file's validation, the randomised benches, `identify`,
/// `evaluate`). Its name is the field's path in the bench file, it has a unit, a range the
/// value must lie in and why (`docs/limits.md`, "Bench values": `min < value <= max`, or
/// `min <= value <= max` where `min_included`), a getter and a setter on a [`Bench`], and,
/// for the parameters a randomised bench draws, how ([`Randomized`]).
#[derive(Debug, Clone, Copy)]
pub struct BenchParam {
    /// The field's path in the bench file, e.g. `contact.stiffness`.
    pub name: &'static str,
    /// Its unit (`""` for a pure number), e.g. `N·m/rad`.
    pub unit: &'static str,
    /// The lower end.
    pub min: f64,
    /// Whether `min` itself is allowed.
    pub min_included: bool,
    /// The upper end (included).
    pub max: f64,
    /// What [`BenchError`] says: the range, its unit and the reason for it.
    pub expected: &'static str,
    /// The field's value in a bench.
    pub get: fn(&Bench) -> f64,
    /// Sets the field in a bench (unchecked: [`Bench::validate`] checks).
    pub set: fn(&mut Bench, f64),
    /// How a randomised bench draws it (`None`: it keeps the nominal bench's value).
    pub randomized: Option<Randomized>,
}

impl BenchParam {
    /// Whether `value` is finite and within the limit.
    pub fn admits(&self, value: f64) -> bool {
        let above = if self.min_included {
            value >= self.min
        } else {
            value > self.min
        };
        value.is_finite() && above && value <= self.max
    }

    /// The parameter named `name` (`None` for another name).
    pub fn of(name: &str) -> Option<&'static BenchParam> {
        BENCH_PARAMS.iter().find(|p| p.name == name)
    }

    /// The `[randomize]` range it is drawn from by default (`BenchRanges::DEFAULT`'s; `None`
    /// where it is not drawn).
    pub fn default_range(&self) -> Option<[f64; 2]> {
        self.randomized.map(|r| (r.range)(&BenchRanges::DEFAULT))
    }

    /// `Ok` if `value` is admitted, else the [`BenchError`] naming `field`.
    pub(crate) fn check(&self, field: &'static str, value: f64) -> Result<(), BenchError> {
        if self.admits(value) {
            Ok(())
        } else {
            Err(BenchError {
                field,
                value,
                expected: self.expected,
            })
        }
    }
}

/// How a randomised bench draws a parameter ([`BenchRanges::sample`]).
#[derive(Debug, Clone, Copy)]
pub struct Randomized {
    /// Its range's field in the bench file, e.g. `randomize.servo_kp`.
    pub field: &'static str,
    /// Which of the [`DRAWS`](crate::DRAWS) uniform numbers draws it.
    pub draw: usize,
    /// How the range is sampled.
    pub spread: Spread,
    /// Its range in a [`BenchRanges`].
    pub range: fn(&BenchRanges) -> [f64; 2],
}

/// How a range `[lo, hi]` is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spread {
    /// Uniformly.
    Uniform,
    /// Log-uniformly (a scale: 3–10 is as likely as 10–30); `lo > 0`.
    LogUniform,
    /// One of the two ends, each with probability ½.
    Choice,
}

/// Each joint range's ends within `±MAX_JOINT_ANGLE` (rad): 16 turns, where a stop never
/// engages a servo's motion and `sin`, `cos` keep their digits.
pub const MAX_JOINT_ANGLE: f64 = 100.0;

macro_rules! param {
    ($name:literal, $($path:ident).+, $unit:literal, $min:expr, $included:expr, $max:expr,
     $expected:literal, $randomized:expr) => {
        BenchParam {
            name: $name,
            unit: $unit,
            min: $min,
            min_included: $included,
            max: $max,
            expected: $expected,
            get: |b: &Bench| b.$($path).+,
            set: |b: &mut Bench, v: f64| b.$($path).+ = v,
            randomized: $randomized,
        }
    };
}

/// Every scalar parameter of the bench (the registry), in the order [`Bench::validate`]
/// checks them. The upper ends
/// lie orders of magnitude beyond any bench of this size (the nominal one is
/// `docs/dynamics.md`'s) and keep the step's arithmetic finite: the stiff terms enter the
/// implicit update as `k h²` and `c h` at the internal step `h = 1/8 ms`; the lower ends of
/// the regularisation speeds keep `1/v_s³` finite. `docs/limits.md` gives each reason.
pub const BENCH_PARAMS: [BenchParam; 38] = [
    param!(
        "gravity",
        gravity,
        "m/s²",
        0.0,
        true,
        100.0,
        "must be within [0, 100] m/s² (about 10 g; the weight feeds the contact and the feedback's load)",
        None
    ),
    param!(
        "carriage.mass",
        carriage.mass,
        "kg",
        0.0,
        false,
        100.0,
        "must be within (0, 100] kg (a bench carriage; the mass matrix's entries stay comparable)",
        Some(Randomized {
            field: "randomize.carriage_mass",
            draw: 3,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.carriage_mass,
        })
    ),
    param!(
        "carriage.viscous",
        carriage.viscous,
        "N·s/m",
        0.0,
        true,
        1e4,
        "must be within [0, 1e4] N·s/m (beyond it the rail holds the carriage still)",
        Some(Randomized {
            field: "randomize.carriage_viscous",
            draw: 2,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.carriage_viscous,
        })
    ),
    param!(
        "carriage.coulomb",
        carriage.coulomb,
        "N",
        0.0,
        true,
        1e4,
        "must be within [0, 1e4] N (beyond it no leg can move the carriage)",
        None
    ),
    param!(
        "carriage.slip_speed",
        carriage.slip_speed,
        "m/s",
        1e-6,
        true,
        10.0,
        "must be within [1e-6, 10] m/s (below, the friction's slope 1/v_s overflows the step; above, it is viscous at every speed)",
        None
    ),
    param!(
        "carriage.static",
        carriage.static_friction,
        "N",
        0.0,
        true,
        1e4,
        "must be within [0, 1e4] N (the breakaway friction; at or below carriage.coulomb there is no stiction)",
        None
    ),
    param!(
        "carriage.stribeck_speed",
        carriage.stribeck_speed,
        "m/s",
        1e-6,
        true,
        10.0,
        "must be within [1e-6, 10] m/s (how fast the friction falls from carriage.static to carriage.coulomb)",
        None
    ),
    param!(
        "carriage.rail_stiffness",
        carriage.rail_stiffness,
        "N/m",
        0.0,
        false,
        1e9,
        "must be within (0, 1e9] N/m (k h² stays within the implicit step's range)",
        None
    ),
    param!(
        "carriage.rail_damping",
        carriage.rail_damping,
        "s/m",
        0.0,
        true,
        1e3,
        "must be within [0, 1e3] s/m (Hunt–Crossley damping; beyond it the rail is a glue)",
        None
    ),
    param!(
        "links.l1",
        links.l1,
        "m",
        0.0,
        false,
        10.0,
        "must be within (0, 10] m (a bench's thigh; lengths are squared in the mass matrix)",
        None
    ),
    param!(
        "links.l2",
        links.l2,
        "m",
        0.0,
        false,
        10.0,
        "must be within (0, 10] m (a bench's shank; lengths are squared in the mass matrix)",
        None
    ),
    param!(
        "links.hip_height",
        links.hip_height,
        "m",
        0.0,
        false,
        10.0,
        "must be within (0, 10] m (a bench's hip above the ground)",
        None
    ),
    param!(
        "links.thigh_mass",
        links.thigh_mass,
        "kg",
        0.0,
        false,
        100.0,
        "must be within (0, 100] kg (the mass matrix's entries stay comparable)",
        None
    ),
    param!(
        "links.knee_mass",
        links.knee_mass,
        "kg",
        0.0,
        true,
        100.0,
        "must be within [0, 100] kg (the mass matrix's entries stay comparable)",
        None
    ),
    param!(
        "links.shank_mass",
        links.shank_mass,
        "kg",
        0.0,
        false,
        100.0,
        "must be within (0, 100] kg (the mass matrix's entries stay comparable)",
        None
    ),
    param!(
        "links.foot_mass",
        links.foot_mass,
        "kg",
        0.0,
        true,
        100.0,
        "must be within [0, 100] kg (the mass matrix's entries stay comparable)",
        None
    ),
    param!(
        "links.foot_radius",
        links.foot_radius,
        "m",
        0.0,
        true,
        1.0,
        "must be within [0, 1] m (a foot sphere; the ground is the plane y = -r)",
        None
    ),
    param!(
        "servo.kp",
        servo.kp,
        "N·m/rad",
        0.0,
        true,
        1e4,
        "must be within [0, 1e4] N·m/rad (the explicit servo torque stays stable at the internal step)",
        Some(Randomized {
            field: "randomize.servo_kp",
            draw: 0,
            spread: Spread::LogUniform,
            range: |r: &BenchRanges| r.servo_kp,
        })
    ),
    param!(
        "servo.torque_limit",
        servo.torque_limit,
        "N·m",
        0.0,
        true,
        1e3,
        "must be within [0, 1e3] N·m (a bench servo's stall torque)",
        None
    ),
    param!(
        "servo.no_load_speed",
        servo.no_load_speed,
        "rad/s",
        1e-3,
        true,
        1e4,
        "must be within [1e-3, 1e4] rad/s (the back-EMF damping torque_limit/no_load_speed stays finite)",
        None
    ),
    param!(
        "servo.armature",
        servo.armature,
        "kg·m²",
        0.0,
        true,
        10.0,
        "must be within [0, 10] kg·m² (a rotor's inertia at the joint)",
        None
    ),
    param!(
        "servo.frame",
        servo.frame,
        "s",
        0.0,
        false,
        1.0,
        "must be within (0, 1] s (a servo takes a new reference at least once a second)",
        Some(Randomized {
            field: "randomize.servo_frame",
            draw: 4,
            spread: Spread::Choice,
            range: |r: &BenchRanges| r.servo_frame,
        })
    ),
    param!(
        "servo.frame_phase",
        servo.frame_phase,
        "",
        0.0,
        true,
        1.0,
        "must be within [0, 1] (a fraction of the servo frame: where its first boundary falls)",
        Some(Randomized {
            field: "randomize.servo_frame_phase",
            draw: 8,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.servo_frame_phase,
        })
    ),
    param!(
        "servo.hip_strength",
        servo.hip_strength,
        "",
        0.0,
        true,
        1.0,
        "must be within [0, 1] (the fraction of servo.kp and servo.torque_limit the hip servo has; 0 drives nothing)",
        None
    ),
    param!(
        "servo.knee_strength",
        servo.knee_strength,
        "",
        0.0,
        true,
        1.0,
        "must be within [0, 1] (the fraction of servo.kp and servo.torque_limit the knee servo has; 0 drives nothing)",
        None
    ),
    param!(
        "servo.latency",
        servo.latency,
        "s",
        0.0,
        true,
        0.1,
        "must be within [0, 0.1] s (a servo's internal delay; also a whole number of internal steps and at most 15 frames)",
        None
    ),
    param!(
        "servo.deadband",
        servo.deadband,
        "rad",
        0.0,
        true,
        0.35,
        "must be within [0, 0.35] rad (20°; a hobby servo's is under 1°)",
        None
    ),
    param!(
        "servo.backlash",
        servo.backlash,
        "rad",
        0.0,
        true,
        0.35,
        "must be within [0, 0.35] rad (20° of gear play, total)",
        None
    ),
    param!(
        "contact.friction",
        contact.friction,
        "",
        0.0,
        true,
        10.0,
        "must be within [0, 10] (a friction coefficient; rubber on rough ground is about 1)",
        Some(Randomized {
            field: "randomize.contact_friction",
            draw: 1,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.contact_friction,
        })
    ),
    param!(
        "contact.stiffness",
        contact.stiffness,
        "N/m",
        0.0,
        false,
        1e8,
        "must be within (0, 1e8] N/m (k h² stays within the implicit step's range; a stiffer foot is rigid at this step)",
        Some(Randomized {
            field: "randomize.contact_stiffness",
            draw: 5,
            spread: Spread::LogUniform,
            range: |r: &BenchRanges| r.contact_stiffness,
        })
    ),
    param!(
        "contact.damping",
        contact.damping,
        "s/m",
        0.0,
        true,
        1e3,
        "must be within [0, 1e3] s/m (Hunt–Crossley damping; beyond it the foot sticks to the ground)",
        Some(Randomized {
            field: "randomize.contact_damping",
            draw: 6,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.contact_damping,
        })
    ),
    param!(
        "contact.slip_speed",
        contact.slip_speed,
        "m/s",
        1e-6,
        true,
        10.0,
        "must be within [1e-6, 10] m/s (below, the friction's slope 1/v_s overflows the step; above, it is viscous at every speed)",
        Some(Randomized {
            field: "randomize.contact_slip_speed",
            draw: 7,
            spread: Spread::LogUniform,
            range: |r: &BenchRanges| r.contact_slip_speed,
        })
    ),
    param!(
        "contact.stance_force",
        contact.stance_force,
        "N",
        0.0,
        true,
        1e4,
        "must be within [0, 1e4] N (a threshold on the foot's normal force)",
        None
    ),
    param!(
        "contact.fsr_gain",
        contact.fsr_gain,
        "",
        0.0,
        true,
        10.0,
        "must be within [0, 10] (the fraction of the normal force the foot's FSRs read; 0 is a dead sensor)",
        None
    ),
    param!(
        "stops.stiffness",
        stops.stiffness,
        "N·m/rad",
        0.0,
        true,
        1e6,
        "must be within [0, 1e6] N·m/rad (k h² stays within the implicit step's range)",
        None
    ),
    param!(
        "stops.damping",
        stops.damping,
        "s/rad",
        0.0,
        true,
        1e3,
        "must be within [0, 1e3] s/rad (Hunt–Crossley damping; beyond it a stop is a glue)",
        None
    ),
    param!(
        "start.hip_lift",
        start.hip_lift,
        "rad",
        0.0,
        true,
        0.5,
        "must be within [0, 0.5] rad (a start pose near the foot's touch of the ground; the foot never starts in it)",
        Some(Randomized {
            field: "randomize.start_hip_lift",
            draw: 9,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.start_hip_lift,
        })
    ),
    param!(
        "start.knee",
        start.knee,
        "rad",
        0.0,
        true,
        0.5,
        "must be within [0, 0.5] rad (a start pose near the straight leg, the knee off its stop at 0)",
        Some(Randomized {
            field: "randomize.start_knee",
            draw: 10,
            spread: Spread::Uniform,
            range: |r: &BenchRanges| r.start_knee,
        })
    ),
];

impl Bench {
    /// The weight the rail carries (N): carriage, links and foot under gravity. The feedback's
    /// foot load is the normal force as a fraction of it.
    pub fn weight(&self) -> f64 {
        let l = &self.links;
        self.gravity
            * (self.carriage.mass + l.thigh_mass + l.knee_mass + l.shank_mass + l.foot_mass)
    }

    /// The foot's sensed load per newton of normal force (1/N): `contact.fsr_gain` over the
    /// [`weight`](Self::weight), what the feedback's foot load multiplies the normal force
    /// by (`1/weight` to the bit at the nominal `fsr_gain = 1`).
    pub fn load_per_newton(&self) -> f64 {
        self.contact.fsr_gain / self.weight()
    }

    /// Each servo's `(kp, torque_limit)` at its strength, hip then knee (N·m/rad, N·m).
    pub fn servo_drive(&self) -> [(f64, f64); 2] {
        let s = &self.servo;
        [s.hip_strength, s.knee_strength].map(|k| (s.kp * k, s.torque_limit * k))
    }

    /// The nominal bench (see `docs/dynamics.md` for where each value comes from).
    pub const NOMINAL: Bench = Bench {
        gravity: 9.81,
        carriage: Carriage {
            mass: 0.6,
            viscous: 0.5,
            coulomb: 0.1,
            slip_speed: 1e-3,
            static_friction: 0.0,
            stribeck_speed: 0.01,
            one_sided: false,
            rail_stiffness: 1e4,
            rail_damping: 3.0,
        },
        links: Links {
            l1: 0.10,
            l2: 0.10,
            hip_height: 0.18,
            thigh_mass: 0.030,
            knee_mass: 0.040,
            shank_mass: 0.020,
            foot_mass: 0.010,
            foot_radius: 0.010,
            hip_range: [-core::f64::consts::FRAC_PI_2, core::f64::consts::FRAC_PI_2],
            knee_range: [0.0, 2.5],
        },
        servo: Servo {
            kp: 10.0,
            torque_limit: 1.0,
            no_load_speed: 6.0,
            armature: 1e-3,
            frame: 0.020,
            frame_phase: 0.0,
            hip_strength: 1.0,
            knee_strength: 1.0,
            latency: 0.0,
            deadband: 0.0,
            backlash: 0.0,
        },
        contact: FootContact {
            friction: 0.8,
            stiffness: 1e4,
            damping: 3.0,
            slip_speed: 1e-2,
            stance_force: 0.05,
            fsr_gain: 1.0,
        },
        stops: Stops {
            stiffness: 1e3,
            damping: 1.0,
        },
        start: StartPose {
            hip_lift: 0.0,
            knee: 0.0,
        },
    };

    /// The start pose `[θ2, θ3]` (rad) of [`start`](Self::start): the knee at `start.knee`,
    /// the hip at the angle `θ2 > 0` where the foot touches the ground with that knee
    /// (`L1 cos θ2 + L2 cos(θ2 − θ3) = h`, the leg's reach then `R = |L1 + L2 e^{iθ3}|`:
    /// `θ2 = arg(L1 + L2 e^{iθ3}) + acos(h/R)`, or the `arg` alone if the leg cannot reach)
    /// plus `start.hip_lift`. With both 0 it is `[`[`start_hip_angle`](crate::start_hip_angle)`, 0]`
    /// to the bit.
    pub fn start_pose(&self) -> [f64; 2] {
        let l = &self.links;
        let knee = self.start.knee;
        let (a, b) = (l.l1 + l.l2 * libm::cos(knee), l.l2 * libm::sin(knee));
        let reach = lanes::sqrt(a * a + b * b);
        let span2 = reach * reach - l.hip_height * l.hip_height;
        let span = lanes::sqrt(if span2 > 0.0 { span2 } else { 0.0 });
        let touch = lanes::atan2(b, a) + lanes::atan2(span, l.hip_height);
        [touch + self.start.hip_lift, knee]
    }

    /// Checks every field.
    ///
    /// # Errors
    /// A [`BenchError`] naming the first field that is not finite or outside its
    /// [`BENCH_PARAMS`] entry, or a joint range whose ends are not finite, beyond
    /// `±`[`MAX_JOINT_ANGLE`], or not `lo < hi`.
    pub fn validate(&self) -> Result<(), BenchError> {
        for param in &BENCH_PARAMS {
            param.check(param.name, (param.get)(self))?;
        }
        let l = &self.links;
        for (field, [lo, hi]) in [
            ("links.hip_range", l.hip_range),
            ("links.knee_range", l.knee_range),
        ] {
            for value in [lo, hi] {
                if !(value.is_finite() && libm::fabs(value) <= MAX_JOINT_ANGLE) {
                    return Err(BenchError {
                        field,
                        value,
                        expected: "must be finite and within ±100 rad (16 turns)",
                    });
                }
            }
            if lo >= hi {
                return Err(BenchError {
                    field,
                    value: hi,
                    expected: "must be above the range's lower end",
                });
            }
        }
        Ok(())
    }

    /// The back-EMF damping `τ_max/ω0` of each servo (N·m·s/rad).
    pub fn servo_damping(&self) -> f64 {
        self.servo.torque_limit / self.servo.no_load_speed
    }
}

/// A bench file that cannot be used.
#[cfg(feature = "std")]
#[derive(Debug, thiserror::Error)]
pub enum BenchFileError {
    /// Not TOML, or not a bench description (an unknown field, a wrong type).
    #[error("bench file: {0}")]
    Parse(#[from] toml::de::Error),
    /// A value out of range.
    #[error(transparent)]
    Invalid(#[from] BenchError),
}

#[cfg(feature = "std")]
impl Bench {
    /// Parses and validates a bench file; missing fields take their nominal values.
    ///
    /// # Errors
    /// [`BenchFileError::Parse`] for bad TOML or an unknown field,
    /// [`BenchFileError::Invalid`] for a value out of range.
    ///
    /// ```
    /// let bench = dynamics::Bench::from_toml("[links]\nhip_height = 0.5\n").unwrap();
    /// assert_eq!(bench.links.hip_height, 0.5);
    /// assert_eq!(bench.carriage, dynamics::Bench::NOMINAL.carriage);
    /// ```
    pub fn from_toml(text: &str) -> Result<Bench, BenchFileError> {
        Ok(Self::from_toml_with_ranges(text)?.0)
    }

    /// [`from_toml`](Self::from_toml), and the file's `[randomize]` table, validated
    /// ([`BenchRanges::validate`](crate::BenchRanges::validate); `None` without one). A bench file may carry that table
    /// wherever it is read: it describes how uncertain the bench is, which only
    /// `cpgwalk evaluate` uses.
    ///
    /// # Errors
    /// As [`from_toml`](Self::from_toml), for the table too.
    ///
    /// ```
    /// let (bench, ranges) =
    ///     dynamics::Bench::from_toml_with_ranges("[randomize]\nservo_kp = [5.0, 20.0]\n").unwrap();
    /// assert_eq!(bench, dynamics::Bench::NOMINAL);
    /// let ranges = ranges.unwrap();
    /// assert_eq!(ranges.servo_kp, [5.0, 20.0]);
    /// assert_eq!(ranges.servo_frame, dynamics::BenchRanges::DEFAULT.servo_frame);
    /// ```
    pub fn from_toml_with_ranges(
        text: &str,
    ) -> Result<(Bench, Option<crate::BenchRanges>), BenchFileError> {
        let file: BenchFileToml = toml::from_str(text)?;
        let n = Bench::NOMINAL;
        let bench = Bench {
            gravity: file.gravity.unwrap_or(n.gravity),
            carriage: file.carriage.unwrap_or(n.carriage),
            links: file.links.unwrap_or(n.links),
            servo: file.servo.unwrap_or(n.servo),
            contact: file.contact.unwrap_or(n.contact),
            stops: file.stops.unwrap_or(n.stops),
            start: file.start.unwrap_or(n.start),
        };
        bench.validate()?;
        if let Some(ranges) = &file.randomize {
            ranges.validate()?;
        }
        Ok((bench, file.randomize))
    }

    /// The bench as a TOML file (every field; it parses back to the same bits).
    pub fn to_toml(&self) -> std::string::String {
        // A struct of floats and arrays always serialises.
        toml::to_string(self).unwrap_or_default()
    }
}

/// A bench file as TOML has it: [`Bench`]'s tables and the optional `[randomize]`. Read
/// straight from the text (not through a `toml::Table`), so that an error keeps its line.
/// `bench_file_has_every_bench_field` checks it against [`Bench`].
#[cfg(feature = "std")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct BenchFileToml {
    gravity: Option<f64>,
    carriage: Option<Carriage>,
    links: Option<Links>,
    servo: Option<Servo>,
    contact: Option<FootContact>,
    stops: Option<Stops>,
    start: Option<StartPose>,
    randomize: Option<crate::BenchRanges>,
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn bench_file_has_every_bench_field() {
        let mut bench = Bench::NOMINAL;
        bench.gravity = 9.0;
        bench.carriage.mass = 0.7;
        bench.links.l1 = 0.11;
        bench.servo.kp = 4.0;
        bench.servo.knee_strength = 0.35;
        bench.contact.friction = 0.5;
        bench.contact.fsr_gain = 0.0;
        bench.stops.damping = 2.0;
        bench.servo.latency = 0.04;
        bench.servo.deadband = 0.01;
        bench.servo.backlash = 0.03;
        bench.carriage.static_friction = 0.3;
        bench.carriage.stribeck_speed = 0.02;
        assert!(bench.to_toml().contains("static = 0.3"));
        assert_eq!(Bench::from_toml(&bench.to_toml()).unwrap(), bench);
        let (_, ranges) = Bench::from_toml_with_ranges(&bench.to_toml()).unwrap();
        assert_eq!(ranges, None);
    }

    /// Each servo drives at its own strength: at a large error the first internal step's
    /// torque (from rest, so no back-EMF) is each joint's clipped stall torque.
    #[test]
    fn each_servo_drives_at_its_strength() {
        let first_torque = |bench: &Bench| {
            let mut leg = crate::DynamicLeg::new((), bench, 1.25e-4, 1).unwrap();
            let hip = crate::start_hip_angle(bench);
            leg.step(hip + 1.0, 1.0).torque
        };
        assert_eq!(first_torque(&Bench::NOMINAL), [1.0, 1.0]);
        let mut weak = Bench::NOMINAL;
        weak.servo.knee_strength = 0.35;
        assert_eq!(first_torque(&weak), [1.0, 0.35]);
        assert_eq!(weak.servo_drive(), [(10.0, 1.0), (3.5, 0.35)]);
        weak.servo.hip_strength = 0.0;
        assert_eq!(first_torque(&weak), [0.0, 0.35]);
        let e = Bench::from_toml("[servo]\nknee_strength = 1.5\n").unwrap_err();
        assert!(
            e.to_string().contains("bench.servo.knee_strength = 1.5"),
            "{e}"
        );
    }

    /// The sensed load per newton is `1/weight` to the bit at the nominal gain, zero for a
    /// dead sensor.
    #[test]
    fn the_fsr_gain_scales_the_sensed_load() {
        let n = Bench::NOMINAL;
        assert_eq!(n.load_per_newton().to_bits(), (1.0 / n.weight()).to_bits());
        let mut dead = n;
        dead.contact.fsr_gain = 0.0;
        assert_eq!(dead.load_per_newton(), 0.0);
        let e = Bench::from_toml("[contact]\nfsr_gain = -1\n").unwrap_err();
        assert!(e.to_string().contains("bench.contact.fsr_gain"), "{e}");
    }

    /// The MuJoCo export carries each servo at its strength and a sensor gain other than 1.
    #[test]
    fn the_mjcf_carries_each_servo_strength_and_the_fsr_gain() {
        let mut b = Bench::NOMINAL;
        b.servo.knee_strength = 0.35;
        b.contact.fsr_gain = 0.0;
        let hip = r#"<position name="hip" joint="theta2" kp="10.0" forcerange="-1.0 1.0"/>"#;
        let knee = r#"<position name="knee" joint="theta3" kp="3.5" forcerange="-0.35 0.35"/>"#;
        let xml = crate::mjcf(&b);
        assert!(xml.contains(hip) && xml.contains(knee), "{xml}");
        assert!(
            xml.contains(r#"<numeric name="fsr_gain" data="0.0"/>"#),
            "{xml}"
        );
        assert!(!crate::mjcf(&Bench::NOMINAL).contains("<custom>"));
        let two = crate::mjcf_two_legs(&b, [0.06, -0.06]).unwrap();
        assert!(two.contains(r#"joint="theta3_2" kp="3.5" forcerange="-0.35 0.35""#));
        assert!(
            two.contains(r#"<numeric name="fsr_gain" data="0.0"/>"#),
            "{two}"
        );
    }

    #[test]
    fn randomize_table_is_validated_and_unknown_fields_refused() {
        let e = Bench::from_toml("[randomize]\nservo_kp = [0.0, 3.0]\n").unwrap_err();
        assert!(e.to_string().contains("randomize.servo_kp"), "{e}");
        let e = Bench::from_toml("[randomize]\nkp = [1.0, 3.0]\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `kp`"), "{e}");
        let e = Bench::from_toml("[randomise]\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `randomise`"), "{e}");
        // The line of a bad bench field is still reported.
        let e = Bench::from_toml("[servo]\n\nkp = \"x\"\n").unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
    }
}
