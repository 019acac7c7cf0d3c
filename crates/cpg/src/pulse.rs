//! The pulse train that drives a CPG: `A` for the first `width` of every `period`, else 0.

/// A pulse train `I_inj(t) = amplitude` while `(t mod period) < width`, else 0, with its edges
/// counted in whole integration steps so no step is misclassified by float rounding.
///
/// ```
/// use cpg::PulseTrain;
/// // 1 s period, 0.1 s width at dt = 1 ms.
/// let pulse = PulseTrain::from_seconds(0.8, 1.0, 0.1, 1e-3)?;
/// assert_eq!(pulse.level(0), 0.8);
/// assert_eq!(pulse.level(99), 0.8);
/// assert_eq!(pulse.level(100), 0.0);
/// assert_eq!(pulse.level(1000), 0.8);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PulseTrain {
    amplitude: f64,
    period_steps: u64,
    width_steps: u64,
}

/// A pulse train whose timing cannot be counted in whole steps.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PulseError {
    /// The amplitude is NaN or infinite.
    #[error("pulse amplitude {0} is not a finite number")]
    AmplitudeNotFinite(f64),
    /// `dt` is not a positive finite number.
    #[error("time step dt = {0} s must be a positive finite number")]
    BadStep(f64),
    /// The period is not a positive whole number of steps.
    #[error(
        "pulse period {period} s is not a positive whole number of steps of {dt} s; \
         choose a period that is a multiple of dt"
    )]
    PeriodNotWhole {
        /// The requested period (s).
        period: f64,
        /// The time step (s).
        dt: f64,
    },
    /// The width is not a whole number of steps in `0..=period`.
    #[error(
        "pulse width {width} s is not a whole number of steps of {dt} s between 0 and the \
         period; choose a width that is a multiple of dt and at most the period"
    )]
    WidthNotWhole {
        /// The requested width (s).
        width: f64,
        /// The time step (s).
        dt: f64,
    },
}

/// `seconds / dt` as a whole step count, if it is one to within 1e-9 relative (and at most
/// 9e15, so the count is exact).
///
/// ```
/// assert_eq!(cpg::whole_steps(0.1, 1e-3), Some(100));
/// assert_eq!(cpg::whole_steps(0.1005, 1e-3), None);
/// ```
pub fn whole_steps(seconds: f64, dt: f64) -> Option<u64> {
    let ratio = seconds / dt;
    let rounded = libm::round(ratio);
    let close = libm::fabs(ratio - rounded) <= 1e-9 * libm::fmax(1.0, rounded);
    // 2^53 keeps the count exact in an f64 and in range for u64.
    (ratio.is_finite() && close && (0.0..=9.0e15).contains(&rounded)).then_some(rounded as u64)
}

impl PulseTrain {
    /// A pulse train from its timing in steps. `width_steps` is clamped to `period_steps`;
    /// a `period_steps` of 0 is treated as 1.
    pub fn from_steps(amplitude: f64, period_steps: u64, width_steps: u64) -> Self {
        let period_steps = period_steps.max(1);
        Self {
            amplitude,
            period_steps,
            width_steps: width_steps.min(period_steps),
        }
    }

    /// A pulse train from its timing in seconds at step `dt`.
    ///
    /// # Errors
    /// When the amplitude is not finite, or `period` and `width` are not whole numbers of
    /// steps (`0 < period`, `0 <= width <= period`).
    pub fn from_seconds(
        amplitude: f64,
        period: f64,
        width: f64,
        dt: f64,
    ) -> Result<Self, PulseError> {
        if !amplitude.is_finite() {
            return Err(PulseError::AmplitudeNotFinite(amplitude));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PulseError::BadStep(dt));
        }
        let period_steps = whole_steps(period, dt)
            .filter(|&n| n > 0)
            .ok_or(PulseError::PeriodNotWhole { period, dt })?;
        let width_steps = whole_steps(width, dt)
            .filter(|&n| n <= period_steps)
            .ok_or(PulseError::WidthNotWhole { width, dt })?;
        Ok(Self::from_steps(amplitude, period_steps, width_steps))
    }

    /// The same timing with another amplitude.
    pub fn with_amplitude(self, amplitude: f64) -> Self {
        Self { amplitude, ..self }
    }

    /// The amplitude `A`.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The period in steps.
    pub fn period_steps(&self) -> u64 {
        self.period_steps
    }

    /// The width in steps.
    pub fn width_steps(&self) -> u64 {
        self.width_steps
    }

    /// Whether the pulse is high during step `step` (the step from `t = step dt`).
    #[inline(always)]
    pub fn is_high(&self, step: u64) -> bool {
        step % self.period_steps < self.width_steps
    }

    /// The injected current during step `step`: the amplitude while high, else 0.
    #[inline(always)]
    pub fn level(&self, step: u64) -> f64 {
        if self.is_high(step) {
            self.amplitude
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_timing_counts_exact_steps() {
        let p = PulseTrain::from_seconds(1.0, 1.0, 0.1, 1e-3).unwrap();
        assert_eq!((p.period_steps(), p.width_steps()), (1000, 100));
        let high = (0..10_000).filter(|&k| p.is_high(k)).count();
        assert_eq!(high, 1000);
    }

    #[test]
    fn rejects_timing_off_the_step_grid() {
        assert!(matches!(
            PulseTrain::from_seconds(1.0, 1.0005, 0.1, 1e-3),
            Err(PulseError::PeriodNotWhole { .. })
        ));
        assert!(matches!(
            PulseTrain::from_seconds(1.0, 1.0, 1.5, 1e-3),
            Err(PulseError::WidthNotWhole { .. })
        ));
        assert!(matches!(
            PulseTrain::from_seconds(1.0, 0.0, 0.0, 1e-3),
            Err(PulseError::PeriodNotWhole { .. })
        ));
        assert!(matches!(
            PulseTrain::from_seconds(f64::NAN, 1.0, 0.1, 1e-3),
            Err(PulseError::AmplitudeNotFinite(_))
        ));
        assert!(matches!(
            PulseTrain::from_seconds(1.0, 1.0, 0.1, 0.0),
            Err(PulseError::BadStep(_))
        ));
    }
}
