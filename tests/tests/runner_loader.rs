//! `runner info` and `runner simulate` on broken FMUs: each one exits non-zero (and
//! does not crash or panic) with an error that names the file and what was expected,
//! and a zip-slip archive writes nothing outside the cache.

use std::path::{Path, PathBuf};
use std::process::Command;

use e2e::fixtures::{self, lag, BadFmu};

/// Words the error for `kind` must contain verbatim, besides the FMU's file name:
/// the runner's own wording where a looser word would also match the file name or
/// another error.
fn expected_words(kind: BadFmu) -> Vec<String> {
    let undefined = format!("undefined symbol: {}", lag::UNDEFINED_FUNCTION);
    let words: Vec<&str> = match kind {
        BadFmu::NotAZip => vec!["is not an FMU: it is not a zip archive"],
        BadFmu::NoModelDescription => {
            vec!["is not an FMU: the archive has no modelDescription.xml at its root"]
        }
        BadFmu::Fmi1 => vec!["fmiVersion", "1.0", "2.0"],
        // FMI 3.0 is imported: the FMI 2.0 binary under the description lacks the
        // FMI 3.0 functions, and the first one is named.
        BadFmu::Fmi3 => vec![
            "binaries/x86_64-linux/Lag.so",
            "does not export the FMI 3.0 function fmi3",
        ],
        BadFmu::ModelExchangeOnly => vec!["CoSimulation", "Model Exchange"],
        // Says what it looked for and what there is instead.
        BadFmu::MissingBinary => vec!["binaries/linux64/Lag.so", "binaries/win64/Lag.dll"],
        BadFmu::MissingSymbol => vec![lag::OMITTED_FUNCTION],
        // A load error (not a crash at the first call), naming the symbol.
        BadFmu::UndefinedFunction => vec!["cannot load the FMU binary", &undefined],
        // Whatever Python the test's PATH offers, the symbol no Python has is named.
        BadFmu::UndefinedInPythonLayout => vec![lag::UNDEFINED_FUNCTION],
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
        BadFmu::ZipSlipParent | BadFmu::ZipSlipAbsolute | BadFmu::ZipSlipSymlink => vec![],
    };
    // A zip-slip FMU is refused for its one malicious entry, named in quotes.
    let entry = kind.malicious_entry().map(|e| format!("\"{e}\""));
    words.into_iter().map(str::to_string).chain(entry).collect()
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
    for w in words {
        assert!(stderr.contains(w), "{what}: the error lacks {w:?}:\n{all}");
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
            fixtures::simulate_cmd(&fmu, &["--stop-time", "1", "--step-size", "0.1"], &out_csv)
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

/// Runs `runner info` and `runner simulate` on one zip-slip FMU with the cache four levels
/// below a fresh folder. So every `../` of the archive would land inside that folder (where
/// we can see it) if the runner followed it. Checks that both refuse it for `why`, naming
/// its malicious entry. Checks that nothing was written anywhere: not beside the cache, not
/// in it (all entries are checked before any is written), not at the absolute path nor
/// through the symlink.
fn check_zip_slip(kind: BadFmu, why: &str) {
    let outside = Path::new(fixtures::ZIP_SLIP_OUTSIDE);
    let _ = std::fs::remove_dir_all(outside);
    let fmu = fixtures::bad_fmu(kind);
    let entry = kind.malicious_entry().expect("a zip-slip FMU");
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
            "runner {command} accepted {kind:?}:\n{stderr}"
        );
        assert!(
            stderr.contains(&format!("entry \"{entry}\": {why}")),
            "runner {command} {kind:?}: not refused for {entry:?} ({why}):\n{stderr}"
        );
    }
    let all = files_below(root.path());
    assert!(all.is_empty(), "{kind:?}: files written: {all:#?}");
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
            "{kind:?}: stray entries in {}",
            parent.display()
        );
        d = parent;
    }
    assert!(
        std::fs::read_dir(&cache).unwrap().next().is_none(),
        "{kind:?}: the cache is not empty"
    );
    assert!(
        !outside.exists(),
        "{kind:?}: {} was created",
        outside.display()
    );
}

// One test: all three use ZIP_SLIP_OUTSIDE, and it must not exist before each run.
#[test]
fn zip_slip_fmus_are_each_refused_for_their_entry_and_write_nothing() {
    check_zip_slip(BadFmu::ZipSlipParent, "it contains a \"..\" component");
    check_zip_slip(BadFmu::ZipSlipAbsolute, "it is an absolute path");
    check_zip_slip(BadFmu::ZipSlipSymlink, "it is a symbolic link");
}

#[test]
fn the_default_cache_is_private_and_a_foreign_one_is_refused() {
    let home = tempfile::tempdir().unwrap();
    let info = |fmu: &Path, env: &[(&str, &Path)]| {
        let mut cmd = fixtures::runner_cmd();
        cmd.arg("info").arg(fmu).env_remove("FMU_RUNNER_CACHE");
        for (k, v) in env {
            cmd.env(k, v);
        }
        fixtures::output_text(&mut cmd)
    };
    // Without $FMU_RUNNER_CACHE: $XDG_CACHE_HOME/fmu-runner, created private (0700),
    // not a folder in the shared temp dir.
    let xdg = home.path().join("xdg");
    let (out, stdout, stderr) = info(
        &fixtures::lag_fmu(),
        &[("XDG_CACHE_HOME", &xdg), ("HOME", home.path())],
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let cache = xdg.join("fmu-runner");
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(&cache).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o700, "{}: mode {mode:o}", cache.display());
    let entries = |dir: &Path| -> Vec<std::ffi::OsString> {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    };
    let unpacked = entries(&cache);
    assert_eq!(unpacked.len(), 1, "one unpacked FMU: {unpacked:?}");
    // Else $HOME/.cache/fmu-runner.
    let (out, _, stderr) = info(&fixtures::lag_fmu(), &[("HOME", home.path())]);
    assert!(out.status.success(), "{stderr}");
    assert!(home.path().join(".cache/fmu-runner").is_dir(), "{stderr}");

    // A cache root that is a symbolic link, or that others can write into, is refused by name
    // (someone else may own a link's target, or swap it). Nothing is written through it. The
    // refused runs get another FMU than the one unpacked above. So a runner that followed the
    // link would add an entry to its target (an FMU already there would be found, not
    // written). The target's time stamp is set into the past first, so any write would move
    // it.
    let link = home.path().join("link");
    std::os::unix::fs::symlink(&cache, &link).unwrap();
    let shared = home.path().join("shared");
    std::fs::create_dir(&shared).unwrap();
    std::fs::set_permissions(&shared, std::fs::Permissions::from_mode(0o777)).unwrap();
    let past = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000);
    for dir in [&cache, &shared] {
        std::fs::File::open(dir)
            .unwrap()
            .set_modified(past)
            .unwrap();
    }
    let mtime = |dir: &Path| std::fs::metadata(dir).unwrap().modified().unwrap();
    let other = fixtures::lag_quirky_fmu();
    for (root, why) in [(&link, "symbolic link"), (&shared, "others can write")] {
        let (out, stdout, stderr) = info(&other, &[("FMU_RUNNER_CACHE", root)]);
        assert!(
            out.status.code().is_some_and(|c| c != 0),
            "{} accepted:\n{stdout}\n{stderr}",
            root.display()
        );
        assert!(
            stderr.contains(&root.display().to_string()) && stderr.contains(why),
            "{stderr}"
        );
        assert_eq!(
            entries(&cache),
            unpacked,
            "{}: written through",
            root.display()
        );
        assert_eq!(mtime(&cache), past, "{}: written through", root.display());
        assert!(entries(&shared).is_empty(), "{}", root.display());
        assert_eq!(mtime(&shared), past, "{}: written into", root.display());
    }
}
