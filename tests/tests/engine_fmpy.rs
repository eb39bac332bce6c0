//! Engine.fmu in FMPy (PyPI): validation, default and parameterised runs, and the
//! published curves of paper 1 reproduced. The checks and their tolerances are in
//! tests/python/engine_fmpy.py, next to the closed forms they compare against.

use e2e::{fmu, run_python_file};

fn check(name: &str) -> String {
    run_python_file("engine_fmpy.py", &[name, fmu("Engine").to_str().unwrap()])
}

#[test]
fn fmpy_finds_no_problems() {
    assert!(check("validate").contains("No problems found"));
    // The command users type, too.
    let out = std::process::Command::new(e2e::python())
        .args(["-m", "fmpy", "validate"])
        .arg(fmu("Engine"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("No problems found"),
        "{stdout}"
    );
}

#[test]
fn fmpy_simulates_defaults_and_start_values() {
    check("defaults");
}

#[test]
fn torque_curves_of_fig9_match_the_closed_form() {
    check("fig9");
}

#[test]
fn bench_reaches_the_brake_balance_after_the_throttle_step() {
    check("bench");
}

#[test]
fn bench_steady_states_of_fig11() {
    check("steady_curves");
}

#[test]
fn out_of_range_parameters_are_rejected_with_a_message() {
    check("rejects");
}
