//! Running our FMUs' Windows binaries under Wine. The portable C importers of
//! `tests/fixtures/importer` (FMI 2.0) and `tests/fixtures/importer3` (FMI 3.0) are each
//! built twice from one source: for Linux with `cc`, for Windows with Zig
//! (`zig cc -target x86_64-windows-gnu`, from the cross toolchain that `cargo xtask pack`
//! installs). Beside them is the test-only stand-in for `bcryptprimitives.dll` that Wine 8
//! lacks. The `runner` itself is built for Windows (`runner.exe`, by cargo-zigbuild) beside
//! the same stand-in. `Misbehave.fmu` gets a `win64` DLL of `lag.c` besides its Linux binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use crate::fixtures::{cached, misbehave_fmu, write_zip, Entry};
use crate::{target_dir, workspace_root};

const IMPORTER: &str = include_str!("../fixtures/importer/importer.c");
const PRNG: &str = include_str!("../fixtures/importer/processprng.c");
const HEADER: &str = include_str!("../fixtures/lag/fmi2_min.h");
const IMPORTER3: &str = include_str!("../fixtures/importer3/importer3.c");
const LAG_C: &str = include_str!("../fixtures/lag/lag.c");

/// The DLLs of Windows 10 and later (in System32) that our Windows binaries may
/// import, besides its API sets (`api-ms-win-*`).
pub const SYSTEM_DLLS: [&str; 7] = [
    "kernel32.dll",
    "ntdll.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "advapi32.dll",
    "msvcrt.dll",
];

/// The Windows target of the cross toolchain.
pub const WINDOWS: &str = "x86_64-pc-windows-gnu";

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
        zig_cc(work, &[], &format!("{name}.exe"), &source);
        build_prng(work);
    })
}

/// Runs `zig cc -target x86_64-windows-gnu -O2 ARGS -o work/OUT SOURCE`, panicking
/// with the compiler's message if it fails.
fn zig_cc(work: &Path, args: &[&str], out: &str, source: &Path) {
    let what = format!("zig cc {}", source.display());
    let built = Command::new(zig_python())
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
        .arg(source)
        .output()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        built.status.success(),
        "{what} failed:\n{}",
        String::from_utf8_lossy(&built.stderr)
    );
}

/// The stand-in `bcryptprimitives.dll` (its `ProcessPrng`, which Wine 8 lacks and
/// Rust's standard library calls) built into `work`, beside a Windows program.
fn build_prng(work: &Path) {
    let source = workspace_root().join("tests/fixtures/importer/processprng.c");
    zig_cc(work, &["-shared"], "bcryptprimitives.dll", &source);
}

/// The folder of `runner.exe`, the runner built for Windows in release mode with
/// cargo-zigbuild (from the cross toolchain in `target/cross-venv`), beside the
/// stand-in `bcryptprimitives.dll`; built once per process, as fresh as the sources
/// (cargo rebuilds what changed).
pub fn runner_windows() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let bin = zig_python().parent().expect("cross-venv/bin").to_path_buf();
        let path = std::env::var_os("PATH").unwrap_or_default();
        let path = std::env::join_paths(std::iter::once(bin).chain(std::env::split_paths(&path)))
            .expect("PATH");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let built = Command::new(cargo)
            .args(["zigbuild", "--quiet", "--release", "-p", "runner-cli"])
            .args(["--bin", "runner", "--target", WINDOWS])
            .arg("--manifest-path")
            .arg(workspace_root().join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", target_dir())
            .env("PATH", path)
            .output()
            .expect("cargo zigbuild runs");
        assert!(
            built.status.success(),
            "cargo zigbuild of runner.exe failed:\n{}",
            String::from_utf8_lossy(&built.stderr)
        );
        let exe = target_dir()
            .join(WINDOWS)
            .join("release")
            .join("runner.exe");
        let bytes = std::fs::read(&exe).unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
        cached("runner-windows", &[&bytes, PRNG.as_bytes()], |work| {
            std::fs::write(work.join("runner.exe"), &bytes).expect("copy runner.exe");
            build_prng(work);
        })
    })
    .clone()
}

/// [`misbehave_fmu`] with `binaries/win64/Lag.dll` besides its Linux binary: `lag.c`
/// built for Windows by Zig with the same definitions.
pub fn misbehave_fmu_windows() -> PathBuf {
    let linux = misbehave_fmu();
    let archive = std::fs::read(&linux).expect("Misbehave.fmu");
    let dir = cached(
        "misbehave-win64",
        &[&archive, LAG_C.as_bytes(), HEADER.as_bytes()],
        |work| {
            let guid = format!("-DLAG_GUID=\"{}\"", crate::fixtures::lag::MISBEHAVE_GUID);
            let source = workspace_root().join("tests/fixtures/lag/lag.c");
            zig_cc(
                work,
                &["-shared", "-std=c99", "-DLAG_MISBEHAVE=1", &guid],
                "Lag.dll",
                &source,
            );
            let dll = std::fs::read(work.join("Lag.dll")).expect("Lag.dll");
            let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&archive)).expect("a zip");
            let mut files: Vec<(String, Vec<u8>)> = Vec::new();
            for i in 0..zip.len() {
                let mut e = zip.by_index(i).expect("an entry");
                let mut data = Vec::new();
                std::io::Read::read_to_end(&mut e, &mut data).expect("read an entry");
                files.push((e.name().expect("a name").into_owned(), data));
            }
            files.push(("binaries/win64/Lag.dll".into(), dll));
            let entries: Vec<Entry<'_>> = files
                .iter()
                .map(|(name, data)| Entry::File(name, data))
                .collect();
            write_zip(&work.join("Misbehave.fmu"), &entries);
            for built in ["Lag.dll", "Lag.pdb", "Lag.lib"] {
                let _ = std::fs::remove_file(work.join(built));
            }
        },
    );
    dir.join("Misbehave.fmu")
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
    crate::scenario::output_within(
        wine_command(wine, exe).args(args),
        std::time::Duration::from_secs(300),
    )
}

/// The command that runs `exe` under Wine in the test suite's Wine prefix (made on
/// first use), with the stand-in `bcryptprimitives.dll` preferred; add its arguments.
pub fn wine_command(wine: &Path, exe: &Path) -> Command {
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
    command(exe)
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

/// The DLLs a PE binary imports, lower-cased, sorted, each once.
pub fn imported_dlls(file: &object::File<'_>) -> Vec<String> {
    use object::read::Object;
    let mut dlls: Vec<String> = file
        .imports()
        .unwrap()
        .map(|i| String::from_utf8_lossy(i.unwrap().library()).to_lowercase())
        .collect();
    dlls.sort();
    dlls.dedup();
    dlls
}
