//! Running our FMUs' Windows binaries under Wine: the portable C importers of
//! `tests/fixtures/importer` (FMI 2.0) and `tests/fixtures/importer3` (FMI 3.0), each
//! built twice from one source, for Linux (with `cc`) and for Windows (with Zig,
//! `zig cc -target x86_64-windows-gnu`, from the cross toolchain that
//! `cargo xtask pack` installs), beside the test-only stand-in for
//! `bcryptprimitives.dll` that Wine 8 lacks.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use crate::fixtures::cached;
use crate::{target_dir, workspace_root};

const IMPORTER: &str = include_str!("../fixtures/importer/importer.c");
const PRNG: &str = include_str!("../fixtures/importer/processprng.c");
const HEADER: &str = include_str!("../fixtures/lag/fmi2_min.h");
const IMPORTER3: &str = include_str!("../fixtures/importer3/importer3.c");

/// The python of the cross toolchain, which has Zig (`python -m ziglang`).
pub fn zig_python() -> PathBuf {
    target_dir().join("cross-venv").join("bin").join("python")
}

/// The importer for Linux (`importer`) and for Windows (`importer.exe`, with
/// `bcryptprimitives.dll` beside it), built once.
pub fn importers() -> PathBuf {
    build_importer(
        "importer",
        "importer",
        &[IMPORTER.as_bytes(), PRNG.as_bytes(), HEADER.as_bytes()],
    )
}

/// The FMI 3.0 importer (tests/fixtures/importer3) for Linux (`importer3`) and for
/// Windows (`importer3.exe`, with `bcryptprimitives.dll` beside it), built once.
pub fn importers3() -> PathBuf {
    build_importer(
        "importer3",
        "importer3",
        &[IMPORTER3.as_bytes(), PRNG.as_bytes()],
    )
}

/// Builds `tests/fixtures/<dir>/<name>.c` for Linux with `cc` and for Windows with
/// Zig, and the stand-in `bcryptprimitives.dll` beside the Windows one; cached by
/// the sources' contents.
fn build_importer(dir: &str, name: &str, sources: &[&[u8]]) -> PathBuf {
    cached(name, sources, |work| {
        let fixtures = workspace_root().join("tests/fixtures");
        let build = |cmd: &mut Command, what: &str| {
            let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(
                out.status.success(),
                "{what} failed:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        };
        let source = fixtures.join(dir).join(format!("{name}.c"));
        build(
            Command::new("cc")
                .arg("-O2")
                .arg("-o")
                .arg(work.join(name))
                .arg(&source)
                .arg("-ldl"),
            &format!("cc {name}.c"),
        );
        let zig = |args: &[&str], out: &str, source: &Path| {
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
                    .arg(source),
                &format!("zig cc {}", source.display()),
            )
        };
        zig(&[], &format!("{name}.exe"), &source);
        zig(
            &["-shared"],
            "bcryptprimitives.dll",
            &fixtures.join("importer").join("processprng.c"),
        );
    })
}

/// Runs `importer.exe` with `args` under Wine, in a Wine prefix of the test suite's
/// own (made on first use), with the stand-in `bcryptprimitives.dll` preferred.
pub fn run_windows(wine: &Path, args: &[&str]) -> Output {
    run_windows_exe(wine, &importers().join("importer.exe"), args)
}

/// Runs `importer3.exe` (FMI 3.0) with `args` under Wine, as [`run_windows`] does.
pub fn run_windows3(wine: &Path, args: &[&str]) -> Output {
    run_windows_exe(wine, &importers3().join("importer3.exe"), args)
}

/// Runs `exe` under Wine with `args`, in the test suite's Wine prefix.
fn run_windows_exe(wine: &Path, exe: &Path, args: &[&str]) -> Output {
    let prefix = target_dir().join("wine-prefix");
    // Neither Mono nor Gecko (a new prefix would offer to install them), and the
    // stand-in before Wine's own bcryptprimitives.
    let command = |program: &Path| {
        let mut c = Command::new(wine);
        c.arg(program)
            .env("WINEPREFIX", &prefix)
            .env("WINEDEBUG", "-all")
            .env("WINEDLLOVERRIDES", "bcryptprimitives=n;mscoree,mshtml=");
        c
    };
    // The prefix is made once, before any test uses it: two Wine processes making
    // the same new prefix at once lose each other's server.
    static PREFIX: OnceLock<()> = OnceLock::new();
    PREFIX.get_or_init(|| {
        let made = crate::scenario::output_within(
            command(Path::new("wineboot")).arg("--init"),
            std::time::Duration::from_secs(300),
        );
        assert!(
            made.status.success(),
            "wineboot --init failed: {}",
            String::from_utf8_lossy(&made.stderr)
        );
    });
    crate::scenario::output_within(command(exe).args(args), std::time::Duration::from_secs(300))
}

/// Runs the Linux `importer3` (FMI 3.0) with `args`.
pub fn run_linux3(args: &[&str]) -> Output {
    Command::new(importers3().join("importer3"))
        .args(args)
        .output()
        .expect("the Linux importer3 runs")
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
