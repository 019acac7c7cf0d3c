//! The CLI's side of its files: `say!`, the input size caps, and the errors of atomic
//! writes (`bench_host::files`) and of the run directory's claim (`bench_host::run_dir`) as
//! the CLI reports them.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

use anyhow::Result;

use crate::failure::bad_input;

/// The most bytes a gait file, configuration or calibration may have (16 MiB; they are
/// kilobytes): a larger file, or an endless one such as `/dev/zero`, is refused before it
/// fills memory.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The most bytes a checkpoint may have (1 GiB: a population of `ga::MAX_POPULATION` with
/// its statistics is about 30 MB).
pub const MAX_CHECKPOINT_BYTES: u64 = 1 << 30;

/// The most bytes an MCAP rollout log may have for `inspect` (1 GiB: a rollout of the
/// longest allowed duration, `gait::limits::MAX_STEPS` samples, is a few hundred MB).
pub const MAX_LOG_BYTES: u64 = 1 << 30;

pub use bench_host::files::{read_bytes_capped, read_capped};

/// Writes `path` atomically with whatever `fill` writes into the buffered temp file
/// (`bench_host::files::write_atomic`: a device such as `/dev/null` is written in place).
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<()>,
{
    // `fill`'s own error is kept whole (its context chain), the file's gets the path.
    let mut failed: Option<anyhow::Error> = None;
    let written = bench_host::files::write_atomic(path, |w| {
        fill(w).map_err(|e| {
            let shown = io::Error::other(format!("{e:#}"));
            failed = Some(e);
            shown
        })
    });
    match (written, failed) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(e)) => Err(e.context(format!("writing {}", path.display()))),
        (Err(e), None) => Err(e.into()),
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(bench_host::files::write_bytes_atomic(path, bytes)?)
}

/// `println!` that never panics: a line to stdout, whose failure (a closed pipe, as in
/// `cpgwalk inspect FILE | head`) is the `io::Error` returned, which `main` reports as
/// success for a broken pipe (`failure::exit_code`).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use say;

/// The command line as the provenance records keep it: each argument as text, a non-UTF-8
/// one (a path) with its invalid bytes replaced by U+FFFD.
pub fn command_line() -> Vec<String> {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect()
}

pub use bench_host::files::same_file;

/// Refuses an output path that is the same file as an input: each pair is the flag and the
/// path, for the message.
pub fn refuse_overwriting_inputs(
    outputs: &[(&str, &Path)],
    inputs: &[(&str, &Path)],
) -> Result<()> {
    for (out_flag, out) in outputs {
        for (in_flag, input) in inputs {
            if same_file(out, input) {
                return Err(bad_input(format!(
                    "{out_flag} {} is the same file as {in_flag} {}: writing it would destroy \
                     the input; choose another {out_flag}",
                    out.display(),
                    input.display()
                )));
            }
        }
    }
    Ok(())
}

pub use bench_host::run_dir::{Claim, RunDir, utc_timestamp};

/// A run-directory error as the CLI reports it: bad input (exit 2) when the directory asked
/// for is the problem.
fn run_dir_error(e: bench_host::run_dir::RunDirError) -> anyhow::Error {
    if e.is_bad_input() {
        bad_input(e.to_string())
    } else {
        e.into()
    }
}

/// Creates `dir` (and parents) and checks a file can be written in it
/// (`bench_host::run_dir::prepare_dir`).
pub fn prepare_dir(dir: &Path) -> Result<()> {
    bench_host::run_dir::prepare_dir(dir).map_err(run_dir_error)
}

/// Creates (if needed) and locks `dir` for a run, as `claim` says
/// (`bench_host::run_dir::claim_run_dir`); its errors are bad input naming `flag` and `dir`.
pub fn claim_run_dir(dir: &Path, flag: &str, claim: Claim) -> Result<RunDir> {
    bench_host::run_dir::claim_run_dir(dir, flag, claim).map_err(run_dir_error)
}
