//! The release archives of `cargo xtask dist` (`target/dist/`), read with tools independent
//! of the code that wrote them. `sha256sum -c` checks `SHA256SUMS` of the archives and,
//! inside each unpacked archive, of its files; `tar` and Python's `zipfile` list and unpack
//! them. Each archive holds its folder with the binary, the eight FMUs byte for byte as
//! `target/fmu` has them, README.md, LICENSE and SHA256SUMS. The binary is the platform's,
//! read with the `object` crate:
//! - the Linux one an x86-64 ELF that runs here (`--version`);
//! - the Windows one an x86-64 PE importing only Windows' own DLLs;
//! - each macOS one a Mach-O of its architecture that links only the system's libraries and
//!   calls `flock` (the cache's locks) and `dlopen`. It is marked for Rust's oldest macOS
//!   of its architecture (10.12, 11.0). For Apple silicon it carries the code signature
//!   without which macOS refuses to run an arm64 binary.
//!
//! Running the macOS ones needs a Mac; the Windows one runs under Wine in
//! tests/runner_windows.rs.

use std::path::{Path, PathBuf};
use std::process::Command;

use e2e::prerequisites::not_run;
use e2e::windows::SYSTEM_DLLS;
use e2e::{target_dir, which};
use object::read::macho::{LoadCommandVariant, MachHeader};
use object::{Object, ObjectSymbol};

const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The targets and whether each archive is a zip.
const TARGETS: [(&str, bool); 4] = [
    ("x86_64-unknown-linux-gnu", false),
    ("x86_64-pc-windows-gnu", true),
    ("x86_64-apple-darwin", false),
    ("aarch64-apple-darwin", false),
];

/// Lists a zip (argv[1]) as `tar -tv` does, mode first and name last.
const ZIP_LIST: &str = "import stat, sys, zipfile
for i in zipfile.ZipFile(sys.argv[1]).infolist():
    print(stat.filemode(i.external_attr >> 16), i.file_size, i.filename)";

fn dist() -> PathBuf {
    target_dir().join("dist")
}

fn run(cmd: &mut Command) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The files every archive carries besides the binary, below its folder.
fn shared_files() -> Vec<String> {
    let mut names = Vec::new();
    for (dir, prefix) in [
        (target_dir().join("fmu"), "fmu"),
        (target_dir().join("fmu/fmi3"), "fmu/fmi3"),
    ] {
        let mut fmus: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".fmu"))
            .collect();
        fmus.sort();
        names.extend(fmus.into_iter().map(|n| format!("{prefix}/{n}")));
    }
    names.extend(["README.md", "LICENSE", "SHA256SUMS"].map(String::from));
    names
}

/// The archives that are there, or the test says why not.
fn archives(test: &str) -> Option<Vec<(&'static str, bool, PathBuf)>> {
    if !dist().join("SHA256SUMS").is_file() {
        not_run(
            test,
            "no target/dist/SHA256SUMS: the archives were not made",
            "`cargo xtask dist` (or `cargo xtask test`, which makes them)",
        );
        return None;
    }
    let cross = std::fs::read_to_string(dist().join("cross-build.txt")).ok();
    let mut found = Vec::new();
    for (target, zip) in TARGETS {
        let name = format!(
            "runner-{VERSION}-{target}.{}",
            if zip { "zip" } else { "tar.gz" }
        );
        let path = dist().join(&name);
        if !path.is_file() {
            match &cross {
                Some(why) if !target.contains("linux") => {
                    not_run(
                        test,
                        &format!("no {name}: {}", why.trim()),
                        "`cargo xtask dist` with rustup and Python 3 (it installs the cross toolchain)",
                    );
                    continue;
                }
                _ => panic!("{} is missing", path.display()),
            }
        }
        found.push((target, zip, path));
    }
    Some(found)
}

#[test]
fn every_archive_holds_the_binary_the_fmus_and_checksums_that_sha256sum_accepts() {
    const TEST: &str = "release archives (tests/dist.rs)";
    let Some(archives) = archives(TEST) else {
        return;
    };
    if which("sha256sum").is_none() {
        not_run(
            TEST,
            "no sha256sum here",
            "`sudo apt-get install coreutils`",
        );
        return;
    }
    // The archives' own checksums, by an independent implementation.
    let checked = run(Command::new("sha256sum")
        .args(["--strict", "-c", "SHA256SUMS"])
        .current_dir(dist()));
    assert_eq!(
        checked.lines().filter(|l| l.ends_with(": OK")).count(),
        archives.len(),
        "{checked}"
    );
    for (target, zip, archive) in &archives {
        let folder = format!("runner-{VERSION}-{target}");
        let exe = if *zip { "runner.exe" } else { "runner" };
        // Each file with its mode: `tar -tvzf` begins a line with it, the zip's is in
        // the high half of each entry's external attributes.
        let listing = if *zip {
            run(Command::new("python3").arg("-c").arg(ZIP_LIST).arg(archive))
        } else {
            run(Command::new("tar").arg("-tvzf").arg(archive))
        };
        let files: Vec<(&str, &str)> = listing
            .lines()
            .map(|l| {
                let mut words = l.split_whitespace();
                (words.next().unwrap(), words.last().unwrap())
            })
            .filter(|(_, name)| !name.ends_with('/'))
            .collect();
        let mut listed: Vec<&str> = files.iter().map(|f| f.1).collect();
        listed.sort();
        let mut want: Vec<String> = std::iter::once(exe.to_string())
            .chain(shared_files())
            .map(|f| format!("{folder}/{f}"))
            .collect();
        want.sort();
        assert_eq!(listed, want, "{}", archive.display());
        let exe_mode = files.iter().find(|f| f.1.ends_with(&format!("/{exe}")));
        assert_eq!(
            exe_mode.map(|f| f.0),
            Some("-rwxr-xr-x"),
            "{}: the binary is not executable",
            archive.display()
        );
        let tmp = tempfile::tempdir().unwrap();
        if *zip {
            run(Command::new("python3")
                .args(["-m", "zipfile", "-e"])
                .arg(archive)
                .arg(tmp.path()));
        } else {
            run(Command::new("tar")
                .arg("-xzf")
                .arg(archive)
                .arg("-C")
                .arg(tmp.path()));
        }
        let unpacked = tmp.path().join(&folder);
        let inside = run(Command::new("sha256sum")
            .args(["--strict", "-c", "SHA256SUMS"])
            .current_dir(&unpacked));
        assert_eq!(
            inside.lines().filter(|l| l.ends_with(": OK")).count(),
            want.len() - 1,
            "{inside}"
        );
        for fmu in shared_files().iter().filter(|f| f.ends_with(".fmu")) {
            assert_eq!(
                std::fs::read(unpacked.join(fmu)).unwrap(),
                std::fs::read(target_dir().join(fmu)).unwrap(),
                "{}: {fmu} is not target/{fmu}",
                archive.display()
            );
        }
        let binary = unpacked.join(exe);
        if *zip {
            // zipfile does not restore modes; the listing showed it.
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&binary, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        check_binary(target, &binary);
        println!(
            "{}: {} files, checksums OK ({:.1} MB)",
            archive.display(),
            want.len(),
            std::fs::metadata(archive).unwrap().len() as f64 / 1e6
        );
    }
}

/// The binary is the target's and fit for it (see the module docs).
fn check_binary(target: &str, path: &Path) {
    let data = std::fs::read(path).unwrap();
    let file = object::File::parse(&*data).unwrap();
    match target {
        "x86_64-unknown-linux-gnu" => {
            assert_eq!(file.format(), object::BinaryFormat::Elf);
            assert_eq!(file.architecture(), object::Architecture::X86_64);
            let version = run(Command::new(path).arg("--version"));
            // clap names the package: the binary is `runner`, the package `runner-cli`.
            assert_eq!(version.trim(), format!("runner-cli {VERSION}"));
        }
        "x86_64-pc-windows-gnu" => {
            assert_eq!(file.format(), object::BinaryFormat::Pe);
            assert_eq!(file.architecture(), object::Architecture::X86_64);
            let dlls = e2e::windows::imported_dlls(&file);
            // Besides the FMUs' DLLs: the Known Folders API (%LOCALAPPDATA%).
            let known_folders = ["shell32.dll", "ole32.dll", "combase.dll"];
            for dll in &dlls {
                assert!(
                    SYSTEM_DLLS.contains(&dll.as_str())
                        || known_folders.contains(&dll.as_str())
                        || dll.starts_with("api-ms-win-"),
                    "runner.exe imports {dll}, which Windows does not have"
                );
            }
            println!("runner.exe imports {}", dlls.join(", "));
        }
        macos => {
            let arch = if macos.starts_with("aarch64") {
                object::Architecture::Aarch64
            } else {
                object::Architecture::X86_64
            };
            assert_eq!(file.format(), object::BinaryFormat::MachO);
            assert_eq!(file.architecture(), arch, "{macos}");
            let undefined: Vec<String> = file
                .symbols()
                .filter(|s| s.is_undefined())
                .filter_map(|s| s.name().ok().map(str::to_string))
                .collect();
            for needed in ["_flock", "_dlopen", "_kill"] {
                assert!(
                    undefined.iter().any(|s| s == needed),
                    "{macos}: does not call {needed}"
                );
            }
            let header =
                object::macho::MachHeader64::<object::Endianness>::parse(&*data, 0).unwrap();
            let endian = header.endian().unwrap();
            let mut commands = header.load_commands(endian, &*data, 0).unwrap();
            let (mut libraries, mut signed, mut minos) = (Vec::new(), false, None);
            while let Some(command) = commands.next().unwrap() {
                if command.cmd() == object::macho::LC_CODE_SIGNATURE {
                    signed = true;
                }
                match command.variant().unwrap() {
                    LoadCommandVariant::Dylib(d) => libraries.push(
                        String::from_utf8_lossy(command.string(endian, d.dylib.name).unwrap())
                            .into_owned(),
                    ),
                    LoadCommandVariant::BuildVersion(b, _) => minos = Some(b.minos.get(endian)),
                    // The older command, which a linker writes for macOS before 10.14.
                    LoadCommandVariant::VersionMin(v) => minos = Some(v.version.get(endian)),
                    _ => {}
                }
            }
            // The oldest macOS it runs on: Rust's minimum for the target, 10.12
            // (x86-64) or 11.0 (arm64), not the linker's newest.
            let minos = minos.expect("an LC_BUILD_VERSION or LC_VERSION_MIN_MACOSX");
            let version = format!("{}.{}", minos.major(), minos.minor());
            let oldest = if arch == object::Architecture::Aarch64 {
                "11.0"
            } else {
                "10.12"
            };
            assert_eq!(version, oldest, "{macos}: the oldest macOS it runs on");
            assert!(
                libraries.iter().any(|l| l == "/usr/lib/libSystem.B.dylib"),
                "{libraries:?}"
            );
            for l in &libraries {
                assert!(
                    l.starts_with("/usr/lib/") || l.starts_with("/System/Library/"),
                    "{macos}: links {l}, not one of macOS's own libraries"
                );
            }
            if arch == object::Architecture::Aarch64 {
                assert!(signed, "{macos}: no code signature (LC_CODE_SIGNATURE)");
            }
            println!(
                "{macos}: Mach-O {arch:?} for macOS {version} and later, links {}{}",
                libraries.join(", "),
                if signed { ", signed (ad hoc)" } else { "" }
            );
        }
    }
}
