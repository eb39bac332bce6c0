//! Third-party FMI 3.0 Co-Simulation FMUs, checked with FMPy's FMI 3.0 import against an
//! independent source (the closed form, the same recursion in Rust). They are `Lag3.fmu`
//! (C, written against our own declarations of the FMI 3.0 API) and `Accumulator3.fmu`
//! (PythonFMU3). Then the runner runs them, and must give FMPy's table.
//!
//! The `runner_*` tests need the runner's FMI 3.0 import. Everything else (building
//! the fixtures, FMPy's validation and results) needs only the venv that `cargo xtask
//! test` installs: FMPy and PythonFMU3 are required, never skipped.
//!
//! Tolerances: where the runner and FMPy make the same calls with the same values (same time
//! grid, same start values, inputs on the grid), the FMU does all the arithmetic. There the
//! results must be identical bit for bit. Against the closed form, the deviation is rounding
//! only: tens of steps of a few ulps each. So an absolute 1e-12 on values of order one is
//! loose for rounding and tight for any modelling error. A wrong step formula or a step off
//! by one is above 1e-3.

use std::ffi::OsString;

use e2e::fixtures::{steps, venv_path, Bound, Experiment};
use e2e::fmi3_fixtures::{
    accumulator3, compare3, fmpy3_simulate, fmpy_describe, fmpy_write_csv, info_row, lag3,
    lag3_binary, lag3_fmu, pythonfmu3_fmu, runner3_args, runner3_simulate, runner_info, Table3,
    PLATFORM,
};
use object::{Object, ObjectSymbol};

/// The closed-form tolerance, absolute (see the module's comment).
const CLOSED_FORM_ABS: f64 = 1e-12;

/// Lag3's default experiment as the tests run it: 0 to 5 s in steps of 0.1 s, u = 1.
fn lag3_default<'a>() -> Experiment<'a> {
    Experiment {
        start_time: 0.0,
        stop_time: 5.0,
        step: Some(0.1),
        start_values: &[("u", 1.0)],
        validate: true,
        ..Default::default()
    }
}

/// Every parameter away from its start value, `base` negative and below −2^31 (an
/// importer that narrows Int64 or drops its sign shows it).
const LAG3_PARAMETERS: [(&str, f64); 8] = [
    ("u", 0.75),
    ("T", 0.5),
    ("k", 2.0),
    ("y0", 0.25),
    ("threshold", 1.0),
    ("stride", 7.0),
    ("base", -3_000_000_000.0),
    ("hold", 0.0),
];
const LAG3_LABEL: [(&str, &str); 1] = [("label", "lag3 under test")];

fn lag3_parameters<'a>() -> Experiment<'a> {
    Experiment {
        start_time: 0.0,
        stop_time: 2.0,
        step: Some(0.05),
        start_values: &LAG3_PARAMETERS,
        validate: true,
        ..Default::default()
    }
}

/// u = 1, then 3 from t = 1 (an event on the grid); hold true from t = 2 to t = 3.
const LAG3_INPUT: &str = "time,u,hold\n0,1,0\n1,1,0\n1,3,0\n2,3,0\n2,3,1\n3,3,1\n3,3,0\n5,3,0\n";

/// The inputs FMPy applies for the step that starts at `t` from [`LAG3_INPUT`]: the
/// values after an event at the event time itself (FMI 3.0 Co-Simulation without
/// event mode), held between rows.
fn lag3_input_at(t: f64) -> (f64, bool) {
    let u = if t >= 1.0 - 1e-9 { 3.0 } else { 1.0 };
    let hold = (2.0 - 1e-9..3.0 - 1e-9).contains(&t);
    (u, hold)
}

/// Parameters of a Lag3 run: T, k, y0, threshold, stride, base.
struct Lag3Parameters {
    t: f64,
    k: f64,
    y0: f64,
    threshold: f64,
    stride: i64,
    base: i64,
}

const LAG3_DEFAULTS: Lag3Parameters = Lag3Parameters {
    t: lag3::T,
    k: lag3::K,
    y0: lag3::Y0,
    threshold: lag3::THRESHOLD,
    stride: lag3::STRIDE as i64,
    base: lag3::BASE,
};

/// Asserts FMPy's Lag3 table `r` against the recursion of `lag3.c` recomputed here
/// (bit for bit), with the inputs `input(t)` applied for the step from `t`; returns
/// the recomputed y.
fn check_lag3_outputs(
    r: &Table3,
    p: &Lag3Parameters,
    input: impl Fn(f64) -> (f64, bool),
) -> Vec<f64> {
    assert_eq!(
        r.names,
        ["time", "y", "yv", "n", "count", "high"],
        "FMPy's columns: time, then the outputs grouped by type (Float64, Int32, Int64, Boolean)"
    );
    let time = r.column("time");
    let h = steps(&time);
    let mut y = vec![p.y0];
    for (i, h) in h.iter().enumerate() {
        let (u, hold) = input(time[i]);
        let next = if hold {
            y[i]
        } else {
            lag3::step(y[i], u, p.k, p.t, *h)
        };
        y.push(next);
    }
    let (n, count, high, yv) = (
        r.column("n"),
        r.column("count"),
        r.column("high"),
        r.cells("yv"),
    );
    for i in 0..time.len() {
        let (y_fmpy, y_rust) = (r.column("y")[i], y[i]);
        assert_eq!(
            y_fmpy.to_bits(),
            y_rust.to_bits(),
            "y at t={}: FMPy {y_fmpy:e}, lag3::step {y_rust:e}",
            time[i]
        );
        assert_eq!(n[i], i as f64, "n at t={}", time[i]);
        assert_eq!(
            count[i],
            (p.base + p.stride * i as i64) as f64,
            "count at t={}",
            time[i]
        );
        assert_eq!(
            high[i],
            f64::from(u8::from(y[i] > p.threshold)),
            "high at t={}",
            time[i]
        );
        // FMPy records a row right after the step that ends there, before it sets the
        // inputs of the next step: yv holds the input of the step before (the first
        // row, the input set during initialization).
        let (u, _) = input(time[i.saturating_sub(1)]);
        let expected = lag3::yv(y[i], u, p.k);
        assert_eq!(
            yv[i].len(),
            lag3::YV_SIZE,
            "yv at t={}: {:?}",
            time[i],
            yv[i]
        );
        for (a, b) in yv[i].iter().zip(expected) {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "yv at t={}: {:?} vs {expected:?}",
                time[i],
                yv[i]
            );
        }
    }
    y
}

/// The entry names of the zip archive `fmu`, in archive order.
fn zip_names(fmu: &std::path::Path) -> Vec<String> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().unwrap().to_string())
        .collect()
}

// ------------------------------------------------------------------------------------
// Lag3 in FMPy

#[test]
fn lag3_passes_fmpy_validation_and_fmpy_reads_its_fmi3_types() {
    let d = fmpy_describe(&lag3_fmu());
    assert_eq!(
        d["problems"],
        serde_json::json!([]),
        "validate_fmu: {}",
        d["problems"]
    );
    assert_eq!(d["fmiVersion"], "3.0");
    // FMPy 0.3.32 reports FMI 3.0's platform tuples by their FMI 2.0 names.
    assert_eq!(d["platforms"], serde_json::json!(["linux64"]));
    assert_eq!(
        zip_names(&lag3_fmu()),
        [
            "modelDescription.xml",
            &format!("binaries/{PLATFORM}/lag3.so"),
            "resources/lag3.txt"
        ]
    );
    let variables = d["variables"].as_array().unwrap();
    assert_eq!(variables.len(), lag3::VARIABLES.len(), "{variables:?}");
    for (v, (name, causality, ty)) in variables.iter().zip(lag3::VARIABLES) {
        let shape: &[u64] = if name == "yv" {
            &[lag3::YV_SIZE as u64]
        } else {
            &[]
        };
        assert_eq!(v, &serde_json::json!([name, ty, causality, shape]));
    }
}

/// FMPy resolves every fmi3 function of its FMI 3.0 class at load time; lag3.so
/// exports exactly those and nothing else (the rest is hidden).
#[test]
fn lag3_exports_exactly_the_fmi3_functions_fmpy_resolves() {
    let resolved = e2e::run_python(
        "import inspect\nfrom fmpy.fmi3 import FMU3Slave\n\
         print(' '.join(n for n, _ in inspect.getmembers(FMU3Slave) if n.startswith('fmi3')))",
        &[],
    );
    let mut resolved: Vec<&str> = resolved.split_whitespace().collect();
    resolved.sort_unstable();
    assert_eq!(resolved.len(), 75, "FMPy's FMI 3.0 functions: {resolved:?}");
    let data = std::fs::read(lag3_binary()).unwrap();
    let file = object::File::parse(&*data).unwrap();
    let mut exported: Vec<String> = file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .map(|s| s.name().unwrap().to_string())
        .collect();
    exported.sort_unstable();
    assert_eq!(exported, resolved);
}

#[test]
fn lag3_in_fmpy_follows_the_closed_form() {
    let r = fmpy3_simulate(&lag3_fmu(), &lag3_default(), &[]);
    assert_eq!(r.rows.len(), 51, "0 to 5 s in steps of 0.1 s");
    let y = check_lag3_outputs(&r, &LAG3_DEFAULTS, |_| (1.0, false));
    let mut worst = 0.0f64;
    for (t, y) in r.column("time").iter().zip(&y) {
        let exact = lag3::closed_form(*t, 1.0, lag3::K, lag3::T, lag3::Y0);
        worst = worst.max((y - exact).abs());
        assert!(
            (y - exact).abs() <= CLOSED_FORM_ABS,
            "y({t}) = {y:e}, closed form {exact:e}"
        );
    }
    println!("Lag3 in FMPy: largest |y - closed form| = {worst:e}");
}

#[test]
fn lag3_in_fmpy_takes_every_parameter_type_as_a_start_value() {
    let r = fmpy3_simulate(&lag3_fmu(), &lag3_parameters(), &LAG3_LABEL);
    let p = Lag3Parameters {
        t: 0.5,
        k: 2.0,
        y0: 0.25,
        threshold: 1.0,
        stride: 7,
        base: -3_000_000_000,
    };
    let y = check_lag3_outputs(&r, &p, |_| (0.75, false));
    for (t, y) in r.column("time").iter().zip(&y) {
        let exact = lag3::closed_form(*t, 0.75, p.k, p.t, p.y0);
        assert!(
            (y - exact).abs() <= CLOSED_FORM_ABS,
            "y({t}) = {y:e}, closed form {exact:e}"
        );
    }
}

#[test]
fn lag3_in_fmpy_applies_the_input_file_with_its_boolean() {
    let input = e2e::fixtures::input_csv(LAG3_INPUT);
    let e = Experiment {
        input: Some(&input),
        ..lag3_default()
    };
    let r = fmpy3_simulate(&lag3_fmu(), &e, &[]);
    let y = check_lag3_outputs(&r, &LAG3_DEFAULTS, lag3_input_at);
    // Positive control of the hold: y stays put exactly over [2, 3].
    let t = r.column("time");
    let at = |s: f64| y[t.iter().position(|x| (x - s).abs() < 1e-9).unwrap()];
    assert_eq!(at(2.0), at(3.0), "held from 2 to 3");
    assert!(at(3.5) > at(3.0), "moving again after 3");
}

/// FMPy's `write_csv` names an array variable once, with its elements in one cell separated
/// by spaces, and writes Booleans as True/False. The runner's result follows the same column
/// names. Its Booleans are 0/1, as the cross-check rules ask; both read as the same numbers.
#[test]
fn fmpy_writes_an_fmi3_array_as_one_column_of_space_separated_elements() {
    let text = fmpy_write_csv(&lag3_fmu(), &lag3_default(), &[]);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(r#""time","y","yv","n","count","high""#),
        "{text}"
    );
    let second: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!(second.len(), 6, "{second:?}");
    assert_eq!(second[0], "0.1");
    let yv: Vec<&str> = second[2].split(' ').collect();
    assert_eq!(yv.len(), lag3::YV_SIZE, "yv is one cell: {:?}", second[2]);
    assert_eq!(yv[1], "1", "k*u = 1, as %.16g writes it");
    assert_eq!(second[5], "False");
    // And the exact table reads the same numbers, to write_csv's 16 digits.
    let exact = fmpy3_simulate(&lag3_fmu(), &lag3_default(), &[]);
    let written = Table3::parse(&text, "write_csv");
    assert_eq!(written.names, exact.names);
    for (a, b) in written
        .rows
        .iter()
        .flatten()
        .flatten()
        .zip(exact.rows.iter().flatten().flatten())
    {
        assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0), "{a} vs {b}");
    }
}

// ------------------------------------------------------------------------------------
// Lag3 in the runner (needs the runner's FMI 3.0 import)

#[test]
fn runner_simulates_lag3_as_fmpy_does() {
    let fmu = lag3_fmu();
    let input = e2e::fixtures::input_csv(LAG3_INPUT);
    let with_input = Experiment {
        input: Some(&input),
        ..lag3_default()
    };
    for (what, e, strings) in [
        ("Lag3, default parameters", lag3_default(), &[][..]),
        (
            "Lag3, every parameter set",
            lag3_parameters(),
            &LAG3_LABEL[..],
        ),
        ("Lag3, input file", with_input, &[][..]),
    ] {
        let fmpy = fmpy3_simulate(&fmu, &e, strings);
        let (runner, log) = runner3_simulate(&fmu, &runner3_args(&e, strings), None);
        compare3(what, &runner, &fmpy, Bound::Exact);
        // The FMU's own warning reaches the runner's log, as FMI 3.0's logger passes it.
        assert!(
            log.contains("fmi3InstantiateCoSimulation: instance"),
            "{what}:\n{log}"
        );
    }
}

/// A step that completes and sets `terminateSimulation` (Lag3's `t_end`, off the 0.1 s grid's
/// last point) ends the run after that step's row. That holds in FMPy (which records the
/// step, then stops) and in the runner alike: the same rows, bit for bit.
#[test]
fn runner_keeps_the_row_of_a_step_that_completes_and_asks_to_terminate() {
    let fmu = lag3_fmu();
    let e = Experiment {
        start_values: &[("u", 1.0), ("t_end", 2.0)],
        ..lag3_default()
    };
    let fmpy = fmpy3_simulate(&fmu, &e, &[]);
    let (runner, log) = runner3_simulate(&fmu, &runner3_args(&e, &[]), None);
    compare3("Lag3 ending at t_end = 2", &runner, &fmpy, Bound::Exact);
    let time = runner.column("time");
    assert_eq!(
        time.last().copied(),
        Some(2.0),
        "the last row is the terminating step's end, 2 s, not the stop time 5 s: {time:?}"
    );
    assert_eq!(time.len(), 21, "rows at 0, 0.1, …, 2");
    assert!(log.contains("ended early"), "the runner says so:\n{log}");
}

/// With steps of 0.1 s and a row every 0.5 s, Lag3's terminating step (t_end = 1.2)
/// falls between rows. The runner reads the FMU for that last row when the step asks
/// to end the run (it reads only for rows otherwise), so the row holds that step's
/// values: those a run with a row at every step records there, bit for bit.
#[test]
fn a_terminating_step_between_rows_makes_a_row_of_its_own_values() {
    let fmu = lag3_fmu();
    let e = Experiment {
        start_values: &[("u", 1.0), ("t_end", 1.2)],
        ..lag3_default()
    };
    let mut args = runner3_args(&e, &[]);
    args.extend(["--output-interval".into(), "0.5".into()]);
    let (sparse, log) = runner3_simulate(&fmu, &args, None);
    assert!(log.contains("ended early"), "{log}");
    let (dense, _) = runner3_simulate(&fmu, &runner3_args(&e, &[]), None);
    let (time, every) = (sparse.column("time"), dense.column("time"));
    assert_eq!(
        time.len(),
        4,
        "rows at 0, 0.5, 1 and the terminating step: {time:?}"
    );
    assert_eq!(every.len(), 13, "rows at 0, 0.1, …, 1.2: {every:?}");
    for (k, d) in [0, 5, 10, 12].into_iter().enumerate() {
        assert_eq!(sparse.rows[k], dense.rows[d], "row {k} (t = {})", time[k]);
    }
    assert_ne!(
        sparse.rows[3][1..],
        sparse.rows[2][1..],
        "the last row's values moved since t = 1, so a stale read would show"
    );
}

#[test]
fn runner_passes_lag3_messages_with_a_percent_sign_unformatted() {
    let fmu = lag3_fmu();
    let mut args = runner3_args(&lag3_default(), &[]);
    args.push(OsString::from("--debug-logging"));
    let (_, log) = runner3_simulate(&fmu, &args, None);
    assert!(
        log.contains("fmi3Terminate: lag3: 100% of 50 steps done at t=5"),
        "the FMI 3.0 logger gets a finished message, not a format:\n{log}"
    );
}

#[test]
fn runner_info_lists_lag3_variables_with_their_fmi3_types() {
    let info = runner_info(&lag3_fmu(), None);
    assert!(
        info.lines()
            .any(|l| l.starts_with("FMI version") && l.contains("3.0")),
        "{info}"
    );
    assert!(
        info.contains(lag3::TOKEN),
        "the instantiation token:\n{info}"
    );
    for (name, causality, ty) in lag3::VARIABLES {
        let row = info_row(&info, name);
        assert!(
            row.contains(&causality),
            "{name}: no {causality} in {row:?}"
        );
        assert!(
            row.iter()
                .any(|w| *w == ty || w.starts_with(&format!("{ty}["))),
            "{name}: no type {ty} in {row:?}"
        );
    }
    // The array's dimension is shown with it.
    let yv = info_row(&info, "yv");
    assert!(
        yv.iter().any(|w| w.contains("[3]")),
        "yv's dimension: {yv:?}"
    );
}

// ------------------------------------------------------------------------------------
// PythonFMU3

fn accumulator3_default<'a>() -> Experiment<'a> {
    Experiment {
        start_time: 0.0,
        stop_time: 2.0,
        step: Some(0.1),
        validate: true,
        ..Default::default()
    }
}

/// u = 1, then 0.5 from t = 0.5; freeze true from t = 1 to t = 1.5.
const ACCUMULATOR3_INPUT: &str =
    "time,u,freeze\n0,1,0\n0.5,1,0\n0.5,0.5,0\n1,0.5,0\n1,0.5,1\n1.5,0.5,1\n1.5,0.5,0\n2,0.5,0\n";

fn accumulator3_input_at(t: f64) -> (f64, bool) {
    let u = if t >= 0.5 - 1e-9 { 0.5 } else { 1.0 };
    (u, (1.0 - 1e-9..1.5 - 1e-9).contains(&t))
}

/// Asserts FMPy's Accumulator3 table against `do_step` recomputed here (bit for bit)
/// with `input(t)` for the step from `t`; returns the recomputed x.
fn check_accumulator3_outputs(
    r: &Table3,
    gain: f64,
    input: impl Fn(f64) -> (f64, bool),
) -> Vec<f64> {
    assert_eq!(r.names, ["time", "x", "steps", "big", "positive"]);
    let time = r.column("time");
    let mut x = vec![0.0];
    for (i, h) in steps(&time).iter().enumerate() {
        let (u, freeze) = input(time[i]);
        x.push(if freeze {
            x[i]
        } else {
            accumulator3::step(x[i], u, gain, *h)
        });
    }
    let (steps_, big, positive) = (r.column("steps"), r.column("big"), r.column("positive"));
    for (i, t) in time.iter().enumerate() {
        assert_eq!(r.column("x")[i].to_bits(), x[i].to_bits(), "x at t={t}");
        assert_eq!(steps_[i], i as f64, "steps at t={t}");
        assert_eq!(
            big[i],
            (accumulator3::BIG_BASE + i as i64) as f64,
            "big at t={t}"
        );
        assert_eq!(
            positive[i],
            f64::from(u8::from(x[i] > 0.0)),
            "positive at t={t}"
        );
    }
    x
}

#[test]
fn pythonfmu3_fmu_passes_fmpy_validation_and_needs_the_python_c_api() {
    let fmu = pythonfmu3_fmu();
    let d = fmpy_describe(&fmu);
    assert_eq!(
        d["problems"],
        serde_json::json!([]),
        "validate_fmu: {}",
        d["problems"]
    );
    assert_eq!(d["fmiVersion"], "3.0");
    // FMPy 0.3.32 reports FMI 3.0's platform tuples by their FMI 2.0 names.
    assert_eq!(d["platforms"], serde_json::json!(["linux64", "win64"]));
    let binaries: Vec<String> = zip_names(&fmu)
        .into_iter()
        .filter(|n| n.starts_with("binaries/"))
        .collect();
    assert_eq!(
        binaries,
        [
            "binaries/x86_64-windows/Accumulator3.dll",
            "binaries/x86_64-linux/Accumulator3.so"
        ]
    );
    let variables = d["variables"].as_array().unwrap();
    assert_eq!(
        variables.len(),
        accumulator3::VARIABLES.len(),
        "{variables:?}"
    );
    for (v, (name, causality, ty)) in variables.iter().zip(accumulator3::VARIABLES) {
        assert_eq!(v, &serde_json::json!([name, ty, causality, []]));
    }
    // What the runner's libpython lookup keys on (runner::python): the binary leaves
    // the Python C API undefined and the FMU has PythonFMU's resources layout.
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    assert!(zip.by_name("resources/slavemodule.txt").is_ok());
    let mut data = Vec::new();
    std::io::Read::read_to_end(
        &mut zip
            .by_name(&format!(
                "binaries/{PLATFORM}/{}.so",
                accumulator3::MODEL_IDENTIFIER
            ))
            .unwrap(),
        &mut data,
    )
    .unwrap();
    let file = object::File::parse(&*data).unwrap();
    let undefined: Vec<String> = file
        .dynamic_symbols()
        .filter(|s| s.is_undefined())
        .map(|s| s.name().unwrap().to_string())
        .collect();
    assert!(
        undefined
            .iter()
            .any(|s| s == "Py_Initialize" || s == "Py_InitializeEx"),
        "{undefined:?}"
    );
}

#[test]
fn pythonfmu3_fmu_in_fmpy_follows_euler_and_the_closed_form() {
    let r = fmpy3_simulate(&pythonfmu3_fmu(), &accumulator3_default(), &[]);
    assert_eq!(r.rows.len(), 21, "0 to 2 s in steps of 0.1 s");
    let x = check_accumulator3_outputs(&r, accumulator3::GAIN, |_| (accumulator3::U, false));
    // For a constant input Euler is exact: x = gain·u·t up to rounding.
    for (t, x) in r.column("time").iter().zip(&x) {
        let exact = accumulator3::GAIN * accumulator3::U * t;
        assert!(
            (x - exact).abs() <= CLOSED_FORM_ABS,
            "x({t}) = {x:e}, gain*u*t = {exact:e}"
        );
    }
}

#[test]
fn pythonfmu3_fmu_in_fmpy_applies_the_input_file_with_its_boolean() {
    let input = e2e::fixtures::input_csv(ACCUMULATOR3_INPUT);
    let e = Experiment {
        input: Some(&input),
        ..accumulator3_default()
    };
    let r = fmpy3_simulate(&pythonfmu3_fmu(), &e, &[]);
    let x = check_accumulator3_outputs(&r, accumulator3::GAIN, accumulator3_input_at);
    let t = r.column("time");
    let at = |s: f64| x[t.iter().position(|v| (v - s).abs() < 1e-9).unwrap()];
    assert_eq!(at(1.0), at(1.5), "frozen from 1 to 1.5");
    assert!(at(2.0) > at(1.5));
}

#[test]
fn runner_simulates_pythonfmu3_fmu_as_fmpy_does() {
    let fmu = pythonfmu3_fmu();
    let input = e2e::fixtures::input_csv(ACCUMULATOR3_INPUT);
    let with_input = Experiment {
        input: Some(&input),
        ..accumulator3_default()
    };
    let params = [("gain", -1.5)];
    let with_gain = Experiment {
        start_values: &params,
        ..accumulator3_default()
    };
    let tag = [("tag", "set by the test")];
    for (what, e, strings) in [
        ("Accumulator3, defaults", accumulator3_default(), &[][..]),
        ("Accumulator3, gain and tag set", with_gain, &tag[..]),
        ("Accumulator3, input file", with_input, &[][..]),
    ] {
        let fmpy = fmpy3_simulate(&fmu, &e, strings);
        // As the PythonFMU 2.0 tests run it: nothing in the environment but a PATH
        // with the venv first, whose python3 gives the libpython.
        let (runner, _) = runner3_simulate(&fmu, &runner3_args(&e, strings), Some(&venv_path()));
        compare3(what, &runner, &fmpy, Bound::Exact);
    }
}

#[test]
fn runner_info_lists_pythonfmu3_variables_with_their_fmi3_types() {
    let info = runner_info(&pythonfmu3_fmu(), Some(&venv_path()));
    assert!(
        info.lines()
            .any(|l| l.starts_with("FMI version") && l.contains("3.0")),
        "{info}"
    );
    for (name, causality, ty) in accumulator3::VARIABLES {
        let row = info_row(&info, name);
        assert!(
            row.contains(&causality),
            "{name}: no {causality} in {row:?}"
        );
        assert!(
            row.iter()
                .any(|w| *w == ty || w.starts_with(&format!("{ty}["))),
            "{name}: no type {ty} in {row:?}"
        );
    }
}
