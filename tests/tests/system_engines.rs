//! `scenarios/two_engines.json`: the bench Engine's crank speed drives a second,
//! driven Engine with another characteristic (e_n = 0.3) — two instances of the same
//! FMU in one system, under Gauss–Seidel and Jacobi.

use e2e::fixtures::{self, Table};
use std::path::Path;

/// Runs the scenario file with `algorithm` in place of Gauss–Seidel, from a copy in
/// a temporary folder (its relative FMU path made absolute).
fn run(algorithm: &str) -> Table {
    let root = e2e::workspace_root();
    let engine = e2e::fmu("Engine"); // packed, or a clear failure
    let text = std::fs::read_to_string(root.join("scenarios/two_engines.json")).unwrap();
    let text = text
        .replace(
            "\"../target/fmu/Engine.fmu\"",
            &format!("{:?}", engine.to_str().unwrap()),
        )
        .replace("\"gauss-seidel\"", &format!("\"{algorithm}\""));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("two_engines.json");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = fixtures::output_text(
        fixtures::runner_cmd()
            .arg("system")
            .arg(&file)
            .arg("--output")
            .arg(&out),
    );
    assert!(
        status.status.success(),
        "runner system failed:\n{stdout}\n{stderr}"
    );
    Table::read(Path::new(&out))
}

#[test]
fn gauss_seidel_feeds_the_speed_of_the_same_step() {
    let t = run("gauss-seidel");
    let (bench, driven) = (
        t.column("bench.crank_speed"),
        t.column("flexible.crank_speed"),
    );
    assert_eq!(t.rows.len(), 1201);
    // The bench steps first (the connection graph), so the driven engine gets the
    // speed of the same communication point: equal bits on every row.
    assert_eq!(bench, driven);
    // And it computes its own characteristic at that speed: 0.6 (a w^2 + b w + c)
    // with e_n = 0.3 (MODELS.md section 1), in the polynomial range (above idle, below
    // the droop) all run long; 1e-12 relative: rounding only.
    let (w_p, p) = (6000.0 * std::f64::consts::PI / 30.0, 60e3);
    let t_p = p / w_p;
    let a = -t_p / (2.0 * w_p * w_p * 0.7);
    let (b, c) = (-2.0 * a * 0.3 * w_p, t_p * (3.0 - 1.2) / 1.4);
    for (w, torque) in driven.iter().zip(t.column("flexible.torque")) {
        let expected = 0.6 * ((a * w + b) * w + c);
        assert!(
            (torque - expected).abs() <= 1e-12 * expected,
            "w = {w}: {torque} vs {expected}"
        );
    }
    // The speed really moved (the 20 -> 60 % step at 2 s).
    assert!(bench.last().unwrap() - bench[0] > 200.0);
}

#[test]
fn jacobi_feeds_the_speed_of_the_previous_step() {
    let (gs, jacobi) = (run("gauss-seidel"), run("jacobi"));
    let bench = jacobi.column("bench.crank_speed");
    let driven = jacobi.column("flexible.crank_speed");
    // The bench itself does not depend on the other instance: identical either way.
    assert_eq!(bench, gs.column("bench.crank_speed"));
    // Both start from the values exchanged at initialisation; then the driven
    // engine sees the bench's output from one communication step earlier.
    assert_eq!(driven[0], bench[0]);
    for n in 1..bench.len() {
        assert_eq!(driven[n], bench[n - 1], "row {n}");
    }
    assert_ne!(driven, bench);
}
