//! Helpers shared by the end-to-end tests: where the workspace, the packed FMUs and
//! the Python with FMPy are.
//!
//! `cargo xtask test` packs the FMUs and installs FMPy into `target/venv` before it
//! runs `cargo test`. A test that needs one of them fails — never skips — when it is
//! missing, so a CI run without the install step is red.

pub mod fixtures;

use std::path::{Path, PathBuf};
use std::process::Command;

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
