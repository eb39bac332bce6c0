//! How the runner finds the Python that a PythonFMU FMU needs (`runner::python`), on the
//! paths where it must refuse or fail. Each case runs `runner info Oscillator.fmu` in a clean
//! environment whose `PATH` holds one `python3`. That is the venv's, or a fake one: a shell
//! script printing what a real `python3` would report, with one thing changed.
//!
//! Needs the venv's Python with PythonFMU; fails (never skips) without it.

use std::path::{Path, PathBuf};

use e2e::fixtures;
use serde_json::{json, Value};

/// `runner info <fmu>` with `PATH` = `bin` only, from the folder `cwd`: whether it
/// succeeded, and its stdout + stderr.
fn info_with_path(fmu: &Path, bin: &Path, cwd: &Path) -> (bool, String) {
    let mut cmd = fixtures::runner_cmd();
    cmd.arg("info").arg(fmu).current_dir(cwd);
    fixtures::clean_env(&mut cmd, bin.as_os_str());
    let (out, stdout, stderr) = fixtures::output_text(&mut cmd);
    let text = format!("{stdout}\n{stderr}");
    assert!(
        out.status.code().is_some(),
        "the runner died of a signal:\n{text}"
    );
    assert!(!text.contains("panicked"), "the runner panicked:\n{text}");
    (out.status.success(), text)
}

/// What the venv's `python3` reports about itself, in the form the runner reads
/// (asked independently of the runner's own query).
fn real_report() -> Value {
    let out = std::process::Command::new(e2e::python())
        .args([
            "-I",
            "-c",
            "import json, sys, sysconfig\n\
             v = sysconfig.get_config_var\n\
             print(json.dumps({'executable': sys.executable,\n\
               'version': '%d.%d.%d' % sys.version_info[:3],\n\
               'major_minor': '%d.%d' % sys.version_info[:2], 'base_prefix': sys.base_prefix,\n\
               'libdir': v('LIBDIR'), 'instsoname': v('INSTSONAME'),\n\
               'ldlibrary': v('LDLIBRARY'), 'shared': True, 'gil_disabled': False,\n\
               'debug': False}))",
        ])
        .output()
        .expect("run the venv's python");
    assert!(out.status.success(), "{out:?}");
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// A folder with an executable `python3` that runs `body` (a `/bin/sh` script).
fn fake_python(body: &str) -> tempfile::TempDir {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("python3");
    std::fs::write(&script, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    dir
}

/// A fake `python3` that prints `report` (and ignores its arguments).
fn reporting(report: &Value) -> tempfile::TempDir {
    let text = report.to_string();
    assert!(!text.contains('\''), "quoted for the shell: {text}");
    fake_python(&format!("printf '%s\\n' '{text}'"))
}

/// `runner info Oscillator.fmu` with the fake `python3` that reports `report`.
fn info_reporting(report: &Value) -> (bool, String) {
    let bin = reporting(report);
    info_with_path(&fixtures::python_fmu(), bin.path(), bin.path())
}

fn assert_contains(text: &str, parts: &[&str]) {
    for part in parts {
        assert!(text.contains(part), "{part:?} not in:\n{text}");
    }
}

#[test]
fn the_fake_python_reporting_the_real_python_works() {
    // The positive control of the fakes below: the real report, from a script.
    let report = real_report();
    let (ok, text) = info_reporting(&report);
    assert!(ok, "{text}");
    let library =
        Path::new(report["libdir"].as_str().unwrap()).join(report["instsoname"].as_str().unwrap());
    assert_contains(
        &text,
        &[&format!("Python {}", report["version"].as_str().unwrap())],
    );
    assert_contains(&text, &[&library.display().to_string()]);
}

#[test]
fn a_json_py_in_the_current_folder_does_not_run() {
    // The runner asks `python3 -I`: a module planted in the folder it runs from must
    // not be imported in place of the standard library's.
    let dir = tempfile::tempdir().unwrap();
    let marker = dir.path().join("planted-json-ran");
    std::fs::write(
        dir.path().join("json.py"),
        format!(
            "open({:?}, 'w').write('ran')\nraise SystemExit('planted json.py')\n",
            marker.display().to_string()
        ),
    )
    .unwrap();
    let venv_bin: PathBuf = e2e::python().parent().unwrap().to_path_buf();
    let (ok, text) = info_with_path(&fixtures::python_fmu(), &venv_bin, dir.path());
    assert!(ok, "{text}");
    assert!(!marker.exists(), "the planted json.py ran:\n{text}");
    // Positive control: without -I the same python in the same folder imports it.
    let out = std::process::Command::new(venv_bin.join("python3"))
        .args(["-c", "import json"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success() && marker.exists(), "{out:?}");
}

#[test]
fn free_threaded_and_debug_builds_are_refused() {
    // Their libpython would load and the binary with it, with another object layout
    // than PythonFMU's binary is compiled for: refused before it is loaded.
    for (field, words) in [
        ("gil_disabled", "is a free-threaded build (Py_GIL_DISABLED)"),
        ("debug", "is a debug build (Py_DEBUG)"),
    ] {
        let mut report = real_report();
        report[field] = json!(true);
        let (ok, text) = info_reporting(&report);
        assert!(!ok, "{text}");
        assert_contains(
            &text,
            &[
                "Oscillator.so",
                "exported by PythonFMU",
                words,
                "put a regular Python 3 with its shared library first on PATH",
                "LD_PRELOAD",
            ],
        );
    }
}

/// The real report with its library looked for in `libdir` and under `base_prefix`.
fn report_in(libdir: &Path, base_prefix: &Path) -> Value {
    let mut report = real_report();
    report["libdir"] = json!(libdir);
    report["base_prefix"] = json!(base_prefix);
    report
}

#[test]
fn a_python_without_a_shared_library_is_named_with_what_to_install() {
    // A static build: sysconfig names libpython3.X.a only, which cannot be loaded.
    let mut report = real_report();
    let static_lib = format!("libpython{}.a", report["major_minor"].as_str().unwrap());
    report["shared"] = json!(false);
    report["instsoname"] = json!(static_lib);
    report["ldlibrary"] = json!(static_lib);
    let (ok, text) = info_reporting(&report);
    assert!(!ok, "{text}");
    assert_contains(
        &text,
        &[
            "exported by PythonFMU",
            "(it was built without --enable-shared): sysconfig names a static library only",
            "PYTHON_CONFIGURE_OPTS=--enable-shared pyenv install",
            "PYTHONHOME",
        ],
    );
    // A shared build whose library is not where sysconfig and the prefix say: every
    // place tried is named.
    let empty = tempfile::tempdir().unwrap();
    let prefix = tempfile::tempdir().unwrap();
    let report = report_in(empty.path(), prefix.path());
    let (ok, text) = info_reporting(&report);
    assert!(!ok, "{text}");
    let so = report["instsoname"].as_str().unwrap();
    assert_contains(
        &text,
        &[
            &format!("none of {}", empty.path().join(so).display()),
            &prefix.path().join("lib").join(so).display().to_string(),
            "apt install libpython3.",
        ],
    );
}

#[test]
fn a_libpython_that_cannot_be_loaded_is_named() {
    let lib = tempfile::tempdir().unwrap();
    let mut report = report_in(lib.path(), lib.path());
    let so = lib.path().join(report["instsoname"].as_str().unwrap());
    std::fs::write(&so, "not a shared library\n").unwrap();
    report["ldlibrary"] = Value::Null;
    let (ok, text) = info_reporting(&report);
    assert!(!ok, "{text}");
    assert_contains(
        &text,
        &[
            &format!(
                "cannot load {} (the libpython of the python3 on PATH",
                so.display()
            ),
            "LD_PRELOAD",
        ],
    );
}

#[test]
fn a_libpython_that_loads_but_lacks_the_c_api_says_another_python_is_needed() {
    // A shared library that loads but defines no Python symbol (Lag's binary, under
    // libpython's name): the PythonFMU binary still fails, for a Python symbol.
    let lib = tempfile::tempdir().unwrap();
    let report = report_in(lib.path(), lib.path());
    let so = lib.path().join(report["instsoname"].as_str().unwrap());
    let lag = std::fs::File::open(fixtures::lag_fmu()).unwrap();
    let mut zip = zip::ZipArchive::new(lag).unwrap();
    let mut binary = zip.by_name("binaries/linux64/Lag.so").unwrap();
    std::io::copy(&mut binary, &mut std::fs::File::create(&so).unwrap()).unwrap();
    let (ok, text) = info_reporting(&report);
    assert!(!ok, "{text}");
    assert_contains(
        &text,
        &[
            &format!("although {} (Python", so.display()),
            "was loaded first for it: the binary needs another Python, one that defines _Py",
            "put that one first on PATH",
        ],
    );
}

#[test]
fn a_symbol_python_does_not_have_is_not_blamed_on_python() {
    // PythonFMU's layout, so any undefined symbol sends the loader to Python; with
    // the venv's Python loaded the binary still lacks a function of its own.
    let venv_bin: PathBuf = e2e::python().parent().unwrap().to_path_buf();
    let fmu = fixtures::bad_fmu(fixtures::BadFmu::UndefinedInPythonLayout);
    let (ok, text) = info_with_path(&fmu, &venv_bin, &venv_bin);
    assert!(!ok, "{text}");
    assert_contains(
        &text,
        &[
            &format!("undefined symbol: {}", fixtures::lag::UNDEFINED_FUNCTION),
            "was loaded first for it",
            &format!(
                "{} is not Python's, so the binary needs another library too",
                fixtures::lag::UNDEFINED_FUNCTION
            ),
        ],
    );
    assert!(!text.contains("another Python"), "{text}");
}

#[test]
fn a_pyenv_shim_is_followed_to_its_python_and_its_failure_is_quoted() {
    // pyenv puts a script named python3 first on PATH that runs the selected version:
    // the runner takes the library of the Python it runs (sys.executable), not of
    // the script's folder.
    let venv_python = e2e::python();
    let shim = fake_python(&format!("exec '{}' \"$@\"", venv_python.display()));
    let (ok, text) = info_with_path(&fixtures::python_fmu(), shim.path(), shim.path());
    assert!(ok, "{text}");
    assert_contains(
        &text,
        &[&format!("Python         {}", venv_python.display())],
    );
    // With no version selected that has python3, pyenv's shim says so and exits 127.
    let shim = fake_python(
        "echo \"pyenv: python3: command not found\" >&2\n\
         echo \"The \\`python3' command exists in these Python versions:\" >&2\n\
         exit 127",
    );
    let (ok, text) = info_with_path(&fixtures::python_fmu(), shim.path(), shim.path());
    assert!(!ok, "{text}");
    assert_contains(
        &text,
        &[
            "the python3 on PATH did not say where its libpython is (exit status: 127)",
            "pyenv: python3: command not found",
            "LD_PRELOAD",
        ],
    );
}
