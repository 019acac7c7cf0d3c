//! The bench parameters an identification can fit, looked up in `dynamics`' registry
//! ([`dynamics::BENCH_PARAMS`]), and their search boxes.

use dynamics::{Bench, BenchParam, BenchRanges};
use ga::Bound;

use crate::IdentifyError;

/// Every parameter an identification may fit: those the logs' motion depends on and that a
/// bench's builder cannot simply measure (the links' lengths and masses are measured).
pub const FITTABLE: [&str; 11] = [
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

    /// Sets it in `bench`; the frame snapped to a whole number of internal steps.
    pub fn set(&self, bench: &mut Bench, value: f64) {
        let value = if self.name() == "servo.frame" {
            snap_frame(value)
        } else {
            value
        };
        (self.0.set)(bench, value);
    }

    /// Its search box: the hull of its `[randomize]` range (`ranges`, the start file's table
    /// or `BenchRanges::DEFAULT`: the plausible benches) and `start / FACTOR ..= start ·
    /// FACTOR` (a measured bench may lie outside the plausible ones), log-scaled (each
    /// parameter is a scale: a gain, a friction, a time). A start value of 0 spans from the
    /// nominal value instead. The frame's box starts at one internal step.
    pub fn search_box(&self, start: &Bench, ranges: &BenchRanges) -> Bound {
        let s = self.get(start);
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
        let frame = Param::of("servo.frame").unwrap();
        let mut dx = Bench::NOMINAL;
        dx.servo.frame = 1e-3;
        let b = frame.search_box(&dx, &BenchRanges::DEFAULT);
        assert_eq!((b.min, b.max), (2.5e-4, 0.020));
        assert_eq!(snap_frame(0.00031), 2.5e-4);
        assert_eq!(snap_frame(1e-9), FRAME_STEP);
    }
}
