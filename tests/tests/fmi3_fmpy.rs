//! Our FMI 3.0 FMUs (`target/fmu/fmi3/<Model>.fmu`) in FMPy: validation, and the same
//! results as the FMI 2.0 FMU bit for bit (one binary serves both). Then the call-level
//! counterparts of the FMI 2.0 ABI checks through FMPy's `FMU3Slave`:
//! - the state table, illegal call sequences, bad arguments, refused calls;
//! - FMU state round trips, two instances in two threads;
//! - a run past the end of Crash's record.
//!
//! The checks are in tests/python/fmi3_fmpy.py; fmutool's FMI 3.0 checks are here.

use e2e::{fmu, fmu3, run_python_file, MODELS};

fn check(name: &str, args: &[&std::path::Path]) -> String {
    let args: Vec<&str> = std::iter::once(name)
        .chain(args.iter().map(|p| p.to_str().unwrap()))
        .collect();
    run_python_file("fmi3_fmpy.py", &args)
}

/// The check of fmi3_fmpy.py named `name` on each model's FMI 3.0 FMU.
fn check_each_model(name: &str) {
    for model in MODELS {
        check(name, &[&fmu3(model)]);
    }
}

e2e::test_cases! { check_each_model;
    illegal_calls_are_refused_and_the_instance_stays_usable => "illegal",
    the_state_table_is_followed_and_refused_calls_change_nothing => "state_table",
    bad_arguments_are_errors_naming_what_was_wrong => "bad_arguments",
    what_is_not_offered_is_refused_with_a_clear_status => "refused",
}

#[test]
fn fmpy_finds_no_problems_in_any_fmi3_fmu() {
    let fmus: Vec<_> = MODELS.iter().map(|m| fmu3(m)).collect();
    let paths: Vec<&std::path::Path> = fmus.iter().map(|p| p.as_path()).collect();
    let out = check("validate", &paths);
    assert_eq!(
        out.matches("no problems found").count(),
        MODELS.len(),
        "{out}"
    );
}

/// fmu-manipulation-toolbox 2.0 checks FMI 3.0 archives too (conformity against the
/// schema, then its semantic checks).
#[test]
fn fmutool_finds_every_fmi3_fmu_compliant_with_no_semantic_error() {
    for model in MODELS {
        let fmu = fmu3(model);
        e2e::fmutool_check(&fmu, "3");
        println!(
            "{}: compliant with FMI 3.0, no semantic error",
            fmu.display()
        );
    }
}

#[test]
fn fmi3_results_equal_fmi2_results_bit_for_bit() {
    for model in MODELS {
        check("same_results", &[&fmu(model), &fmu3(model)]);
    }
}

#[test]
fn a_run_past_the_crash_record_ends_at_it() {
    check("ended", &[&fmu("Crash"), &fmu3("Crash")]);
}

/// Crash's record ends after 20 steps of its default experiment, before the 65 steps
/// this check takes; its FMU states are checked by the FMI 2.0 tests.
#[test]
fn fmu_state_round_trips_continue_identically() {
    for model in ["Driveline", "Engine", "LateralDynamics"] {
        check("state", &[&fmu3(model)]);
    }
}

#[test]
fn two_instances_in_two_threads_are_independent() {
    for (model, parameter) in [
        ("Driveline", "m"),
        ("Engine", "J_e"),
        ("LateralDynamics", "m"),
    ] {
        let fmu = fmu3(model);
        run_python_file(
            "fmi3_fmpy.py",
            &["threads", fmu.to_str().unwrap(), parameter],
        );
    }
}
