//! `runner system sys.json`: two instances of the C FMU `Lag` in one process,
//! connected, stepped with Gauss–Seidel and with Jacobi. They are checked against the
//! sequences the two definitions predict, computed here from the model's discrete recursion.
//!
//! All comparisons are exact (`==` on f64). The runner only moves values between the
//! instances, and the CSV writes the shortest round-trip text. [`lag::step`] does the
//! FMU's arithmetic bit for bit, so any difference is a master-algorithm error.

use std::path::Path;

use e2e::fixtures::{self, lag, Table};

/// Lag parameters (T, k, y0) of the two instances.
const A: (f64, f64, f64) = (0.5, 2.0, 0.0);
const B: (f64, f64, f64) = (0.2, 1.0, 0.1);
const U: f64 = 1.0;

fn instance(
    name: &str,
    fmu: &Path,
    (t, k, y0): (f64, f64, f64),
    u: Option<f64>,
) -> serde_json::Value {
    let mut start = serde_json::json!({"T": t, "k": k, "y0": y0});
    if let Some(u) = u {
        start["u"] = u.into();
    }
    serde_json::json!({"name": name, "fmu": fmu, "start": start})
}

/// Writes `file` to `<dir>/<name>.json` and runs `runner system` on it.
fn system(
    dir: &Path,
    name: &str,
    file: &serde_json::Value,
) -> (std::process::Output, String, String) {
    let sys = dir.join(format!("{name}.json"));
    std::fs::write(&sys, serde_json::to_string_pretty(file).unwrap()).unwrap();
    fixtures::output_text(fixtures::runner_cmd().arg("system").arg(&sys))
}

/// Runs `runner system` on `file`, which it must refuse (a non-zero exit); returns
/// its stderr.
fn system_error(dir: &Path, file: &serde_json::Value) -> String {
    let (out, stdout, stderr) = system(dir, "sys", file);
    assert!(
        out.status.code().is_some_and(|c| c != 0),
        "{stdout}\n{stderr}"
    );
    stderr
}

/// Writes the system to `<algorithm>.json`, runs `runner system`, returns the results.
fn run_system(
    dir: &Path,
    instances: Vec<serde_json::Value>,
    connections: &[&str],
    algorithm: &str,
) -> Table {
    let file = serde_json::json!({
        "instances": instances,
        "connections": connections,
        "algorithm": algorithm,
        "start": 0.0, "stop": 2.0, "step": 0.1,
        "record": ["a.y", "b.y", "a.n", "b.n"],
        "output": "out.csv",
    });
    let (out, stdout, stderr) = system(dir, algorithm, &file);
    assert!(
        out.status.success(),
        "runner system {algorithm} failed:\n{stdout}\n{stderr}"
    );
    // Lag counts calls made in a state that forbids them and reports them when freed.
    assert!(
        !stderr.contains(lag::ILLEGAL_CALLS),
        "{algorithm}: the runner made an illegal call:\n{stderr}"
    );
    // Two instances of one binary in one process, each created and freed on its own.
    for name in ["a", "b"] {
        let freed = format!("fmi2FreeInstance: instance \"{name}\" freed after 20 steps");
        assert!(
            stderr.contains(&freed),
            "{algorithm}: no {freed:?}:\n{stderr}"
        );
    }
    Table::read(&dir.join("out.csv"))
}

/// `a.y → b.u`, `a.u = U`. Gauss–Seidel steps `a` first and gives `b` the output
/// `a` has at the end of the step (`ya[n+1]`); Jacobi gives `b` the output of the
/// previous communication point (`ya[n]`): a one-step delay.
fn series_expected(t: &[f64], jacobi: bool) -> (Vec<f64>, Vec<f64>) {
    let (mut ya, mut yb) = (vec![A.2], vec![B.2]);
    for (n, h) in fixtures::steps(t).into_iter().enumerate() {
        ya.push(lag::step(ya[n], U, A.1, A.0, h));
        let ub = if jacobi { ya[n] } else { ya[n + 1] };
        yb.push(lag::step(yb[n], ub, B.1, B.0, h));
    }
    (ya, yb)
}

fn check(what: &str, r: &Table, (ya, yb): (Vec<f64>, Vec<f64>)) {
    assert_eq!(r.names, ["time", "a.y", "b.y", "a.n", "b.n"], "{what}");
    assert_eq!(r.rows.len(), 21, "{what}");
    assert_eq!(r.column("a.y"), ya, "{what}: a.y");
    assert_eq!(r.column("b.y"), yb, "{what}: b.y");
    let n: Vec<f64> = (0..21).map(f64::from).collect();
    assert_eq!(r.column("a.n"), n, "{what}: a.n");
    assert_eq!(r.column("b.n"), n, "{what}: b.n");
}

#[test]
fn two_lags_in_series_gauss_seidel_and_jacobi() {
    let fmu = fixtures::lag_fmu();
    let dir = tempfile::tempdir().unwrap();
    let instances = || {
        vec![
            instance("a", &fmu, A, Some(U)),
            instance("b", &fmu, B, None),
        ]
    };
    let gs = run_system(dir.path(), instances(), &["a.y -> b.u"], "gauss-seidel");
    let jacobi = run_system(dir.path(), instances(), &["a.y -> b.u"], "jacobi");
    let t = gs.column("time");
    assert_eq!(jacobi.column("time"), t);
    // Exactly the grid t_n = n·0.1 (FMPy's formula; the CSV writes round-trip text).
    let grid: Vec<f64> = (0..21).map(|n| f64::from(n) * 0.1).collect();
    assert_eq!(t, grid, "time grid");
    check("gauss-seidel", &gs, series_expected(&t, false));
    check("jacobi", &jacobi, series_expected(&t, true));
    // The upstream lag is the same in both; the downstream one differs.
    assert_eq!(gs.column("a.y"), jacobi.column("a.y"));
    assert_ne!(gs.column("b.y"), jacobi.column("b.y"));
}

#[test]
fn gauss_seidel_follows_the_connections_not_the_file_order() {
    // "b" is listed first but consumes "a": Gauss–Seidel must still step "a" first.
    let fmu = fixtures::lag_fmu();
    let dir = tempfile::tempdir().unwrap();
    let gs = run_system(
        dir.path(),
        vec![
            instance("b", &fmu, B, None),
            instance("a", &fmu, A, Some(U)),
        ],
        &["a.y -> b.u"],
        "gauss-seidel",
    );
    let t = gs.column("time");
    check(
        "gauss-seidel, reversed file order",
        &gs,
        series_expected(&t, false),
    );
}

#[test]
fn two_lags_in_a_feedback_loop() {
    // a.y → b.u and b.y → a.u: no direct feedthrough, so no algebraic loop, and
    // nothing but the file order to choose the Gauss–Seidel order by.
    let fmu = fixtures::lag_fmu();
    let dir = tempfile::tempdir().unwrap();
    let a = (0.5, -0.8, 1.0);
    let b = (0.3, 1.5, 0.5);
    let instances = || vec![instance("a", &fmu, a, None), instance("b", &fmu, b, None)];
    let connections = ["a.y -> b.u", "b.y -> a.u"];
    let jacobi = run_system(dir.path(), instances(), &connections, "jacobi");
    let gs = run_system(dir.path(), instances(), &connections, "gauss-seidel");
    let t = jacobi.column("time");

    let simulate = |jacobi: bool| {
        let (mut ya, mut yb) = (vec![a.2], vec![b.2]);
        for (n, h) in fixtures::steps(&t).into_iter().enumerate() {
            ya.push(lag::step(ya[n], yb[n], a.1, a.0, h));
            // Gauss–Seidel: neither has direct feedthrough, so the file order decides
            // (ties go to the earlier instance): `a` first, and `b` sees its new output.
            let ub = if jacobi { ya[n] } else { ya[n + 1] };
            yb.push(lag::step(yb[n], ub, b.1, b.0, h));
        }
        (ya, yb)
    };
    check("jacobi loop", &jacobi, simulate(true));
    check("gauss-seidel loop", &gs, simulate(false));
}

#[test]
fn gauss_seidel_steps_the_feedthrough_instance_after_its_feeder() {
    // A loop of a Lag `a` (no feedthrough) and a Gain `b` (y = k·u: its output depends
    // directly on its input, per its ModelStructure). The master's rule: an instance
    // with direct feedthrough steps after the instances feeding it, so `a` steps first
    // and `b` passes on a's new output at once, whatever the file order.
    let (lag_fmu, gain_fmu) = (fixtures::lag_fmu(), fixtures::gain_fmu());
    let dir = tempfile::tempdir().unwrap();
    let a = (0.5, -0.8, 1.0);
    let b = (1.0, 0.5, 0.0); // only k matters for the gain
    let connections = ["a.y -> b.u", "b.y -> a.u"];
    for b_listed_first in [false, true] {
        let mut instances = vec![
            instance("a", &lag_fmu, a, None),
            instance("b", &gain_fmu, b, None),
        ];
        if b_listed_first {
            instances.reverse();
        }
        let gs = run_system(dir.path(), instances, &connections, "gauss-seidel");
        let t = gs.column("time");
        // Initialization follows the feedthrough too: b's input is a's start output,
        // so the first row already has yb = k·ya.
        let (mut ya, mut yb) = (vec![a.2], vec![b.1 * a.2]);
        for (n, h) in fixtures::steps(&t).into_iter().enumerate() {
            ya.push(lag::step(ya[n], yb[n], a.1, a.0, h));
            yb.push(b.1 * ya[n + 1]);
        }
        // (b first would give yb[n+1] = k·ya[n]: the same ya, a delayed yb.)
        check(
            &format!("lag-gain loop, b listed first: {b_listed_first}"),
            &gs,
            (ya, yb),
        );
    }
}

#[test]
fn an_instance_in_initialization_mode_is_freed_without_fmi2_terminate() {
    // `b` (listed first) refuses to leave initialization mode (T = −1 < 0), while `a`
    // is still in it. FMI 2.0 allows fmi2Terminate only in stepComplete, stepFailed
    // and stepCanceled: `a` must get fmi2FreeInstance alone, and `b` (after its
    // fmi2Error) too. Lag reports any call made in a forbidden state when freed.
    let fmu = fixtures::lag_fmu();
    let dir = tempfile::tempdir().unwrap();
    let file = serde_json::json!({
        "instances": [instance("b", &fmu, (-1.0, 1.0, 0.0), None), instance("a", &fmu, A, Some(U))],
        "stop": 1.0, "step": 0.1,
    });
    let stderr = system_error(dir.path(), &file);
    // The error names the instance, the call, the FMU file and the FMU's reason.
    for w in [
        "instance \"b\"",
        "fmi2ExitInitializationMode returned fmi2Error",
        &fmu.display().to_string(),
        "the time constant T = -1 must be > 0",
    ] {
        assert!(stderr.contains(w), "the error lacks {w:?}:\n{stderr}");
    }
    assert!(
        !stderr.contains(lag::ILLEGAL_CALLS) && !stderr.contains("fmi2Terminate"),
        "an illegal fmi2Terminate:\n{stderr}"
    );
    for name in ["a", "b"] {
        let freed = format!("fmi2FreeInstance: instance \"{name}\" freed after 0 steps");
        assert!(stderr.contains(&freed), "no {freed:?}:\n{stderr}");
    }
}

#[test]
fn a_bad_connection_is_named() {
    let fmu = fixtures::lag_fmu();
    let dir = tempfile::tempdir().unwrap();
    let with_connection = |connection: &str| {
        serde_json::json!({
            "instances": [instance("a", &fmu, A, Some(U)), instance("b", &fmu, B, None)],
            "connections": [connection],
            "stop": 1.0, "step": 0.1,
        })
    };
    let stderr = system_error(dir.path(), &with_connection("a.yy -> b.u"));
    assert!(
        stderr.contains("no variable \"a.yy\"; did you mean \"a.y\"?"),
        "no suggestion of a.y for a.yy:\n{stderr}"
    );
    // An output into an output is no connection either: the runner names the
    // connection and why, in its own words.
    let stderr = system_error(dir.path(), &with_connection("a.y -> b.y"));
    assert!(
        stderr.contains("connection \"a.y -> b.y\": b.y is not an input (its causality is output)"),
        "{stderr}"
    );
}
