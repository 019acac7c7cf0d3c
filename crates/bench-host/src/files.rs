//! Reading files of a bounded size and writing them atomically (a temp file in the same
//! directory, flushed, then renamed), so no reader ever sees a half-written file.

use std::fs::{self, File};
use std::io::{self, BufWriter, Read as _, Write as _};
use std::path::{Path, PathBuf};

fn too_large(max: u64) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("the file is larger than {max} bytes, far more than any valid one"),
    )
}

/// Reads a file of at most `max` bytes (an endless one, such as `/dev/zero`, is refused
/// before it fills memory).
///
/// # Errors
/// The file cannot be read or is longer than `max` bytes.
pub fn read_bytes_capped(path: &Path, max: u64) -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    File::open(path)?.take(max + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(too_large(max));
    }
    Ok(bytes)
}

/// Reads a text file of at most `max` bytes.
///
/// # Errors
/// The file cannot be read, is not UTF-8, or is longer than `max` bytes.
pub fn read_capped(path: &Path, max: u64) -> io::Result<String> {
    let mut text = String::new();
    File::open(path)?.take(max + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max {
        return Err(too_large(max));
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

fn context(e: io::Error, what: String) -> io::Error {
    io::Error::new(e.kind(), format!("{what}: {e}"))
}

/// Writes `path` atomically with whatever `fill` writes into the buffered temp file.
///
/// A path that already names something other than a regular file (`/dev/null`, a FIFO, a
/// terminal) is written in place instead: renaming a temp file over it would replace the
/// device with a regular file.
///
/// # Errors
/// `fill`'s error, or the file cannot be created, written, synced or renamed (the message
/// names the file).
pub fn write_atomic<F>(path: &Path, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let shown = path.display();
    if fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        let mut w = BufWriter::new(File::options().write(true).open(path)?);
        return fill(&mut w)
            .and_then(|()| w.flush())
            .map_err(|e| context(e, format!("writing {shown}")));
    }
    let tmp = temp_path(path);
    let result = (|| -> io::Result<()> {
        let mut w = BufWriter::new(
            File::create(&tmp)
                .map_err(|e| context(e, format!("cannot create {}", tmp.display())))?,
        );
        fill(&mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        fs::rename(&tmp, path)?;
        // The rename is durable only once the directory entry is on disk too.
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        File::open(dir).and_then(|d| d.sync_all())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|e| context(e, format!("writing {shown}")))
}

/// Writes `bytes` to `path` atomically.
///
/// # Errors
/// As [`write_atomic`].
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// `path` if nothing is there, else the first of `STEM-2.EXT`, `STEM-3.EXT`, … that is free:
/// a new name for a file that must not overwrite an earlier one.
pub fn unused_name(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    std::iter::once(path.to_path_buf())
        .chain((2u64..).map(|n| path.with_file_name(format!("{stem}-{n}{ext}"))))
        .find(|p| fs::symlink_metadata(p).is_err())
        .unwrap_or_else(|| path.to_path_buf())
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

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("bench-host-files-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn an_atomic_write_leaves_the_whole_file_and_no_temp() {
        let d = dir("atomic");
        let p = d.join("a.txt");
        write_bytes_atomic(&p, b"one").unwrap();
        write_bytes_atomic(&p, b"two, longer").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two, longer");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
        // A failing fill leaves the old file.
        let e = write_atomic(&p, |_| Err(io::Error::other("no"))).unwrap_err();
        assert!(e.to_string().contains("a.txt"), "{e}");
        assert_eq!(fs::read_to_string(&p).unwrap(), "two, longer");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
    }

    #[test]
    fn a_capped_read_refuses_a_longer_file() {
        let d = dir("capped");
        let p = d.join("b.txt");
        fs::write(&p, "12345").unwrap();
        assert_eq!(read_capped(&p, 5).unwrap(), "12345");
        assert!(read_capped(&p, 4).is_err());
        assert!(read_bytes_capped(Path::new("/dev/zero"), 1000).is_err());
    }

    #[test]
    fn unused_names_count_up_past_the_files_there() {
        let d = dir("unused");
        let p = d.join("0001-reset1.mcap");
        assert_eq!(unused_name(&p), p);
        fs::write(&p, "").unwrap();
        assert_eq!(unused_name(&p), d.join("0001-reset1-2.mcap"));
        fs::write(d.join("0001-reset1-2.mcap"), "").unwrap();
        assert_eq!(unused_name(&p), d.join("0001-reset1-3.mcap"));
    }

    #[test]
    fn a_link_and_another_spelling_are_the_same_file() {
        let d = dir("same");
        let p = d.join("c.txt");
        fs::write(&p, "").unwrap();
        let link = d.join("link.txt");
        std::os::unix::fs::symlink(&p, &link).unwrap();
        assert!(same_file(&p, &link));
        assert!(same_file(&p, &d.join(".").join("c.txt")));
        fs::write(d.join("other.txt"), "").unwrap();
        assert!(!same_file(&p, &d.join("other.txt")));
        assert!(!same_file(&p, &d.join("missing.txt")));
    }
}
