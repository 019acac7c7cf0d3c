//! Typed errors for invalid neuron parameters.

use core::fmt;

/// Which Rowat-Selverston parameter an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NeuronParam {
    /// `A_f`, the amplitude scale of the fast current.
    AF,
    /// `tau_s`, the slow time constant (s).
    TauS,
    /// `tau_m`, the membrane time constant (s).
    TauM,
    /// `sigma_f`, the fast conductance.
    SigmaF,
    /// `sigma_s`, the slow conductance.
    SigmaS,
}

impl NeuronParam {
    /// The parameter's name as it is written in gait files (`"A_f"`, `"tau_s"`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Self::AF => "A_f",
            Self::TauS => "tau_s",
            Self::TauM => "tau_m",
            Self::SigmaF => "sigma_f",
            Self::SigmaS => "sigma_s",
        }
    }
}

impl fmt::Display for NeuronParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A Rowat-Selverston parameter that cannot be simulated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The value is NaN or infinite.
    #[error("{param} = {value} is not a finite number; give a finite value")]
    NotFinite {
        /// The offending parameter.
        param: NeuronParam,
        /// Its value.
        value: f64,
    },
    /// The value must be strictly positive (time constants and `A_f`).
    #[error("{param} = {value} must be > 0 (it divides the dynamics); give a positive value")]
    NotPositive {
        /// The offending parameter.
        param: NeuronParam,
        /// Its value.
        value: f64,
    },
}
