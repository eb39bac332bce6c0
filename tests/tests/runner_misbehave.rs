//! An FMU that misbehaves at a chosen step through `runner simulate`: the C fixture
//! `Misbehave.fmu`, with Discard, Error, Fatal, an endless loop, `abort()`, a write through
//! NULL. Each ends with a message that names what happened (the status and the FMU's log,
//! the timeout, or the signal) and the last good time. The rows before it are kept; the
//! runner itself never dies with the FMU.

use std::path::Path;
use std::time::Duration;

use e2e::fixtures::{misbehave_fmu, runner_cmd, Misbehave};
use e2e::scenario::output_within;

/// The communication step of Misbehave's default experiment (0 to 5 s).
const STEP: f64 = 0.1;
/// The step that misbehaves: the third, from t = 0.2 to 0.3.
const AT: usize = 3;

struct Ran {
    code: Option<i32>,
    stderr: String,
    /// The rows of the result (complete or `.partial`): (file, times).
    times: Vec<f64>,
    complete: bool,
}

fn simulate(how: Misbehave, extra: &[&str]) -> Ran {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let mut cmd = runner_cmd();
    cmd.arg("simulate")
        .arg(misbehave_fmu())
        .args(["--start", &how.start()])
        .args(["--start", &format!("misbehave_step={AT}")])
        .arg("--output")
        .arg(&out)
        .args(extra);
    // A hang without --timeout would hang the test: the harness kills it at 60 s.
    let output = output_within(&mut cmd, Duration::from_secs(60));
    let partial = dir.path().join("out.csv.partial");
    let complete = out.is_file();
    let file = if complete { out } else { partial };
    Ran {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        times: times(&file),
        complete,
    }
}

/// The times of a result file's rows (none if there is no file).
fn times(file: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(file).unwrap_or_default();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

/// The rows before the misbehaving step: t = 0, 0.1, 0.2 (the rows of the first
/// AT - 1 steps and the start), computed as the runner's grid does (i · step).
fn rows_before() -> Vec<f64> {
    (0..AT).map(|i| i as f64 * STEP).collect()
}

#[test]
fn a_well_behaved_run_is_complete() {
    let r = simulate(Misbehave::Nothing, &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.complete);
    assert_eq!(r.times.len(), 51, "0 to 5 s in steps of 0.1");
}

#[test]
fn discard_error_and_fatal_end_the_run_with_the_status_and_the_log() {
    for (how, status) in [
        (Misbehave::Discard, "fmi2Discard"),
        (Misbehave::Error, "fmi2Error"),
        (Misbehave::Fatal, "fmi2Fatal"),
    ] {
        let r = simulate(how, &[]);
        assert_eq!(r.code, Some(1), "{how:?}: {}", r.stderr);
        assert!(!r.complete, "{how:?}");
        assert_eq!(r.times, rows_before(), "{how:?}");
        let log = format!("misbehave = {}, so I return {status}", how as i32);
        assert!(
            r.stderr.contains(&log) && r.stderr.contains("out.csv.partial"),
            "{how:?}: {}",
            r.stderr
        );
        if how == Misbehave::Discard {
            // Not terminated: a fixed-step master cannot repeat the step.
            assert!(
                r.stderr.contains("the run stopped at t=0.2"),
                "{}",
                r.stderr
            );
        } else {
            assert!(
                r.stderr.contains(&format!("fmi2DoStep returned {status}")),
                "{how:?}: {}",
                r.stderr
            );
        }
    }
}

#[test]
fn a_crash_names_the_signal_and_the_last_good_time() {
    for (how, signal) in [
        (Misbehave::Abort, "SIGABRT (signal 6)"),
        (Misbehave::Null, "SIGSEGV (signal 11)"),
    ] {
        let r = simulate(how, &[]);
        assert_eq!(r.code, Some(1), "{how:?}: {}", r.stderr);
        let message =
            format!("error: the FMU crashed: {signal} after t = 0.2 (the last row written)");
        assert!(r.stderr.contains(&message), "{how:?}: {}", r.stderr);
        assert!(r.stderr.contains("out.csv.partial"), "{}", r.stderr);
        // Its own warning came first (the FMU's log, echoed as it arrives).
        let what = match how {
            Misbehave::Abort => "so I call abort()",
            _ => "so I write through a NULL pointer",
        };
        let warned = r.stderr.find(what).expect(&r.stderr);
        assert!(warned < r.stderr.find(&message).unwrap(), "{}", r.stderr);
        assert_eq!(
            r.times,
            rows_before(),
            "{how:?}: every row before the crash"
        );
    }
}

#[test]
fn a_hang_ends_at_the_timeout_with_the_rows_before_it() {
    let r = simulate(Misbehave::Hang, &["--timeout", "1.5"]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains(
            "error: the simulation did not finish within 1.5 s (--timeout) and was stopped after t = 0.2 (the last row written)"
        ),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("so I loop forever"), "{}", r.stderr);
    assert_eq!(r.times, rows_before());
}

#[test]
fn in_process_runs_as_before_and_refuses_a_timeout() {
    let r = simulate(Misbehave::Nothing, &["--in-process"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.times.len(), 51);
    let r = simulate(Misbehave::Nothing, &["--in-process", "--timeout", "1"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("the argument '--in-process' cannot be used with '--timeout <SECONDS>'"),
        "{}",
        r.stderr
    );
}

/// The isolated run writes the same file as the run in this process, byte for byte.
#[test]
fn isolation_changes_no_byte_of_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (name, extra) in [("child.csv", &[][..]), ("here.csv", &["--in-process"][..])] {
        let out = dir.path().join(name);
        let status = runner_cmd()
            .arg("simulate")
            .arg(misbehave_fmu())
            .args(["--start", "u=1", "--output"])
            .arg(&out)
            .args(extra)
            .status()
            .unwrap();
        assert!(status.success());
        files.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(files[0], files[1]);
}
