//! `runner simulate` on FMUs that did not come from our exporter — the C FMU `Lag` and
//! PythonFMU's `Oscillator`. They are compared with FMPy for the same experiment (see
//! [`Bound`] for how closely). Also the C FMU's printf-formatted log messages and its
//! fixed-step restriction. And what the runner does when a step fails (fmi2Error,
//! fmi2Discard), when start values are wrong, and with odd cache paths.
//!
//! Needs the venv's Python with FMPy and PythonFMU; fails (never skips) without it.

use e2e::fixtures::{
    self, compare, lag, sampled_input, Bound, Experiment, InputFile, Parity, Table,
};

/// The first `rows` times of the grid t_n = n·`step` from 0, as the runner and FMPy
/// compute it.
fn grid(rows: u32, step: f64) -> Vec<f64> {
    (0..rows).map(|n| f64::from(n) * step).collect()
}

/// Lag's outputs, compared in every Lag run.
const LAG_OUTPUTS: [&str; 3] = ["y", "n", "high"];

/// The bound for inputs interpolated between samples: FMPy computes `w0·v0 + w1·v1`, and the
/// runner may round differently (one ulp, ~2e-16). The models damp such differences
/// (|a| < 1 for Lag). So 1e-12 relative (absolute below magnitude 1) is 10⁴ above rounding
/// and far below any real error.
const INTERPOLATED: Bound = Bound::Relative(1e-12);

/// Lag's experiment in these cases, before each case's changes: 0 to 1 s in steps
/// of 0.1 s, validated by FMPy.
const LAG: Experiment<'static> = Experiment {
    start_time: 0.0,
    stop_time: 1.0,
    step: Some(0.1),
    start_values: &[],
    input: None,
    validate: true,
    outputs: &[],
};

/// A Lag case run by the runner and FMPy, compared on [`LAG_OUTPUTS`].
fn lag_case(experiment: Experiment<'static>, input: Option<InputFile>, bound: Bound) -> Parity {
    Parity {
        fmu: fixtures::lag_fmu,
        experiment,
        input,
        columns: &LAG_OUTPUTS,
        bound,
        check: |_| {},
    }
}

e2e::test_cases! { Parity::run;
    /// Start values and a constant input: no interpolation at all, so bit for bit, and
    /// the runner's y is the discrete recursion on its own time grid, bit for bit.
    lag_with_start_values_equals_fmpy_and_the_recursion => &Parity {
        check: |runner| {
            let t = runner.column("time");
            let y = runner.column("y");
            let mut expected = 0.25;
            assert_eq!(y[0], expected);
            for i in 1..t.len() {
                expected = lag::step(expected, 1.0, 2.0, 0.5, t[i] - t[i - 1]);
                assert_eq!(y[i], expected, "row {i}");
            }
            // (The CSV text itself, booleans as 0/1 and integers without a fraction,
            // is checked by lag_runner_csv_follows_the_cross_check_conventions:
            // Table::read turns true/false into 1/0 and cannot see it.)
        },
        ..lag_case(
            Experiment {
                stop_time: 5.0,
                start_values: &[("k", 2.0), ("T", 0.5), ("y0", 0.25), ("u", 1.0)],
                ..LAG
            },
            None,
            Bound::Exact,
        )
    },
    /// A smooth input sampled at every communication point: both importers read its
    /// samples exactly, so bit for bit.
    lag_with_an_input_file_equals_fmpy => &lag_case(
        Experiment {
            stop_time: 3.0,
            step: Some(0.05),
            start_values: &[("T", 0.3)],
            ..LAG
        },
        Some(InputFile::Sampled("u", |t| (2.0 * t).sin() + 0.5)),
        Bound::Exact,
    ),
    /// Input samples every 0.35 s, so both importers interpolate linearly between
    /// samples at every communication point: [`INTERPOLATED`].
    lag_with_a_coarse_off_grid_input_equals_fmpy => &lag_case(
        Experiment {
            stop_time: 2.0,
            ..LAG
        },
        Some(InputFile::Text(
            "time,u\n0,0\n0.35,1\n0.7,-0.5\n1.05,2\n1.4,2\n2.1,0.25\n",
        )),
        INTERPOLATED,
    ),
    /// Two rows at t = 0.5 (0 then 1): a discontinuity on a communication point. FMPy
    /// applies the value after the event at t = 0.5 (`after_event=True` for
    /// Co-Simulation), so the step from 0.5 already sees u = 1. Bit for bit: nothing
    /// is interpolated.
    lag_with_a_step_input_on_the_grid_equals_fmpy => &Parity {
        check: |runner| {
            let y = runner.column("y");
            assert_eq!(y[5], 0.0, "y stays 0 until t = 0.5");
            assert!(y[6] > 0.0, "the step from t = 0.5 sees u = 1");
        },
        ..lag_case(
            LAG,
            Some(InputFile::Text("time,u\n0,0\n0.5,0\n0.5,1\n2,1\n")),
            Bound::Exact,
        )
    },
    /// A start time other than 0, the grid `t0 + n·Δt` from it; a constant input, so
    /// bit for bit.
    lag_from_a_later_start_time_equals_fmpy => &Parity {
        check: |runner| assert_eq!(runner.column("time")[0], 1.5),
        ..lag_case(
            Experiment {
                start_time: 1.5,
                stop_time: 3.0,
                step: Some(0.25),
                start_values: &[("u", -1.0)],
                ..LAG
            },
            None,
            Bound::Exact,
        )
    },
    /// FMI 2.0 lets a master set tunable parameters in stepComplete, and FMPy takes
    /// them from the input file like discrete inputs (held between rows). Lag's
    /// `threshold` is tunable; `high = y > threshold` shows when it changed. Held
    /// values, so bit for bit.
    a_tunable_parameter_in_the_input_file_is_applied_like_fmpy => &Parity {
        check: |runner| {
            // high switches on at 0.2 (y > 0.1) and off at 0.7 (threshold 0.9 from
            // t = 0.6).
            let high = runner.column("high");
            assert_eq!(high, [0., 0., 1., 1., 1., 1., 1., 0., 0., 0., 0.]);
        },
        ..lag_case(
            Experiment {
                start_values: &[("u", 1.0)],
                ..LAG
            },
            Some(InputFile::Text("time,threshold\n0,0.1\n0.55,0.9\n1,0.9\n")),
            Bound::Exact,
        )
    },
    /// --stop-time 300 without a step: the DefaultExperiment's 0.1 s would make 3000
    /// steps; FMPy doubles it while there are more than 1000: 0.4 s, 750 steps. (Lag
    /// cannot change its step, so a different grid would also fail in FMPy's loop.)
    /// A constant input: bit for bit.
    lag_default_step_is_fmpys_for_a_long_stop_time => &Parity {
        check: |runner| assert_eq!(runner.rows.len(), 751),
        ..lag_case(
            Experiment {
                stop_time: 300.0,
                step: None,
                start_values: &[("u", 1.0)],
                ..LAG
            },
            None,
            Bound::Exact,
        )
    },
}

#[test]
fn lag_runner_csv_follows_the_cross_check_conventions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = fixtures::output_text(&mut fixtures::simulate_cmd(
        &fixtures::lag_fmu(),
        &["--stop-time", "1", "--step-size", "0.5", "--start", "u=1"],
        &out,
    ));
    assert!(status.status.success(), "{stdout}\n{stderr}");
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0], r#""time","y","n","high""#,
        "header: quoted names, outputs in model order"
    );
    assert_eq!(lines.len(), 4, "{text}");
    // Each row: time and y as shortest round-trip text, n as an integer without a fraction,
    // high as 0/1. y is checked against Lag's exact recursion (bit for bit, see lag::step) on
    // the grid's steps 0.5 − 0 and 1 − 0.5. high = y > threshold 0.5:
    // y(0.5) = 1 − e^−0.5 = 0.393 → 0, y(1) = 1 − e^−1 = 0.632 → 1.
    let mut y = lag::Y0;
    for (i, (line, time)) in lines[1..].iter().zip(["0", "0.5", "1"]).enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 4, "row {i}: {line}");
        assert_eq!(cells[0], time, "row {i}: time");
        if i > 0 {
            y = lag::step(y, 1.0, lag::K, lag::T, 0.5);
        }
        let written: f64 = cells[1].parse().unwrap();
        assert_eq!(written.to_bits(), y.to_bits(), "row {i}: y {}", cells[1]);
        assert_eq!(
            cells[1],
            format!("{y}"),
            "row {i}: shortest round-trip text"
        );
        // The recursion is the continuous solution up to rounding (1e-15 here: two
        // steps of a few ulps of numbers below 1).
        let exact = lag::closed_form(0.5 * i as f64, 1.0, lag::K, lag::T, lag::Y0);
        assert!((y - exact).abs() <= 1e-15, "row {i}: {y} vs {exact}");
        assert_eq!(cells[2], i.to_string(), "row {i}: n");
        let high = if y > lag::THRESHOLD { "1" } else { "0" };
        assert_eq!(cells[3], high, "row {i}: high");
    }
    assert_eq!(lines[3].split(',').nth(3), Some("1"), "high switched on");
}

#[test]
fn lag_output_interval_records_every_kth_step() {
    let fmu = fixtures::lag_fmu();
    let (every, _) = fixtures::runner_simulate(
        &fmu,
        &["--stop-time", "2", "--step-size", "0.1", "--start", "u=1"],
        &[],
    );
    let (sparse, _) = fixtures::runner_simulate(
        &fmu,
        &[
            "--stop-time",
            "2",
            "--step-size",
            "0.1",
            "--output-interval",
            "0.5",
            "--start",
            "u=1",
        ],
        &[],
    );
    let t = sparse.column("time");
    assert_eq!(t, vec![0.0, 0.5, 1.0, 1.5, 2.0]);
    // The same steps were taken: rows 0, 5, 10, 15, 20 of the full run, bit for bit.
    for (i, row) in sparse.rows.iter().enumerate() {
        assert_eq!(row, &every.rows[5 * i], "row at t = {}", t[i]);
    }
    // n counts steps, not rows.
    assert_eq!(sparse.column("n"), vec![0.0, 5.0, 10.0, 15.0, 20.0]);
}

#[test]
fn an_output_interval_alone_is_the_communication_step_as_in_fmpy() {
    // Gain: y = k·u (k = 1) with direct feedthrough, and n counts the doStep calls. An
    // importer sets u(t) before the step from t and records y after it, so a recorded
    // y(t) is u at the previous communication point: the step size shows in y as well
    // as in n. Gain's DefaultExperiment stepSize is 0.1. With the output interval as
    // the step (0.2) there are 5 steps to t = 1. Stepped at the default step there
    // would be 10, and y(t) = u(t − 0.1).
    let input = sampled_input("u", 1.0, 0.2, |t| 3.0 * t * t);
    let fmu = fixtures::gain_fmu();
    let args = [
        "--stop-time",
        "1",
        "--output-interval",
        "0.2",
        "--input",
        input.to_str().unwrap(),
    ];
    let (runner, _) = fixtures::runner_simulate(&fmu, &args, &[]);
    // FMPy's output_interval is its communication step for a Co-Simulation FMU.
    let fmpy = fixtures::fmpy_simulate(
        &fmu,
        &Experiment {
            stop_time: 1.0,
            step: Some(0.2),
            input: Some(&input),
            validate: true,
            ..Default::default()
        },
    );
    // The input is sampled on the grid, so both importers read its samples exactly.
    compare(
        "Gain, --output-interval alone",
        &runner,
        &fmpy,
        &LAG_OUTPUTS,
        Bound::Exact,
    );
    let t = runner.column("time");
    assert_eq!(t, [0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
    assert_eq!(runner.column("n"), [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    // y(t_k) = u(t_{k-1}) = 3 t_{k-1}², y(0) = u(0) (set in initialization mode).
    let y = runner.column("y");
    assert_eq!(y[0], 0.0);
    for k in 1..t.len() {
        assert_eq!(y[k], 3.0 * t[k - 1] * t[k - 1], "y at t = {}", t[k]);
    }
}

#[test]
fn the_help_says_what_an_output_interval_alone_does() {
    let (out, stdout, _) =
        fixtures::output_text(fixtures::runner_cmd().args(["simulate", "--help"]));
    assert!(out.status.success());
    let flat = stdout.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains("--output-interval <OUTPUT_INTERVAL> How often a row is recorded. Alone, it is also the communication step"),
        "{stdout}"
    );
}

/// `runner --help` is a table of contents: one line a command, within 80 columns; the
/// details are in `runner help COMMAND`.
#[test]
fn the_help_lists_each_command_in_one_line() {
    let (out, stdout, _) = fixtures::output_text(fixtures::runner_cmd().arg("--help"));
    assert!(out.status.success());
    let commands: Vec<&str> = stdout
        .lines()
        .skip_while(|l| *l != "Commands:")
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect();
    let names: Vec<&str> = commands
        .iter()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        names,
        ["info", "simulate", "system", "run", "test", "merge", "cache", "help"],
        "{stdout}"
    );
    for line in &commands {
        assert!(line.chars().count() <= 80, "longer than 80 columns: {line}");
    }
    let (out, stdout, _) = fixtures::output_text(fixtures::runner_cmd().args(["help", "run"]));
    assert!(out.status.success());
    assert!(stdout.contains("Exit code 0 pass, 1 a check"), "{stdout}");
}

#[test]
fn lag_quirky_description_is_accepted() {
    let (quirky, _) = fixtures::runner_simulate(
        &fixtures::lag_quirky_fmu(),
        &["--stop-time", "1", "--step-size", "0.1", "--start", "u=1"],
        &[],
    );
    let (plain, _) = fixtures::runner_simulate(
        &fixtures::lag_fmu(),
        &["--stop-time", "1", "--step-size", "0.1", "--start", "u=1"],
        &[],
    );
    assert_eq!(quirky, plain);
}

#[test]
fn lag_log_messages_are_formatted_with_their_arguments() {
    let fmu = fixtures::lag_fmu();
    let (_, text) = fixtures::runner_simulate(
        &fmu,
        &["--stop-time", "1", "--step-size", "0.1", "--start", "u=1"],
        &[],
    );
    // fmi2Instantiate: "%s", "%s", "%s", "%d" arguments.
    let instantiate = text
        .lines()
        .find(|l| l.contains("fmi2Instantiate: instance"))
        .unwrap_or_else(|| panic!("no fmi2Instantiate message in the runner's output:\n{text}"));
    assert!(
        instantiate.contains("resources/lag.txt (\"Lag resource file, format 1\", 27 chars)"),
        "{instantiate}"
    );
    // fmi2Terminate: "%d", "%g", "%.6f", "%.1f%%", "%g"; y(1) = 1 − e^−1.
    assert!(
        text.contains("fmi2Terminate: 10 steps, t=1, y=0.632121 (63.2% of k*u=1)"),
        "no correctly formatted fmi2Terminate message:\n{text}"
    );
    assert!(
        !text.contains("%d") && !text.contains("%g") && !text.contains("%s"),
        "unformatted directives:\n{text}"
    );
}

#[test]
fn lag_is_not_given_a_variable_step_size() {
    // 1.05 / 0.1 is not a whole number of steps and Lag cannot shorten its last step
    // (canHandleVariableCommunicationStepSize is not true): the runner refuses up
    // front, naming both, before it instantiates anything, and writes no result.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = fixtures::output_text(&mut fixtures::simulate_cmd(
        &fixtures::lag_fmu(),
        &["--stop-time", "1.05", "--step-size", "0.1"],
        &out,
    ));
    let text = format!("{stdout}\n{stderr}");
    assert!(
        status.status.code().is_some_and(|c| c != 0),
        "accepted:\n{text}"
    );
    for w in [
        "the step size 0.1 does not divide the interval from 0 to 1.05",
        "canHandleVariableCommunicationStepSize is not true",
    ] {
        assert!(stderr.contains(w), "the refusal lacks {w:?}:\n{text}");
    }
    // Up front: Lag logs every fmi2Instantiate, and there was none.
    assert!(!text.contains("fmi2Instantiate:"), "{text}");
    assert!(!out.exists(), "{} was written", out.display());
    assert!(!dir.path().join("out.csv.partial").exists(), "{text}");
}

#[test]
fn lag_refuses_a_changed_step_size() {
    // Every Lag run through the runner must succeed (fixtures::runner_simulate), and
    // Lag returns fmi2Error when the communication step size changes: so a runner
    // that varied the step would fail those runs. Positive control that Lag does.
    let fmu = runner::Fmu::load(fixtures::lag_fmu()).expect("load Lag.fmu");
    let mut i =
        runner::Instance::instantiate(&fmu, "step-change", runner::InstanceOptions::default())
            .unwrap();
    i.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    let mut i = i
        .enter_initialization_mode()
        .unwrap()
        .exit_initialization_mode()
        .unwrap();
    assert_eq!(i.do_step(0.0, 0.1).unwrap(), runner::StepOutcome::Complete);
    let e = i.do_step(0.1, 0.2).expect_err("a changed step size");
    match &e {
        runner::Error::Call {
            function, status, ..
        } => assert_eq!((*function, *status), ("fmi2DoStep", runner::Status::ERROR)),
        other => panic!("not an FMU call error: {other}"),
    }
    assert!(
        e.to_string().contains(
            "the communication step size changed from 0.10000000000000001 to 0.20000000000000001"
        ),
        "{e}"
    );
}

#[test]
fn python_fmu_runs_in_the_runner_and_equals_fmpy() {
    let fmu = fixtures::python_fmu();
    let input = sampled_input(
        "F",
        2.0,
        0.01,
        |t| {
            if t < 1.0 {
                0.0
            } else {
                1.5 * (t - 1.0)
            }
        },
    );
    let experiment = Experiment {
        stop_time: 2.0,
        step: Some(0.01),
        start_values: &[("c", 5.0)],
        input: Some(&input),
        validate: true,
        ..Default::default()
    };
    let mut args = experiment.runner_args();
    // PythonFMU passes Python log messages on only with loggingOn.
    args.push("--debug-logging".into());
    // No LD_PRELOAD, no PYTHONHOME, no PYTHONPATH: the runner finds the Python itself,
    // the python3 of the venv first on PATH.
    let venv = e2e::python()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    let (runner, text) = fixtures::runner_simulate_clean(&fmu, &args, &fixtures::venv_path());
    let fmpy = fixtures::fmpy_simulate(&fmu, &experiment);
    compare(
        "Oscillator",
        &runner,
        &fmpy,
        &["x", "v", "steps"],
        Bound::Exact,
    );
    // Its Python log message comes through the C++ wrapper and the runner's logger,
    // from an interpreter that runs in the venv (and so sees its site-packages).
    let greeting = format!(
        "Oscillator initialised: m=1.0 c=5.0 d=0.4 x=1.0 v=0.0 in {}",
        venv.display()
    );
    assert!(text.contains(&greeting), "{greeting:?} not in:\n{text}");
}

#[test]
fn python_fmu_without_python_on_path_says_what_to_install() {
    // Nothing to take libpython from: the runner must say why the binary cannot be
    // loaded and what to install or set, and name the binary, not crash.
    let fmu = fixtures::python_fmu();
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty-bin");
    std::fs::create_dir(&empty).unwrap();
    let mut cmd = fixtures::simulate_cmd(
        &fmu,
        &["--stop-time", "0.1", "--step-size", "0.01"],
        &dir.path().join("out.csv"),
    );
    fixtures::clean_env(&mut cmd, empty.as_os_str());
    let (status, stdout, stderr) = fixtures::output_text(&mut cmd);
    let text = format!("{stdout}\n{stderr}");
    assert!(status.status.code().is_some_and(|c| c != 0), "{text}");
    for part in [
        "Oscillator.so",
        "exported by PythonFMU",
        "undefined symbol _Py_NoneStruct",
        "no python3 was found on PATH",
        "apt install python3 libpython3-dev",
        "LD_PRELOAD",
        "PYTHONHOME",
    ] {
        assert!(stderr.contains(part), "{part:?} not in:\n{text}");
    }
}

#[test]
fn lag_debug_logging_passes_every_step_message_formatted() {
    let (r, text) = fixtures::runner_simulate(
        &fixtures::lag_fmu(),
        &[
            "--stop-time",
            "1",
            "--step-size",
            "0.1",
            "--start",
            "u=1",
            "--debug-logging",
        ],
        &[],
    );
    // "fmi2DoStep: t=%g h=%g u=%g -> y=%.17g (step %d)": the %.17g value reads back
    // as the exact double, which must be the recorded y.
    let y = r.column("y");
    let steps: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("fmi2DoStep: t="))
        .collect();
    assert_eq!(steps.len(), 10, "one message per step:\n{text}");
    for (i, line) in steps.iter().enumerate() {
        let want = "h=0.1 u=1 -> y=";
        assert!(
            line.contains(want) && line.ends_with(&format!("(step {})", i + 1)),
            "{line}"
        );
        let logged: f64 = line
            .split("y=")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(logged, y[i + 1], "{line}");
    }
    assert!(steps[4].contains("fmi2DoStep: t=0.4 h=0.1"), "{}", steps[4]);
}

#[test]
fn lag_runs_from_its_default_experiment() {
    // No options at all: DefaultExperiment 0..5 s, step 0.1; result <stem>_out.csv in
    // the working directory.
    let dir = tempfile::tempdir().unwrap();
    let (out, stdout, stderr) = fixtures::output_text(
        fixtures::runner_cmd()
            .arg("simulate")
            .arg(fixtures::lag_fmu())
            .current_dir(dir.path()),
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let r = Table::read(&dir.path().join("Lag_out.csv"));
    let fmpy = fixtures::fmpy_simulate(
        &fixtures::lag_fmu(),
        &Experiment {
            stop_time: 5.0,
            step: Some(0.1),
            validate: true,
            ..Default::default()
        },
    );
    assert_eq!(r.rows.len(), 51);
    compare(
        "Lag default experiment",
        &r,
        &fmpy,
        &LAG_OUTPUTS,
        Bound::Exact,
    );
}

#[test]
fn a_failing_step_keeps_the_results_so_far() {
    // From t = 0.5 the input is 2e6 and Lag's fmi2DoStep returns fmi2Error.
    let (status, text, dir) = fixtures::lag_with_late_input(2e6);
    assert!(status.status.code().is_some_and(|c| c != 0), "{text}");
    for w in [
        "fmi2DoStep",
        "fmi2Error",
        "the input u = 2e+06 is above 1e+06",
    ] {
        assert!(text.contains(w), "the error lacks {w:?}:\n{text}");
    }
    // Rows 0 … 0.5 (the step from 0.4 still reads u(0.4) = 1; the one from 0.5 fails)
    // are on disk, in a file the message names.
    let kept = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.to_string_lossy().contains("out.csv") && text.contains(&*p.to_string_lossy()))
        .unwrap_or_else(|| panic!("no partial result named in the message:\n{text}"));
    // Exactly the grid t_n = n·0.1 up to 0.5 (the CSV writes round-trip text).
    let t = Table::read(&kept).column("time");
    assert_eq!(t, grid(6, 0.1), "kept rows");
}

#[test]
fn a_discarded_step_with_terminated_ends_the_run_early() {
    // From t = 0.5 the input is −2e6: Lag returns fmi2Discard and reports
    // fmi2Terminated = true, i.e. the model asks to end the simulation there. FMPy
    // then records up to the last successful time and returns normally, and so must
    // the runner.
    let (status, text, dir) = fixtures::lag_with_late_input(-2e6);
    assert!(status.status.success(), "{text}");
    assert!(
        text.contains("the model ends the simulation at t=0.5"),
        "the FMU's reason is not shown:\n{text}"
    );
    let runner = Table::read(&dir.path().join("out.csv"));
    // Rows 0 … 0.5, exactly the grid n·0.1.
    assert_eq!(runner.column("time"), grid(6, 0.1), "rows");
    // FMPy on the same input. The input is constant or sampled at every grid point it is read
    // at (0.4 lies within the constant part, 0.5 is a sample). So no interpolation weighs
    // anything but 0 and 1: bit for bit.
    let input = fixtures::input_csv(&fixtures::late_input_csv(-2e6));
    let fmpy = fixtures::fmpy_simulate(
        &fixtures::lag_fmu(),
        &Experiment {
            stop_time: 1.0,
            step: Some(0.1),
            input: Some(&input),
            validate: true,
            ..Default::default()
        },
    );
    // FMPy's simulateCS also records one forced sample at fmi2LastSuccessfulTime
    // after the discarded step: here 0.5 again, the same bits as its row before
    // (the discarded step changed nothing). The runner does not repeat that row; all
    // the others are the runner's, bit for bit.
    let (last, before) = (
        &fmpy.rows[fmpy.rows.len() - 1],
        &fmpy.rows[fmpy.rows.len() - 2],
    );
    assert_eq!(
        fmpy.rows.len(),
        7,
        "FMPy: rows 0 … 0.5 and its forced sample"
    );
    let bits = |r: &[f64]| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(last), bits(before), "FMPy's forced sample at t = 0.5");
    let fmpy = Table {
        names: fmpy.names.clone(),
        rows: fmpy.rows[..6].to_vec(),
    };
    compare(
        "Lag ended by the model",
        &runner,
        &fmpy,
        &LAG_OUTPUTS,
        Bound::Exact,
    );
}

#[test]
fn a_discarded_step_without_terminated_is_an_error() {
    // From t = 0.5 the input is −2e9: Lag returns fmi2Discard with fmi2Terminated
    // false, i.e. "this step could not be completed". A master that cannot shorten the
    // step (Lag has a fixed step) cannot go on, and the run did not reach its stop
    // time: FMPy raises an error here, and the runner must not report success.
    let (status, text, _dir) = fixtures::lag_with_late_input(-2e9);
    assert!(
        status.status.code().is_some_and(|c| c != 0),
        "an incomplete run exited 0:\n{text}"
    );
    assert!(
        text.contains("cannot complete the step from t=0.5"),
        "the FMU's reason is not shown:\n{text}"
    );
}

#[test]
fn bad_start_values_are_named() {
    let cases: [(&str, &[&str]); 3] = [
        ("yy=1", &["no variable \"yy\"; did you mean \"y\"?"]),
        (
            "T=fast",
            &["\"T=fast\": T is a Real", "expected a Real number"],
        ),
        ("n=3", &["n=3", "cannot be set"]),
    ];
    for (start, words) in cases {
        let dir = tempfile::tempdir().unwrap();
        let (out, stdout, stderr) = fixtures::output_text(&mut fixtures::simulate_cmd(
            &fixtures::lag_fmu(),
            &["--stop-time", "1", "--step-size", "0.1", "--start", start],
            &dir.path().join("out.csv"),
        ));
        assert!(
            out.status.code().is_some_and(|c| c != 0),
            "--start {start} accepted:\n{stdout}\n{stderr}"
        );
        for w in words {
            assert!(
                stderr.contains(w),
                "--start {start}: the error lacks {w:?}:\n{stderr}"
            );
        }
    }
}

#[test]
fn resource_uris_are_percent_encoded_and_decoded() {
    // A cache path with a space, a percent sign and non-ASCII: the runner must encode
    // them in the file:/// URI (RFC 3986), and Lag decodes them back to open lag.txt.
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache dir 100% réel");
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = fixtures::output_text(
        fixtures::simulate_cmd(
            &fixtures::lag_fmu(),
            &["--stop-time", "0.5", "--step-size", "0.1"],
            &out,
        )
        .env("FMU_RUNNER_CACHE", &cache),
    );
    let text = format!("{stdout}\n{stderr}");
    assert!(status.status.success(), "{text}");
    assert!(
        text.contains(&format!("read resource {}/", cache.display())),
        "{text}"
    );
}

#[test]
fn runner_info_describes_the_third_party_fmus() {
    let (out, stdout, stderr) =
        fixtures::output_text(fixtures::runner_cmd().arg("info").arg(fixtures::lag_fmu()));
    assert!(out.status.success(), "{stderr}");
    for w in [
        lag::GUID,
        "hand-written C",
        "variable communication step size  no",
        "threshold",
        "tunable",
        "Boolean",
        "Integer",
    ] {
        assert!(
            stdout.contains(w),
            "runner info Lag.fmu lacks {w:?}:\n{stdout}"
        );
    }
    let (out, stdout, stderr) = fixtures::output_text(
        fixtures::runner_cmd()
            .arg("info")
            .arg(fixtures::lag_quirky_fmu()),
    );
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.contains(lag::GUID), "{stdout}");
    let mut cmd = fixtures::runner_cmd();
    cmd.arg("info").arg(fixtures::python_fmu());
    fixtures::clean_env(&mut cmd, &fixtures::venv_path());
    let (out, stdout, stderr) = fixtures::output_text(&mut cmd);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout.contains("PythonFMU 0.7.0") && stdout.contains("Oscillator"),
        "{stdout}"
    );
    // Which Python the runner loaded for it: the venv's.
    let python = stdout
        .lines()
        .find(|l| l.starts_with("Python "))
        .unwrap_or_else(|| panic!("no Python line in:\n{stdout}"));
    assert!(
        python.contains(&e2e::python().display().to_string()),
        "{python}"
    );
}

#[test]
fn recorded_variables_can_be_chosen() {
    let fmu = fixtures::lag_fmu();
    let (all, _) = fixtures::runner_simulate(
        &fmu,
        &[
            "--stop-time",
            "0.2",
            "--step-size",
            "0.1",
            "--all-variables",
            "--start",
            "k=3",
        ],
        &[],
    );
    assert_eq!(
        all.names,
        ["time", "u", "y", "T", "k", "y0", "threshold", "n", "high"]
    );
    assert_eq!(all.column("k"), vec![3.0; 3]);
    let (some, _) = fixtures::runner_simulate(
        &fmu,
        &[
            "--stop-time",
            "0.2",
            "--step-size",
            "0.1",
            "--output-variables",
            "high,y",
        ],
        &[],
    );
    assert_eq!(some.names, ["time", "high", "y"]);
}

#[test]
fn parallel_runners_share_one_cache() {
    // Four processes unpack the same FMU into an empty cache at once: each must get a
    // complete folder (the runner extracts into a temporary folder and renames it).
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let fmu = fixtures::lag_fmu();
    let children: Vec<_> = (0..4)
        .map(|i| {
            fixtures::simulate_cmd(
                &fmu,
                &["--stop-time", "0.5", "--step-size", "0.1"],
                &dir.path().join(format!("out{i}.csv")),
            )
            .env("FMU_RUNNER_CACHE", &cache)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
        })
        .collect();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let first = Table::read(&dir.path().join("out0.csv"));
    for i in 1..4 {
        assert_eq!(Table::read(&dir.path().join(format!("out{i}.csv"))), first);
    }
    let entries: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(
        entries.len(),
        1,
        "one cache entry, no leftovers: {entries:?}"
    );
}

#[test]
fn every_instance_is_freed_whatever_the_outcome() {
    // Lag logs from fmi2FreeInstance, so the message proves the call.
    let (_, text) = fixtures::runner_simulate(
        &fixtures::lag_fmu(),
        &["--stop-time", "1", "--step-size", "0.1"],
        &[],
    );
    assert!(
        text.contains("fmi2FreeInstance: instance \"Lag\" freed after 10 steps"),
        "{text}"
    );
    for (u, steps) in [(2e6, 5), (-2e6, 5), (-2e9, 5)] {
        let (_, text, _dir) = fixtures::lag_with_late_input(u);
        assert!(
            text.contains(&format!(
                "fmi2FreeInstance: instance \"Lag\" freed after {steps} steps"
            )),
            "u = {u:e}: the instance was not freed:\n{text}"
        );
    }
}

#[test]
fn fmi2_terminate_is_not_called_after_an_error() {
    // FMI 2.0: after fmi2Error only fmi2FreeInstance, fmi2Reset and the getters are
    // allowed. Lag logs its fmi2Terminate.
    let (_, text, _dir) = fixtures::lag_with_late_input(2e6);
    assert!(!text.contains("fmi2Terminate:"), "{text}");
    let (_, text) = fixtures::runner_simulate(
        &fixtures::lag_fmu(),
        &["--stop-time", "1", "--step-size", "0.1"],
        &[],
    );
    assert!(
        text.contains("fmi2Terminate: 10 steps"),
        "a normal run terminates:\n{text}"
    );
}

#[test]
fn long_log_messages_are_formatted_in_full() {
    // A cache path of ~700 characters makes Lag's fmi2Instantiate message longer than
    // any small fixed buffer an importer's logger might format into.
    let dir = tempfile::tempdir().unwrap();
    let mut cache = dir.path().to_path_buf();
    for c in ['a', 'b', 'c'] {
        cache.push(std::iter::repeat_n(c, 230).collect::<String>());
    }
    let out = dir.path().join("out.csv");
    let (status, stdout, stderr) = fixtures::output_text(
        fixtures::simulate_cmd(
            &fixtures::lag_fmu(),
            &["--stop-time", "0.1", "--step-size", "0.1"],
            &out,
        )
        .env("FMU_RUNNER_CACHE", &cache),
    );
    assert!(status.status.success(), "{stdout}\n{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.contains("fmi2Instantiate: instance"))
        .unwrap_or_else(|| panic!("no fmi2Instantiate message:\n{stderr}"));
    assert!(line.len() > 800, "{} chars", line.len());
    assert!(
        line.contains(&format!("read resource {}/", cache.display())),
        "{line}"
    );
    assert!(
        line.ends_with("(\"Lag resource file, format 1\", 27 chars)"),
        "truncated: {line}"
    );
}

#[test]
fn a_failed_run_leaves_no_stale_result_beside_its_partial_one() {
    // A run that succeeds, then one into the same file that fails (u = 2e6 from
    // t = 0.5 makes fmi2DoStep fail): the first run's out.csv must not survive to
    // pass for the second's result.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let run = |args: &[&str]| {
        let args = [&["--stop-time", "1", "--step-size", "0.1"], args].concat();
        fixtures::output_text(&mut fixtures::simulate_cmd(
            &fixtures::lag_fmu(),
            &args,
            &out,
        ))
    };
    let (status, stdout, stderr) = run(&[]);
    assert!(status.status.success(), "{stdout}\n{stderr}");
    assert!(out.is_file());
    let input = fixtures::input_csv("time,u\n0,1\n0.45,1\n0.5,2e6\n1,2e6\n");
    let (status, _, stderr) = run(&["--input", input.to_str().unwrap()]);
    assert!(!status.status.success(), "{stderr}");
    assert!(!out.exists(), "the previous run's out.csv is still there");
    let partial = dir.path().join("out.csv.partial");
    assert_eq!(Table::read(&partial).rows.len(), 6, "rows 0 … 0.5");
}

#[test]
fn auto_interval_equals_fmpys() {
    // The default step of an FMU without a DefaultExperiment stepSize, for intervals
    // on both sides of every threshold of FMPy's rule (and of round(log10 t)).
    let totals = [
        1e-3, 0.05, 0.2, 0.25, 0.3, 0.5, 1.0, 2.0, 2.5, 3.0, 3.2, 3.17, 3.16, 4.0, 5.0, 7.0, 10.0,
        12.0, 20.0, 25.0, 30.0, 31.6, 50.0, 99.0, 100.0, 250.0, 316.3, 1000.0, 86400.0,
    ];
    let list = serde_json::to_string(&totals).unwrap();
    let out = e2e::run_python(
        "import json, sys\nfrom fmpy.util import auto_interval\nprint(json.dumps([float(auto_interval(t)) for t in json.loads(sys.argv[1])]))",
        &[&list],
    );
    let fmpy: Vec<f64> = serde_json::from_str(out.trim()).unwrap();
    let ours: Vec<f64> = totals
        .iter()
        .map(|&t| runner::sim::auto_interval(t))
        .collect();
    assert_eq!(ours, fmpy, "for {totals:?}");
}
