//! LateralDynamics.fmu in FMPy: validation, the default experiment, the published
//! cases of paper 2 and the LQR gain against SciPy. The checks and their tolerances
//! are in tests/python/lateral_fmpy.py, next to the closed forms they compare with.

use e2e::{fmu, run_python_file};

fn check(name: &str) -> String {
    run_python_file(
        "lateral_fmpy.py",
        &[name, fmu("LateralDynamics").to_str().unwrap()],
    )
}

e2e::test_cases! { check;
    lqr_gain_equals_scipy_at_several_speeds => "gains",
    default_experiment_is_the_published_lqr_case => "defaults",
    fixed_wheel_deviation_grows_without_bound => "fixed_wheel",
    sinusoidal_steering_case_runs_as_the_closed_form => "sine",
    steering_impulse_case_runs_as_the_closed_form => "impulse",
    lqr_returns_to_the_path_from_both_disturbances => "lqr_cases",
    lane_change_by_y_ref_is_tracked => "lane_change",
    yaw_response_matches_the_textbook_bicycle_model => "yaw_response",
    varying_speed_matches_the_body_fixed_ode => "speed",
    bad_parameters_are_rejected_naming_them => "rejects",
}

#[test]
fn fmpy_finds_no_problems() {
    assert!(check("validate").contains("No problems found"));
}

#[test]
fn driver_loses_stability_beyond_the_critical_delay() {
    let out = check("driver");
    // The critical delay of the Python check (phase-margin closed form, numpy) against
    // the crate's bisection on the closed-loop eigenvalues with a Padé model of the
    // delay. The Padé error at the crossover (ωτ ≈ 0.73) is below 1e-13 and both
    // searches stop below 1e-10 s; they agree to 2e-10 relative. Tolerance 1e-9.
    let numpy: f64 = out
        .lines()
        .find_map(|l| l.split("critical delay ").nth(1))
        .and_then(|rest| rest.trim_end_matches(" s").parse().ok())
        .expect("the check prints the critical delay");
    let lp = lateral::control::SteeringLoop::new(
        &lateral::vehicle::Vehicle::RAJAMANI_SEDAN,
        20.0,
        16.0,
        None,
        Some(&lateral::control::Driver::TYPICAL),
    );
    let rust = lateral::control::critical_delay(&lp, 2.0, 1e-11)
        .unwrap()
        .unwrap();
    assert!(
        (rust - numpy).abs() <= 1e-9 * numpy,
        "critical delay: Rust bisection {rust}, numpy phase margin {numpy}"
    );
    println!("critical driver delay at 20 m/s: Rust (Pade bisection) {rust:.10} s, numpy (phase margin) {numpy:.10} s");
}
