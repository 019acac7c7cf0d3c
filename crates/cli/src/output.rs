//! The output directory and atomic file writes (a temp file in the same directory, flushed,
//! then renamed), so no reader ever sees a half-written file.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result};

use crate::failure::bad_input;

/// Creates `dir` (and parents) and checks a file can be written in it.
pub fn prepare_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).map_err(|e| {
        bad_input(format!(
            "cannot create output directory {}: {e}",
            dir.display()
        ))
    })?;
    let probe = dir.join(format!(".cpgwalk-write-test-{}", std::process::id()));
    File::create(&probe)
        .and_then(|_| fs::remove_file(&probe))
        .map_err(|e| {
            bad_input(format!(
                "output directory {} is not writable: {e}",
                dir.display()
            ))
        })?;
    Ok(())
}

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

/// Whether `a` and `b` name the same file: the same path, or the same device and inode of an
/// existing file (so links and different spellings of one path count).
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if a == b {
        return true;
    }
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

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

/// The files a run leaves in its output directory (`evolve`, and `evolve --device`'s
/// trials): one of them found there means the directory holds another run.
const RUN_FILES: [&str; 8] = [
    "checkpoint.json",
    "trials-checkpoint.json",
    "config.toml",
    "history.csv",
    "best.json",
    "pareto.csv",
    "trials.csv",
    "trials",
];

/// The lock file a run holds in its output directory for its lifetime.
pub const LOCK_FILE: &str = ".cpgwalk.lock";

/// How a run takes its output directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claim {
    /// A new run: the directory must not hold another run's files (`--out`).
    New,
    /// A new run over an earlier one, whose files it overwrites (`--out` with `--force`).
    Overwrite,
    /// The run in the directory, continued (`--resume`).
    Resume,
}

/// The output directory of a running run, locked until this is dropped (an exclusive
/// `flock` on [`LOCK_FILE`], which the kernel releases when the process ends, so a lock left
/// by a killed run is free again at once).
#[derive(Debug)]
pub struct RunDir {
    _lock: File,
}

/// Creates (if needed) and locks `dir` for a run, as `claim` says; on resume, removes the
/// temporary files an interrupted run's atomic writes left (`.NAME.tmp-PID`).
///
/// # Errors
/// Bad input naming `flag` and `dir`: another running process holds the lock, or (for
/// [`Claim::New`]) the directory holds another run's files.
pub fn claim_run_dir(dir: &Path, flag: &str, claim: Claim) -> Result<RunDir> {
    prepare_dir(dir)?;
    let path = dir.join(LOCK_FILE);
    let mut lock = File::options()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| {
            bad_input(format!(
                "{flag} {}: cannot create its lock file {}: {e}",
                dir.display(),
                path.display()
            ))
        })?;
    match lock.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            let holder = fs::read_to_string(&path).unwrap_or_default();
            let holder = holder.trim();
            return Err(bad_input(format!(
                "{flag} {}: another run{} is writing into it (it holds {}); wait for it to end \
                 or choose another {flag}",
                dir.display(),
                if holder.is_empty() {
                    String::new()
                } else {
                    format!(" (process {holder})")
                },
                path.display()
            )));
        }
        Err(fs::TryLockError::Error(e)) => {
            return Err(bad_input(format!(
                "{flag} {}: cannot lock {}: {e}",
                dir.display(),
                path.display()
            )));
        }
    }
    if claim == Claim::New
        && let Some(found) = RUN_FILES.iter().map(|f| dir.join(f)).find(|f| f.exists())
    {
        return Err(bad_input(format!(
            "{flag} {} holds another run ({} exists): continue it with --resume {}, choose \
             another {flag}, or pass --force to overwrite it",
            dir.display(),
            found.display(),
            dir.display()
        )));
    }
    lock.set_len(0)
        .and_then(|()| writeln!(lock, "{}", std::process::id()))
        .with_context(|| format!("cannot write {}", path.display()))?;
    if claim == Claim::Resume {
        remove_stale_temp_files(dir)?;
    }
    Ok(RunDir { _lock: lock })
}

/// Removes the temporary files of atomic writes ([`write_atomic`]) that a killed run left in
/// `dir` and `dir/trials`; only the lock's holder calls this, so none is being written.
fn remove_stale_temp_files(dir: &Path) -> Result<()> {
    for d in [dir.to_path_buf(), dir.join("trials")] {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') && name.contains(".tmp-") && entry.path().is_file() {
                fs::remove_file(entry.path())
                    .with_context(|| format!("cannot remove {}", entry.path().display()))?;
            }
        }
    }
    Ok(())
}

/// The current UTC time as `YYYYMMDDTHHMMSSZ`, for default run directory names.
pub fn utc_timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The proleptic Gregorian date of a day count since 1970-01-01.
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_dir_is_refused_while_locked_and_its_stale_temp_files_go_on_resume() {
        let dir = std::env::temp_dir().join(format!("cpgwalk-claim-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let held = claim_run_dir(&dir, "--out", Claim::New).unwrap();
        let e = claim_run_dir(&dir, "--out", Claim::Overwrite).unwrap_err();
        assert!(format!("{e}").contains("another run"), "{e}");
        assert!(
            format!("{e}").contains(&std::process::id().to_string()),
            "{e}"
        );
        drop(held);
        fs::write(dir.join("history.csv"), "gen\n").unwrap();
        let e = claim_run_dir(&dir, "--out", Claim::New).unwrap_err();
        assert!(format!("{e}").contains("history.csv exists"), "{e}");
        let stale = dir.join(".history.csv.tmp-12345");
        fs::write(&stale, "half").unwrap();
        drop(claim_run_dir(&dir, "--out", Claim::Overwrite).unwrap());
        assert!(stale.exists(), "only a resume cleans");
        drop(claim_run_dir(&dir, "--resume", Claim::Resume).unwrap());
        assert!(!stale.exists());
        assert!(dir.join("history.csv").exists());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn civil_dates() {
        assert_eq!(super::civil_from_days(0), (1970, 1, 1));
        assert_eq!(super::civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(super::civil_from_days(20_800), (2026, 12, 13));
        assert_eq!(super::civil_from_days(11_016), (2000, 2, 29));
    }
}
