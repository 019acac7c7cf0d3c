//! The output directory and atomic file writes (a temp file in the same directory, flushed,
//! then renamed), so no reader ever sees a half-written file.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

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

/// Reads a file of at most `max` bytes.
///
/// # Errors
/// The file cannot be read or is longer than `max` bytes.
pub fn read_bytes_capped(path: &Path, max: u64) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    File::open(path)?.take(max + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("the file is larger than {max} bytes, far more than any valid one"),
        ));
    }
    Ok(bytes)
}

/// Reads a text file of at most `max` bytes.
///
/// # Errors
/// The file cannot be read, is not UTF-8, or is longer than `max` bytes.
pub fn read_capped(path: &Path, max: u64) -> io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    File::open(path)?.take(max + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("the file is larger than {max} bytes, far more than any valid one"),
        ));
    }
    Ok(text)
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `path` atomically with whatever `fill` writes into the buffered temp file.
///
/// A path that already names something other than a regular file (`/dev/null`, `/dev/stdout`,
/// a FIFO, a terminal) is written in place instead: renaming a temp file over it would replace
/// the device with a regular file (as root, `--csv /dev/null` turned the machine's `/dev/null`
/// into a file that every later reader saw the written bytes in).
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<()>,
{
    if fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        return (|| -> Result<()> {
            let file = File::options()
                .write(true)
                .open(path)
                .with_context(|| format!("cannot open {}", path.display()))?;
            let mut w = BufWriter::new(file);
            fill(&mut w)?;
            w.flush()?;
            Ok(())
        })()
        .with_context(|| format!("writing {}", path.display()));
    }
    let tmp = temp_path(path);
    let result = (|| -> Result<()> {
        let mut w = BufWriter::new(
            File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?,
        );
        fill(&mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
        // The rename is durable only once the directory entry is on disk too.
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        File::open(dir)
            .and_then(|d| d.sync_all())
            .with_context(|| format!("cannot sync directory {}", dir.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| Ok(w.write_all(bytes)?))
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
    #[test]
    fn civil_dates() {
        assert_eq!(super::civil_from_days(0), (1970, 1, 1));
        assert_eq!(super::civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(super::civil_from_days(20_800), (2026, 12, 13));
        assert_eq!(super::civil_from_days(11_016), (2000, 2, 29));
    }
}
