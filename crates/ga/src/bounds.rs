//! Gene bounds and the map between a genome and the unit cube.
//!
//! Every operator and every strategy works in the *unit-scaled* space
//! `[0, 1]^n`: a linear gene maps affinely, a log-scale gene maps through its
//! logarithm, so that a mutation of a time constant changes it by a factor
//! rather than by an absolute amount.

use serde::{Deserialize, Serialize};

use crate::GaError;

/// How a gene is spread between its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Uniform between `min` and `max`.
    #[default]
    Linear,
    /// Uniform in `ln(x)` between `ln(min)` and `ln(max)`; needs `0 < min`.
    Log,
}

/// The closed range `[min, max]` of one gene and its scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// How values are spread between `min` and `max`.
    #[serde(default)]
    pub scale: Scale,
}

impl Bound {
    /// A linear-scale bound `[min, max]`.
    #[must_use]
    pub const fn linear(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            scale: Scale::Linear,
        }
    }

    /// A log-scale bound `[min, max]` (needs `0 < min`).
    #[must_use]
    pub const fn log(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            scale: Scale::Log,
        }
    }

    /// Checks this bound, reporting problems as for gene `gene`.
    ///
    /// # Errors
    /// [`GaError::NonFiniteBound`], [`GaError::InvertedBound`] or
    /// [`GaError::NonPositiveLogBound`].
    pub fn validate(&self, gene: usize) -> Result<(), GaError> {
        let (min, max) = (self.min, self.max);
        if !min.is_finite() || !max.is_finite() {
            return Err(GaError::NonFiniteBound { gene, min, max });
        }
        if min > max {
            return Err(GaError::InvertedBound { gene, min, max });
        }
        if self.scale == Scale::Log && min <= 0.0 {
            return Err(GaError::NonPositiveLogBound { gene, min });
        }
        Ok(())
    }

    /// Maps `x` in `[min, max]` to `[0, 1]` (values outside map outside).
    ///
    /// A degenerate bound (`min == max`) maps everything to `0.5`.
    #[must_use]
    pub fn to_unit(&self, x: f64) -> f64 {
        let (lo, hi, v) = match self.scale {
            Scale::Linear => (self.min, self.max, x),
            Scale::Log => (
                libm::log(self.min),
                libm::log(self.max),
                libm::log(x.max(f64::MIN_POSITIVE)),
            ),
        };
        let width = hi - lo;
        if width > 0.0 { (v - lo) / width } else { 0.5 }
    }

    /// Maps `u` in `[0, 1]` back to `[min, max]`, clamping the result into the
    /// bound (so a round trip never leaves it, even by one ulp).
    #[must_use]
    pub fn from_unit(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        let x = match self.scale {
            Scale::Linear => self.min + u * (self.max - self.min),
            Scale::Log => {
                let (lo, hi) = (libm::log(self.min), libm::log(self.max));
                libm::exp(lo + u * (hi - lo))
            }
        };
        x.clamp(self.min, self.max)
    }

    /// Clamps `x` into `[min, max]`.
    #[must_use]
    pub fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.min, self.max)
    }
}

/// Checks a whole set of bounds.
///
/// # Errors
/// [`GaError::EmptyBounds`] if `bounds` is empty, or the first error of
/// [`Bound::validate`].
pub fn validate_bounds(bounds: &[Bound]) -> Result<(), GaError> {
    if bounds.is_empty() {
        return Err(GaError::EmptyBounds);
    }
    bounds
        .iter()
        .enumerate()
        .try_for_each(|(gene, b)| b.validate(gene))
}

/// Maps a genome into the unit cube, writing into `out`.
pub(crate) fn genome_to_unit(bounds: &[Bound], genome: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend(bounds.iter().zip(genome).map(|(b, &x)| b.to_unit(x)));
}

/// Maps a unit-cube point back to a genome inside the bounds.
pub(crate) fn unit_to_genome(bounds: &[Bound], unit: &[f64]) -> Vec<f64> {
    bounds
        .iter()
        .zip(unit)
        .map(|(b, &u)| b.from_unit(u))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_round_trip_is_close() {
        let b = Bound::log(0.01, 10.0);
        for &x in &[0.01, 0.1, 1.0, 3.3, 10.0] {
            let back = b.from_unit(b.to_unit(x));
            assert!((back - x).abs() <= 1e-12 * x, "{x} -> {back}");
        }
        assert!((b.to_unit(0.1) - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_bound_maps_to_centre() {
        let b = Bound::linear(2.0, 2.0);
        assert_eq!(b.to_unit(2.0), 0.5);
        assert_eq!(b.from_unit(0.9), 2.0);
    }
}
