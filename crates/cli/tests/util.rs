use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh directory under the target dir, removed first if it exists.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `cpgwalk` command.
pub fn cpgwalk() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cpgwalk"))
}

/// Runs `cpgwalk args…` and returns its output.
pub fn run(args: &[&str]) -> Output {
    cpgwalk().args(args).output().unwrap()
}

/// Runs and asserts success, returning stdout.
pub fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "cpgwalk {args:?} failed ({:?}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs, asserts exit code 2 and a message without a panic, and returns stderr.
pub fn bad(args: &[&str]) -> String {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "cpgwalk {args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    stderr
}

/// A short simulated time keeps the evolve tests quick.
pub fn short_config(dir: &Path) -> PathBuf {
    let path = dir.join("short.toml");
    std::fs::write(&path, "[settings]\nduration = 2.0\n").unwrap();
    path
}

/// The path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A gait file with everything but what the runs record (provenance), for comparisons.
pub fn gait_core(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("provenance");
    v
}

/// Held by the tests whose assertions are about real-time timing (the live view's missed
/// deadlines) and by the long real-time bench runs (`bench_evolve`), so that no two of them
/// share the two cores.
pub static REALTIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Takes [`REALTIME`] (a panicked holder does not poison it for the others).
pub fn realtime_turn() -> std::sync::MutexGuard<'static, ()> {
    REALTIME.lock().unwrap_or_else(|e| e.into_inner())
}
