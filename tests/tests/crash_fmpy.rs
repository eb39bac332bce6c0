//! Crash.fmu in FMPy (PyPI). The default experiment plays back paper 3's Table 1, and the
//! J211 route equals SciPy's filter. The barrier impact matches its closed forms and
//! brute-force criteria. Bad records are refused, and a run past the record's end ends at it.
//! The Python checks and their tolerances are in tests/python/crash_fmpy.py, next to the
//! references they compare against.

use e2e::fixtures::{compare, fmpy_simulate, runner_simulate, Bound, Experiment};
use e2e::{fmu, run_python_file};

fn check(name: &str) -> String {
    run_python_file("crash_fmpy.py", &[name, fmu("Crash").to_str().unwrap()])
}

e2e::test_cases! { check;
    the_default_experiment_plays_back_table1 => "defaults",
    the_printed_g_column_divides_by_10 => "g_column",
    the_cfc_route_equals_scipy => "scipy_filter",
    the_barrier_impact_matches_closed_forms_and_brute_force_criteria => "barrier",
    bad_records_are_refused_with_the_fmus_message => "rejects",
    the_calls_around_the_records_end_follow_the_state_machine => "terminated_calls",
}

/// A run past the record's end (to 0.2 s) ends at it, 0.16 s, in both importers. The FMU
/// answers the step past it with fmi2Discard and fmi2Terminated = true (FMI 2.0 section
/// 4.2.3). On that FMPy's `simulate_fmu` and `runner simulate` end the run with its results,
/// and no error. The rows are those of the default experiment.
#[test]
fn a_run_past_the_records_end_ends_at_it_in_fmpy_and_the_runner() {
    let crash = fmu("Crash");
    let e = Experiment {
        stop_time: 0.2,
        ..Experiment::default()
    };
    let (runner, text) = runner_simulate(&crash, &e.runner_args(), &[]);
    assert!(
        text.contains("note: the run ended early at t=0.16")
            && text.contains("table1.csv ends at 0.16 s"),
        "{text}"
    );
    let mut fmpy = fmpy_simulate(&crash, &e);
    // FMPy samples the last successful time once more when the FMU terminates
    // (`recorder.sample(time, force=True)`): the same row twice.
    let n = fmpy.rows.len();
    assert!(n >= 2 && fmpy.rows[n - 1] == fmpy.rows[n - 2], "{fmpy:?}");
    fmpy.rows.pop();
    let whole = fmpy_simulate(
        &crash,
        &Experiment {
            stop_time: 0.16,
            ..Experiment::default()
        },
    );
    let columns = ["x", "v", "a", "a_peak_g", "HIC15", "x_perm", "restitution"];
    compare("Crash to 0.2 s", &runner, &fmpy, &columns, Bound::Exact);
    compare("the default run", &runner, &whole, &columns, Bound::Exact);
    let t = runner.column("time");
    assert_eq!(t.len(), 21, "Table 1's 21 rows");
    assert!((t[20] - 0.16).abs() < 1e-15, "{t:?}");
    println!(
        "Crash to 0.2 s: both importers end at t = {} after 21 rows",
        t[20]
    );
}
