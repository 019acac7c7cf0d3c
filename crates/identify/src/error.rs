//! What can go wrong in an identification, each saying what was wrong and how to fix it.

use std::path::PathBuf;

/// Why an identification cannot run or failed. Every variant but [`Search`](Self::Search) is
/// bad input ([`IdentifyError::is_bad_input`]): a file, a name or a value the caller gave.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// No parameter to fit.
    #[error("give at least one of {valid}")]
    NoParams {
        /// The parameters that can be fitted.
        valid: String,
    },
    /// A parameter name that is not fittable.
    #[error("unknown parameter {name:?}; the parameters identify can fit are {valid}")]
    UnknownParam {
        /// The name given.
        name: String,
        /// The parameters that can be fitted.
        valid: String,
    },
    /// A parameter named twice.
    #[error("{0} is listed twice")]
    RepeatedParam(String),
    /// An evaluation budget outside `1..=MAX_EVALUATIONS`.
    #[error("{0}: give 1 to {max}", max = crate::MAX_EVALUATIONS)]
    Evaluations(u64),
    /// No log to fit.
    #[error("give at least one log to fit")]
    NoLogs,
    /// More logs than [`MAX_LOGS`](crate::MAX_LOGS).
    #[error("{0} logs: at most {max} (fitted and held out together)", max = crate::MAX_LOGS)]
    TooManyLogs(usize),
    /// Logs that together are longer than [`MAX_REPLAY_S`](crate::MAX_REPLAY_S).
    #[error(
        "the logs span {0:.0} s: at most {max} s (every evaluation replays them all)",
        max = crate::MAX_REPLAY_S
    )]
    TooLong(f64),
    /// A log file that cannot be read at all.
    #[error("cannot read the log {}: {source}", path.display())]
    ReadLog {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A log that is not a usable bench log.
    #[error("{}: {message}", path.display())]
    BadLog {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Logs of different benches.
    #[error(
        "the logs are of different benches: {} is {first}, {} is {other} (fit one bench at a time)",
        first_path.display(),
        other_path.display()
    )]
    MixedBenches {
        /// The first fitted log.
        first_path: PathBuf,
        /// Its protocol.
        first: &'static str,
        /// A log of another protocol.
        other_path: PathBuf,
        /// That protocol.
        other: &'static str,
    },
    /// The start bench (or the fitted one) cannot replay a log.
    #[error("{0}")]
    Replay(String),
    /// The optimiser failed (not the input's fault).
    #[error("CMA-ES: {0}")]
    Search(String),
}

impl IdentifyError {
    /// Whether the error is the caller's input (a command line exits 2 on it).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Self::Search(_))
    }
}
