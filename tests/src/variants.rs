//! A model crate of ours built again with an edit to its sources and packed as an
//! FMU: a changed model, as a user who edits a parameter's value would make it, for
//! the regression tests. The copy is a workspace of its own whose library has
//! another name (`lib<crate>_variant.so`). It is built into the workspace's target
//! folder, so that it shares the compiled dependencies and overwrites none of ours.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fixtures::{cached, replace_once, write_zip, Entry};
use crate::{target_dir, workspace_root};

/// `fmu/<krate>` with each `(file under src/, from, to)` edit made once, packed as
/// `<identifier>.fmu` with the model description its binary reports.
pub fn variant_fmu(krate: &str, identifier: &str, edits: &[(&str, &str, &str)]) -> PathBuf {
    let src = workspace_root().join("fmu").join(krate);
    // The variant's own name: one per set of edits (a cached build replaces only an
    // older build of the same name).
    let edited: String = edits
        .iter()
        .map(|(file, from, to)| format!("{file}\n{from}\n{to}\n"))
        .collect();
    let name = format!("variant-{krate}-{:016x}", fnv1a(edited.as_bytes()));
    // Everything the build reads: the crate, the kit and FMI crates it builds on, the
    // lock file, the edits.
    let mut key: Vec<Vec<u8>> = vec![edited.into_bytes()];
    for dir in [
        src.clone(),
        workspace_root().join("fmu/export"),
        workspace_root().join("fmu/fmi2"),
    ] {
        for file in files(&dir.join("src"))
            .into_iter()
            .chain([dir.join("Cargo.toml")])
        {
            key.push(fs::read(&file).unwrap());
        }
    }
    key.push(fs::read(workspace_root().join("Cargo.lock")).unwrap());
    let key: Vec<&[u8]> = key.iter().map(Vec::as_slice).collect();
    let dir = cached(&name, &key, |work| {
        let copy = work.join(krate);
        copy_tree(&src.join("src"), &copy.join("src"));
        for (file, from, to) in edits {
            let path = copy.join("src").join(file);
            let text = fs::read_to_string(&path).unwrap();
            fs::write(&path, replace_once(&text, from, to)).unwrap();
        }
        fs::write(copy.join("Cargo.toml"), manifest(krate, &src)).unwrap();
        // The workspace's versions of every dependency, so that they are reused.
        fs::copy(workspace_root().join("Cargo.lock"), copy.join("Cargo.lock")).unwrap();
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let out = Command::new(&cargo)
            .args(["build", "--release", "--quiet", "--lib", "--manifest-path"])
            .arg(copy.join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", target_dir())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "the variant of {krate} does not build:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let so = target_dir()
            .join("release")
            .join(format!("lib{}_variant.so", krate.replace('-', "_")));
        let binary = fs::read(&so).unwrap();
        let xml = description(&so);
        let binary_name = format!("binaries/linux64/{identifier}.so");
        let mut entries = vec![
            Entry::File("modelDescription.xml", xml.as_bytes()),
            Entry::File(&binary_name, &binary),
        ];
        let resources: Vec<(String, Vec<u8>)> = files(&src.join("resources"))
            .into_iter()
            .map(|f| {
                let name = f.strip_prefix(&src).unwrap().to_string_lossy().into_owned();
                (name, fs::read(&f).unwrap())
            })
            .collect();
        for (name, data) in &resources {
            entries.push(Entry::File(name, data));
        }
        write_zip(&work.join(format!("{identifier}.fmu")), &entries);
    });
    dir.join(format!("{identifier}.fmu"))
}

/// The copy's manifest: the crate's own, its workspace entries made explicit (the
/// workspace's dependency specifications, paths made absolute), as a workspace of
/// its own with a library of another name.
fn manifest(krate: &str, src: &Path) -> String {
    let own = fs::read_to_string(src.join("Cargo.toml")).unwrap();
    let root = fs::read_to_string(workspace_root().join("Cargo.toml")).unwrap();
    let workspace_dep = |name: &str| -> String {
        let spec = root
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("{name} is not a workspace dependency"));
        spec.replace(
            "path = \"",
            &format!("path = \"{}/", workspace_root().display()),
        )
    };
    let mut deps = String::new();
    let mut in_deps = false;
    for line in own.lines() {
        if line.starts_with('[') {
            in_deps = line == "[dependencies]";
            continue;
        }
        if let Some(name) = line.strip_suffix(".workspace = true").filter(|_| in_deps) {
            deps.push_str(&format!("{name} = {}\n", workspace_dep(name)));
        } else if in_deps && !line.trim().is_empty() {
            deps.push_str(line);
            deps.push('\n');
        }
    }
    format!(
        "[package]\nname = \"{krate}-variant\"\nversion = \"0.1.0\"\nedition = \"2021\"\npublish = false\n\n[lib]\nname = \"{}_variant\"\npath = \"src/lib.rs\"\ncrate-type = [\"cdylib\"]\n\n[dependencies]\n{deps}\n[workspace]\n",
        krate.replace('-', "_")
    )
}

/// What the binary reports as its model description (`fmuExportModelDescription`).
fn description(so: &Path) -> String {
    // SAFETY: one of our model libraries, whose initialisers have no effects.
    let lib = unsafe { libloading::Library::new(so) }.unwrap();
    // SAFETY: export_fmu! gives every model this symbol, returning a static
    // NUL-terminated string.
    unsafe {
        let f: libloading::Symbol<unsafe extern "C" fn() -> *const std::ffi::c_char> =
            lib.get(b"fmuExportModelDescription").unwrap();
        std::ffi::CStr::from_ptr(f()).to_string_lossy().into_owned()
    }
}

/// The files under `dir`, sorted (none if it does not exist).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(files(&p));
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Copies every file under `from` to the same place under `to`.
pub fn copy_tree(from: &Path, to: &Path) {
    for f in files(from) {
        let dest = to.join(f.strip_prefix(from).unwrap());
        fs::create_dir_all(dest.parent().unwrap()).unwrap();
        fs::copy(&f, &dest).unwrap();
    }
}
