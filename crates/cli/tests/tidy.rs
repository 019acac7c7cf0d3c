//! Every Rust source file under a `src/` of the workspace starts with a module doc (`//!`, or
//! `#![doc = include_str!(...)]` for a crate whose README is its doc), so the code map in
//! ARCHITECTURE.md stays discoverable from the files themselves. (Test modules are documented
//! where their `mod` is declared.)

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if name == "target" || name == ".venv" || name.to_string_lossy().starts_with('.') {
            continue;
        }
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs")
            && path.components().any(|c| c.as_os_str() == "src")
        {
            out.push(path);
        }
    }
}

#[test]
fn every_rust_file_starts_with_a_module_doc() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in ["crates", "python/src", "canary/src"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 30, "found only {} files", files.len());
    let undocumented: Vec<_> = files
        .iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            // The first line that is not blank and not an inner attribute other than a doc.
            let first = text
                .lines()
                .map(str::trim)
                .find(|l| !l.is_empty() && (!l.starts_with("#![") || l.starts_with("#![doc")));
            !first.is_some_and(|l| l.starts_with("//!") || l.starts_with("#![doc"))
        })
        .collect();
    assert!(
        undocumented.is_empty(),
        "files without a leading //! doc: {undocumented:#?}"
    );
}
