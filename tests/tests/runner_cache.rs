//! `runner cache list` and `runner cache clean`: the cache shown as it is, and trimmed
//! without ever removing an FMU that a running process has loaded (a second process,
//! `hold_fmu`, holds one while the runner cleans).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use e2e::fixtures;

fn runner(cache: &Path, args: &[&str]) -> (Output, String) {
    let mut cmd = fixtures::runner_cmd();
    cmd.env("FMU_RUNNER_CACHE", cache).args(args);
    let (out, stdout, stderr) = fixtures::output_text(&mut cmd);
    assert!(out.status.success(), "runner {args:?}:\n{stdout}\n{stderr}");
    (out, stdout)
}

/// The entry folders in the cache (named by the FMU's SHA-256).
fn entry_folders(cache: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(cache)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().is_some_and(|n| n.len() == 64))
        .collect();
    found.sort();
    found
}

#[test]
fn clean_keeps_the_fmu_a_running_process_has_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let lag = fixtures::lag_fmu();
    // An entry nobody holds: `runner info` loads the FMU and exits.
    runner(&cache, &["info", lag.to_str().unwrap()]);
    // And one that a second process keeps loaded.
    let mut holder = Command::new(env!("CARGO_BIN_EXE_hold_fmu"))
        .arg(fixtures::gain_fmu())
        .env("FMU_RUNNER_CACHE", &cache)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(holder.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let held = PathBuf::from(line.trim().strip_prefix("loaded ").expect(&line));
    assert_eq!(held.parent(), Some(cache.as_path()));
    assert_eq!(entry_folders(&cache).len(), 2);

    let (_, list) = runner(&cache, &["cache", "list"]);
    assert!(list.contains("2 unpacked FMUs"), "{list}");
    let row = |model: &str| {
        list.lines()
            .find(|l| l.contains(&format!(" {model} ")))
            .unwrap_or_else(|| panic!("no {model} in:\n{list}"))
            .to_string()
    };
    assert!(row("Gain").ends_with("in use"), "{list}");
    assert!(!row("Lag").contains("in use"), "{list}");

    let (_, cleaned) = runner(&cache, &["cache", "clean"]);
    assert!(
        cleaned.contains("removed 1 unpacked FMU") && cleaned.contains("kept 1 in use"),
        "{cleaned}"
    );
    assert_eq!(entry_folders(&cache), std::slice::from_ref(&held));
    assert!(held.join("binaries/linux64/Lag.so").is_file(), "intact");
    // The FMU still runs from the cache it shares with the holder.
    runner(&cache, &["info", lag.to_str().unwrap()]);

    // The holder ends: its entry may go now, but not with --older-than, being fresh.
    drop(holder.stdin.take());
    assert!(holder.wait().unwrap().success());
    let (_, recent) = runner(&cache, &["cache", "clean", "--older-than", "1"]);
    assert!(
        recent.contains("removed 0 unpacked FMUs") && recent.contains("kept 2 used more recently"),
        "{recent}"
    );
    let (_, all) = runner(&cache, &["cache", "clean"]);
    assert!(all.contains("removed 2 unpacked FMUs"), "{all}");
    assert!(entry_folders(&cache).is_empty());
    let (_, list) = runner(&cache, &["cache", "list"]);
    assert!(list.contains("0 unpacked FMUs"), "{list}");
}

#[test]
fn a_bad_number_of_days_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = fixtures::runner_cmd();
    cmd.env("FMU_RUNNER_CACHE", dir.path())
        .args(["cache", "clean", "--older-than", "soon"]);
    let (out, _, stderr) = fixtures::output_text(&mut cmd);
    assert!(!out.status.success());
    assert!(
        stderr.contains("\"soon\" is not a number of days"),
        "{stderr}"
    );
}

#[test]
fn a_loader_that_waits_for_a_locked_entry_says_so() {
    use std::os::fd::AsRawFd;
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let lag = fixtures::lag_fmu();
    runner(&cache, &["info", lag.to_str().unwrap()]);
    let entry = entry_folders(&cache).pop().unwrap();
    // What a `runner cache clean` suspended in the middle holds: the exclusive lock.
    let cleaner = std::fs::File::open(&entry).unwrap();
    // SAFETY: flock on a descriptor that is open while `cleaner` lives.
    assert_eq!(
        unsafe { libc::flock(cleaner.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) },
        0
    );
    let mut loader = fixtures::runner_cmd()
        .env("FMU_RUNNER_CACHE", &cache)
        .args(["info", lag.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = BufReader::new(loader.stderr.take().unwrap());
    let (lines, said) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in stderr.lines() {
            let _ = lines.send(line.unwrap());
        }
    });
    // The note comes after a second; a minute is a deadline that only a missing note
    // (or a machine stalled for a minute) exceeds, never a speed check.
    let note = said
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("no note from the waiting loader");
    assert!(
        note.contains("waiting for the FMU cache entry")
            && note.contains(&entry.display().to_string())
            && note.contains("runner cache clean"),
        "{note}"
    );
    assert!(loader.try_wait().unwrap().is_none(), "it still waits");
    drop(cleaner);
    assert!(loader.wait().unwrap().success(), "it goes on once released");
}
