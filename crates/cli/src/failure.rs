//! How a failure maps to an exit code: 0 success, 1 runtime failure, 2 bad usage or bad input,
//! 130 interrupted (Ctrl-C). A broken pipe (`cpgwalk simulate | head`) counts as success. The
//! bench runtime's set-up errors say themselves whether they are bad input
//! (`bench_host::SetupError::is_bad_input`).

use std::fmt;

/// Bad input: a file that is missing, malformed or holds invalid values, or an unusable
/// option. Exit code 2.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// The run was interrupted by Ctrl-C after saving its state. Exit code 130.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl fmt::Display for Interrupted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// An `anyhow::Error` marked as bad input.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(message.into()))
}

/// The pseudo exit code of a broken pipe: reported as success, printed as nothing.
pub const BROKEN_PIPE: u8 = 0;

/// The exit code for an error.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if cause.is::<BadInput>()
            || cause
                .downcast_ref::<bench_host::SetupError>()
                .is_some_and(bench_host::SetupError::is_bad_input)
        {
            return 2;
        }
        if cause.is::<Interrupted>() {
            return 130;
        }
        if let Some(io) = cause.downcast_ref::<std::io::Error>()
            && io.kind() == std::io::ErrorKind::BrokenPipe
        {
            return BROKEN_PIPE;
        }
    }
    1
}
