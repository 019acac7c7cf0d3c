//! What a file, a path or a pipe can do to the commands (issue 26): corrupt MCAP logs exit 2
//! naming the file and the record, never abort; a closed stdout ends a command quietly;
//! non-UTF-8 paths; `--out` refuses another run's directory and is locked while a run
//! lives; a failed start leaves nothing; an output never overwrites an input.

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

use crate::bench::example_gait;
use crate::util::{bad, cpgwalk, ok, run, s, short_config, temp_dir};

/// A rollout log of the example gait, `seconds` long.
fn rollout_log(dir: &Path, seconds: &str) -> PathBuf {
    let gait = example_gait(dir);
    let log = dir.join("rollout.mcap");
    ok(&[
        "simulate",
        "--params",
        s(&gait),
        "--duration",
        seconds,
        "--mcap",
        s(&log),
    ]);
    log
}

/// A bench log of the example gait on the mock bench, `seconds` long.
fn bench_log(dir: &Path, seconds: &str) -> PathBuf {
    let gait = example_gait(dir);
    let log = dir.join("bench.mcap");
    ok(&[
        "run",
        "--device",
        "mock",
        "--params",
        s(&gait),
        "--duration",
        seconds,
        "--log",
        s(&log),
    ]);
    log
}

/// The offset of the first record with `opcode` (the MCAP framing: 8 magic bytes, then
/// opcode `u8`, length `u64`, body).
fn first_record(bytes: &[u8], opcode: u8) -> usize {
    let mut pos = 8;
    while bytes[pos] != opcode {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        pos += 9 + len as usize;
    }
    pos
}

/// Asserts a run ended with 0 or 2 (then naming `file`), never a panic or a signal.
fn clean_or_refused(out: &Output, file: &Path, what: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    match out.status.code() {
        Some(0) => {}
        Some(2) => assert!(stderr.contains(s(file)), "{what}: {stderr}"),
        other => panic!("{what}: exit {other:?} ({:?}): {stderr}", out.status),
    }
}

/// Flips one bit at `offsets.len()` places of `log`, each in a copy, and runs `args` (with
/// `FILE` replaced by the copy) on each: exit 0 or 2, never an abort.
fn flip_bits(dir: &Path, log: &Path, args: &[&str], offsets: impl Iterator<Item = usize>) {
    let bytes = std::fs::read(log).unwrap();
    let bad_file = dir.join("flipped.mcap");
    let (mut read, mut refused) = (0, 0);
    for (i, at) in offsets.enumerate() {
        let mut b = bytes.clone();
        b[at % bytes.len()] ^= 1 << (i % 8);
        std::fs::write(&bad_file, &b).unwrap();
        let args: Vec<&str> = args
            .iter()
            .map(|a| if *a == "FILE" { s(&bad_file) } else { *a })
            .collect();
        let out = run(&args);
        clean_or_refused(&out, &bad_file, &format!("bit {} of byte {at}", i % 8));
        if out.status.success() {
            read += 1;
        } else {
            refused += 1;
        }
    }
    assert!(
        refused > 0 && read + refused > 100,
        "{read} read, {refused} refused"
    );
}

#[test]
fn a_flipped_chunk_size_is_exit_2_naming_the_file_and_the_record() {
    let dir = temp_dir("files-chunk-size");
    let log = bench_log(&dir, "1");
    let mut bytes = std::fs::read(&log).unwrap();
    let chunk = first_record(&bytes, 0x06);
    // uncompressed_size, after the opcode, the length and two times: ~9.8·10¹⁵ bytes claimed.
    bytes[chunk + 9 + 16 + 6] ^= 0x20;
    let bad_log = dir.join("bad.mcap");
    std::fs::write(&bad_log, &bytes).unwrap();
    for args in [
        vec!["inspect", s(&bad_log)],
        vec!["identify", "--log", s(&bad_log), "--out", "/dev/null"],
        vec![
            "identify",
            "--log",
            s(&log),
            "--holdout",
            s(&bad_log),
            "--out",
            "/dev/null",
        ],
    ] {
        let e = bad(&args);
        assert!(e.contains(s(&bad_log)), "{e}");
        assert!(
            e.contains(&format!("chunk record (opcode 0x06) at byte {chunk}")),
            "{e}"
        );
    }
}

#[test]
fn bit_flips_in_a_rollout_log_are_refused_or_read_never_an_abort() {
    let dir = temp_dir("files-flip-rollout");
    let log = rollout_log(&dir, "0.5");
    let len = std::fs::metadata(&log).unwrap().len() as usize;
    // 250 offsets spread over the whole file, the records' framing and the chunks'.
    flip_bits(
        &dir,
        &log,
        &["inspect", "FILE"],
        (0..250).map(|i| i * len / 250 + i % 7),
    );
}

#[test]
fn bit_flips_in_a_bench_log_are_refused_or_read_never_an_abort() {
    let dir = temp_dir("files-flip-bench");
    let log = bench_log(&dir, "1");
    let len = std::fs::metadata(&log).unwrap().len() as usize;
    flip_bits(
        &dir,
        &log,
        &["inspect", "FILE"],
        (0..250).map(|i| i * len / 250 + i % 5),
    );
}

#[test]
fn inspect_summarises_a_bench_log_and_one_cut_short() {
    let dir = temp_dir("files-inspect-bench");
    let log = bench_log(&dir, "2");
    let out = ok(&["inspect", s(&log)]);
    assert!(out.contains("(bench log)"), "{out}");
    assert!(out.contains(" protocol at "), "{out}");
    assert!(out.contains("/bench/sample ("), "{out}");
    assert!(out.contains("result            completed"), "{out}");
    assert!(out.contains("m walked"), "{out}");
    let cycles: u64 = out
        .lines()
        .find_map(|l| l.trim().strip_prefix("cycles"))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(cycles > 100, "{out}");

    // Cut in the middle, as a crash leaves it: read up to the last whole record.
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = ok(&["inspect", s(&cut)]);
    assert!(out.contains("no footer"), "{out}");
    assert!(out.contains("none: the run did not end cleanly"), "{out}");
}

#[test]
fn a_closed_stdout_ends_inspect_quietly() {
    let dir = temp_dir("files-pipe");
    let log = rollout_log(&dir, "0.5");
    let bench = bench_log(&dir, "1");
    let gait = example_gait(&dir);
    for file in [&log, &bench, &gait] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = cpgwalk()
            .args(["inspect", s(file)])
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(out.status.code(), Some(0), "{}: {stderr}", file.display());
        assert!(stderr.is_empty(), "{stderr}");
    }
}

/// `evolve` with a few small generations into `out`, and its extra `args`.
fn evolve(dir: &Path, out: &OsStr, args: &[&str]) -> Output {
    cpgwalk()
        .args(["evolve", "--pop", "8", "--generations", "1", "--seed", "3"])
        .args(["--threads", "1", "--quiet", "--config"])
        .arg(short_config(dir))
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_non_utf8_out_path_is_recorded_lossily() {
    let dir = temp_dir("files-non-utf8");
    let mut name = dir.as_os_str().as_bytes().to_vec();
    name.extend_from_slice(b"/run-\xff\xfe");
    let out = OsStr::from_bytes(&name);
    let result = evolve(&dir, out, &[]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    let best = std::fs::read_to_string(Path::new(out).join("best.json")).unwrap();
    assert!(best.contains("run-\u{fffd}\u{fffd}"), "{best}");
}

#[test]
fn out_onto_another_run_is_refused_unless_forced_and_a_held_lock_refuses_a_second_run() {
    let dir = temp_dir("files-out");
    let out = dir.join("run");
    assert!(evolve(&dir, out.as_os_str(), &[]).status.success());
    let before = std::fs::read(out.join("best.json")).unwrap();

    let again = evolve(&dir, out.as_os_str(), &[]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--out") && stderr.contains(&format!("{}/", s(&out))),
        "{stderr}"
    );
    assert!(
        stderr.contains("--force") && stderr.contains("--resume"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(out.join("best.json")).unwrap(), before);

    let forced = evolve(&dir, out.as_os_str(), &["--force"]);
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );

    // A run holding the lock: this process, through the same flock.
    let lock = std::fs::File::options()
        .write(true)
        .open(out.join(".cpgwalk.lock"))
        .unwrap();
    lock.try_lock().unwrap();
    for args in [vec!["--force"], vec![]] {
        let second = evolve(&dir, out.as_os_str(), &args);
        let stderr = String::from_utf8_lossy(&second.stderr);
        assert_eq!(second.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("another run"), "{stderr}");
    }
    let resumed = cpgwalk()
        .args([
            "evolve",
            "--resume",
            s(&out),
            "--generations",
            "2",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(resumed.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&resumed.stderr).contains("--resume"));
    drop(lock);

    // A lock file left by a dead process holds nothing: the run takes it over; and a resume
    // removes the temporary files an interrupted write left.
    std::fs::write(out.join(".cpgwalk.lock"), "999999999\n").unwrap();
    let stale = out.join(".history.csv.tmp-999999999");
    std::fs::write(&stale, "half a file").unwrap();
    ok(&[
        "evolve",
        "--resume",
        s(&out),
        "--generations",
        "2",
        "--quiet",
    ]);
    assert!(!stale.exists());
}

#[test]
fn a_bench_evolution_on_a_missing_device_leaves_nothing() {
    let dir = temp_dir("files-no-device");
    let gait = example_gait(&dir);
    let out = dir.join("run");
    let result = cpgwalk()
        .args(["evolve", "--device", "/dev/nonexistent-cpgwalk", "--init"])
        .arg(&gait)
        .args(["--evaluations", "4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success());
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("/dev/nonexistent-cpgwalk"), "{stderr}");
    assert!(
        !out.exists(),
        "{:?}",
        std::fs::read_dir(&out).map(|d| d.count())
    );
}

#[test]
fn simulate_refuses_an_output_that_is_its_input() {
    let dir = temp_dir("files-same");
    let gait = example_gait(&dir);
    let before = std::fs::read(&gait).unwrap();
    // The same file by another spelling, and through a hard link.
    let spelled = dir.join(".").join("example.json");
    let linked = dir.join("linked.json");
    std::fs::hard_link(&gait, &linked).unwrap();
    for (flag, out) in [("--csv", &spelled), ("--mcap", &linked), ("--csv", &gait)] {
        let e = bad(&["simulate", "--params", s(&gait), flag, s(out)]);
        assert!(e.contains(flag) && e.contains("--params"), "{e}");
        assert!(e.contains(s(out)) && e.contains(s(&gait)), "{e}");
    }
    let both = dir.join("both.out");
    let e = bad(&[
        "simulate",
        "--params",
        s(&gait),
        "--csv",
        s(&both),
        "--mcap",
        s(&both),
    ]);
    assert!(e.contains("--csv") && e.contains("--mcap"), "{e}");
    assert!(!both.exists());
    assert_eq!(std::fs::read(&gait).unwrap(), before);
}
