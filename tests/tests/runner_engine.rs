//! `runner simulate` on our Engine.fmu equals FMPy's `simulate_fmu` for the same
//! experiment: bit for bit where no input is interpolated, to 1e-12 where both
//! importers interpolate an input file (their formulas differ by an ulp or so).

use e2e::fixtures::{self, compare, Bound, Experiment, InputFile, Parity, Table};

/// The outputs compared in every run.
const OUTPUTS: [&str; 11] = [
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
    "n_Pmax",
];

#[test]
fn default_bench_run_is_bit_identical_to_fmpy() {
    let fmu = e2e::fmu("Engine");
    let (ours, _) = fixtures::runner_simulate(&fmu, &[] as &[&str], &[]);
    let fmpy = fixtures::fmpy_simulate(
        &fmu,
        &Experiment {
            stop_time: 10.0,
            step: Some(0.01),
            validate: true,
            ..Default::default()
        },
    );
    assert_eq!(ours.rows.len(), 1001);
    compare("default bench run", &ours, &fmpy, &OUTPUTS, Bound::Exact);
}

/// The Engine's experiment in these cases, before each case's changes: 0 to 5 s in
/// steps of 0.01 s, validated by FMPy.
const ENGINE: Experiment<'static> = Experiment {
    start_time: 0.0,
    stop_time: 5.0,
    step: Some(0.01),
    start_values: &[],
    input: None,
    validate: true,
    outputs: &[],
};

/// An Engine case run by the runner and FMPy, compared on [`OUTPUTS`].
fn engine_case(experiment: Experiment<'static>, input: Option<InputFile>, bound: Bound) -> Parity {
    Parity {
        fmu: || e2e::fmu("Engine"),
        experiment,
        input,
        columns: &OUTPUTS,
        bound,
        check: |_| {},
    }
}

e2e::test_cases! { Parity::run;
    /// Start values of parameters and no input: bit for bit. Equal runs would also
    /// pass if the shared Experiment plumbing dropped the start values for both
    /// importers, so the check asks paper 1's definitions whether the FMU got them.
    start_values_give_the_same_run_as_in_fmpy => &Parity {
        check: |ours| {
            // Eq. 8: T_emax = T_P (3 − e_n) / 2 with T_P = P_emax / ω_P; the same real
            // number as the FMU computes, rounded in another order (n_P·π/30 here,
            // n_P·(π/30) there): a few ulps, 1e-15 relative.
            let t_p = 45e3 / (5500.0 * std::f64::consts::PI / 30.0);
            let t_emax = ours.column("T_emax");
            let expected = t_p * (3.0 - 0.45) / 2.0;
            assert!(
                (t_emax[0] - expected).abs() <= 1e-15 * expected,
                "T_emax = {} vs {expected} from P_emax = 45 kW, n_P = 5500 rpm, e_n = 0.45",
                t_emax[0]
            );
            // n_T = e_n n_P (eq. 7) and e_T = 1.5 − 0.5 e_n (eq. 8): one rounding each,
            // the same as the FMU's, so exact.
            assert_eq!(ours.column("n_T")[0], 0.45 * 5500.0);
            assert_eq!(ours.column("e_T")[0], 1.5 - 0.5 * 0.45);
            // throttle_rate = 2/s: the bench's throttle step is 20 -> 60 % at 2 s (its
            // defaults). 0.1 s in it is at 0.2 + 2·(t − 2) = 0.4, not yet at 0.6 (where the
            // default 5/s would be). 1e-13 absolute: the position adds the rate times
            // each step's length, 20 steps rounding by about an ulp of 0.4 each, ~1e-15.
            let time = ours.column("time");
            let i = time
                .iter()
                .position(|&t| t >= 2.1 - 1e-9)
                .expect("a row at 2.1 s");
            let position = ours.column("throttle_position")[i];
            let expected = 0.2 + 2.0 * (time[i] - 2.0);
            assert!(
                (position - expected).abs() <= 1e-13,
                "throttle position {position} at t = {} vs {expected}",
                time[i]
            );
        },
        ..engine_case(
            Experiment {
                step: Some(0.005),
                start_values: &[
                    ("P_emax", 45e3),
                    ("n_P", 5500.0),
                    ("e_n", 0.45),
                    ("throttle_rate", 2.0),
                ],
                ..ENGINE
            },
            None,
            Bound::Exact,
        )
    },
    /// A speed sweep with a pedal blip; rows off the 0.01 s grid, so both importers
    /// interpolate linearly between them. FMPy computes w0·v0 + w1·v1, the runner
    /// v0 + w·(v1 − v0): an ulp or so apart (~2e-16). No output amplifies that, as a
    /// driven engine's only state is the rate-limited throttle position. 1e-12
    /// relative is 10³ above that.
    driven_engine_with_an_input_file_matches_fmpy => &Parity {
        check: |ours| {
            // The speed follows the file: the runner really drove the engine. As in
            // FMPy, the row at t = 1 holds the outputs after the step from 0.99, whose
            // input was the file's value at 0.99 (held over the step).
            let (time, w) = (ours.column("time"), ours.column("crank_speed"));
            let at = |t: f64| 80.0 + 220.0 * t / 1.005;
            // 1e-12 relative: the runner interpolates as 80 + ((t − 0)/1.005)·(300 −
            // 80), this line as 80 + 220·t/1.005. That is the same real number rounded in
            // another order, a few ulps of ~297 rad/s (~1e-15 relative): 10³ below the
            // bound.
            assert!(
                (w[100] - at(time[99])).abs() <= 1e-12 * w[100],
                "speed at t = 1: {} vs {}",
                w[100],
                at(time[99])
            );
        },
        ..engine_case(
            Experiment {
                start_values: &[("bench", 0.0)],
                ..ENGINE
            },
            Some(InputFile::Text(
                "time,speed,throttle\n0,80,0.3\n1.005,300,0.3\n1.5,320,1\n3.333,650,1\n4,500,0.1\n5,90,0\n",
            )),
            Bound::Relative(1e-12),
        )
    },
    /// `--stop-time 30` without a step: FMPy doubles the DefaultExperiment's 0.01 s
    /// while it makes more than 1000 steps, to 0.04 s (750 steps); 1/500 of the
    /// interval or the plain stepSize would give other grids. No input: bit for bit.
    default_step_for_another_stop_time_is_fmpys => &Parity {
        check: |ours| assert_eq!(ours.rows.len(), 751),
        ..engine_case(
            Experiment {
                stop_time: 30.0,
                step: None,
                ..ENGINE
            },
            None,
            Bound::Exact,
        )
    },
}

#[test]
fn an_unwritable_output_is_reported_before_any_fmu_call() {
    let (out, stdout, stderr) = fixtures::output_text(
        fixtures::runner_cmd()
            .arg("simulate")
            .arg(e2e::fmu("Engine"))
            .args(["--debug-logging", "--output", "/nonexistent-dir/out.csv"]),
    );
    assert!(!out.status.success());
    assert!(
        stderr.contains("/nonexistent-dir/out.csv.partial: cannot create the result file"),
        "{stderr}"
    );
    // With debug logging on, every fmi2 call the Engine receives is logged (logCalls);
    // none was.
    let text = format!("{stdout}{stderr}");
    assert!(!text.contains("logCalls"), "the FMU was called:\n{text}");
}

/// The FMI functions the Engine received in `runner simulate Engine.fmu
/// --debug-logging` with `starts`, in order: with logging on it logs each call
/// (category logCalls) before it runs it.
fn engine_calls(starts: &[&str]) -> (Table, Vec<String>) {
    let mut args = vec!["--stop-time", "0.02", "--debug-logging"];
    for s in starts {
        args.extend(["--start", s]);
    }
    let (table, text) = fixtures::runner_simulate(&e2e::fmu("Engine"), &args, &[]);
    let calls = text
        .lines()
        .filter_map(|l| {
            l.split_once("logCalls: ")
                .map(|(_, f)| f.trim().to_string())
        })
        .collect();
    (table, calls)
}

/// The calls between `from` and `to` (exclusive), each of which must occur once.
fn calls_between<'a>(calls: &'a [String], from: &str, to: &str) -> &'a [String] {
    let at = |f: &str| {
        let all: Vec<usize> = (0..calls.len()).filter(|&i| calls[i] == f).collect();
        assert_eq!(all.len(), 1, "{f} once: {calls:?}");
        all[0]
    };
    &calls[at(from) + 1..at(to)]
}

#[test]
fn the_runner_sets_an_input_in_initialization_mode_never_right_after_instantiation() {
    // FMI 2.0 allows setting an input in initializationMode and stepComplete, not in
    // instantiated (fmi2::rules: a Tolerated permission the FMU accepts and an
    // importer must not use). So the start value of the input `throttle` must arrive
    // between fmi2EnterInitializationMode and fmi2ExitInitializationMode.

    // How many fmi2SetReal calls came before fmi2EnterInitializationMode.
    let set_in_instantiated = |calls: &[String]| {
        calls
            .iter()
            .take_while(|c| c.as_str() != "fmi2EnterInitializationMode")
            .filter(|c| c.as_str() == "fmi2SetReal")
            .count()
    };
    let (table, calls) = engine_calls(&["throttle=0.5"]);
    assert_eq!(
        set_in_instantiated(&calls),
        0,
        "an input set in instantiated: {calls:?}"
    );
    let init = calls_between(
        &calls,
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
    );
    assert_eq!(init, ["fmi2SetReal"], "{calls:?}");
    // It reached the FMU: the bench starts at the demanded throttle position.
    assert_eq!(table.column("throttle_position")[0], 0.5);
    // Positive control: a fixed parameter with initial = exact is set as early as the
    // standard allows, in instantiated, and the log shows that call there.
    let (_, calls) = engine_calls(&["P_emax=50000"]);
    assert_eq!(
        set_in_instantiated(&calls),
        1,
        "P_emax not set in instantiated: {calls:?}"
    );
    let init = calls_between(
        &calls,
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
    );
    assert!(init.is_empty(), "{calls:?}");
}

#[test]
fn outputs_are_read_for_rows_only_and_the_rows_are_those_of_a_row_per_step() {
    // 1 050 steps of 1 ms on the bench and a row every 0.1 s, and the stop time's row
    // off that grid: an FMU that feeds no input and that no event watches is read
    // (fmi2GetReal) for its first row and for each of the 11 rows after it, as FMPy
    // reads at output points. The values are the ones a run read after every step
    // records at those times, bit for bit.
    let calls = |interval: &str| {
        let args = [
            "--stop-time",
            "1.05",
            "--step-size",
            "0.001",
            "--output-interval",
            interval,
            "--start",
            "throttle=0.6",
            "--start",
            "bench_step_time=0.05",
            "--debug-logging",
        ];
        let (table, text) = fixtures::runner_simulate(&e2e::fmu("Engine"), &args, &[]);
        let calls: Vec<String> = text
            .lines()
            .filter_map(|l| {
                l.split_once("logCalls: ")
                    .map(|(_, f)| f.trim().to_string())
            })
            .collect();
        let count = |f: &str| calls.iter().filter(|c| c.as_str() == f).count();
        (table, count("fmi2DoStep"), count("fmi2GetReal"))
    };
    let (sparse, steps, gets) = calls("0.1");
    assert_eq!(steps, 1050);
    assert_eq!(sparse.rows.len(), 12, "0, 0.1, …, 1 and 1.05");
    assert_eq!(gets, 12, "fmi2GetReal once per row");
    let (dense, steps, gets) = calls("0.001");
    assert_eq!((steps, dense.rows.len()), (1050, 1051));
    assert_eq!(
        gets, 1051,
        "positive control: a row per step reads at every step"
    );
    assert_eq!(sparse.names, dense.names);
    let at = |k: usize| if k == 11 { 1050 } else { 100 * k };
    for (k, row) in sparse.rows.iter().enumerate() {
        assert_eq!(row, &dense.rows[at(k)], "row {k} (t = {})", row[0]);
    }
    // The throttle steps up at 0.05 s and the crank speed rises from then on, so a
    // stale read would show.
    let speed = sparse.column("crank_speed");
    assert!(speed.windows(2).all(|w| w[0] != w[1]), "{speed:?}");
}
