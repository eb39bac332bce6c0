//! `runner simulate` on our Engine.fmu equals FMPy's `simulate_fmu` for the same
//! experiment: bit for bit where no input is interpolated, to 1e-12 where both
//! importers interpolate an input file (their formulas differ by an ulp or so).

use e2e::fixtures::{self, Experiment, Table};
use std::path::Path;

const OUTPUTS: [&str; 10] = [
    "torque",
    "power",
    "torque_full_load",
    "crank_speed",
    "n",
    "load_torque",
    "throttle_position",
    "T_emax",
    "e_T",
    "n_T",
];

fn runner(args: &[&str]) -> Table {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = fixtures::output_text(
        fixtures::runner_cmd()
            .arg("simulate")
            .arg(e2e::fmu("Engine"))
            .args(args)
            .arg("--output")
            .arg(&out),
    );
    assert!(
        status.status.success(),
        "runner {args:?} failed:\n{stdout}\n{stderr}"
    );
    Table::read(&out)
}

/// Compares every output column; `rel = 0` demands identical bits.
fn compare(what: &str, ours: &Table, fmpy: &Table, rel: f64) {
    assert_eq!(
        ours.column("time"),
        fmpy.column("time"),
        "{what}: time grid"
    );
    for c in OUTPUTS {
        for (i, (a, b)) in ours.column(c).iter().zip(fmpy.column(c)).enumerate() {
            let ok = if rel == 0.0 {
                a.to_bits() == b.to_bits()
            } else {
                (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
            };
            assert!(ok, "{what}: {c} row {i}: runner {a:e} vs FMPy {b:e}");
        }
    }
}

#[test]
fn default_bench_run_is_bit_identical_to_fmpy() {
    let ours = runner(&[]);
    let fmpy = fixtures::fmpy_simulate(
        &e2e::fmu("Engine"),
        &Experiment {
            stop_time: 10.0,
            step: Some(0.01),
            validate: true,
            ..Default::default()
        },
    );
    assert_eq!(ours.rows.len(), 1001);
    compare("default bench run", &ours, &fmpy, 0.0);
}

#[test]
fn start_values_give_the_same_run_as_in_fmpy() {
    let starts = [
        ("P_emax", 45e3),
        ("n_P", 5500.0),
        ("e_n", 0.45),
        ("throttle_rate", 2.0),
    ];
    let ours = runner(&[
        "--stop-time",
        "5",
        "--step-size",
        "0.005",
        "--start",
        "P_emax=45000",
        "--start",
        "n_P=5500",
        "--start",
        "e_n=0.45",
        "--start",
        "throttle_rate=2",
    ]);
    let fmpy = fixtures::fmpy_simulate(
        &e2e::fmu("Engine"),
        &Experiment {
            stop_time: 5.0,
            step: Some(0.005),
            start_values: &starts,
            validate: true,
            ..Default::default()
        },
    );
    compare("start values", &ours, &fmpy, 0.0);
}

#[test]
fn driven_engine_with_an_input_file_matches_fmpy() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    // A speed sweep with a pedal blip; rows off the 0.01 s grid, so both importers
    // interpolate linearly between them.
    std::fs::write(
        &input,
        "time,speed,throttle\n0,80,0.3\n1.005,300,0.3\n1.5,320,1\n3.333,650,1\n4,500,0.1\n5,90,0\n",
    )
    .unwrap();
    let ours = runner(&[
        "--stop-time",
        "5",
        "--step-size",
        "0.01",
        "--start",
        "bench=false",
        "--input",
        input.to_str().unwrap(),
    ]);
    let fmpy = fixtures::fmpy_simulate(
        &e2e::fmu("Engine"),
        &Experiment {
            stop_time: 5.0,
            step: Some(0.01),
            start_values: &[("bench", 0.0)],
            input: Some(Path::new(&input)),
            validate: true,
            ..Default::default()
        },
    );
    // The speed follows the file: the runner really drove the engine. As in FMPy, the
    // row at t = 1 holds the outputs after the step from 0.99, whose input was the
    // file's value at 0.99 (held over the step).
    let w = ours.column("crank_speed");
    let at = |t: f64| 80.0 + 220.0 * t / 1.005;
    assert!(
        (w[100] - at(0.99)).abs() < 1e-9,
        "speed at t = 1: {} vs {}",
        w[100],
        at(0.99)
    );
    compare("driven engine with input file", &ours, &fmpy, 1e-12);
}

#[test]
fn default_step_for_another_stop_time_is_fmpys() {
    // `--stop-time 30` alone: FMPy doubles the DefaultExperiment's 0.01 s while it
    // makes more than 1000 steps, to 0.04 s (750 steps); 1/500 of the interval or
    // the plain stepSize would give other grids.
    let ours = runner(&["--stop-time", "30"]);
    let fmpy = fixtures::fmpy_simulate(
        &e2e::fmu("Engine"),
        &Experiment {
            stop_time: 30.0,
            step: None,
            validate: true,
            ..Default::default()
        },
    );
    assert_eq!(ours.rows.len(), 751);
    compare("stop 30, default step", &ours, &fmpy, 0.0);
}
