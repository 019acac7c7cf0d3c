//! A run's output directory: created, checked writable, and locked for the run's lifetime
//! (`evolve`, `evolve --device`, `repertoire`), with the default name of a new one.
//!
//! The lock is an exclusive `flock` on [`LOCK_FILE`], which the kernel releases when the
//! process ends, so a lock left by a killed run is free again at once. A resumed run removes
//! the temporary files that the killed run's atomic writes ([`crate::files::write_atomic`])
//! left behind.

use std::fs::{self, File};
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};

/// The files a run leaves in its output directory (`evolve`, and `evolve --device`'s
/// trials): one of them found there means the directory holds another run.
pub const RUN_FILES: [&str; 8] = [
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

impl Claim {
    /// A new run's claim: over an earlier run's files with `force`, else [`Claim::New`].
    pub fn fresh(force: bool) -> Self {
        if force { Self::Overwrite } else { Self::New }
    }
}

/// Why a directory cannot be a run's output directory. `flag` is the option (or keyword)
/// that named it, for the message.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// The directory cannot be created.
    #[error("cannot create output directory {}: {source}", dir.display())]
    Create {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// No file can be written in it.
    #[error("output directory {} is not writable: {source}", dir.display())]
    NotWritable {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// Its lock file cannot be created or locked.
    #[error("{flag} {}: cannot {what} {}: {source}", dir.display(), lock.display())]
    Lock {
        /// The option that named the directory.
        flag: String,
        /// The directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// `"create its lock file"` or `"lock"`.
        what: &'static str,
        /// Why.
        source: io::Error,
    },
    /// Another running process holds the lock.
    #[error(
        "{flag} {}: another run{} is writing into it (it holds {}); wait for it to end or \
         choose another {flag}",
        dir.display(),
        holder.as_ref().map(|p| format!(" (process {p})")).unwrap_or_default(),
        lock.display()
    )]
    Locked {
        /// The option that named the directory.
        flag: String,
        /// The directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// The holder's process id, as its lock file says.
        holder: Option<String>,
    },
    /// A new run's directory holds another run's files.
    #[error(
        "{flag} {} holds another run ({} exists): continue it with --resume {}, choose \
         another {flag}, or pass --force to overwrite it",
        dir.display(),
        found.display(),
        dir.display()
    )]
    HoldsAnotherRun {
        /// The option that named the directory.
        flag: String,
        /// The directory.
        dir: PathBuf,
        /// The first of [`RUN_FILES`] found there.
        found: PathBuf,
    },
    /// The lock file cannot be written, or a stale temp file removed (not the input's fault).
    #[error("cannot {what} {}: {source}", path.display())]
    Io {
        /// `"write"` or `"remove"`.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
}

impl RunDirError {
    /// Whether the directory asked for is the problem (bad input), not the machine.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Self::Io { .. })
    }
}

/// Creates `dir` (and parents) and checks a file can be written in it.
///
/// # Errors
/// [`RunDirError::Create`] or [`RunDirError::NotWritable`].
pub fn prepare_dir(dir: &Path) -> Result<(), RunDirError> {
    fs::create_dir_all(dir).map_err(|source| RunDirError::Create {
        dir: dir.to_path_buf(),
        source,
    })?;
    let probe = dir.join(format!(".cpgwalk-write-test-{}", std::process::id()));
    File::create(&probe)
        .and_then(|_| fs::remove_file(&probe))
        .map_err(|source| RunDirError::NotWritable {
            dir: dir.to_path_buf(),
            source,
        })
}

/// The output directory of a running run, locked until this is dropped.
#[derive(Debug)]
pub struct RunDir {
    _lock: File,
}

/// Creates (if needed) and locks `dir` for a run, as `claim` says; on resume, removes the
/// temporary files an interrupted run's atomic writes left (`.NAME.tmp-PID`).
///
/// # Errors
/// A [`RunDirError`] naming `flag` and `dir`: another running process holds the lock, or (for
/// [`Claim::New`]) the directory holds another run's files.
pub fn claim_run_dir(dir: &Path, flag: &str, claim: Claim) -> Result<RunDir, RunDirError> {
    prepare_dir(dir)?;
    let path = dir.join(LOCK_FILE);
    let lock_error = |what, source| RunDirError::Lock {
        flag: flag.to_owned(),
        dir: dir.to_path_buf(),
        lock: path.clone(),
        what,
        source,
    };
    let mut lock = File::options()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| lock_error("create its lock file", e))?;
    match lock.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            let holder = fs::read_to_string(&path).unwrap_or_default();
            let holder = holder.trim();
            return Err(RunDirError::Locked {
                flag: flag.to_owned(),
                dir: dir.to_path_buf(),
                lock: path.clone(),
                holder: (!holder.is_empty()).then(|| holder.to_owned()),
            });
        }
        Err(fs::TryLockError::Error(e)) => return Err(lock_error("lock", e)),
    }
    if claim == Claim::New
        && let Some(found) = RUN_FILES.iter().map(|f| dir.join(f)).find(|f| f.exists())
    {
        return Err(RunDirError::HoldsAnotherRun {
            flag: flag.to_owned(),
            dir: dir.to_path_buf(),
            found,
        });
    }
    lock.set_len(0)
        .and_then(|()| writeln!(lock, "{}", std::process::id()))
        .map_err(|source| RunDirError::Io {
            what: "write",
            path: path.clone(),
            source,
        })?;
    if claim == Claim::Resume {
        remove_stale_temp_files(dir)?;
    }
    Ok(RunDir { _lock: lock })
}

/// Removes the temporary files of atomic writes that a killed run left in `dir` and
/// `dir/trials`; only the lock's holder calls this, so none is being written.
fn remove_stale_temp_files(dir: &Path) -> Result<(), RunDirError> {
    for d in [dir.to_path_buf(), dir.join("trials")] {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') && name.contains(".tmp-") && entry.path().is_file() {
                fs::remove_file(entry.path()).map_err(|source| RunDirError::Io {
                    what: "remove",
                    path: entry.path(),
                    source,
                })?;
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
    timestamp_of(secs)
}

/// `secs` since 1970-01-01 00:00:00 UTC as `YYYYMMDDTHHMMSSZ`.
pub fn timestamp_of(secs: u64) -> String {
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
    fn civil_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(20_800), (2026, 12, 13));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }
}
