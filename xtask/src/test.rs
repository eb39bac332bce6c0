//! `cargo xtask test`: `cargo test --workspace --release --no-fail-fast`, its output passed
//! through as it comes and read for one summary at the end. The summary lists the tests that
//! failed, each with the command that runs it again. It lists the tests that could not run on
//! this machine (what they need and how to get it), and the counts.
//!
//! A test that cannot run here for want of something beyond the README's prerequisites
//! (Slurm, Chromium, Wine, the cross toolchain) passes and leaves one line in
//! `target/not-run/` (`e2e::prerequisites::not_run`). This summary lists them, and counts
//! them as skipped in its closing line. With `REQUIRE_ALL_TESTS=1` (CI sets it) such a test
//! fails instead.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use crate::{cargo, target_dir, Result};

/// The environment variable that turns every "not run" into a failure.
pub const REQUIRE_ALL: &str = "REQUIRE_ALL_TESTS";

/// The folder under `target/` where tests that could not run leave their line.
fn not_run_dir() -> PathBuf {
    target_dir().join("not-run")
}

pub fn run(extra: &[String], python: &Path) -> Result<()> {
    let dir = not_run_dir();
    match std::fs::remove_dir_all(&dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!("{}: {e}", dir.display()))
        }
        _ => {}
    }
    // One pipe for both streams keeps cargo's "Running …" lines (stderr) in order
    // with the test binaries' results (stdout), so each result is read against the
    // binary that printed it.
    let (reader, writer) = std::io::pipe().map_err(|e| format!("a pipe for cargo test: {e}"))?;
    let stderr = writer
        .try_clone()
        .map_err(|e| format!("a pipe for cargo test: {e}"))?;
    let mut command = cargo();
    command
        .args(["test", "--workspace", "--release", "--no-fail-fast"])
        .args(extra)
        .env("FMPY_PYTHON", python)
        .stdout(writer)
        .stderr(stderr);
    let mut child = command
        .spawn()
        .map_err(|e| format!("cannot start cargo test: {e}"))?;
    // The command holds the pipe's writing ends: dropped, the reader sees the end
    // when cargo and its test binaries have closed theirs.
    drop(command);
    let mut tally = Tally::default();
    let mut input = BufReader::new(reader);
    let mut line = Vec::new();
    let mut out = std::io::stdout();
    loop {
        line.clear();
        match input.read_until(b'\n', &mut line) {
            Ok(0) => break,
            Ok(_) => {
                let _ = out.write_all(&line);
                tally.read(String::from_utf8_lossy(&line).trim_end());
            }
            Err(e) => return Err(format!("reading cargo test's output: {e}")),
        }
    }
    let status = child
        .wait()
        .map_err(|e| format!("waiting for cargo test: {e}"))?;
    let not_run = read_not_run(&dir)?;
    let required = std::env::var(REQUIRE_ALL).is_ok_and(|v| v == "1");

    println!("\n── cargo xtask test: summary ──");
    for t in &tally.failed {
        let rerun = t
            .rerun
            .as_deref()
            .map_or_else(String::new, |r| format!(" (`cargo test --release {r}`)"));
        if t.tests.is_empty() {
            println!("failed: {}{rerun}: the test binary itself failed", t.label);
        }
        for name in &t.tests {
            println!("failed: {name} in {}{rerun}", t.label);
        }
    }
    let build_failed = !status.success() && tally.failed.is_empty();
    if build_failed {
        println!("failed: cargo test ended ({status}) before a test failed: see its errors above");
    }
    if tally.ignored > 0 {
        println!(
            "ignored: {} (#[ignore]: run only when asked, such as the halves that other tests run in a child process)",
            tally.ignored
        );
    }
    for line in &not_run {
        println!("not run: {line}");
    }
    // A test that could not run returned, and libtest counted it as passed.
    println!(
        "tests: {} passed, {} failed, {} skipped",
        tally.passed.saturating_sub(not_run.len() as u64),
        tally.failed_count(),
        not_run.len()
    );
    if !status.success() {
        return Err(format!("cargo test failed ({status})"));
    }
    if required && !not_run.is_empty() {
        return Err(format!(
            "{REQUIRE_ALL}=1, and {} test(s) did not run",
            not_run.len()
        ));
    }
    Ok(())
}

/// The lines that tests which could not run left, sorted.
fn read_not_run(dir: &Path) -> Result<Vec<String>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", dir.display())),
    };
    let mut lines = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        lines.extend(text.lines().map(str::to_string));
    }
    lines.sort();
    Ok(lines)
}

/// A test binary with failures.
#[derive(Debug, Default, PartialEq)]
struct FailedTarget {
    /// The binary and its source, e.g. `slurm (tests/slurm.rs)`.
    label: String,
    /// Cargo's arguments that run it again, e.g. `-p e2e --test slurm`.
    rerun: Option<String>,
    tests: Vec<String>,
}

/// What the output of `cargo test` says, read line by line.
#[derive(Debug, Default)]
struct Tally {
    current: String,
    failed: Vec<FailedTarget>,
    passed: u64,
    failed_tests: u64,
    ignored: u64,
}

impl Tally {
    fn read(&mut self, line: &str) {
        let l = line.trim_start();
        if let Some(rest) = l.strip_prefix("Running ") {
            self.current = target_label(rest);
        } else if let Some(krate) = l.strip_prefix("Doc-tests ") {
            self.current = format!("the doc tests of {krate}");
        } else if let Some(name) = l
            .strip_prefix("test ")
            .and_then(|r| r.strip_suffix(" ... FAILED"))
        {
            self.target().tests.push(name.to_string());
        } else if let Some(counts) = l.strip_prefix("test result: ") {
            let count = |what: &str| {
                counts
                    .split(';')
                    .find_map(|part| part.trim().strip_suffix(what))
                    .and_then(|n| n.trim().rsplit(' ').next()?.parse::<u64>().ok())
                    .unwrap_or(0)
            };
            self.passed += count(" passed");
            self.failed_tests += count(" failed");
            self.ignored += count(" ignored");
        } else if let Some(rest) = l
            .strip_prefix("error: test failed, to rerun pass `")
            .or_else(|| l.strip_prefix("error: doctest failed, to rerun pass `"))
        {
            let rerun = rest.split('`').next().unwrap_or_default().to_string();
            self.target().rerun = Some(rerun);
        }
    }

    /// The entry of the binary running now, made on its first failure.
    fn target(&mut self) -> &mut FailedTarget {
        if self.failed.last().is_none_or(|t| t.label != self.current) {
            self.failed.push(FailedTarget {
                label: self.current.clone(),
                ..FailedTarget::default()
            });
        }
        let last = self.failed.len() - 1;
        &mut self.failed[last]
    }

    /// Failed tests, and binaries that failed without a failed test (a crash).
    fn failed_count(&self) -> u64 {
        let crashed = self.failed.iter().filter(|t| t.tests.is_empty()).count() as u64;
        self.failed_tests + crashed
    }
}

/// `tests/slurm.rs (target/release/deps/slurm-0123abcd)` as `slurm (tests/slurm.rs)`.
fn target_label(running: &str) -> String {
    let (source, binary) = match running.rsplit_once(" (") {
        Some((s, b)) => (s, b.trim_end_matches(')')),
        None => return running.to_string(),
    };
    let file = Path::new(binary)
        .file_stem()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = file.rsplit_once('-').map_or(file.as_str(), |(n, _)| n);
    format!("{name} ({source})")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines as cargo 1.95 prints them for a run with a passing unit-test binary, an
    /// integration test with a failure, one that crashed, and doc tests.
    #[test]
    fn a_run_is_summarised_by_binary() {
        let output = "\
     Running unittests src/lib.rs (target/release/deps/fmi2-5f0c2a1b)

running 2 tests
test md::tests::a ... ok
test md::tests::b ... ok

test result: ok. 2 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out; finished in 0.00s

     Running tests/slurm.rs (target/release/deps/slurm-9e8d7c6b)

running 2 tests
test fig17_as_a_slurm_job_array ... FAILED
test other ... ok

failures:

test result: FAILED. 1 passed; 1 failed; 3 ignored; 0 measured; 0 filtered out; finished in 1.20s

error: test failed, to rerun pass `-p e2e --test slurm`
     Running tests/crash.rs (target/release/deps/crash-0a1b2c3d)

running 1 test
error: test failed, to rerun pass `-p e2e --test crash`

Caused by:
  process didn't exit successfully: `target/release/deps/crash-0a1b2c3d` (signal: 11, SIGSEGV)
   Doc-tests fmu_export

running 2 tests
test fmu/export/src/lib.rs - (line 10) ... ok
test fmu/export/src/lib.rs - (line 20) ... FAILED

test result: FAILED. 1 passed; 1 failed; 0 ignored; 0 measured; 0 filtered out; finished in 0.3s

error: doctest failed, to rerun pass `-p fmu-export --doc`
";
        let mut t = Tally::default();
        for line in output.lines() {
            t.read(line);
        }
        assert_eq!((t.passed, t.failed_tests, t.ignored), (4, 2, 3));
        assert_eq!(
            t.failed,
            vec![
                FailedTarget {
                    label: "slurm (tests/slurm.rs)".into(),
                    rerun: Some("-p e2e --test slurm".into()),
                    tests: vec!["fig17_as_a_slurm_job_array".into()],
                },
                FailedTarget {
                    label: "crash (tests/crash.rs)".into(),
                    rerun: Some("-p e2e --test crash".into()),
                    tests: vec![],
                },
                FailedTarget {
                    label: "the doc tests of fmu_export".into(),
                    rerun: Some("-p fmu-export --doc".into()),
                    tests: vec!["fmu/export/src/lib.rs - (line 20)".into()],
                },
            ]
        );
        assert_eq!(t.failed_count(), 3);
    }

    #[test]
    fn unit_test_binaries_are_named_by_their_crate() {
        assert_eq!(
            target_label("unittests src/main.rs (target/release/deps/runner-ab12)"),
            "runner (unittests src/main.rs)"
        );
    }
}
