//! Helpers shared by the end-to-end tests: where the workspace, the packed FMUs and
//! the Python with FMPy are.
//!
//! `cargo xtask test` packs the FMUs and installs FMPy into `target/venv` before it
//! runs `cargo test`. A test that needs one of them fails — never skips — when it is
//! missing, so a CI run without the install step is red. A test that needs more than
//! the README's prerequisites says it did not run ([`prerequisites`]).

pub mod fixtures;
/// The FMI 3.0 fixtures' former module, now part of [`fixtures`].
pub use fixtures as fmi3_fixtures;
pub mod prerequisites;
pub mod scenario;
pub mod shards;
pub mod variants;
pub mod windows;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A table of test cases that share one body: each `NAME => CASE` becomes
/// `#[test] fn NAME() { RUN(CASE); }`, with the doc comment and attributes written
/// above it. Each case keeps a test name of its own, to run alone with `--exact`.
///
/// ```text
/// e2e::test_cases! { check;
///     /// Why this case, and its tolerance.
///     default_experiment_matches => "defaults",
/// }
/// ```
#[macro_export]
macro_rules! test_cases {
    ($run:expr; $($(#[$meta:meta])* $name:ident => $case:expr),+ $(,)?) => {
        $(
            $(#[$meta])*
            #[test]
            fn $name() {
                $run($case);
            }
        )+
    };
}

/// The workspace root (this crate lives in `<root>/tests`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// `target/` of the workspace (honours `CARGO_TARGET_DIR`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// A program on the PATH, if there is one.
pub fn which(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// A packed FMU of ours, `target/fmu/<model_identifier>.fmu`.
pub fn fmu(model_identifier: &str) -> PathBuf {
    let p = target_dir()
        .join("fmu")
        .join(format!("{model_identifier}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask test` (it packs the FMUs first) or `cargo xtask pack`",
        p.display()
    );
    p
}

/// A packed FMI 3.0 FMU of ours, `target/fmu/fmi3/<model_identifier>.fmu` (the twin
/// of [`fmu`], with the same binary).
pub fn fmu3(model_identifier: &str) -> PathBuf {
    let p = target_dir()
        .join("fmu")
        .join("fmi3")
        .join(format!("{model_identifier}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask test` (it packs the FMUs first) or `cargo xtask pack`",
        p.display()
    );
    p
}

/// The models we ship, by model identifier.
pub const MODELS: [&str; 4] = ["Crash", "Driveline", "Engine", "LateralDynamics"];

/// The Python interpreter that has FMPy (and PythonFMU): `$FMPY_PYTHON`, else
/// `target/venv/bin/python`, as installed by `cargo xtask test`.
pub fn python() -> PathBuf {
    let p = std::env::var_os("FMPY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("venv").join("bin").join("python"));
    assert!(
        p.is_file(),
        "no Python with FMPy at {}: run `cargo xtask test`, which installs it",
        p.display()
    );
    p
}

/// Every FMU that `cargo xtask pack` wrote to `target/fmu/`, sorted; at least one.
pub fn packed_fmus() -> Vec<PathBuf> {
    let dir = target_dir().join("fmu");
    let mut all: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e}: run `cargo xtask test` (it packs the FMUs)",
                dir.display()
            )
        })
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    all.sort();
    assert!(
        !all.is_empty(),
        "no FMU in {}: run `cargo xtask pack`",
        dir.display()
    );
    all
}

/// Every FMI 3.0 FMU that `cargo xtask pack` wrote to `target/fmu/fmi3/`, sorted;
/// one per model.
pub fn packed_fmus3() -> Vec<PathBuf> {
    let fmus: Vec<PathBuf> = MODELS.iter().map(|m| fmu3(m)).collect();
    let dir = target_dir().join("fmu").join("fmi3");
    let count = std::fs::read_dir(&dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.path().extension().is_some_and(|x| x == "fmu"))
                .count()
        })
        .unwrap_or(0);
    assert_eq!(count, MODELS.len(), "{}: one FMU per model", dir.display());
    fmus
}

/// A command-line tool installed into the test venv (next to its python), such as
/// `fmutool`; panics if it is missing.
pub fn venv_tool(name: &str) -> PathBuf {
    let p = python().with_file_name(name);
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask test`, which installs tests/requirements.txt",
        p.display()
    );
    p
}

/// Runs the ignored test `name` of the calling test binary alone, in a child process
/// (`--exact NAME --ignored --nocapture --test-threads 1`), with `env` added; returns
/// its output (exit status, stdout, stderr) for the caller to judge. For what must
/// not happen in the test process itself: a call that would end every instance of a
/// loaded FMU, or one through a dangling pointer that another test thread's
/// allocation could make valid again.
pub fn run_ignored_test(name: &str, env: &[(&str, &std::ffi::OsStr)]) -> std::process::Output {
    let exe = std::env::current_exe().expect("the test binary's path");
    let mut cmd = Command::new(&exe);
    cmd.args([
        "--exact",
        name,
        "--ignored",
        "--nocapture",
        "--test-threads",
        "1",
    ]);
    cmd.envs(env.iter().copied());
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", exe.display()));
    // A name that matches no test runs nothing and exits 0: never a pass.
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("1 passed") || !out.status.success(),
        "{name} did not run in {}:\n{}",
        exe.display(),
        String::from_utf8_lossy(&out.stdout)
    );
    out
}

/// Runs Python source text with `args`, returns its stdout; panics with the script's
/// output when it fails.
pub fn run_python(script: &str, args: &[&str]) -> String {
    let mut cmd = Command::new(python());
    cmd.arg("-c").arg(script).args(args);
    finish(cmd)
}

/// Runs `tests/python/<file>` with `args`, as [`run_python`] does.
pub fn run_python_file(file: &str, args: &[&str]) -> String {
    let mut cmd = Command::new(python());
    cmd.arg(workspace_root().join("tests").join("python").join(file))
        .args(args);
    finish(cmd)
}

fn finish(mut cmd: Command) -> String {
    let out = cmd.output().expect("cannot start the venv's python");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "python failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // Shown with --nocapture: the figures a closing note quotes.
    print!("{stdout}");
    stdout
}

/// Asserts `actual` within the relative tolerance `tol` of `expected` (printing both,
/// for `--nocapture` runs that report the figures).
pub fn assert_rel(what: &str, actual: f64, expected: f64, tol: f64) {
    println!("{what}: {actual} (expected {expected})");
    assert!(
        (actual - expected).abs() <= tol * expected.abs(),
        "{what}: {actual} vs {expected} (relative tolerance {tol})"
    );
}

/// `fmutool -input FMU -check` (fmu-manipulation-toolbox) must find `fmu` compliant
/// with FMI `version` ("2" or "3") and flag nothing (it prefixes what it flags with
/// ERROR or WARNING); panics with its output otherwise.
pub fn fmutool_check(fmu: &Path, version: &str) {
    // fmutool may write next to its working directory: give it a scratch one.
    let scratch = tempfile::tempdir().expect("a scratch folder");
    let out = Command::new(venv_tool("fmutool"))
        .arg("-input")
        .arg(fmu)
        .arg("-check")
        .current_dir(scratch.path())
        .output()
        .expect("fmutool starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let name = fmu.display();
    assert!(out.status.success(), "{name}: fmutool failed:\n{text}");
    assert!(
        text.contains(&format!("seems to be compliant with FMI-{version}.0")),
        "{name}: not compliant:\n{text}"
    );
    assert!(
        text.contains(&format!(
            "No semantic error against the FMI-{version} standard"
        )),
        "{name}: semantic errors:\n{text}"
    );
    let flagged: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("ERROR") || l.starts_with("WARNING"))
        .collect();
    assert!(flagged.is_empty(), "{name}: {flagged:?}");
}
