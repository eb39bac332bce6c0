//! Engine.fmu in FMPy (PyPI): validation, default and parameterised runs, and the
//! published curves of paper 1 reproduced. The checks and their tolerances are in
//! tests/python/engine_fmpy.py, next to the closed forms they compare against.

use e2e::{fmu, run_python_file};

fn check(name: &str) -> String {
    run_python_file("engine_fmpy.py", &[name, fmu("Engine").to_str().unwrap()])
}

e2e::test_cases! { check;
    fmpy_simulates_defaults_and_start_values => "defaults",
    torque_curves_of_fig9_match_the_closed_form => "fig9",
    bench_reaches_the_brake_balance_after_the_throttle_step => "bench",
    bench_steady_states_of_fig11 => "steady_curves",
    out_of_range_parameters_are_rejected_with_a_message => "rejects",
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
