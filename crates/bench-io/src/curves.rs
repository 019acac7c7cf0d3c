//! Sensor curves: ADC counts ↔ volts, Sharp IR volts ↔ distance, FSR volts ↔ force.
//!
//! Each curve converts both ways. The host needs *volts → quantity*; the mock bench and the
//! board emulator need *quantity → volts → counts* to synthesise readings. Both directions
//! check their input and return a typed [`CurveError`] instead of a NaN.
//!
//! The curves are plain `core` + `libm` code, so they give the same numbers on a host and on a
//! microcontroller. Defaults and their sources are in the crate README.

use serde::{Deserialize, Serialize};

/// Why a sensor value could not be converted.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// The input was NaN or infinite.
    #[error("{quantity} = {value} is not a finite number")]
    NotFinite {
        /// What the input was (with its unit).
        quantity: &'static str,
        /// The input.
        value: f64,
    },
    /// The input is outside the range where the curve is valid.
    #[error("{quantity} = {value} is outside the valid range {min}..={max}")]
    OutOfRange {
        /// What the input was (with its unit).
        quantity: &'static str,
        /// The input.
        value: f64,
        /// The lowest valid input.
        min: f64,
        /// The highest valid input.
        max: f64,
    },
}

impl crate::error::Error for CurveError {
    fn kind(&self) -> crate::ErrorKind {
        crate::ErrorKind::OutOfRange
    }
}

fn finite(quantity: &'static str, value: f64) -> Result<f64, CurveError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CurveError::NotFinite { quantity, value })
    }
}

fn within(quantity: &'static str, value: f64, min: f64, max: f64) -> Result<f64, CurveError> {
    let value = finite(quantity, value)?;
    if value >= min && value <= max {
        Ok(value)
    } else {
        Err(CurveError::OutOfRange {
            quantity,
            value,
            min,
            max,
        })
    }
}

/// The analog-to-digital converter: `volts = counts · reference_volts / 2^bits`.
///
/// That is the AVR convention (an Uno's `analogRead` returns `floor(V · 1024 / Vref)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Adc {
    /// Reference voltage (V). Default 5.0 (Uno, `AREF` = AVcc).
    pub reference_volts: f64,
    /// Resolution (bits). Default 10 (Uno; the Firmata capability response says `ANALOG/10`).
    pub bits: u8,
}

impl Default for Adc {
    fn default() -> Self {
        Self {
            reference_volts: 5.0,
            bits: 10,
        }
    }
}

impl Adc {
    /// `2^bits`, the number of codes (1024 for 10 bits).
    pub fn codes(&self) -> f64 {
        libm::exp2(f64::from(self.bits))
    }

    /// The highest code (`2^bits − 1`), saturated at `u16::MAX`.
    pub fn max_counts(&self) -> u16 {
        let max = self.codes() - 1.0;
        if max >= f64::from(u16::MAX) {
            u16::MAX
        } else {
            max as u16
        }
    }

    /// The voltage a count stands for (the bottom of its bin).
    pub fn volts(&self, counts: u16) -> f64 {
        f64::from(counts) * self.reference_volts / self.codes()
    }

    /// The count an input voltage gives: truncated like the AVR ADC and clamped to
    /// `0..=max_counts()` as the converter saturates. Inputs within 1e-6 LSB below a code
    /// boundary are taken as on it, so [`volts`](Self::volts) → `counts` is the identity.
    pub fn counts(&self, volts: f64) -> Result<u16, CurveError> {
        let volts = finite("ADC input (V)", volts)?;
        let code = libm::floor(volts * self.codes() / self.reference_volts + 1e-6);
        if code <= 0.0 {
            Ok(0)
        } else if code >= f64::from(self.max_counts()) {
            Ok(self.max_counts())
        } else {
            Ok(code as u16)
        }
    }
}

/// The Sharp GP2Y0A21YK / GP2D12 IR distance sensor, as the inverse power fit
/// `d[cm] = coefficient · V^exponent`, valid from `min_cm` to `max_cm`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SharpCurve {
    /// Fit coefficient (cm at 1 V). Default 29.988 (`guillaume-rico/SharpIR` README).
    pub coefficient: f64,
    /// Fit exponent (negative). Default −1.173 (same source).
    pub exponent: f64,
    /// Nearest valid distance (cm). Default 10 (data sheet; the curve folds over below it).
    pub min_cm: f64,
    /// Farthest valid distance (cm). Default 80 (data sheet).
    pub max_cm: f64,
}

impl Default for SharpCurve {
    fn default() -> Self {
        Self {
            coefficient: 29.988,
            exponent: -1.173,
            min_cm: 10.0,
            max_cm: 80.0,
        }
    }
}

impl SharpCurve {
    /// The distance (cm) for an output voltage. Fails unless the voltage is positive and the
    /// distance lands in `min_cm..=max_cm`.
    pub fn distance_cm(&self, volts: f64) -> Result<f64, CurveError> {
        let (v_min, v_max) = self.volts_range();
        let volts = within("Sharp IR output (V)", volts, v_min, v_max)?;
        let d = self.coefficient * libm::pow(volts, self.exponent);
        // Rounding at the ends of the range must not turn a valid voltage into an error.
        Ok(d.clamp(self.min_cm, self.max_cm))
    }

    /// The distance in metres (see [`distance_cm`](Self::distance_cm)).
    pub fn distance_m(&self, volts: f64) -> Result<f64, CurveError> {
        Ok(self.distance_cm(volts)? / 100.0)
    }

    /// The output voltage at a distance (cm): `V = (d / coefficient)^(1 / exponent)`.
    /// Fails outside `min_cm..=max_cm`.
    pub fn volts(&self, distance_cm: f64) -> Result<f64, CurveError> {
        let d = within(
            "Sharp IR distance (cm)",
            distance_cm,
            self.min_cm,
            self.max_cm,
        )?;
        Ok(self.volts_unchecked(d))
    }

    fn volts_unchecked(&self, distance_cm: f64) -> f64 {
        libm::pow(distance_cm / self.coefficient, 1.0 / self.exponent)
    }

    /// The voltages of the range's ends, lowest first (0.43 V at 80 cm to 2.55 V at 10 cm with
    /// the defaults).
    pub fn volts_range(&self) -> (f64, f64) {
        let a = self.volts_unchecked(self.max_cm);
        let b = self.volts_unchecked(self.min_cm);
        if a <= b { (a, b) } else { (b, a) }
    }
}

/// An Interlink FSR 402 in a voltage divider: the FSR from `supply_volts` to the output and
/// `divider_ohms` (R_M) from the output to ground, so
/// `V = supply · R_M / (R_M + R_FSR)` with the power law `R_FSR = r_at_1n_ohms · F^exponent`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FsrCurve {
    /// Divider supply (V). Default 5.0.
    pub supply_volts: f64,
    /// The measuring resistor R_M (Ω). Default 10 000 (Adafruit "Using an FSR"; saturates
    /// above about 10 N — use 1–3 kΩ for body weight).
    pub divider_ohms: f64,
    /// FSR resistance at 1 N (Ω). Default 7 100 (power-law fit to Adafruit's table).
    pub r_at_1n_ohms: f64,
    /// Power-law exponent (negative). Default −0.77 (same fit).
    pub exponent: f64,
    /// Actuation force (N): below it the FSR is open (> 10 MΩ) and the output is 0 V.
    /// Default 0.2 (FSR 400 series data sheet).
    pub actuation_n: f64,
}

impl Default for FsrCurve {
    fn default() -> Self {
        Self {
            supply_volts: 5.0,
            divider_ohms: 10_000.0,
            r_at_1n_ohms: 7_100.0,
            exponent: -0.77,
            actuation_n: 0.2,
        }
    }
}

impl FsrCurve {
    /// The FSR's resistance (Ω) under a force (N); infinite (open) below the actuation force.
    pub fn resistance_ohms(&self, force_n: f64) -> Result<f64, CurveError> {
        let f = within("FSR force (N)", force_n, 0.0, f64::MAX)?;
        if f < self.actuation_n || f == 0.0 {
            Ok(f64::INFINITY)
        } else {
            Ok(self.r_at_1n_ohms * libm::pow(f, self.exponent))
        }
    }

    /// The divider's output voltage under a force (N): 0 V below the actuation force.
    pub fn volts(&self, force_n: f64) -> Result<f64, CurveError> {
        let r = self.resistance_ohms(force_n)?;
        if r.is_infinite() {
            Ok(0.0)
        } else {
            Ok(self.supply_volts * self.divider_ohms / (self.divider_ohms + r))
        }
    }

    /// The force (N) for a divider output voltage: 0 N at 0 V. Fails for voltages below 0 or at
    /// or above the supply (a saturated divider: the force is beyond what R_M can resolve).
    pub fn force_n(&self, volts: f64) -> Result<f64, CurveError> {
        let v = finite("FSR divider output (V)", volts)?;
        let out_of_range = CurveError::OutOfRange {
            quantity: "FSR divider output (V)",
            value: v,
            min: 0.0,
            max: self.supply_volts,
        };
        if v < 0.0 || v >= self.supply_volts {
            return Err(out_of_range);
        }
        if v == 0.0 {
            return Ok(0.0);
        }
        let r = self.divider_ohms * (self.supply_volts / v - 1.0);
        let f = libm::pow(r / self.r_at_1n_ohms, 1.0 / self.exponent);
        if f.is_finite() {
            Ok(f)
        } else {
            Err(out_of_range)
        }
    }
}
