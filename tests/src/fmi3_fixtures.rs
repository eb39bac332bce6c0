//! FMI 3.0 fixtures: third-party FMI 3.0 Co-Simulation FMUs, FMPy's FMI 3.0 results
//! (with array variables), and the runner's, to compare.
//!
//! | builder | what it is |
//! |---|---|
//! | [`lag3_fmu`] | `Lag3.fmu`: a first-order lag written in C against our own declarations of the FMI 3.0 API (`tests/fixtures/lag3/`) |
//! | [`pythonfmu3_fmu`] | `Accumulator3.fmu`, built by PythonFMU3 from `tests/fixtures/python3/Accumulator3.py` |
//! | [`fmpy3_simulate`] | FMPy's result, every element of an array variable kept, as a [`Table3`] |
//! | [`fmpy_write_csv`] | the CSV text FMPy's own `write_csv` makes of a result (its naming of arrays) |
//! | [`runner3_simulate`] | `runner simulate`'s result, as a [`Table3`] |
//!
//! The builders cache their output below `target/fixtures/` as
//! [`fixtures`](crate::fixtures) does.
//!
//! FMPy writes an array variable as **one** column named after the variable, its
//! elements in that one cell separated by spaces (`"yv"` → `0.1 1 0.9`); the Modelica
//! Reference FMUs' `fmusim` does the same. [`Table3`] reads that form, and a result
//! whose arrays are split into `yv[1]`… columns does not match FMPy's column names.

use std::ffi::{OsStr, OsString};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fixtures::{
    cached, clean_env, output_text, runner_cmd, simulate_cmd, write_zip, Bound, Entry, Experiment,
};
use crate::{python, run_python};

const LAG3_C: &str = include_str!("../fixtures/lag3/lag3.c");
const LAG3_H: &str = include_str!("../fixtures/lag3/fmi3_min.h");
const LAG3_MD: &str = include_str!("../fixtures/lag3/modelDescription.xml");
const LAG3_RESOURCE: &str = include_str!("../fixtures/lag3/resources/lag3.txt");
const ACCUMULATOR3_PY: &str = include_str!("../fixtures/python3/Accumulator3.py");

/// The only platform the C fixtures are built for.
const TARGET: &str = "x86_64-unknown-linux-gnu";
/// The FMI 3.0 platform tuple of the C fixtures' target (x86-64 Linux).
pub const PLATFORM: &str = "x86_64-linux";

/// The C FMU `Lag3` (`tests/fixtures/lag3/lag3.c`): `T·der(y) = k·u − y`, `y(0) = y0`,
/// discretised exactly for an input held over each communication step.
pub mod lag3 {
    /// The instantiation token in `modelDescription.xml` and compiled into the binary.
    pub const TOKEN: &str = "{b3f0c1d2-7e4a-4c59-a1d8-3f6e2b9c4a70}";
    /// The binary is `binaries/x86_64-linux/lag3.so`.
    pub const MODEL_IDENTIFIER: &str = "lag3";
    /// What `fmi3FreeInstance` logs (as a warning) when the instance received a call
    /// in a state that does not allow it (the phrase of the FMI 2.0 Lag, so that the
    /// runner helpers of [`fixtures`](crate::fixtures) catch it too).
    pub const ILLEGAL_CALLS: &str = "illegal call(s)";

    /// Start values, as in `modelDescription.xml`.
    pub const T: f64 = 1.0;
    pub const K: f64 = 1.0;
    pub const Y0: f64 = 0.0;
    pub const THRESHOLD: f64 = 0.5;
    pub const STRIDE: i32 = 3;
    pub const BASE: i64 = 5_000_000_000;
    pub const LABEL: &str = "lag3";
    /// The elements of the array output `yv`.
    pub const YV_SIZE: usize = 3;

    /// Every variable: name, causality, FMI 3.0 type (as the model description's
    /// element names it).
    pub const VARIABLES: [(&str, &str, &str); 16] = [
        ("time", "independent", "Float64"),
        ("u", "input", "Float64"),
        ("y", "output", "Float64"),
        ("T", "parameter", "Float64"),
        ("k", "parameter", "Float64"),
        ("y0", "parameter", "Float64"),
        ("threshold", "parameter", "Float64"),
        ("n", "output", "Int32"),
        ("stride", "parameter", "Int32"),
        ("base", "parameter", "Int64"),
        ("count", "output", "Int64"),
        ("hold", "input", "Boolean"),
        ("high", "output", "Boolean"),
        ("label", "parameter", "String"),
        ("yv", "output", "Float64"),
        ("t_end", "parameter", "Float64"),
    ];

    /// One communication step of the FMU, with the same floating-point operations in
    /// the same order as `fmi3DoStep` in `lag3.c` (both call the C library's `exp`,
    /// and neither contracts to FMA on x86-64), so the result is bit-identical.
    pub fn step(y: f64, u: f64, k: f64, t: f64, h: f64) -> f64 {
        let a = (-h / t).exp();
        let target = k * u;
        target + (y - target) * a
    }

    /// The continuous solution for a constant input from `y(0) = y0`.
    pub fn closed_form(time: f64, u: f64, k: f64, t: f64, y0: f64) -> f64 {
        k * u + (y0 - k * u) * (-time / t).exp()
    }

    /// The array output `yv` for state `y`, input `u` and gain `k`, as `lag3.c`
    /// computes it.
    pub fn yv(y: f64, u: f64, k: f64) -> [f64; YV_SIZE] {
        [y, k * u, k * u - y]
    }
}

/// Compiles `lag3.c` into the shared library `out` (warnings on, symbols hidden but
/// the fmi3 functions).
fn compile_lag3(work: &Path, out: &Path) {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        panic!("the C fixtures are built for binaries/x86_64-linux only");
    }
    let src = work.join("src");
    fs::create_dir_all(&src).expect("create src/");
    fs::write(src.join("lag3.c"), LAG3_C).expect("write lag3.c");
    fs::write(src.join("fmi3_min.h"), LAG3_H).expect("write fmi3_min.h");
    // As for lag.c: cc finds the C compiler and its flags; we link the shared object.
    let compiler = cc::Build::new()
        .target(TARGET)
        .host(TARGET)
        .opt_level(2)
        .debug(false)
        .pic(true)
        .warnings(true)
        .extra_warnings(true)
        .std("c99")
        .cargo_metadata(false)
        .cargo_warnings(false)
        .out_dir(work)
        .try_get_compiler()
        .unwrap_or_else(|e| panic!("no C compiler for the Lag3 fixture: {e}"));
    let mut cmd = compiler.to_command();
    cmd.args(["-fvisibility=hidden", "-shared", "-o"])
        .arg(out)
        .arg(src.join("lag3.c"))
        .arg("-lm");
    let (output, _, stderr) = output_text(&mut cmd);
    assert!(
        output.status.success(),
        "compiling the Lag3 fixture failed: {cmd:?}\n{stderr}"
    );
    // The C sources are kept free of warnings: one is a failure, not noise.
    assert!(
        stderr.trim().is_empty(),
        "the Lag3 fixture compiles with warnings: {cmd:?}\n{stderr}"
    );
}

fn read(path: &Path) -> Vec<u8> {
    fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The compiled `lag3.so`.
pub fn lag3_binary() -> PathBuf {
    let so = format!("{}.so", lag3::MODEL_IDENTIFIER);
    let dir = cached("lag3-so", &[LAG3_C.as_bytes(), LAG3_H.as_bytes()], |work| {
        compile_lag3(work, &work.join(&so))
    });
    dir.join(so)
}

/// `Lag3.fmu`: the C first-order lag as an FMI 3.0 Co-Simulation FMU, packed as a
/// third-party tool would (`modelDescription.xml`, `binaries/x86_64-linux/lag3.so`,
/// `resources/lag3.txt`).
///
/// - Float64 `u` (input), `y` (output), `T`, `k`, `y0` (fixed parameters),
///   `threshold` (tunable); Int32 output `n` (steps done) and parameter `stride`;
///   Int64 parameter `base` (above 2^32) and output `count = base + stride·n`; Boolean
///   input `hold` (y keeps its value over a step started while it is true) and output
///   `high = y > threshold`; String parameter `label`; the Float64 array output
///   `yv` = `{y, k·u, k·u − y}` (`<Dimension start="3"/>`); the independent `time`.
/// - `<ModelStructure>` lists the outputs with their dependencies (`yv` depends on
///   `u` directly, the others on no input) and the initial unknowns.
/// - Exports all 75 functions of the FMI 3.0 API (FMPy resolves every one);
///   Model Exchange, Scheduled Execution, clocks, FMU state and derivatives return
///   fmi3Error (their instantiation functions NULL).
/// - Logs through the non-variadic FMI 3.0 callback; a warning in
///   `fmi3InstantiateCoSimulation` always, and with logging on a message per step
///   and one with a literal `%` in `fmi3Terminate`.
/// - `fmi3InstantiateCoSimulation` returns NULL with a log message unless the
///   resource path is a file system path ending in `/` (not a `file:` URI) with
///   `lag3.txt` in it, and for `eventModeUsed` (it declares no event mode).
/// - Counts calls in states that forbid them; `fmi3FreeInstance` then logs
///   [`lag3::ILLEGAL_CALLS`]. Refuses a change of the communication step size, as it
///   declares `canHandleVariableCommunicationStepSize="false"`.
pub fn lag3_fmu() -> PathBuf {
    assert!(
        LAG3_C.contains(&format!("#define LAG3_TOKEN \"{}\"", lag3::TOKEN))
            && LAG3_MD.contains(&format!("instantiationToken=\"{}\"", lag3::TOKEN)),
        "lag3.c, modelDescription.xml and lag3::TOKEN disagree"
    );
    let so = lag3_binary();
    let dir = cached(
        "lag3",
        &[&read(&so), LAG3_MD.as_bytes(), LAG3_RESOURCE.as_bytes()],
        |work| {
            let binary = format!("binaries/{PLATFORM}/{}.so", lag3::MODEL_IDENTIFIER);
            let so = read(&so);
            write_zip(
                &work.join("Lag3.fmu"),
                &[
                    Entry::File("modelDescription.xml", LAG3_MD.as_bytes()),
                    Entry::File(&binary, &so),
                    Entry::File("resources/lag3.txt", LAG3_RESOURCE.as_bytes()),
                ],
            );
        },
    );
    dir.join("Lag3.fmu")
}

// ------------------------------------------------------------------------------------
// PythonFMU3

/// The PythonFMU3 model `Accumulator3` (`tests/fixtures/python3/Accumulator3.py`):
/// `der(x) = gain·u`, one explicit Euler step `x ← x + h·(gain·u)` per `doStep`.
pub mod accumulator3 {
    /// The binary is `binaries/x86_64-linux/Accumulator3.so`.
    pub const MODEL_IDENTIFIER: &str = "Accumulator3";
    /// `big` is this plus the number of steps.
    pub const BIG_BASE: i64 = 1 << 40;
    /// Start values.
    pub const U: f64 = 1.0;
    pub const GAIN: f64 = 2.0;
    pub const TAG: &str = "py3";

    /// Every variable: name, causality, FMI 3.0 type.
    pub const VARIABLES: [(&str, &str, &str); 9] = [
        ("time", "independent", "Float64"),
        ("u", "input", "Float64"),
        ("gain", "parameter", "Float64"),
        ("x", "output", "Float64"),
        ("steps", "output", "Int32"),
        ("big", "output", "Int64"),
        ("freeze", "input", "Boolean"),
        ("positive", "output", "Boolean"),
        ("tag", "parameter", "String"),
    ];

    /// One step as `do_step` computes it (Python floats are IEEE doubles and the
    /// operations are the same, so the result is bit-identical).
    pub fn step(x: f64, u: f64, gain: f64, h: f64) -> f64 {
        x + h * (gain * u)
    }
}

/// The version of PythonFMU3 in the test venv; panics, saying how to install it, if
/// there is none. It is pinned in `tests/requirements.txt`, which `cargo xtask test`
/// installs, so it is a requirement of the suite, not an optional tool.
pub fn require_pythonfmu3() -> String {
    let out = Command::new(python())
        .args([
            "-c",
            "from importlib.metadata import version; print(version('pythonfmu3'))",
        ])
        .output()
        .expect("cannot start the venv's python");
    assert!(
        out.status.success(),
        "PythonFMU3 is not installed in the test venv ({}): run `cargo xtask venv` (or \
         `cargo xtask test`), which installs tests/requirements.txt\n{}",
        python().display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// `Accumulator3.fmu`, built by `python -m pythonfmu3 build -f Accumulator3.py -d DIR`
/// with the venv's PythonFMU3 (a random instantiation token each build).
///
/// - Its binaries are `binaries/x86_64-linux/Accumulator3.so` and
///   `binaries/x86_64-windows/Accumulator3.dll` (none for macOS). Like PythonFMU 2.0's,
///   the Linux one embeds a Python interpreter without linking libpython: no
///   `DT_NEEDED` entry for it, the `Py*` symbols left undefined for the process to
///   provide (`dlopen` alone fails on `_Py_NoneStruct`), and `resources/slavemodule.txt`
///   names the model module, which `resources/` carries with its own copy of the
///   `pythonfmu3` package.
/// - Unlike PythonFMU 2.0 it starts the interpreter with the program name
///   `./PythonFMU` (when no interpreter runs yet), so the interpreter takes the prefix
///   its libpython was built for, whatever `python3` is first on `PATH`: the standard
///   library is found, a virtual environment's site-packages are not. Hence the model
///   has no array: PythonFMU3 needs numpy for those.
/// - It removes a literal `file://` from the resource path, so the FMI 3.0 path and a
///   `file:///` URI both work.
/// - Its `fmi3InstantiateScheduledExecution` throws a C++ exception through the C
///   ABI, which ends the process: an importer must not call it.
pub fn pythonfmu3_fmu() -> PathBuf {
    let version = require_pythonfmu3();
    let py = python();
    let dir = cached(
        "pythonfmu3-accumulator3",
        &[
            ACCUMULATOR3_PY.as_bytes(),
            py.as_os_str().as_encoded_bytes(),
            version.as_bytes(),
        ],
        |work| {
            let src = work.join("src");
            fs::create_dir_all(&src).expect("create src/");
            fs::write(src.join("Accumulator3.py"), ACCUMULATOR3_PY).expect("write Accumulator3.py");
            let (out, stdout, stderr) = output_text(
                Command::new(&py)
                    .args(["-m", "pythonfmu3", "build", "-f"])
                    .arg(src.join("Accumulator3.py"))
                    .arg("-d")
                    .arg(work)
                    .current_dir(work),
            );
            assert!(
                out.status.success() && work.join("Accumulator3.fmu").is_file(),
                "pythonfmu3 build failed ({}):\n{stdout}\n{stderr}",
                out.status
            );
            let _ = fs::remove_dir_all(work.join("src").join("__pycache__"));
        },
    );
    dir.join("Accumulator3.fmu")
}

// ------------------------------------------------------------------------------------
// Result tables with array variables

/// A result CSV in FMPy's FMI 3.0 form: column names (without quotes) and rows whose
/// cells hold one number, or for an array variable its elements separated by spaces.
/// Booleans may be `0`/`1`, `true`/`false` or `True`/`False` (FMPy's `write_csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct Table3 {
    pub names: Vec<String>,
    pub rows: Vec<Vec<Vec<f64>>>,
}

impl Table3 {
    /// Reads a CSV file with a header row.
    pub fn read(path: &Path) -> Table3 {
        let text = fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        Table3::parse(&text, &path.display().to_string())
    }

    /// Parses CSV text with a header row; `what` names it in messages.
    pub fn parse(text: &str, what: &str) -> Table3 {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let names = reader
            .headers()
            .unwrap_or_else(|e| panic!("{what}: bad header: {e}"))
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        let rows = reader
            .records()
            .enumerate()
            .map(|(i, r)| {
                let r = r.unwrap_or_else(|e| panic!("{what}: row {}: {e}", i + 2));
                r.iter()
                    .map(|cell| {
                        cell.split_whitespace()
                            .map(|s| match s {
                                "true" | "True" => 1.0,
                                "false" | "False" => 0.0,
                                s => s.parse().unwrap_or_else(|e| {
                                    panic!("{what}: row {}: {s:?}: {e}", i + 2)
                                }),
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        Table3 { names, rows }
    }

    /// The index of column `name`; panics with the available names.
    pub fn col(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name:?} in {:?}", self.names))
    }

    /// The cells of column `name`, each with its elements.
    pub fn cells(&self, name: &str) -> Vec<Vec<f64>> {
        let i = self.col(name);
        self.rows.iter().map(|r| r[i].clone()).collect()
    }

    /// The values of the scalar column `name`; panics on a cell that is not one number.
    pub fn column(&self, name: &str) -> Vec<f64> {
        self.cells(name)
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                assert_eq!(c.len(), 1, "{name}, row {i}: {c:?} is not one number");
                c[0]
            })
            .collect()
    }
}

/// The FMPy script shared by [`fmpy3_simulate`] and [`fmpy_write_csv`]: simulates
/// `argv[1]` as configured by the JSON `argv[3]` and writes `argv[2]`, either with
/// FMPy's own `write_csv` or with every element as `repr` (which round-trips, where
/// `write_csv`'s `%.16g` for array elements does not).
const FMPY3_SCRIPT: &str = r#"
import json, sys
from fmpy import simulate_fmu
from fmpy.util import read_csv, write_csv
fmu, out, cfg = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
start_values = dict(cfg['start_values'])
start_values.update(dict(cfg['string_starts']))
kwargs = dict(start_time=cfg['start'], stop_time=cfg['stop'], output_interval=cfg['step'],
              start_values=start_values, validate=cfg['validate'], fmi_type='CoSimulation')
if cfg['input']:
    kwargs['input'] = read_csv(cfg['input'])
if cfg['outputs']:
    kwargs['output'] = cfg['outputs']
r = simulate_fmu(fmu, **kwargs)
if cfg['fmpy_csv']:
    write_csv(out, r)
else:
    names = r.dtype.names
    def cell(v):
        if getattr(v, 'shape', ()):
            return ' '.join(repr(float(e)) for e in v.flatten())
        return repr(float(v))
    with open(out, 'w') as f:
        f.write(','.join('"%s"' % n for n in names) + '\n')
        for row in r:
            f.write(','.join(cell(row[n]) for n in names) + '\n')
"#;

fn fmpy3_run(fmu: &Path, e: &Experiment<'_>, strings: &[(&str, &str)], fmpy_csv: bool) -> String {
    let out = tempfile::NamedTempFile::new().expect("temp file");
    let cfg = serde_json::json!({
        "start": e.start_time,
        "stop": e.stop_time,
        "step": e.step,
        "start_values": e.start_values.iter().map(|(n, v)| (n.to_string(), *v)).collect::<Vec<_>>(),
        "string_starts": strings,
        "input": e.input.map(|p| p.to_string_lossy().into_owned()),
        "validate": e.validate,
        "outputs": e.outputs,
        "fmpy_csv": fmpy_csv,
    });
    crate::fixtures::python_with_private_tmp(
        FMPY3_SCRIPT,
        &[
            &fmu.to_string_lossy(),
            &out.path().to_string_lossy(),
            &cfg.to_string(),
        ],
    );
    fs::read_to_string(out.path()).expect("FMPy's result file")
}

/// Simulates `fmu` with FMPy's FMI 3.0 import; `strings` are start values of String
/// variables (the [`Experiment`] holds numbers only). Every value is written with
/// `repr`, so the table holds FMPy's doubles exactly.
pub fn fmpy3_simulate(fmu: &Path, e: &Experiment<'_>, strings: &[(&str, &str)]) -> Table3 {
    Table3::parse(&fmpy3_run(fmu, e, strings, false), "FMPy's result")
}

/// The text of FMPy's own `fmpy.util.write_csv` for the same simulation as
/// [`fmpy3_simulate`]: the reference for the column names and the cell form.
pub fn fmpy_write_csv(fmu: &Path, e: &Experiment<'_>, strings: &[(&str, &str)]) -> String {
    fmpy3_run(fmu, e, strings, true)
}

/// The experiment `e` and the String start values `strings` as `runner simulate`
/// options ([`Experiment::runner_args`] and one `--start NAME=TEXT` per string).
pub fn runner3_args(e: &Experiment<'_>, strings: &[(&str, &str)]) -> Vec<OsString> {
    let mut args = e.runner_args();
    for (name, text) in strings {
        args.extend(["--start".into(), format!("{name}={text}").into()]);
    }
    args
}

/// Runs `runner simulate <fmu> <args>` into a temporary CSV and returns its table and
/// stdout + stderr; with `path`, in an environment of nothing but `PATH` = `path`
/// ([`clean_env`]). Panics unless it exits 0, and if Lag3 counted an illegal call.
pub fn runner3_simulate(fmu: &Path, args: &[OsString], path: Option<&OsStr>) -> (Table3, String) {
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = dir.path().join("out.csv");
    let mut cmd = simulate_cmd(fmu, args, &out);
    if let Some(path) = path {
        clean_env(&mut cmd, path);
    }
    let (status, stdout, stderr) = output_text(&mut cmd);
    let text = format!("{stdout}\n{stderr}");
    assert!(
        status.status.success(),
        "runner simulate {} {args:?} failed ({}):\n{text}",
        fmu.display(),
        status.status
    );
    assert!(
        !text.contains(lag3::ILLEGAL_CALLS),
        "the runner made an illegal call:\n{text}"
    );
    (Table3::read(&out), text)
}

/// `runner info <fmu>` (with `path` as in [`runner3_simulate`]), which must succeed:
/// its stdout.
pub fn runner_info(fmu: &Path, path: Option<&OsStr>) -> String {
    let mut cmd = runner_cmd();
    cmd.arg("info").arg(fmu);
    if let Some(path) = path {
        clean_env(&mut cmd, path);
    }
    let (status, stdout, stderr) = output_text(&mut cmd);
    assert!(
        status.status.success(),
        "runner info {} failed ({}):\n{stdout}\n{stderr}",
        fmu.display(),
        status.status
    );
    stdout
}

/// Asserts that `runner` is the same table as `fmpy`: the same columns (time first;
/// the others by name, since FMPy groups its outputs by type and the runner keeps the
/// model description's order), the same number of rows, the time column bit for bit
/// (both use the grid formula `t_n = t0 + n·Δt`), the same number of elements in each
/// cell, and every element within `bound`.
pub fn compare3(what: &str, runner: &Table3, fmpy: &Table3, bound: Bound) {
    let sorted = |t: &Table3| {
        let mut names = t.names.clone();
        names.sort();
        names
    };
    assert_eq!(sorted(runner), sorted(fmpy), "{what}: the columns");
    assert_eq!(
        runner.names.first().map(String::as_str),
        Some("time"),
        "{what}: time must be the first column"
    );
    assert_eq!(
        runner.rows.len(),
        fmpy.rows.len(),
        "{what}: {} rows vs FMPy's {}",
        runner.rows.len(),
        fmpy.rows.len()
    );
    let t = runner.column("time");
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "{what}: time must increase"
    );
    for (i, (r, f)) in runner.rows.iter().zip(&fmpy.rows).enumerate() {
        for (c, name) in runner.names.iter().enumerate() {
            let (a, b) = (&r[c], &f[fmpy.col(name)]);
            assert_eq!(
                a.len(),
                b.len(),
                "{what}: {name}, row {i}: {a:?} vs FMPy {b:?}: not as many elements"
            );
            for (x, y) in a.iter().zip(b) {
                let ok = match (name.as_str(), bound) {
                    ("time", _) | (_, Bound::Exact) => x.to_bits() == y.to_bits(),
                    (_, Bound::Relative(rel)) => {
                        (x - y).abs() <= rel * x.abs().max(y.abs()).max(1.0)
                    }
                };
                assert!(
                    ok,
                    "{what}: {name}, row {i}: runner {x:e} vs FMPy {y:e} (|Δ| = {:e}, {bound:?})",
                    (x - y).abs()
                );
            }
        }
    }
}

/// The line of `runner info`'s variable table for `name` (its first word), split
/// into words; panics with the output if there is none.
pub fn info_row<'a>(info: &'a str, name: &str) -> Vec<&'a str> {
    info.lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .find(|w| w.first() == Some(&name))
        .unwrap_or_else(|| panic!("runner info lists no variable {name:?}:\n{info}"))
}

/// `fmpy.validate_fmu` on `fmu` and FMPy's reading of its model description: FMI
/// version, the platforms it has binaries for, and each variable's name, type and
/// shape (empty for a scalar).
pub fn fmpy_describe(fmu: &Path) -> serde_json::Value {
    let out = run_python(
        "import json, sys\n\
         from fmpy import read_model_description, supported_platforms\n\
         from fmpy.validation import validate_fmu\n\
         md = read_model_description(sys.argv[1])\n\
         print(json.dumps({'problems': validate_fmu(sys.argv[1]),\n\
           'fmiVersion': md.fmiVersion,\n\
           'platforms': supported_platforms(sys.argv[1]),\n\
           'variables': [[v.name, v.type, v.causality, list(v.shape or [])] for v in md.modelVariables]}))",
        &[&fmu.to_string_lossy()],
    );
    serde_json::from_str(out.trim().lines().last().unwrap_or(""))
        .unwrap_or_else(|e| panic!("FMPy printed {out:?}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const FMPY_CSV: &str =
        "\"time\",\"y\",\"yv\",\"high\"\n0.0,0.5,0.5 1 0.5,False\n0.1,0.25,0.25 1 0.75,True\n";

    #[test]
    fn a_table_reads_array_cells_and_python_booleans() {
        let t = Table3::parse(FMPY_CSV, "text");
        assert_eq!(t.names, ["time", "y", "yv", "high"]);
        assert_eq!(t.cells("yv"), [vec![0.5, 1.0, 0.5], vec![0.25, 1.0, 0.75]]);
        assert_eq!(t.column("high"), [0.0, 1.0]);
    }

    #[test]
    fn compare3_accepts_the_same_table_with_0_1_booleans() {
        let fmpy = Table3::parse(FMPY_CSV, "fmpy");
        let runner = Table3::parse(
            &FMPY_CSV.replace("False", "0").replace("True", "1"),
            "runner",
        );
        compare3("same", &runner, &fmpy, Bound::Exact);
    }

    /// The same table with its columns after time in another order (the runner's
    /// model-description order against FMPy's by-type order) is the same table.
    #[test]
    fn compare3_compares_columns_by_name() {
        let fmpy = Table3::parse(FMPY_CSV, "fmpy");
        let mut reordered = fmpy.clone();
        let last = reordered.names.len() - 1;
        reordered.names.swap(1, last);
        for row in &mut reordered.rows {
            row.swap(1, last);
        }
        compare3("reordered", &reordered, &fmpy, Bound::Exact);
    }

    /// Positive controls: one ulp in one array element, a missing element, and the
    /// arrays split into `yv[1]`… columns are each refused.
    #[test]
    fn compare3_refuses_an_ulp_a_missing_element_and_split_array_columns() {
        let fmpy = Table3::parse(FMPY_CSV, "fmpy");
        let mut ulp = fmpy.clone();
        ulp.rows[1][2][2] = f64::from_bits(ulp.rows[1][2][2].to_bits() + 1);
        let mut short = fmpy.clone();
        short.rows[0][2].pop();
        let split = Table3::parse(
            "\"time\",\"y\",\"yv[1]\",\"yv[2]\",\"yv[3]\",\"high\"\n0.0,0.5,0.5,1,0.5,0\n0.1,0.25,0.25,1,0.75,1\n",
            "split",
        );
        for (what, runner) in [("ulp", ulp), ("short", short), ("split", split)] {
            let refused = std::panic::catch_unwind(|| {
                compare3(what, &runner, &fmpy, Bound::Exact);
            });
            assert!(refused.is_err(), "{what} was accepted");
        }
    }
}
