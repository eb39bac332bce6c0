//! Each FMU carries Linux, Windows and macOS binaries (`cargo xtask pack`), checked
//! here as far as this Linux machine can: FMPy lists the three platforms; each binary
//! exports all 34 `fmi2*` functions; the macOS one is universal (x86_64 and arm64,
//! both checked), links only the system's libraries in /usr/lib and is named
//! `@rpath/<id>.dylib`; the Windows one imports only Windows' own DLLs. The binaries
//! are read with the `object` crate, independent of the toolchain that wrote them.
//! Running the Windows binaries is tests/tests/windows.rs (under Wine); running the
//! macOS ones needs a Mac.

use std::io::Read;
use std::path::Path;

use e2e::prerequisites::not_run;
use e2e::{packed_fmus, target_dir};
use fmi2::abi::FUNCTION_NAMES;
use object::read::macho::{FatArch, LoadCommandVariant, MachHeader, MachOFatFile32};
use object::Object;

/// The reason `cargo xtask pack` wrote when it packed for Linux alone, if it did.
fn linux_only() -> Option<String> {
    std::fs::read_to_string(target_dir().join("fmu").join("cross-build.txt")).ok()
}

/// The Windows and macOS binaries are there, or the test says it did not run.
fn cross_packed(test: &str) -> bool {
    match linux_only() {
        None => true,
        Some(why) => {
            not_run(
                test,
                &format!("the FMUs carry the Linux binary alone ({})", why.trim()),
                "`cargo xtask pack` with rustup and Python 3 (it installs the cross toolchain), then `cargo xtask test`",
            );
            false
        }
    }
}

fn entry(fmu: &Path, name: &str) -> Vec<u8> {
    let file = std::fs::File::open(fmu).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut e = zip
        .by_name(name)
        .unwrap_or_else(|e| panic!("{}: no {name}: {e}", fmu.display()));
    let mut data = Vec::new();
    e.read_to_end(&mut data).unwrap();
    data
}

fn id(fmu: &Path) -> String {
    fmu.file_stem().unwrap().to_string_lossy().into_owned()
}

/// The names of the 34 functions missing from `exports` (less a leading `prefix`).
fn missing(exports: &[String], prefix: &str) -> Vec<&'static str> {
    FUNCTION_NAMES
        .iter()
        .copied()
        .filter(|f| !exports.iter().any(|e| e.strip_prefix(prefix) == Some(f)))
        .collect()
}

fn exports(file: &object::File<'_>) -> Vec<String> {
    file.exports()
        .unwrap()
        .filter_map(|e| match e.unwrap().name() {
            object::read::NameOrOrdinal::Name(n) => Some(String::from_utf8_lossy(n).into_owned()),
            object::read::NameOrOrdinal::Ordinal(_) => None,
        })
        .collect()
}

#[test]
fn fmpy_lists_linux_windows_and_macos_for_every_fmu() {
    if !cross_packed("win64 and darwin64 binaries (tests/platforms.rs)") {
        return;
    }
    for fmu in packed_fmus() {
        let out = e2e::run_python(
            "import sys, fmpy; print(' '.join(sorted(fmpy.supported_platforms(sys.argv[1]))))",
            &[fmu.to_str().unwrap()],
        );
        assert_eq!(out.trim(), "darwin64 linux64 win64", "{}", fmu.display());
        println!(
            "{}: {} ({:.1} MB)",
            fmu.display(),
            out.trim(),
            std::fs::metadata(&fmu).unwrap().len() as f64 / 1e6
        );
    }
}

#[test]
fn the_linux_binary_exports_every_function() {
    for fmu in packed_fmus() {
        let data = entry(&fmu, &format!("binaries/linux64/{}.so", id(&fmu)));
        let file = object::File::parse(&*data).unwrap();
        assert_eq!(file.format(), object::BinaryFormat::Elf);
        assert_eq!(
            missing(&exports(&file), ""),
            Vec::<&str>::new(),
            "{}",
            fmu.display()
        );
    }
}

#[test]
fn the_windows_binary_exports_every_function_and_imports_only_windows() {
    if !cross_packed("win64 binaries (tests/platforms.rs)") {
        return;
    }
    // What Windows 10 and later have in System32 (api-ms-win-* are its API sets).
    let system = [
        "kernel32.dll",
        "ntdll.dll",
        "userenv.dll",
        "ws2_32.dll",
        "bcryptprimitives.dll",
        "advapi32.dll",
        "msvcrt.dll",
    ];
    for fmu in packed_fmus() {
        let data = entry(&fmu, &format!("binaries/win64/{}.dll", id(&fmu)));
        let file = object::File::parse(&*data).unwrap();
        assert_eq!(file.format(), object::BinaryFormat::Pe);
        assert_eq!(file.architecture(), object::Architecture::X86_64);
        assert_eq!(
            missing(&exports(&file), ""),
            Vec::<&str>::new(),
            "{}",
            fmu.display()
        );
        let mut dlls: Vec<String> = file
            .imports()
            .unwrap()
            .map(|i| String::from_utf8_lossy(i.unwrap().library()).to_lowercase())
            .collect();
        dlls.sort();
        dlls.dedup();
        for dll in &dlls {
            assert!(
                system.contains(&dll.as_str()) || dll.starts_with("api-ms-win-"),
                "{}: imports {dll}, which Windows does not have",
                fmu.display()
            );
        }
        println!("{}: win64 imports {}", fmu.display(), dlls.join(", "));
    }
}

#[test]
fn the_macos_binary_is_universal_exports_every_function_and_links_only_the_system() {
    if !cross_packed("darwin64 binaries (tests/platforms.rs)") {
        return;
    }
    for fmu in packed_fmus() {
        let id = id(&fmu);
        let data = entry(&fmu, &format!("binaries/darwin64/{id}.dylib"));
        let fat = MachOFatFile32::parse(&*data)
            .unwrap_or_else(|e| panic!("{}: not a universal binary: {e}", fmu.display()));
        let mut arches = Vec::new();
        for arch in fat.arches() {
            let slice = arch.data(&*data).unwrap();
            let file = object::File::parse(slice).unwrap();
            arches.push(file.architecture());
            // Mach-O names C symbols with a leading underscore.
            assert_eq!(
                missing(&exports(&file), "_"),
                Vec::<&str>::new(),
                "{} ({:?})",
                fmu.display(),
                file.architecture()
            );
            let header =
                object::macho::MachHeader64::<object::Endianness>::parse(slice, 0).unwrap();
            let endian = header.endian().unwrap();
            let mut commands = header.load_commands(endian, slice, 0).unwrap();
            let (mut name, mut libraries) = (None, Vec::new());
            while let Some(command) = commands.next().unwrap() {
                match command.variant().unwrap() {
                    LoadCommandVariant::IdDylib(d) => {
                        name = Some(command.string(endian, d.dylib.name).unwrap().to_vec());
                    }
                    LoadCommandVariant::Dylib(d) => {
                        libraries.push(
                            String::from_utf8_lossy(command.string(endian, d.dylib.name).unwrap())
                                .into_owned(),
                        );
                    }
                    _ => {}
                }
            }
            assert_eq!(
                name.as_deref(),
                Some(format!("@rpath/{id}.dylib").as_bytes()),
                "{}: install name",
                fmu.display()
            );
            assert!(
                libraries.iter().any(|l| l == "/usr/lib/libSystem.B.dylib"),
                "{libraries:?}"
            );
            for l in &libraries {
                assert!(
                    l.starts_with("/usr/lib/"),
                    "{}: links {l}, not one of macOS's own libraries",
                    fmu.display()
                );
            }
            println!(
                "{}: darwin64 {:?} links {}",
                fmu.display(),
                file.architecture(),
                libraries.join(", ")
            );
        }
        arches.sort_by_key(|a| format!("{a:?}"));
        assert_eq!(
            arches,
            [object::Architecture::Aarch64, object::Architecture::X86_64],
            "{}",
            fmu.display()
        );
    }
}
