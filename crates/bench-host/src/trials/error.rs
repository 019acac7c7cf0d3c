//! What can stop a trial or a trial session, typed.

use std::path::PathBuf;

use bench_io::reset::ResetError;

/// Why a health check failed: what the bench's readings showed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HealthError {
    /// No reading came fresh from the device in the check's half second.
    #[error("no fresh sensor data in 0.5 s ({last})")]
    NoFreshData {
        /// The last reading's problem.
        last: String,
    },
    /// Every foot force sensor read saturated or invalid.
    #[error("every foot sensor reads saturated or invalid")]
    FootSensors,
    /// Too few valid IR readings.
    #[error("the IR sensor gave {valid} valid readings of {of} ({last})")]
    Ir {
        /// Valid readings.
        valid: usize,
        /// Readings taken.
        of: usize,
        /// The last reading's problem.
        last: String,
    },
    /// The servos report angles that are not numbers.
    #[error("the servos report angles hip {hip} rad, knee {knee} rad")]
    Angles {
        /// The hip's reported angle (rad).
        hip: f64,
        /// The knee's reported angle (rad).
        knee: f64,
    },
    /// The carriage has not come to rest.
    #[error("the carriage is still moving (at {x_m:.3} m)")]
    Moving {
        /// Where it was (m, IR).
        x_m: f64,
    },
}

impl HealthError {
    /// Whether the IR sensor is what failed (the carriage may be out of its sight).
    pub fn is_ir(&self) -> bool {
        matches!(self, Self::Ir { .. })
    }
}

/// What stopped a trial session.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// Ctrl-C (the session's interrupt counter, [`crate::trials::BenchTrials::interrupts`]); the
    /// leg was made safe.
    #[error("interrupted (Ctrl-C) {0}")]
    Interrupted(String),
    /// The bench failed its health check on every attempt.
    #[error(
        "the bench failed its health check {attempts} times ({why}): check the servos' power, \
         the sensors' wiring and the cable to {device}, then resume"
    )]
    Unhealthy {
        /// Attempts made.
        attempts: u32,
        /// The last check's failure.
        why: HealthError,
        /// The device's name.
        device: String,
    },
    /// Where the carriage starts leaves no room for a trial.
    #[error("before the first trial: {0}")]
    Start(ResetError),
    /// The automatic reset could not plan a move.
    #[error("the automatic reset: {0}")]
    ResetPlan(ResetError),
    /// The automatic reset ran out of attempts.
    #[error(
        "the automatic reset could not bring the carriage back in {attempts} attempts: it is at \
         {x_m:.3} m, its start {home_m:.3} m, the tolerance {:.0} mm; push it back by hand and \
         resume (or use the operator reset)",
        tolerance_m * 1e3
    )]
    ResetFailed {
        /// Attempts made.
        attempts: u32,
        /// Where the carriage is (m, IR).
        x_m: f64,
        /// Where it should be (m, IR).
        home_m: f64,
        /// How close it had to come (m).
        tolerance_m: f64,
    },
    /// The operator reset has no operator to ask.
    #[error(
        "the operator reset needs an operator: give the session one, or use the automatic reset"
    )]
    NoOperator,
    /// A value given to the session is not valid (a caller's mistake).
    #[error("{0}")]
    Invalid(String),
    /// A resumed session was asked for another gait than the one its recorded trial ran.
    #[error(
        "trial {index} ran other genes than these: replay the recorded trials in their order \
         (the same optimiser and seed), or start a new session"
    )]
    Diverged {
        /// The trial's index.
        index: u64,
    },
    /// A file of the session could not be read or written.
    #[error("{}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// A trial's or a reset's log could not be written.
    #[error("the log {}: {message}", path.display())]
    Log {
        /// The log file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A session file (checkpoint, `trials.csv`) is not what this session wrote.
    #[error("{}: {message}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

impl TrialError {
    /// Whether the error is bad input (a flag, a file), not a fault of the bench.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Invalid(_) | Self::Corrupt { .. } | Self::Diverged { .. }
        )
    }
}
