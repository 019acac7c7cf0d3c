//! The run checkpoint (`checkpoint.json`): the one definition the CLI's `evolve` and Python's
//! `Optimizer` both write and resume from, so a run can move between the two.

use std::string::{String, ToString};
use std::vec::Vec;

use crate::problem::{ConfigError, EvolveConfig};

/// What `checkpoint.json` holds: the seed, the command line, the configuration and the
/// optimiser's whole state, enough to continue the run exactly.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunCheckpoint {
    /// The cpgwalk version that wrote it.
    pub cpgwalk_version: String,
    /// The run's seed.
    pub seed: u64,
    /// The command line that started the run (empty from Python).
    pub command: Vec<String>,
    /// The configuration.
    pub config: EvolveConfig,
    /// The optimiser's state.
    pub optimizer: ga::Checkpoint,
}

/// A resumable run: a checkpoint that passed [`RunCheckpoint::validate`].
#[derive(Debug, Clone)]
pub struct ResumedRun {
    /// The run's seed.
    pub seed: u64,
    /// The configuration, within every limit.
    pub config: EvolveConfig,
    /// The optimiser, consistent with the configuration.
    pub strategy: ga::AnyStrategy,
}

impl RunCheckpoint {
    /// A checkpoint of `strategy` in the run `config`, written by this version.
    pub fn new(
        seed: u64,
        command: Vec<String>,
        config: EvolveConfig,
        strategy: ga::AnyStrategy,
    ) -> Self {
        Self {
            cpgwalk_version: env!("CARGO_PKG_VERSION").into(),
            seed,
            command,
            config,
            optimizer: ga::Checkpoint {
                format: ga::CHECKPOINT_FORMAT,
                strategy,
            },
        }
    }

    /// The checkpoint as JSON (floats round-trip to the bit).
    ///
    /// # Errors
    /// [`ConfigError::CheckpointJson`] if serialisation fails (a non-finite float in the
    /// configuration, which validation excludes).
    pub fn to_json(&self) -> Result<String, ConfigError> {
        serde_json::to_string(self).map_err(|e| ConfigError::CheckpointJson(e.to_string()))
    }

    /// Parses a checkpoint's JSON; nothing is validated yet (the caller may still change the
    /// configuration, e.g. extend `stop.max_generations`, before [`RunCheckpoint::validate`]).
    ///
    /// # Errors
    /// [`ConfigError::CheckpointJson`]: not JSON, or not a checkpoint's shape.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        serde_json::from_str(text).map_err(|e| ConfigError::CheckpointJson(e.to_string()))
    }

    /// The run a checkpoint's JSON resumes: parsed, its generation limit set to `generations`
    /// if given (a run continued further), then validated ([`RunCheckpoint::validate`]).
    ///
    /// # Errors
    /// A [`ConfigError`] naming what is wrong.
    pub fn resume(text: &str, generations: Option<u64>) -> Result<ResumedRun, ConfigError> {
        let mut state = Self::from_json(text)?;
        if let Some(g) = generations {
            state.config.stop.max_generations = Some(g);
        }
        state.validate()
    }

    /// Validates the checkpoint exactly as a fresh run: its configuration within every
    /// limit ([`EvolveConfig::validate`]), the optimiser's state consistent and belonging to
    /// that configuration ([`EvolveConfig::validate_strategy`]).
    ///
    /// # Errors
    /// A [`ConfigError`] naming what is wrong.
    pub fn validate(self) -> Result<ResumedRun, ConfigError> {
        self.config.validate()?;
        let strategy = self
            .optimizer
            .into_strategy()
            .map_err(ConfigError::Strategy)?;
        self.config.validate_strategy(&strategy)?;
        Ok(ResumedRun {
            seed: self.seed,
            config: self.config,
            strategy,
        })
    }
}
