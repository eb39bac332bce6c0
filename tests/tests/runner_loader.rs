//! `runner info` and `runner simulate` on broken FMUs: each one exits non-zero (and
//! does not crash or panic) with an error that names the file and what was expected,
//! and a zip-slip archive writes nothing outside the cache.

use std::path::{Path, PathBuf};
use std::process::Command;

use e2e::fixtures::{self, lag, BadFmu};

/// Key words the error for `kind` must contain (compared case-insensitively), besides
/// the FMU's file name.
fn expected_words(kind: BadFmu) -> Vec<String> {
    let words: Vec<&str> = match kind {
        BadFmu::NotAZip => vec!["zip"],
        BadFmu::NoModelDescription => vec!["modelDescription.xml"],
        BadFmu::Fmi1 => vec!["fmiVersion", "1.0", "2.0"],
        BadFmu::Fmi3 => vec!["fmiVersion", "3.0", "2.0"],
        BadFmu::ModelExchangeOnly => vec!["CoSimulation", "Model Exchange"],
        // Says what it looked for and what there is instead.
        BadFmu::MissingBinary => vec!["binaries/linux64/Lag.so", "binaries/win64/Lag.dll"],
        BadFmu::MissingSymbol => vec![lag::OMITTED_FUNCTION],
        // The runner's own words and the FMU's log line (formatted with its arguments).
        BadFmu::GuidMismatch => vec![
            "fmi2Instantiate",
            lag::WRONG_GUID,
            "GUID mismatch",
            lag::GUID,
        ],
        BadFmu::MissingResource => vec![
            "fmi2Instantiate",
            "cannot read the resource file",
            "resources/lag.txt",
        ],
        BadFmu::ZipSlip => vec!["../evil-1.txt"],
    };
    words.into_iter().map(str::to_string).collect()
}

/// Whether `runner info` can see the problem: everything up to loading the binary.
/// GUID and resource problems show only when the FMU is instantiated.
fn info_detects(kind: BadFmu) -> bool {
    !matches!(kind, BadFmu::GuidMismatch | BadFmu::MissingResource)
}

fn check_failure(what: &str, fmu: &Path, cmd: &mut Command, words: &[String]) -> String {
    let (out, stdout, stderr) = fixtures::output_text(cmd);
    let all = format!("{stdout}\n{stderr}");
    assert!(
        out.status.code().is_some_and(|c| c != 0),
        "{what}: expected a non-zero exit (not a signal), got {}\n{all}",
        out.status
    );
    assert!(
        !all.contains("panicked"),
        "{what}: the runner panicked:\n{all}"
    );
    let name = fmu.file_name().unwrap().to_string_lossy();
    assert!(
        stderr.contains(&*name),
        "{what}: the error does not name {name}:\n{all}"
    );
    let lower = stderr.to_lowercase();
    for w in words {
        assert!(
            lower.contains(&w.to_lowercase()),
            "{what}: the error lacks {w:?}:\n{all}"
        );
    }
    stderr
}

#[test]
fn runner_info_refuses_each_broken_fmu_with_a_clear_error() {
    for kind in BadFmu::ALL.into_iter().filter(|k| info_detects(*k)) {
        let fmu = fixtures::bad_fmu(kind);
        let cache = tempfile::tempdir().unwrap();
        check_failure(
            &format!("runner info {}", kind.file_name()),
            &fmu,
            fixtures::runner_cmd()
                .arg("info")
                .arg(&fmu)
                .env("FMU_RUNNER_CACHE", cache.path()),
            &expected_words(kind),
        );
    }
}

#[test]
fn runner_simulate_refuses_each_broken_fmu_with_a_clear_error() {
    for kind in BadFmu::ALL {
        let fmu = fixtures::bad_fmu(kind);
        let dir = tempfile::tempdir().unwrap();
        let out_csv = dir.path().join("out.csv");
        check_failure(
            &format!("runner simulate {}", kind.file_name()),
            &fmu,
            fixtures::runner_cmd()
                .args(["simulate"])
                .arg(&fmu)
                .args(["--stop-time", "1", "--step-size", "0.1", "--output"])
                .arg(&out_csv)
                .env("FMU_RUNNER_CACHE", dir.path().join("cache")),
            &expected_words(kind),
        );
    }
}

/// Every file below `dir` (not following symlinks).
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        if e.file_type().unwrap().is_dir() {
            out.extend(files_below(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn zip_slip_writes_nothing_outside_the_cache() {
    let outside = Path::new(fixtures::ZIP_SLIP_OUTSIDE);
    let _ = std::fs::remove_dir_all(outside);
    let fmu = fixtures::bad_fmu(BadFmu::ZipSlip);
    // The cache four levels down, so that every "../" entry of the archive would land
    // inside `root` (where we can see it) if the runner followed it.
    let root = tempfile::tempdir().unwrap();
    let cache = root.path().join("a/b/c/d/cache");
    std::fs::create_dir_all(&cache).unwrap();
    for command in ["info", "simulate"] {
        let (out, _, stderr) = fixtures::output_text(
            fixtures::runner_cmd()
                .arg(command)
                .arg(&fmu)
                .env("FMU_RUNNER_CACHE", &cache),
        );
        assert!(
            out.status.code().is_some_and(|c| c != 0),
            "runner {command} accepted ZipSlip.fmu:\n{stderr}"
        );
        assert!(
            stderr.contains("../evil-1.txt"),
            "runner {command}: the error names no entry:\n{stderr}"
        );
    }
    // Nothing beside the cache, nothing in it (the runner checks all entries before it
    // writes any), nothing at the absolute path or through the symlink.
    let all = files_below(root.path());
    assert!(all.is_empty(), "files written: {all:#?}");
    let mut d = cache.clone();
    while d != root.path() {
        let parent = d.parent().unwrap().to_path_buf();
        let entries: Vec<_> = std::fs::read_dir(&parent)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(
            entries,
            vec![d.file_name().unwrap().to_owned()],
            "stray entries in {}",
            parent.display()
        );
        d = parent;
    }
    assert!(!outside.exists(), "{} was created", outside.display());
}
