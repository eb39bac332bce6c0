//! Several runner processes at once, and runs that are killed. Processes unpacking the same
//! FMU into an empty cache at the same moment all succeed with the same result: the archive
//! is unpacked into a staging folder and renamed into place. A sweep killed in the middle
//! leaves only whole files in its results folder. Every summary is written to a temporary
//! file and renamed; the records' journal is read back line by line, a torn line dropped.

use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use e2e::fixtures::runner_exe;
use e2e::fmu;

/// How many runners start at once: more than the cores, so that they interleave.
const RUNNERS: usize = 8;

#[test]
fn runners_unpacking_one_fmu_at_once_all_succeed_alike() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let engine = fmu("Engine");
    let children: Vec<_> = (0..RUNNERS)
        .map(|i| {
            let out = tmp.path().join(format!("out{i}.csv"));
            let child = Command::new(runner_exe())
                .env("FMU_RUNNER_CACHE", &cache)
                .arg("simulate")
                .arg(&engine)
                .args(["--stop-time", "1", "--output"])
                .arg(&out)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            (child, out)
        })
        .collect();
    let mut results = Vec::new();
    for (child, out) in children {
        let output = child.wait_with_output().unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        results.push(std::fs::read(&out).unwrap());
    }
    assert!(results[0].len() > 1000, "a real result");
    assert!(
        results.iter().all(|r| *r == results[0]),
        "identical results"
    );
    // One entry, complete, and no staging folder left behind.
    let entries: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
    assert_eq!(entries[0].len(), 64, "a SHA-256: {entries:?}");
    assert!(cache
        .join(&entries[0])
        .join("modelDescription.xml")
        .is_file());
}

/// Every file in `dir` and below (but the temporary files of writes in progress) is
/// whole: JSON parses, a CSV ends with its newline.
fn assert_whole(dir: &Path) -> usize {
    let mut files = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            files += assert_whole(&path);
        } else if !name.starts_with(".partial-") {
            let text = std::fs::read(&path).unwrap();
            match path.extension().and_then(|e| e.to_str()) {
                Some("json") => {
                    serde_json::from_slice::<serde_json::Value>(&text)
                        .unwrap_or_else(|e| panic!("{}: half-written: {e}", path.display()));
                }
                Some("csv") => assert!(text.ends_with(b"\n"), "{}", path.display()),
                _ => {}
            }
            files += 1;
        }
    }
    files
}

#[test]
fn a_sweep_killed_midway_leaves_only_whole_files() {
    let tmp = tempfile::tempdir().unwrap();
    let script = tmp.path().join("script.rhai");
    std::fs::write(
        &script,
        r#"let sys = system();
sys.add("e", "Engine");
sys.stop_time = 20.0;
let rows = sweep("s", grid(#{ P_emax: linspace(40e3, 80e3, 2000) }), |p| {
    #{ n: sys.run(#{ P_emax: p.P_emax }).final("n") }
});
"#,
    )
    .unwrap();
    for in_process in [false, true] {
        let results = tmp.path().join(format!("results-{in_process}"));
        let mut cmd = Command::new(runner_exe());
        cmd.env("FMU_RUNNER_CACHE", tmp.path().join("cache"))
            .arg("run")
            .arg(&script)
            .arg("--results")
            .arg(&results)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            // Its own process group, with its workers: one kill ends them all.
            .process_group(0);
        if in_process {
            cmd.arg("--in-process");
        }
        let mut child = cmd.spawn().unwrap();
        // Kill it once some records are there, well before the 2000th.
        let records = results.join("sweeps/s");
        let start = Instant::now();
        let finished = || {
            let mut n = 0;
            dsl::journal::read(&records, |_, _| n += 1).unwrap();
            n
        };
        while finished() < 20 {
            assert!(start.elapsed() < Duration::from_secs(60), "no records");
            assert!(child.try_wait().unwrap().is_none(), "it ended by itself");
            std::thread::sleep(Duration::from_millis(5));
        }
        let pgid = child.id() as i32;
        // SAFETY: kill(2) on the process group of our own child, which is running.
        unsafe { libc::kill(-pgid, libc::SIGKILL) };
        child.wait().unwrap();
        assert_whole(&results);
        // The journal's whole lines are the records; a line the kill cut is dropped.
        let whole = finished();
        assert!(whole >= 20, "{whole} records");
        assert!(finished() < 2000, "killed before the end");
        assert!(
            !results.join("summary.json").exists(),
            "it was killed before the end"
        );
    }
}
