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

/// A source file's module path in its crate (`src/a/b.rs` and `src/a/b/mod.rs` are `a::b`;
/// `lib.rs` and `main.rs` the root, empty).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap_or(file);
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The first path segments after `crate::` in `text` (`crate::a::B` gives `a`, `crate::{a,
/// b::C}` gives `a` and `b`), the code before a `#[cfg(test)]` only.
fn crate_paths(text: &str) -> Vec<Vec<String>> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let code: String = code
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = Vec::new();
    let path_at = |s: &str| -> Vec<String> {
        s.split("::")
            .map(|seg| {
                seg.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect::<String>()
            })
            .take_while(|seg| !seg.is_empty())
            .collect()
    };
    for (i, _) in code.match_indices("crate::") {
        // Not `bench_host::crate::…`-like: `crate` starts a word.
        if i > 0 && code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 0;
            let end = group
                .char_indices()
                .find(|&(_, c)| {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => return true,
                        '}' => depth -= 1,
                        _ => {}
                    }
                    false
                })
                .map_or(group.len(), |(j, _)| j);
            let mut depth = 0;
            let mut start = 0;
            let inner = &group[..end];
            for (j, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(path_at(inner[start..j].trim()));
                        start = j + 1;
                    }
                    _ => {}
                }
            }
            out.push(path_at(inner[start..].trim()));
        } else {
            out.push(path_at(rest));
        }
    }
    out.retain(|p| !p.is_empty());
    out
}

/// No new module cycle in any crate: a module that uses another's items (`crate::…`) is not
/// used by it, directly or through others (the cycles older than this test are listed in
/// `KNOWN` until they are broken). A parent and its own submodules may use each other (the
/// parent declares them); a name the crate root re-exports (`pub use a::B`) counts as `a`'s.
#[test]
fn no_crate_has_a_module_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut srcs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    srcs.push(root.join("python/src"));
    let mut cycles = Vec::new();
    for src in &srcs {
        let mut files = Vec::new();
        rust_files(src, &mut files);
        let modules: Vec<Vec<String>> = files.iter().map(|f| module_of(src, f)).collect();
        // The root's re-exports: `pub use a::{B, C};` and `pub use a::B;`.
        let mut reexports = std::collections::BTreeMap::new();
        for (f, m) in files.iter().zip(&modules) {
            if !m.is_empty() {
                continue;
            }
            let text = std::fs::read_to_string(f).unwrap_or_default();
            for line in text.split(';') {
                let Some(rest) = line.trim().strip_prefix("pub use ") else {
                    continue;
                };
                let Some((first, names)) = rest.split_once("::") else {
                    continue;
                };
                let names = names.trim_start_matches('{').trim_end_matches('}');
                for n in names.split(',') {
                    let n = n.split_whitespace().last().unwrap_or("").to_string();
                    reexports.insert(n, first.trim().to_string());
                }
            }
        }
        // The longest module that is a prefix of a path.
        let resolve = |path: &[String]| -> Option<Vec<String>> {
            let mut path = path.to_vec();
            if let Some(m) = reexports.get(&path[0]) {
                path = vec![m.clone()];
            }
            (1..=path.len())
                .rev()
                .map(|n| path[..n].to_vec())
                .find(|p| modules.contains(p))
        };
        let related = |a: &[String], b: &[String]| a.starts_with(b) || b.starts_with(a);
        let mut edges: std::collections::BTreeMap<
            Vec<String>,
            std::collections::BTreeSet<Vec<String>>,
        > = Default::default();
        for (f, m) in files.iter().zip(&modules) {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            for p in crate_paths(&text) {
                if let Some(to) = resolve(&p)
                    && !related(m, &to)
                {
                    edges.entry(m.clone()).or_default().insert(to);
                }
            }
        }
        // A cycle: a module reached again from itself.
        for start in edges.keys() {
            let mut stack = vec![(start.clone(), vec![start.join("::")])];
            let mut seen = std::collections::BTreeSet::new();
            while let Some((m, trail)) = stack.pop() {
                for next in edges.get(&m).into_iter().flatten() {
                    if next == start {
                        let mut t = trail.clone();
                        t.push(next.join("::"));
                        cycles.push(format!("{}: {}", src.display(), t.join(" → ")));
                    } else if seen.insert(next.clone()) {
                        let mut t = trail.clone();
                        t.push(next.join("::"));
                        stack.push((next.clone(), t));
                    }
                }
            }
        }
    }
    // The cycles that were there before this test: each a crate and its modules, sorted. A new
    // one fails; one that is gone must leave this list.
    const KNOWN: [(&str, &[&str]); 13] = [
        ("gait", &["batch", "rollout"]),
        ("ga", &["cma_me", "strategy"]),
        ("ga", &["cmaes", "strategy"]),
        ("ga", &["cma_me", "cmaes", "strategy"]),
        ("ga", &["ga", "strategy"]),
        ("ga", &["map_elites", "strategy"]),
        ("ga", &["cma_me", "map_elites", "strategy"]),
        ("ga", &["nsga2", "strategy"]),
        ("ga", &["observer", "run"]),
        ("ga", &["observer", "run", "strategy"]),
        ("ga", &["run", "strategy"]),
        ("dynamics", &["bench", "mjcf", "model", "randomize", "step"]),
        ("kernels", &["descriptors", "rollout"]),
    ];
    let known = |c: &(String, Vec<String>)| {
        KNOWN.iter().any(|(k, m)| {
            *k == c.0
                && (c.0 == "dynamics" && c.1.iter().all(|x| m.contains(&x.as_str()))
                    || m.iter().copied().eq(c.1.iter().map(String::as_str)))
        })
    };
    let found: Vec<(String, Vec<String>)> = cycles
        .iter()
        .map(|c| {
            let (src, trail) = c.split_once(": ").unwrap();
            let krate = Path::new(src)
                .parent()
                .and_then(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut m: Vec<String> = trail.split(" → ").map(str::to_string).collect();
            m.sort();
            m.dedup();
            (krate, m)
        })
        .collect();
    let new: Vec<&String> = cycles
        .iter()
        .zip(&found)
        .filter(|(_, f)| !known(f))
        .map(|(c, _)| c)
        .collect();
    assert!(new.is_empty(), "new module cycles: {new:#?}");
    for (k, m) in KNOWN {
        assert!(
            found.iter().any(|(fk, fm)| fk == k
                && (k == "dynamics" && !fm.is_empty()
                    || fm.iter().map(String::as_str).eq(m.iter().copied()))),
            "the cycle {k}: {m:?} is gone: take it off KNOWN"
        );
    }
}

/// Every file and folder ARCHITECTURE.md's code map names under a crate's heading (`` `x.rs` ``,
/// `` `dir/` ``) is in that crate.
#[test]
fn architecture_names_only_files_that_exist() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let mut section: Option<PathBuf> = None;
    let mut missing = Vec::new();
    let mut checked = 0;
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("### ") {
            section = h
                .split('`')
                .nth(1)
                .map(|p| root.join(p.trim_end_matches('/')))
                .filter(|p| p.is_dir());
            continue;
        }
        if line.starts_with("## ") {
            section = None;
        }
        let Some(dir) = &section else { continue };
        for (k, token) in line.split('`').enumerate() {
            if k % 2 == 0 || token.contains(' ') || token.contains('*') {
                continue;
            }
            let is_file = token.ends_with(".rs");
            let is_dir = token.ends_with('/') && !token.starts_with('.');
            if !is_file && !is_dir {
                continue;
            }
            let name = token.trim_end_matches('/');
            // A path from the repository's root, or a name somewhere in the crate.
            let found = root.join(name).exists() || {
                let mut files = Vec::new();
                let leaf = Path::new(name).file_name().unwrap_or_default().to_owned();
                walk(dir, &mut files);
                files
                    .iter()
                    .any(|f| f.file_name() == Some(&leaf) && f.to_string_lossy().ends_with(name))
            };
            checked += 1;
            if !found {
                missing.push(format!("{}: {token}", dir.display()));
            }
        }
    }
    assert!(checked > 50, "checked only {checked} names");
    assert!(missing.is_empty(), "named but missing: {missing:#?}");
}

/// Every file and folder under `dir` (skipping `target` and hidden ones).
fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        if name == "target" || name.to_string_lossy().starts_with('.') {
            continue;
        }
        let path = entry.path();
        out.push(path.clone());
        if path.is_dir() {
            walk(&path, out);
        }
    }
}
