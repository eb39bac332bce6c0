//! `fmi2Fatal` and `fmi2Error` from a third-party FMU's `fmi2DoStep`, through the
//! runner's CLI and its library.
//!
//! FMI 2.0: after `fmi2Fatal` "it is not possible to call any other function" — no getter,
//! no `fmi2Terminate`, not even `fmi2FreeInstance`. After `fmi2Error` the getters stay
//! allowed (that is how one inspects a failure), with `fmi2Reset` and `fmi2FreeInstance`.
//! No setter and no `fmi2Terminate` are allowed then.
//!
//! Lag (`tests/fixtures/lag/lag.c`) returns `fmi2Fatal` for an input above [`lag::U_FATAL`]
//! and `fmi2Error` above [`lag::U_ERROR`]. It reports every call it receives after
//! `fmi2Fatal` outside the FMI API, since it may not use the importer's logger then. The
//! reports go to stderr and to the file named by `$LAG_AFTER_FATAL_LOG`, which the CLI tests
//! see. Tests in this process read them through [`lag::calls_after_fatal`]. The positive
//! controls below make such calls on purpose, so a silent detector cannot pass for a
//! well-behaved runner. They print one "called after fmi2Fatal" line each to this process's
//! stderr.

use std::path::{Path, PathBuf};

use e2e::fixtures::{self, lag, Table};
use fmi2::abi::{self, Status};
use runner::{Error, Fmu, Instance, InstanceOptions, Stepping};

/// Value references of Lag (see `lag.c`).
const U: u32 = 0;
const Y: u32 = 1;
const N: u32 = 0;
const HIGH: u32 = 0;

/// The step of every run here.
const H: f64 = 0.1;

/// The first `rows` times of the runner's grid, t_n = n·H (as FMPy computes it).
fn grid(rows: u32) -> Vec<f64> {
    (0..rows).map(|n| f64::from(n) * H).collect()
}

// ------------------------------------------------------------------------------------
// The CLI

#[test]
fn a_fatal_step_fails_the_run_keeps_its_rows_and_calls_nothing_after() {
    // From t = 0.5 the input is 2e12: the step from 0.5 returns fmi2Fatal (the one
    // from 0.4 still reads u(0.4) = 1).
    let (status, text, dir) = fixtures::lag_with_late_input(2e12);
    assert!(
        status.status.code().is_some_and(|c| c != 0),
        "a fatal run must exit non-zero (and not by a signal): {:?}\n{text}",
        status.status
    );
    let fmu = fixtures::lag_fmu();
    for w in [
        "fmi2DoStep",
        "fmi2Fatal",
        "instance \"Lag\"",
        &fmu.display().to_string(),
        // The FMU's printf-formatted reason, formatted.
        "the input u = 2e+12 is above 1e+12 at t=0.5: the model's memory is corrupted",
    ] {
        assert!(text.contains(w), "the error lacks {w:?}:\n{text}");
    }
    assert!(!text.contains('%'), "an unformatted message:\n{text}");

    // Rows 0 … 0.5 are kept as out.csv.partial, named in the message; no out.csv.
    let partial = dir.path().join("out.csv.partial");
    assert!(
        text.contains(&*partial.to_string_lossy()),
        "the message does not name {}:\n{text}",
        partial.display()
    );
    assert!(!dir.path().join("out.csv").exists(), "{text}");
    // Exactly the grid t_n = n·H (the CSV writes round-trip text): 0 … 0.5.
    let t = Table::read(&partial).column("time");
    assert_eq!(t, grid(6), "kept rows");

    // No call at all after fmi2Fatal: Lag would have written a line to stderr and to
    // $LAG_AFTER_FATAL_LOG for each (fmi2FreeInstance and fmi2Terminate included).
    assert!(
        !text.contains(lag::CALLED_AFTER_FATAL),
        "the runner called the FMU after fmi2Fatal:\n{text}"
    );
    let log = dir.path().join("after-fatal.log");
    assert!(
        !log.exists(),
        "the runner called the FMU after fmi2Fatal:\n{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    assert!(!text.contains(lag::ILLEGAL_CALLS), "{text}");
    // Lag logs from fmi2FreeInstance and fmi2Terminate when it runs them.
    for w in ["fmi2FreeInstance:", "fmi2Terminate:"] {
        assert!(!text.contains(w), "{w} after fmi2Fatal:\n{text}");
    }
}

#[test]
fn an_error_step_still_frees_the_instance_and_makes_no_illegal_call() {
    // The counterpart: after fmi2Error the runner must call fmi2FreeInstance (Lag logs
    // it), but neither fmi2Terminate nor a setter (Lag is in state error and counts
    // them as illegal, reported by fmi2FreeInstance).
    let (status, text, dir) = fixtures::lag_with_late_input(2e6);
    assert!(status.status.code().is_some_and(|c| c != 0), "{text}");
    assert!(
        text.contains("fmi2FreeInstance: instance \"Lag\" freed after 5 steps"),
        "{text}"
    );
    assert!(!text.contains(lag::ILLEGAL_CALLS), "{text}");
    assert!(!text.contains("fmi2Terminate:"), "{text}");
    assert!(!text.contains(lag::CALLED_AFTER_FATAL), "{text}");
    assert!(!dir.path().join("after-fatal.log").exists());
}

// ------------------------------------------------------------------------------------
// The library

/// A `Lag.fmu` loaded in this process (its binary stays loaded while this lives).
fn lag() -> Fmu {
    Fmu::load(fixtures::lag_fmu()).expect("load Lag.fmu")
}

/// An initialized Lag instance named `name` that has done `steps` steps with u = 1.
fn stepped(fmu: &Fmu, name: &str, steps: u32) -> Instance<Stepping> {
    let mut i = Instance::instantiate(fmu, name, InstanceOptions::default()).unwrap();
    i.setup_experiment(None, 0.0, Some(10.0)).unwrap();
    let i = i.enter_initialization_mode().unwrap();
    let mut i = i.exit_initialization_mode().unwrap();
    i.set_real(&[U], &[1.0]).unwrap();
    for n in 0..steps {
        assert_eq!(
            i.do_step(f64::from(n) * H, H).unwrap(),
            runner::StepOutcome::Complete
        );
    }
    i
}

/// Sets u = `u` and steps from t = `steps`·H; returns the error the step must fail with.
fn failing_step(i: &mut Instance<Stepping>, u: f64, steps: u32) -> Error {
    i.set_real(&[U], &[u]).unwrap();
    i.do_step(f64::from(steps) * H, H)
        .expect_err("the step must fail")
}

fn call_status(e: &Error) -> (&'static str, runner::Status) {
    match e {
        Error::Call {
            function, status, ..
        } => (*function, *status),
        other => panic!("not an FMU call error: {other}"),
    }
}

/// `lag::calls_after_fatal` for an instance of `fmu`.
fn calls_after_fatal(library: &Path, c: abi::Component) -> (i32, Option<String>) {
    // SAFETY: the library is kept loaded by the caller's Fmu, and `c` is a Lag
    // instance that returned fmi2Fatal (Lag never frees it) or is live.
    unsafe { lag::calls_after_fatal(library, c) }
}

/// Makes instance `name` return fmi2Fatal after 5 steps; returns it, its raw component
/// and the library path, after checking the error.
fn fatal(fmu: &Fmu, name: &str) -> (Instance<Stepping>, abi::Component, PathBuf) {
    let mut i = stepped(fmu, name, 5);
    let e = failing_step(&mut i, 2e12, 5);
    assert_eq!(
        call_status(&e),
        ("fmi2DoStep", runner::Status::FATAL),
        "{e}"
    );
    let message = e.to_string();
    for w in [
        format!("instance \"{name}\""),
        fmu.path().display().to_string(),
        "fmi2Fatal".to_string(),
        "the input u = 2e+12 is above 1e+12 at t=0.5".to_string(),
    ] {
        assert!(message.contains(&w), "{w:?} missing: {message}");
    }
    let c = i.component();
    let library = i.library().path().to_path_buf();
    assert_eq!(calls_after_fatal(&library, c), (0, None));
    (i, c, library)
}

#[test]
fn after_fatal_the_library_refuses_every_call_and_frees_nothing() {
    // Ended three ways: dropped, terminate (refused, then dropped), reset (same). A
    // fmi2Fatal ends every instance of the loaded FMU, so each way loads it anew.
    for end in ["drop", "terminate", "reset"] {
        let fmu = lag();
        let name = format!("fatal-{end}");
        let (mut i, c, library) = fatal(&fmu, &name);
        let mut y = [f64::NAN];
        let e = i
            .get_real(&[Y], &mut y)
            .expect_err("fmi2GetReal after fmi2Fatal");
        assert!(
            e.to_string().contains("fmi2GetReal") && e.to_string().contains("fmi2Fatal"),
            "{e}"
        );
        assert!(y[0].is_nan(), "get_real wrote {y:?}");
        assert!(i.get_integer(&[N], &mut [0]).is_err());
        assert!(i.get_boolean(&[HIGH], &mut [0]).is_err());
        assert!(i.get_string(&[]).is_err());
        assert!(i.set_real(&[U], &[1.0]).is_err());
        assert!(i.do_step(0.6, H).is_err());
        assert_eq!(
            calls_after_fatal(&library, c),
            (0, None),
            "{name}: a call reached the FMU after fmi2Fatal"
        );
        let lines_before = i.log().len();
        let sink = i.log_sink().clone();
        match end {
            "drop" => drop(i),
            "terminate" => assert!(i.terminate().is_err(), "terminate after fmi2Fatal"),
            _ => assert!(i.reset().is_err(), "reset after fmi2Fatal"),
        }
        // Not even fmi2FreeInstance (nor fmi2Terminate) while dropping.
        assert_eq!(
            calls_after_fatal(&library, c),
            (0, None),
            "{name}: the runner called the FMU after fmi2Fatal"
        );
        let log = sink.lock().unwrap();
        assert_eq!(log.len(), lines_before, "{name}: logged after: {log:?}");
        // Nor can a new instance of the same loaded FMU be made.
        let e = Instance::instantiate(&fmu, "after", InstanceOptions::default()).unwrap_err();
        assert!(
            e.to_string()
                .contains("another instance of this FMU returned fmi2Fatal"),
            "{e}"
        );
    }
}

#[test]
fn calls_after_fatal_are_detected() {
    // Positive control of the detector the test above relies on: raw calls after
    // fmi2Fatal, around the safe wrapper, are counted (fmi2FreeInstance too).
    let fmu = lag();
    let (i, c, library) = fatal(&fmu, "fatal-raw-calls");
    let lib = i.library().fmi2().unwrap().clone();
    let mut y = [0.0];
    // SAFETY: a live component of this library; calling it is illegal, not unsafe:
    // Lag answers without touching the arguments or the callbacks.
    let status = unsafe { (lib.get_real)(c, [Y].as_ptr(), 1, y.as_mut_ptr()) };
    assert_ne!(status, Status::OK);
    assert_eq!(
        calls_after_fatal(&library, c),
        (1, Some("fmi2GetReal".to_string()))
    );
    drop(i);
    // SAFETY: as above; Lag keeps the memory of an instance that returned fmi2Fatal.
    unsafe { (lib.free_instance)(c) };
    assert_eq!(
        calls_after_fatal(&library, c),
        (2, Some("fmi2GetReal".to_string()))
    );
}

#[test]
fn calls_after_fatal_reach_stderr_and_the_log_file() {
    // Positive control of what the CLI tests look for: runs the helper below in a
    // child process with $LAG_AFTER_FATAL_LOG set.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("after-fatal.log");
    let out = e2e::run_ignored_test(
        "helper_calls_free_instance_after_fatal",
        &[(lag::AFTER_FATAL_ENV, log.as_os_str())],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let line = "Lag: instance \"fatal-helper\": fmi2FreeInstance called after fmi2Fatal";
    assert!(stderr.contains(line), "not on stderr:\n{stderr}");
    let written = std::fs::read_to_string(&log).unwrap_or_default();
    assert_eq!(written, format!("{line}\n"));
}

#[test]
#[ignore = "run by calls_after_fatal_reach_stderr_and_the_log_file, in a child process"]
fn helper_calls_free_instance_after_fatal() {
    let fmu = lag();
    let (i, c, _) = fatal(&fmu, "fatal-helper");
    let lib = i.library().fmi2().unwrap().clone();
    drop(i);
    // SAFETY: Lag keeps the memory of an instance that returned fmi2Fatal.
    unsafe { (lib.free_instance)(c) };
}

#[test]
fn after_an_error_the_getters_still_return_the_last_values() {
    // FMI 2.0 allows fmi2Get* in state error ("usable for debugging only"), which is
    // how a user inspects what went wrong; Lag answers them there.
    let fmu = lag();
    let mut i = stepped(&fmu, "error-get-real", 5);
    let mut y5 = lag::Y0;
    for _ in 0..5 {
        y5 = lag::step(y5, 1.0, lag::K, lag::T, H);
    }
    let e = failing_step(&mut i, 2e6, 5);
    assert_eq!(
        call_status(&e),
        ("fmi2DoStep", runner::Status::ERROR),
        "{e}"
    );
    assert!(
        e.to_string().contains("the input u = 2e+06 is above 1e+06"),
        "{e}"
    );

    let mut v = [f64::NAN; 2];
    i.get_real(&[U, Y], &mut v)
        .unwrap_or_else(|e| panic!("fmi2GetReal after fmi2Error: {e}"));
    assert_eq!(v[0], 2e6, "u as set");
    // The last completed step's y, bit for bit (every step here is exactly H, and the
    // failed step changed nothing).
    assert_eq!(v[1].to_bits(), y5.to_bits(), "y = {} vs {y5}", v[1]);
    let mut n = [-1];
    i.get_integer(&[N], &mut n).unwrap();
    assert_eq!(n, [5]);
    let mut high = [-1];
    i.get_boolean(&[HIGH], &mut high).unwrap();
    assert_eq!(high[0] != 0, y5 > lag::THRESHOLD);
    assert_eq!(i.get_string(&[]).unwrap(), Vec::<String>::new());

    // No setter, no further step in state error: the runner refuses them itself.
    assert!(i.set_real(&[U], &[1.0]).is_err());
    assert!(i.do_step(0.5, H).is_err());
    // Dropping calls fmi2FreeInstance only (Lag counts fmi2Terminate or a setter in
    // state error as illegal and reports it when freed).
    let sink = i.log_sink().clone();
    drop(i);
    let log: Vec<String> = sink.lock().unwrap().iter().map(|l| l.to_string()).collect();
    let log = log.join("\n");
    assert!(
        log.contains("fmi2FreeInstance: instance \"error-get-real\" freed after 5 steps"),
        "{log}"
    );
    assert!(!log.contains(lag::ILLEGAL_CALLS), "{log}");
    assert!(!log.contains("fmi2Terminate:"), "{log}");
}

#[test]
fn a_fatal_instance_ends_every_instance_of_its_fmu() {
    // FMI 2.0: after fmi2Fatal "the model computations are irreparably corrupted for
    // all FMU instances". Two Lags from one binary; `a` returns fmi2Fatal at its first
    // step, with $LAG_FATAL_ENDS_ALL set, so Lag reports any later call of `a` *or* `b`
    // (shown to work by fatal_ends_all_reports_the_other_instances_calls below).
    // Both orderings: under Jacobi `b`'s inputs are set before `a` steps.
    for algorithm in ["gauss-seidel", "jacobi"] {
        let dir = tempfile::tempdir().unwrap();
        let fmu = fixtures::lag_fmu();
        let sys = serde_json::json!({
            "instances": [
                {"name": "a", "fmu": fmu, "start": {"u": 2e12}},
                {"name": "b", "fmu": fmu, "start": {"u": 1.0}},
            ],
            "algorithm": algorithm,
            "start": 0.0, "stop": 1.0, "step": H,
            "output": dir.path().join("out.csv"),
        });
        let file = dir.path().join("sys.json");
        std::fs::write(&file, sys.to_string()).unwrap();
        let log = dir.path().join("after-fatal.log");
        let (out, stdout, stderr) = fixtures::output_text(
            fixtures::runner_cmd()
                .arg("system")
                .arg(&file)
                .env(lag::AFTER_FATAL_ENV, &log)
                .env("LAG_FATAL_ENDS_ALL", "1"),
        );
        let text = format!("{stdout}\n{stderr}");
        assert!(
            out.status.code().is_some_and(|c| c != 0),
            "{algorithm}: {text}"
        );
        assert!(
            text.contains("fmi2Fatal") && text.contains("instance \"a\""),
            "{algorithm}: {text}"
        );
        // `b` existed (so there was an instance to call wrongly): Lag logs its
        // fmi2Instantiate.
        assert!(
            text.contains("fmi2Instantiate: instance \"b\" read resource"),
            "{algorithm}: b was not instantiated:\n{text}"
        );
        // No call of `a` or `b` after a's fmi2Fatal: neither fmi2Terminate nor
        // fmi2FreeInstance of `b`, nor anything else.
        assert!(
            !text.contains(lag::CALLED_AFTER_FATAL),
            "{algorithm}: {text}"
        );
        assert!(
            !log.exists(),
            "{algorithm}: {}",
            std::fs::read_to_string(&log).unwrap_or_default()
        );
    }
}

#[test]
fn fatal_ends_all_reports_the_other_instances_calls() {
    // Positive control of the test above: with $LAG_FATAL_ENDS_ALL, a call of `b`
    // after `a` returned fmi2Fatal is reported. In a child process, because the
    // switch is global to the loaded Lag and would end the instances of every other
    // test in this process.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("after-fatal.log");
    let out = e2e::run_ignored_test(
        "helper_calls_another_instance_after_fatal",
        &[
            (lag::AFTER_FATAL_ENV, log.as_os_str()),
            ("LAG_FATAL_ENDS_ALL", std::ffi::OsStr::new("1")),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let line = "Lag: instance \"b\": fmi2GetReal called after fmi2Fatal";
    assert!(stderr.contains(line), "not on stderr:\n{stderr}");
    let written = std::fs::read_to_string(&log).unwrap_or_default();
    assert_eq!(written, format!("{line}\n"), "only b's one raw call");
}

#[test]
#[ignore = "run by fatal_ends_all_reports_the_other_instances_calls, in a child process"]
fn helper_calls_another_instance_after_fatal() {
    let fmu = lag();
    let b = stepped(&fmu, "b", 2);
    let (b_c, library) = (b.component(), b.library().path().to_path_buf());
    let (a, _, _) = fatal(&fmu, "a");
    assert_eq!(
        calls_after_fatal(&library, b_c),
        (0, None),
        "b before any call"
    );
    let lib = b.library().fmi2().unwrap().clone();
    let mut y = [0.0];
    // SAFETY: a live component of this library; calling it is illegal, not unsafe:
    // Lag answers without touching the arguments or the callbacks.
    let status = unsafe { (lib.get_real)(b_c, [Y].as_ptr(), 1, y.as_mut_ptr()) };
    assert_ne!(status, Status::OK);
    assert_eq!(
        calls_after_fatal(&library, b_c),
        (1, Some("fmi2GetReal".to_string()))
    );
    // The library itself calls neither instance again, not even when dropping them.
    drop(b);
    drop(a);
    assert_eq!(
        calls_after_fatal(&library, b_c),
        (1, Some("fmi2GetReal".to_string()))
    );
}
