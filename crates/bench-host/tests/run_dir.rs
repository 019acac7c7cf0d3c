use std::fs;

use bench_host::run_dir::{Claim, LOCK_FILE, RunDirError, claim_run_dir, timestamp_of};

#[test]
fn a_run_dir_is_refused_while_locked_and_its_stale_temp_files_go_on_resume() {
    let dir = std::env::temp_dir().join(format!("bench-host-claim-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    let held = claim_run_dir(&dir, "--out", Claim::New).unwrap();
    assert_eq!(
        fs::read_to_string(dir.join(LOCK_FILE)).unwrap().trim(),
        std::process::id().to_string()
    );
    let e = claim_run_dir(&dir, "--out", Claim::Overwrite).unwrap_err();
    assert!(matches!(e, RunDirError::Locked { .. }), "{e:?}");
    assert!(e.is_bad_input());
    let text = e.to_string();
    assert!(text.starts_with("--out "), "{text}");
    assert!(text.contains("another run"), "{text}");
    assert!(text.contains(&std::process::id().to_string()), "{text}");
    drop(held);
    fs::write(dir.join("history.csv"), "gen\n").unwrap();
    let e = claim_run_dir(&dir, "--out", Claim::New).unwrap_err();
    assert!(matches!(e, RunDirError::HoldsAnotherRun { .. }), "{e:?}");
    assert!(e.to_string().contains("history.csv exists"), "{e}");
    let stale = dir.join(".history.csv.tmp-12345");
    let stale_trial = dir.join("trials").join(".0001.mcap.tmp-12345");
    fs::create_dir_all(dir.join("trials")).unwrap();
    fs::write(&stale, "half").unwrap();
    fs::write(&stale_trial, "half").unwrap();
    drop(claim_run_dir(&dir, "--out", Claim::Overwrite).unwrap());
    assert!(stale.exists(), "only a resume cleans");
    drop(claim_run_dir(&dir, "--resume", Claim::Resume).unwrap());
    assert!(!stale.exists());
    assert!(!stale_trial.exists());
    assert!(dir.join("history.csv").exists());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_that_cannot_be_made_is_bad_input_naming_it() {
    let file = std::env::temp_dir().join(format!("bench-host-notadir-{}", std::process::id()));
    fs::write(&file, "").unwrap();
    let e = claim_run_dir(&file.join("run"), "--out", Claim::New).unwrap_err();
    assert!(matches!(e, RunDirError::Create { .. }), "{e:?}");
    assert!(e.is_bad_input());
    assert!(
        e.to_string().contains("cannot create output directory"),
        "{e}"
    );
    fs::remove_file(&file).unwrap();
}

#[test]
fn a_forced_new_run_overwrites() {
    assert_eq!(Claim::fresh(false), Claim::New);
    assert_eq!(Claim::fresh(true), Claim::Overwrite);
}

#[test]
fn timestamps_are_utc_dates_and_times() {
    assert_eq!(timestamp_of(0), "19700101T000000Z");
    assert_eq!(timestamp_of(20_800 * 86_400 + 3661), "20261213T010101Z");
    assert_eq!(timestamp_of(11_016 * 86_400 + 86_399), "20000229T235959Z");
}
