//! `scenarios/two_engines.json`: the bench Engine's crank speed drives a second, driven
//! Engine with another characteristic (e_n = 0.3). That is two instances of the same FMU in
//! one system, under Gauss–Seidel and Jacobi. The driven engine's torque is checked against
//! FMPy running that FMU alone (needs the venv's FMPy).

use e2e::fixtures::{self, Experiment, Table};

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
    fixtures::runner_system(&file, &out).0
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
    // And it computes its own characteristic at that speed. FMPy runs the same FMU alone with
    // the scenario's start values (driven, e_n = 0.3, throttle 0.6) and these speeds as its
    // input file. It gives the same torque bit for bit. Under Gauss–Seidel the step from t_n
    // already sees the bench's speed at t_{n+1}. FMPy applies the file's value at t_n to the
    // step from t_n, so the file carries bench[n + 1] at t_n. It is written with the grid's own
    // times, so FMPy's interpolation weighs 0 and 1: exact. Row 0 is left out: there the system
    // has exchanged the bench's initial speed, while FMPy's row 0 already holds the file's
    // value for the first step.
    let time = t.column("time");
    let mut csv = String::from("time,speed\n");
    for (n, tn) in time.iter().enumerate() {
        let speed = bench[(n + 1).min(bench.len() - 1)];
        csv.push_str(&format!("{tn:?},{speed:?}\n"));
    }
    let input = fixtures::input_csv(&csv);
    let fmpy = fixtures::fmpy_simulate(
        &e2e::fmu("Engine"),
        &Experiment {
            stop_time: 12.0,
            step: Some(0.01),
            start_values: &[("bench", 0.0), ("e_n", 0.3), ("throttle", 0.6)],
            input: Some(&input),
            validate: true,
            outputs: &["crank_speed", "torque"],
            ..Default::default()
        },
    );
    assert_eq!(fmpy.column("time"), time, "the same grid");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&fmpy.column("crank_speed")[1..]),
        bits(&driven[1..]),
        "the speed FMPy fed in"
    );
    assert_eq!(
        bits(&fmpy.column("torque")[1..]),
        bits(&t.column("flexible.torque")[1..]),
        "flexible.torque vs FMPy's"
    );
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
