//! The gait file (JSON): a genome, the settings it was evolved and is simulated with, and
//! optionally its costs and where it came from.
//!
//! ```json
//! {
//!   "genome": {
//!     "hip":  {"A": 0.9, "A_f": 0.35, "tau_s": 0.6, "tau_m": 0.12, "sigma_f": 1.6, "sigma_s": 4.0},
//!     "knee": {"A": 1.2, "A_f": 0.45, "tau_s": 0.5, "tau_m": 0.1,  "sigma_f": 2.2, "sigma_s": 6.0}
//!   },
//!   "settings": {"duration": 10.0, "dt": 0.001}
//! }
//! ```
//! Missing settings take their defaults; unknown keys, non-finite numbers and invalid
//! parameters are errors that name the field. This module parses and prints; reading and
//! writing files is the caller's (the CLI and the Python package).

use std::string::String;
use std::vec::Vec;

use crate::costs::Costs;
use crate::error::GaitError;
use crate::genome::Genome;
use crate::rollout::Simulator;
use crate::settings::Settings;

/// Where a gait came from. Every field is optional.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Provenance {
    /// The cpgwalk version that wrote the file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpgwalk_version: Option<String>,
    /// The optimiser's seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Generations run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generations: Option<u64>,
    /// Evaluations made.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluations: Option<u64>,
    /// The cost minimised (`"j1"` or `"j2"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<String>,
    /// Whether the constraints `theta2 > 0`, `theta3 > 0` were imposed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraints: Option<bool>,
    /// The optimiser (`"ga"`, `"cmaes"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strategy: Option<String>,
    /// The command line that made the file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command: Option<Vec<String>>,
    /// When it was made, seconds since the UNIX epoch.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub created_unix: Option<u64>,
}

/// A gait file's contents.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitFile {
    /// The 12 CPG parameters.
    pub genome: Genome,
    /// The simulation settings (defaults where missing).
    #[serde(default)]
    pub settings: Settings,
    /// The costs recorded when the file was written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub costs: Option<Costs>,
    /// Where the gait came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// A gait file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Not valid JSON, or not the gait file's shape (unknown key, missing gene, wrong type).
    #[error("line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser found.
        message: String,
    },
    /// Well-formed, but a value cannot be simulated.
    #[error(transparent)]
    Invalid(#[from] GaitError),
}

impl From<serde_json::Error> for FileError {
    fn from(e: serde_json::Error) -> Self {
        use std::string::ToString;
        // serde_json appends " at line L column C" to its message; keep just the message.
        let full = e.to_string();
        let message = match full.rfind(" at line ") {
            Some(i) => full[..i].to_string(),
            None => full,
        };
        FileError::Json {
            line: e.line(),
            column: e.column(),
            message,
        }
    }
}

impl GaitFile {
    /// A file holding just a genome and settings.
    pub fn new(genome: Genome, settings: Settings) -> Self {
        Self {
            genome,
            settings,
            costs: None,
            provenance: None,
        }
    }

    /// Parses and validates a gait file (the genome and settings must be simulable).
    ///
    /// ```
    /// let text = r#"{"genome": {
    ///   "hip":  {"A": 0.9, "A_f": 0.35, "tau_s": 0.6, "tau_m": 0.12, "sigma_f": 1.6, "sigma_s": 4.0},
    ///   "knee": {"A": 1.2, "A_f": 0.45, "tau_s": 0.5, "tau_m": 0.0, "sigma_f": 2.2, "sigma_s": 6.0}}}"#;
    /// let err = gait::file::GaitFile::from_json(text).unwrap_err();
    /// assert!(err.to_string().starts_with("genome.knee.tau_m = 0 must be > 0"), "{err}");
    /// ```
    ///
    /// # Errors
    /// [`FileError::Json`] with the position for syntax and shape errors, [`FileError::Invalid`]
    /// naming the field for values the simulator cannot use.
    pub fn from_json(text: &str) -> Result<Self, FileError> {
        let file: GaitFile = serde_json::from_str(text)?;
        file.simulator()?;
        Ok(file)
    }

    /// The simulator for the file's settings, after checking the genome is simulable.
    ///
    /// # Errors
    /// The first invalid setting or gene.
    pub fn simulator(&self) -> Result<Simulator, GaitError> {
        let sim = Simulator::new(self.settings)?;
        sim.cpg(&self.genome)?;
        Ok(sim)
    }

    /// The file as pretty-printed JSON (with a trailing newline).
    pub fn to_json(&self) -> String {
        // Serialising plain structs of numbers and strings to a String cannot fail except on
        // non-finite floats, which serde_json writes as `null`.
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }
}
