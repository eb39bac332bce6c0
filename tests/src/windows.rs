//! Running our FMUs' Windows binaries under Wine: the portable C importer of
//! `tests/fixtures/importer` built twice from one source, for Linux (with `cc`) and
//! for Windows (with Zig, `zig cc -target x86_64-windows-gnu`, from the cross
//! toolchain that `cargo xtask pack` installs), beside the test-only stand-in for
//! `bcryptprimitives.dll` that Wine 8 lacks.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::fixtures::cached;
use crate::{target_dir, workspace_root};

const IMPORTER: &str = include_str!("../fixtures/importer/importer.c");
const PRNG: &str = include_str!("../fixtures/importer/processprng.c");
const HEADER: &str = include_str!("../fixtures/lag/fmi2_min.h");

/// The python of the cross toolchain, which has Zig (`python -m ziglang`).
pub fn zig_python() -> PathBuf {
    target_dir().join("cross-venv").join("bin").join("python")
}

/// The importer for Linux (`importer`) and for Windows (`importer.exe`, with
/// `bcryptprimitives.dll` beside it), built once.
pub fn importers() -> PathBuf {
    cached(
        "importer",
        &[IMPORTER.as_bytes(), PRNG.as_bytes(), HEADER.as_bytes()],
        |work| {
            let src = workspace_root().join("tests/fixtures/importer");
            let build = |cmd: &mut Command, what: &str| {
                let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
                assert!(
                    out.status.success(),
                    "{what} failed:\n{}",
                    String::from_utf8_lossy(&out.stderr)
                );
            };
            build(
                Command::new("cc")
                    .arg("-O2")
                    .arg("-o")
                    .arg(work.join("importer"))
                    .arg(src.join("importer.c"))
                    .arg("-ldl"),
                "cc importer.c",
            );
            let zig = |args: &[&str], out: &str, source: &str| {
                build(
                    Command::new(zig_python())
                        .args([
                            "-m",
                            "ziglang",
                            "cc",
                            "-target",
                            "x86_64-windows-gnu",
                            "-O2",
                        ])
                        .args(args)
                        .arg("-o")
                        .arg(work.join(out))
                        .arg(src.join(source)),
                    &format!("zig cc {source}"),
                )
            };
            zig(&[], "importer.exe", "importer.c");
            zig(&["-shared"], "bcryptprimitives.dll", "processprng.c");
        },
    )
}

/// Runs `importer.exe` with `args` under Wine, in a Wine prefix of the test suite's
/// own (made on first use), with the stand-in `bcryptprimitives.dll` preferred.
pub fn run_windows(wine: &Path, args: &[&str]) -> Output {
    let prefix = target_dir().join("wine-prefix");
    // Neither Mono nor Gecko (a new prefix would offer to install them), and the
    // stand-in before Wine's own bcryptprimitives. A first run makes the prefix.
    crate::scenario::output_within(
        Command::new(wine)
            .arg(importers().join("importer.exe"))
            .args(args)
            .env("WINEPREFIX", &prefix)
            .env("WINEDEBUG", "-all")
            .env("WINEDLLOVERRIDES", "bcryptprimitives=n;mscoree,mshtml="),
        std::time::Duration::from_secs(300),
    )
}

/// Runs the Linux `importer` with `args`.
pub fn run_linux(args: &[&str]) -> Output {
    Command::new(importers().join("importer"))
        .args(args)
        .output()
        .expect("the Linux importer runs")
}

/// A Linux path as Wine's Windows programs see it (its `Z:` drive is `/`).
pub fn wine_path(path: &Path) -> String {
    format!("Z:{}", path.display()).replace('/', "\\")
}
