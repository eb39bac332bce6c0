//! Driveline.fmu in FMPy (PyPI): its default experiment against the tractive balance's
//! closed form, and bad parameters refused with the FMU's message. (FMPy's validation
//! and `fmutool -check` run for every packed FMU in fmu_tools.rs.) The checks and their
//! tolerances are in tests/python/driveline_fmpy.py.

use e2e::{fmu, run_python_file};

fn check(name: &str) -> String {
    run_python_file(
        "driveline_fmpy.py",
        &[name, fmu("Driveline").to_str().unwrap()],
    )
}

e2e::test_cases! { check;
    fmpy_simulates_the_default_flying_start_as_the_closed_form => "defaults",
    bad_parameters_are_refused_with_their_names => "rejects",
}
