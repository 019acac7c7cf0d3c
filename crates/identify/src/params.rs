//! The bench parameters an identification can fit, looked up in `dynamics`' registry
//! ([`dynamics::BENCH_PARAMS`]), and their search boxes.

use dynamics::{Bench, BenchParam, BenchRanges};
use ga::Bound;

use crate::IdentifyError;

/// Every parameter an identification may fit: those the logs' motion depends on and that a
/// bench's builder cannot simply measure (the links' lengths and masses are measured). The
/// servo and rail effects ([`EFFECTS`]) are fitted only when named.
pub const FITTABLE: [&str; 15] = [
    "servo.kp",
    "servo.torque_limit",
    "servo.no_load_speed",
    "servo.frame",
    "servo.armature",
    "carriage.viscous",
    "carriage.coulomb",
    "carriage.mass",
    "contact.friction",
    "contact.stiffness",
    "contact.damping",
    "servo.latency",
    "servo.deadband",
    "servo.backlash",
    "carriage.static",
];

/// The servo and rail effects an identification may fit, each with the upper end of its
/// search box, which starts at 0 (none: their nominal value) and is linear: the latency (s;
/// also at most `dynamics::MAX_LATENCY_FRAMES` of the start bench's frames), the deadband and
/// the backlash (rad), the breakaway friction (N, as a multiple of the start's
/// `carriage.coulomb`, at least 1 N: at or below Coulomb's it is off).
pub const EFFECTS: [(&str, f64); 4] = [
    ("servo.latency", 0.05),
    ("servo.deadband", 0.05),
    ("servo.backlash", 0.1),
    ("carriage.static", FACTOR),
];

/// What is fitted when no parameters are named: the servos (gain, stall torque, no-load speed,
/// frame), the rail's friction and the foot's.
pub const DEFAULT_PARAMS: [&str; 7] = [
    "servo.kp",
    "servo.torque_limit",
    "servo.no_load_speed",
    "servo.frame",
    "carriage.viscous",
    "carriage.coulomb",
    "contact.friction",
];

/// How far a parameter's search box reaches at least, as a factor either way of its start
/// value (log-scaled).
pub const FACTOR: f64 = 4.0;

/// The servo frame's granularity (s): the model's internal step at the mock's 1 ms physics
/// step, of which a frame must be a whole number.
pub const FRAME_STEP: f64 = dynamics::CONVERGED_STEP;

/// A frame snapped to a whole number of internal steps (at least one).
pub fn snap_frame(frame: f64) -> f64 {
    (frame / FRAME_STEP).round().max(1.0) * FRAME_STEP
}

/// A latency snapped to a whole number of internal steps (0 or more).
pub fn snap_latency(latency: f64) -> f64 {
    (latency / FRAME_STEP).round().max(0.0) * FRAME_STEP
}

/// A fittable parameter: its registry entry.
#[derive(Debug, Clone, Copy)]
pub struct Param(pub &'static BenchParam);

impl Param {
    /// The fittable parameter `name` (`None` for another name).
    pub fn of(name: &str) -> Option<Self> {
        FITTABLE
            .contains(&name)
            .then(|| BenchParam::of(name).map(Self))
            .flatten()
    }

    /// Its name in the bench file.
    pub fn name(&self) -> &'static str {
        self.0.name
    }

    /// Its unit.
    pub fn unit(&self) -> &'static str {
        self.0.unit
    }

    /// Its value in `bench`.
    pub fn get(&self, bench: &Bench) -> f64 {
        (self.0.get)(bench)
    }

    /// Sets it in `bench`; the frame and the latency snapped to a whole number of internal
    /// steps.
    pub fn set(&self, bench: &mut Bench, value: f64) {
        let value = match self.name() {
            "servo.frame" => snap_frame(value),
            "servo.latency" => snap_latency(value),
            _ => value,
        };
        (self.0.set)(bench, value);
    }

    /// Whether its value is snapped to whole internal steps (the frame, the latency).
    pub fn snaps(&self) -> bool {
        matches!(self.name(), "servo.frame" | "servo.latency")
    }

    /// Its [`EFFECTS`] box's upper end, for a servo or rail effect.
    fn effect_span(&self) -> Option<f64> {
        EFFECTS
            .iter()
            .find(|(name, _)| *name == self.name())
            .map(|&(_, span)| span)
    }

    /// Its search box: the hull of its `[randomize]` range (`ranges`, the start file's table
    /// or `BenchRanges::DEFAULT`: the plausible benches) and `start / FACTOR ..= start ·
    /// FACTOR` (a measured bench may lie outside the plausible ones), log-scaled (each
    /// parameter is a scale: a gain, a friction, a time). A start value of 0 spans from the
    /// nominal value instead. The frame's box starts at one internal step. A servo or rail
    /// effect's box is linear from 0 ([`EFFECTS`]), reaching `start · FACTOR` at least.
    pub fn search_box(&self, start: &Bench, ranges: &BenchRanges) -> Bound {
        let s = self.get(start);
        if let Some(span) = self.effect_span() {
            let hi = match self.name() {
                "servo.latency" => span
                    .min((dynamics::MAX_LATENCY_FRAMES as f64 * start.servo.frame).max(FRAME_STEP)),
                "carriage.static" => (span * start.carriage.coulomb).max(1.0),
                _ => span,
            };
            return Bound::linear(0.0, hi.max(s * FACTOR));
        }
        let reference = if s > 0.0 {
            s
        } else {
            self.get(&Bench::NOMINAL)
        };
        let (mut lo, mut hi) = (reference / FACTOR, reference * FACTOR);
        if let Some(r) = self.0.randomized {
            let [a, b] = (r.range)(ranges);
            let (a, b) = (a.min(b), a.max(b));
            if a > 0.0 {
                lo = lo.min(a);
            }
            hi = hi.max(b);
        }
        if self.name() == "servo.frame" {
            lo = lo.max(FRAME_STEP);
        }
        Bound::log(lo, hi)
    }
}

/// The fittable parameters' names, comma-separated.
pub fn param_names() -> String {
    FITTABLE.join(", ")
}

/// The parameters `names` gives, in its order (names trimmed), or [`DEFAULT_PARAMS`] for
/// `None`.
///
/// # Errors
/// No name, an unknown one (the error lists the valid ones) or one named twice.
pub fn parse_params<S: AsRef<str>>(names: Option<&[S]>) -> Result<Vec<Param>, IdentifyError> {
    let names: Vec<&str> = match names {
        Some(list) => list.iter().map(|s| s.as_ref().trim()).collect(),
        None => DEFAULT_PARAMS.to_vec(),
    };
    if names.iter().all(|n| n.is_empty()) {
        return Err(IdentifyError::NoParams {
            valid: param_names(),
        });
    }
    let mut out: Vec<Param> = Vec::new();
    for name in names {
        let Some(p) = Param::of(name) else {
            return Err(IdentifyError::UnknownParam {
                name: name.into(),
                valid: param_names(),
            });
        };
        if out.iter().any(|q| q.name() == p.name()) {
            return Err(IdentifyError::RepeatedParam(name.into()));
        }
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_parse_and_unknown_names_list_the_valid_ones() {
        let p = parse_params::<&str>(None).unwrap();
        assert_eq!(p.len(), DEFAULT_PARAMS.len());
        let p = parse_params(Some(&["servo.kp", " carriage.coulomb"])).unwrap();
        assert_eq!(p[1].name(), "carriage.coulomb");
        let e = parse_params(Some(&["servo.gain"])).unwrap_err();
        assert!(e.to_string().contains("servo.torque_limit"), "{e}");
        assert!(parse_params(Some(&["servo.kp", "servo.kp"])).is_err());
        assert!(parse_params::<&str>(Some(&[])).is_err());
        // A registry parameter that is measured, not fitted.
        assert!(parse_params(Some(&["links.l1"])).is_err());
        // Every fittable name is in the registry.
        for name in FITTABLE {
            assert!(Param::of(name).is_some(), "{name}");
        }
    }

    #[test]
    fn search_boxes_hold_the_ranges_and_a_factor_of_four() {
        let kp = Param::of("servo.kp").unwrap();
        let b = kp.search_box(&Bench::NOMINAL, &BenchRanges::DEFAULT);
        assert_eq!((b.min, b.max), (2.5, 40.0));
        let latency = Param::of("servo.latency").unwrap();
        let b = latency.search_box(&Bench::NOMINAL, &BenchRanges::DEFAULT);
        assert_eq!((b.min, b.max, b.scale), (0.0, 0.05, ga::Scale::Linear));
        let mut dx = Bench::NOMINAL;
        dx.servo.frame = 1e-3;
        assert_eq!(latency.search_box(&dx, &BenchRanges::DEFAULT).max, 0.015);
        let b = Param::of("carriage.static")
            .unwrap()
            .search_box(&Bench::NOMINAL, &BenchRanges::DEFAULT);
        assert_eq!((b.min, b.max), (0.0, 1.0));
        assert_eq!(snap_latency(0.00031), 2.5e-4);
        assert_eq!(snap_latency(-1.0), 0.0);
        // The effects are not fitted by default.
        for (name, _) in EFFECTS {
            assert!(FITTABLE.contains(&name) && !DEFAULT_PARAMS.contains(&name));
        }
        let frame = Param::of("servo.frame").unwrap();
        let mut dx = Bench::NOMINAL;
        dx.servo.frame = 1e-3;
        let b = frame.search_box(&dx, &BenchRanges::DEFAULT);
        assert_eq!((b.min, b.max), (2.5e-4, 0.020));
        assert_eq!(snap_frame(0.00031), 2.5e-4);
        assert_eq!(snap_frame(1e-9), FRAME_STEP);
    }
}
