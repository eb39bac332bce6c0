//! Each FMU carries Linux, Windows and macOS binaries (`cargo xtask pack`), checked here as
//! far as this Linux machine can:
//! - FMPy lists the three platforms;
//! - each binary exports all 34 `fmi2*` functions;
//! - the macOS one is universal (x86_64 and arm64, both checked), links only the system's
//!   libraries in /usr/lib and is named `@rpath/<id>.dylib`;
//! - the Windows one imports only Windows' own DLLs.
//!
//! The binaries are read with the `object` crate, independent of the toolchain that wrote
//! them. Running the Windows binaries is tests/tests/windows.rs (under Wine); running the
//! macOS ones needs a Mac.
//!
//! The FMI 3.0 archives (`target/fmu/fmi3/`) carry the same binaries under FMI 3.0's
//! platform tuples, thin dylibs for the two macOS ones and an ARM Linux one besides. Each
//! binary exports all 75 `fmi3*` functions and still the 34 `fmi2*` ones. Each is the very
//! file of the FMI 2.0 archive (or a slice of its universal dylib). The ARM Linux one is an
//! AArch64 ELF.

use std::io::Read;
use std::path::Path;

use e2e::prerequisites::not_run;
use e2e::{packed_fmus, packed_fmus3, target_dir};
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
    let system = e2e::windows::SYSTEM_DLLS;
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
        let dlls = e2e::windows::imported_dlls(&file);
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
            let (mut name, mut libraries, mut minos) = (None, Vec::new(), None);
            while let Some(command) = commands.next().unwrap() {
                match command.variant().unwrap() {
                    LoadCommandVariant::IdDylib(d) => {
                        name = Some(command.string(endian, d.dylib.name).unwrap().to_vec());
                    }
                    LoadCommandVariant::BuildVersion(b, _) => minos = Some(b.minos.get(endian)),
                    // The older command, which a linker writes for macOS before 10.14.
                    LoadCommandVariant::VersionMin(v) => minos = Some(v.version.get(endian)),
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
            // Rust's minimum for the target, as the runner's, not the linker's newest
            // macOS: an FMU must load on the Macs the runner runs on.
            let minos = minos.expect("an LC_BUILD_VERSION or LC_VERSION_MIN_MACOSX");
            let oldest = if file.architecture() == object::Architecture::Aarch64 {
                "11.0"
            } else {
                "10.12"
            };
            assert_eq!(
                format!("{}.{}", minos.major(), minos.minor()),
                oldest,
                "{} ({:?}): the oldest macOS it loads on",
                fmu.display(),
                file.architecture()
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

// --- FMI 3.0 ------------------------------------------------------------------------

/// The tuples of an FMI 3.0 archive: folder, binary's extension, format, machine.
const TUPLES: [(&str, &str, object::BinaryFormat, object::Architecture); 5] = [
    (
        "x86_64-linux",
        "so",
        object::BinaryFormat::Elf,
        object::Architecture::X86_64,
    ),
    (
        "aarch64-linux",
        "so",
        object::BinaryFormat::Elf,
        object::Architecture::Aarch64,
    ),
    (
        "x86_64-windows",
        "dll",
        object::BinaryFormat::Pe,
        object::Architecture::X86_64,
    ),
    (
        "x86_64-darwin",
        "dylib",
        object::BinaryFormat::MachO,
        object::Architecture::X86_64,
    ),
    (
        "aarch64-darwin",
        "dylib",
        object::BinaryFormat::MachO,
        object::Architecture::Aarch64,
    ),
];

/// The folders under `binaries/` of an archive.
fn binary_folders(fmu: &Path) -> Vec<String> {
    let zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut folders: Vec<String> = zip
        .file_names()
        .map(|n| n.unwrap().into_owned())
        .filter_map(|n| {
            n.strip_prefix("binaries/")
                .and_then(|rest| rest.split('/').next())
                .map(str::to_string)
        })
        .collect();
    folders.sort();
    folders.dedup();
    folders
}

/// The fmi3 and fmi2 functions missing from a binary's exports.
fn missing3(exports: &[String], prefix: &str) -> Vec<&'static str> {
    fmi3::abi::FUNCTION_NAMES
        .iter()
        .chain(FUNCTION_NAMES.iter())
        .copied()
        .filter(|f| !exports.iter().any(|e| e.strip_prefix(prefix) == Some(f)))
        .collect()
}

#[test]
fn every_fmi3_fmu_carries_the_five_tuples_and_fmpy_lists_its_platforms() {
    let host_only = linux_only().is_some();
    for fmu in packed_fmus3() {
        let mut want: Vec<&str> = TUPLES
            .iter()
            .map(|t| t.0)
            .filter(|t| !host_only || *t == "x86_64-linux")
            .collect();
        want.sort();
        assert_eq!(binary_folders(&fmu), want, "{}", fmu.display());
        let out = e2e::run_python(
            "import sys, fmpy; print(' '.join(sorted(fmpy.supported_platforms(sys.argv[1]))))",
            &[fmu.to_str().unwrap()],
        );
        // FMPy names the tuples by FMI 2.0's platforms (it knows no ARM Linux).
        let listed = if host_only {
            "linux64"
        } else {
            "darwin64 linux64 win64"
        };
        assert_eq!(out.trim(), listed, "{}", fmu.display());
        println!(
            "{}: {} (FMPy: {})",
            fmu.display(),
            want.join(", "),
            out.trim()
        );
    }
    if host_only {
        cross_packed("the FMI 3.0 archives' cross tuples (tests/platforms.rs)");
    }
}

#[test]
fn every_fmi3_binary_exports_the_fmi3_and_fmi2_functions_for_its_machine() {
    let host_only = linux_only().is_some();
    for fmu in packed_fmus3() {
        let id = id(&fmu);
        for (tuple, ext, format, machine) in TUPLES {
            if host_only && tuple != "x86_64-linux" {
                continue;
            }
            let data = entry(&fmu, &format!("binaries/{tuple}/{id}.{ext}"));
            let file = object::File::parse(&*data)
                .unwrap_or_else(|e| panic!("{}: {tuple}: {e}", fmu.display()));
            assert_eq!(file.format(), format, "{}: {tuple}", fmu.display());
            assert_eq!(file.architecture(), machine, "{}: {tuple}", fmu.display());
            let prefix = if format == object::BinaryFormat::MachO {
                "_"
            } else {
                ""
            };
            assert_eq!(
                missing3(&exports(&file), prefix),
                Vec::<&str>::new(),
                "{}: {tuple}",
                fmu.display()
            );
            println!(
                "{}: {tuple} {:?} {:?} exports all 75 fmi3 and 34 fmi2 functions",
                fmu.display(),
                format,
                machine
            );
        }
    }
    if host_only {
        cross_packed("the FMI 3.0 archives' cross tuples (tests/platforms.rs)");
    }
}

/// Nothing is built twice: the FMI 3.0 archive's binaries are the FMI 2.0 archive's
/// files, and its two dylibs the slices of the universal one. The thin dylibs keep
/// the install name `@rpath/<id>.dylib`.
#[test]
fn the_fmi3_binaries_are_the_fmi2_binaries() {
    let host_only = linux_only().is_some();
    for fmu3 in packed_fmus3() {
        let id = id(&fmu3);
        let fmu2 = e2e::fmu(&id);
        assert!(
            entry(&fmu3, &format!("binaries/x86_64-linux/{id}.so"))
                == entry(&fmu2, &format!("binaries/linux64/{id}.so")),
            "{id}: the Linux binaries differ"
        );
        if host_only {
            continue;
        }
        assert!(
            entry(&fmu3, &format!("binaries/x86_64-windows/{id}.dll"))
                == entry(&fmu2, &format!("binaries/win64/{id}.dll")),
            "{id}: the Windows binaries differ"
        );
        let universal = entry(&fmu2, &format!("binaries/darwin64/{id}.dylib"));
        let fat = MachOFatFile32::parse(&*universal).unwrap();
        for tuple in ["x86_64-darwin", "aarch64-darwin"] {
            let thin = entry(&fmu3, &format!("binaries/{tuple}/{id}.dylib"));
            assert!(
                fat.arches()
                    .iter()
                    .any(|a| a.data(&*universal).unwrap() == thin.as_slice()),
                "{id}: {tuple} is no slice of the universal dylib"
            );
            let header =
                object::macho::MachHeader64::<object::Endianness>::parse(&*thin, 0).unwrap();
            let endian = header.endian().unwrap();
            let mut commands = header.load_commands(endian, &*thin, 0).unwrap();
            let mut name = None;
            while let Some(command) = commands.next().unwrap() {
                if let LoadCommandVariant::IdDylib(d) = command.variant().unwrap() {
                    name = Some(command.string(endian, d.dylib.name).unwrap().to_vec());
                }
            }
            assert_eq!(
                name.as_deref(),
                Some(format!("@rpath/{id}.dylib").as_bytes()),
                "{id}: {tuple} install name"
            );
        }
        println!("{id}: the FMI 3.0 binaries are the FMI 2.0 archive's");
    }
    if host_only {
        cross_packed("the FMI 3.0 archives' cross tuples (tests/platforms.rs)");
    }
}
