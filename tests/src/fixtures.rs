//! Test fixtures for the runner: FMUs that did not come from our export kit, FMUs that
//! are broken in one specific way each, the runner's CLI binary, and FMPy as the
//! reference importer.
//!
//! Every builder writes below `target/fixtures/` and is cheap to call again: a fixture
//! lives in a folder named after a SHA-256 of everything it is built from (sources,
//! compiler flags, this file's format version), is built in a private temporary folder
//! and then renamed into place in one step, so parallel tests and parallel test
//! binaries never see a half-written FMU, and a changed source gets a new folder.
//!
//! | builder | what it is |
//! |---|---|
//! | [`lag_fmu`] | `Lag.fmu`: a first-order lag written in C (`tests/fixtures/lag/`), compiled with the system C compiler at test time |
//! | [`lag_quirky_fmu`] | the same binary with a model description full of unknown attributes and elements |
//! | [`gain_fmu`] | `Gain.fmu`: `lag.c` built as a static gain `y = k·u`, with direct feedthrough |
//! | [`misbehave_fmu`] | `Misbehave.fmu`: the lag that, at a chosen step, returns Discard, Error or Fatal, loops forever, calls `abort()` or writes through NULL ([`Misbehave`]) |
//! | [`python_fmu`] | `Oscillator.fmu`, built by PythonFMU from `tests/fixtures/python/Oscillator.py` |
//! | [`bad_fmu`] | one FMU per loader error, see [`BadFmu`] |
//! | [`runner_exe`] | the `runner` CLI, built for the profile the tests run in |
//! | [`fmpy_simulate`] | FMPy's result for an FMU, as a [`Table`] |
//! | [`runner_simulate`] | the runner's result for an FMU, as a [`Table`] |
//! | [`simulate_both`] | both for one [`Experiment`], to [`compare`] under a [`Bound`] |

use std::collections::HashSet;
use std::ffi::{OsStr, OsString};
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Mutex, OnceLock};

use sha2::{Digest, Sha256};

use crate::{python, run_python, target_dir, workspace_root};

/// Bump when the layout of the built fixtures changes (invalidates every cached one).
const FORMAT: &str = "fixtures-v3";

const LAG_C: &str = include_str!("../fixtures/lag/lag.c");
const LAG_H: &str = include_str!("../fixtures/lag/fmi2_min.h");
const LAG_MD: &str = include_str!("../fixtures/lag/modelDescription.xml");
const LAG_RESOURCE: &str = include_str!("../fixtures/lag/resources/lag.txt");
const OSCILLATOR_PY: &str = include_str!("../fixtures/python/Oscillator.py");

/// The only platform the fixtures are built for: `binaries/linux64` is x86-64 Linux.
const TARGET: &str = "x86_64-unknown-linux-gnu";

// ------------------------------------------------------------------------------------
// The Lag model

/// The C FMU `Lag` (`tests/fixtures/lag/lag.c`): `T·der(y) = k·u − y`, `y(0) = y0`,
/// discretised exactly for an input held over each communication step.
pub mod lag {
    /// The GUID in `modelDescription.xml` and compiled into the binary.
    pub const GUID: &str = "{6f1d2c3e-8b7a-4e5f-9c0d-1a2b3c4d5e6f}";
    /// The model identifier: the binary is `binaries/linux64/Lag.so`.
    pub const MODEL_IDENTIFIER: &str = "Lag";
    /// The GUID the [`BadFmu::GuidMismatch`](super::BadFmu::GuidMismatch) description
    /// declares instead of [`GUID`].
    pub const WRONG_GUID: &str = "{00000000-0000-4000-8000-000000000000}";
    /// The function [`BadFmu::MissingSymbol`](super::BadFmu::MissingSymbol) lacks.
    pub const OMITTED_FUNCTION: &str = "fmi2GetRealOutputDerivatives";
    /// The function that the binary of
    /// [`BadFmu::UndefinedFunction`](super::BadFmu::UndefinedFunction) calls and
    /// nothing defines (`lag.c` built with `-DLAG_CALL_UNDEFINED`).
    pub const UNDEFINED_FUNCTION: &str = "lagUndefinedFunction";
    /// The file `fmi2Instantiate` reads from the resources folder.
    pub const RESOURCE_FILE: &str = "lag.txt";
    /// What `fmi2FreeInstance` logs (as a warning) when the instance received a call
    /// in a state that does not allow it.
    pub const ILLEGAL_CALLS: &str = "illegal call(s)";
    /// The GUID of [`gain_fmu`](super::gain_fmu) (`lag.c` built with `-DLAG_GAIN`).
    pub const GAIN_GUID: &str = "{9a8b7c6d-5e4f-4a3b-8c2d-1e0f9a8b7c6d}";
    /// The GUID of [`misbehave_fmu`](super::misbehave_fmu) (`-DLAG_MISBEHAVE`).
    pub const MISBEHAVE_GUID: &str = "{3c1e5a7b-9d2f-4b6e-8a0c-5f7d9b1e3a5c}";

    /// `fmi2DoStep` returns `fmi2Error` for an input `u` above this (and the instance
    /// is then in state error: getters allowed, setters and `fmi2Terminate` not).
    pub const U_ERROR: f64 = 1e6;
    /// `fmi2DoStep` returns `fmi2Fatal` for an input `u` above this.
    pub const U_FATAL: f64 = 1e12;
    /// What Lag writes to stderr (and to [`AFTER_FATAL_ENV`]'s file) for each call it
    /// receives after it returned `fmi2Fatal`: `Lag: instance "NAME": FUNCTION called
    /// after fmi2Fatal`. It calls no logger then: FMI 2.0 allows no call at all.
    pub const CALLED_AFTER_FATAL: &str = "called after fmi2Fatal";
    /// The environment variable naming a file Lag appends [`CALLED_AFTER_FATAL`] lines
    /// to (read at each such call).
    pub const AFTER_FATAL_ENV: &str = "LAG_AFTER_FATAL_LOG";

    /// How many calls the Lag instance `component` received after it returned
    /// `fmi2Fatal`, and the first one, through `lagCallsAfterFatal` (an extra export of
    /// `lag.c`, not an FMI function; it calls nothing on the importer's side). Lag never
    /// frees an instance that returned `fmi2Fatal`, so this stays valid after the
    /// importer dropped it.
    ///
    /// # Safety
    /// `library` is the path of a Lag binary loaded in this process (kept loaded, e.g.
    /// by a live `runner::Fmu`), and `component` an instance it created that is either
    /// live or returned `fmi2Fatal`.
    pub unsafe fn calls_after_fatal(
        library: &std::path::Path,
        component: fmi2::abi::Component,
    ) -> (i32, Option<String>) {
        use std::ffi::{c_char, c_int, c_void, CStr, CString};
        use std::os::unix::ffi::OsStrExt as _;
        extern "C" {
            fn dlopen(filename: *const c_char, flags: c_int) -> *mut c_void;
            fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
            fn dlclose(handle: *mut c_void) -> c_int;
        }
        // glibc's values (x86-64 Linux, the only platform of the fixtures).
        const RTLD_NOW: c_int = 2;
        const RTLD_NOLOAD: c_int = 4;
        type Query = unsafe extern "C" fn(fmi2::abi::Component, *mut *const c_char) -> c_int;
        let path = CString::new(library.as_os_str().as_bytes()).expect("no NUL in the path");
        // SAFETY: RTLD_NOLOAD only finds the library already loaded (no initialisers
        // run); the symbol has the type of `Query` in lag.c; the caller guarantees
        // that `component` is readable; dlclose drops the reference dlopen added.
        unsafe {
            let handle = dlopen(path.as_ptr(), RTLD_NOW | RTLD_NOLOAD);
            assert!(!handle.is_null(), "{} is not loaded", library.display());
            let sym = dlsym(handle, c"lagCallsAfterFatal".as_ptr());
            assert!(
                !sym.is_null(),
                "{} lacks lagCallsAfterFatal",
                library.display()
            );
            let query: Query = std::mem::transmute::<*mut c_void, Query>(sym);
            let mut first: *const c_char = std::ptr::null();
            let n = query(component, &mut first);
            let first =
                (!first.is_null()).then(|| CStr::from_ptr(first).to_string_lossy().into_owned());
            dlclose(handle);
            (n, first)
        }
    }

    /// Start values of the parameters, as in `modelDescription.xml`.
    pub const T: f64 = 1.0;
    pub const K: f64 = 1.0;
    pub const Y0: f64 = 0.0;
    pub const THRESHOLD: f64 = 0.5;

    /// One communication step of the FMU, with the same floating-point operations in
    /// the same order as `fmi2DoStep` in `lag.c` (both call the C library's `exp`, and
    /// neither contracts to FMA on x86-64), so the result is bit-identical.
    pub fn step(y: f64, u: f64, k: f64, t: f64, h: f64) -> f64 {
        let a = (-h / t).exp();
        let target = k * u;
        target + (y - target) * a
    }

    /// The continuous solution for a constant input from `y(0) = y0`.
    pub fn closed_form(time: f64, u: f64, k: f64, t: f64, y0: f64) -> f64 {
        k * u + (y0 - k * u) * (-time / t).exp()
    }
}

/// `target/fixtures/<name>-<hash>/`, built by `build` into a temporary folder first.
pub(crate) fn cached(name: &str, key: &[&[u8]], build: impl FnOnce(&Path)) -> PathBuf {
    static MEMO: OnceLock<Mutex<HashSet<PathBuf>>> = OnceLock::new();
    let memo = MEMO.get_or_init(|| Mutex::new(HashSet::new()));
    cached_in(memo, &target_dir().join("fixtures"), name, key, build)
}

/// [`cached`] below `root`, with `memo` the set of fixture folders this process has
/// already seen complete.
fn cached_in(
    memo: &Mutex<HashSet<PathBuf>>,
    root: &Path,
    name: &str,
    key: &[&[u8]],
    build: impl FnOnce(&Path),
) -> PathBuf {
    let mut hasher = Sha256::new();
    for part in std::iter::once(FORMAT.as_bytes())
        .chain(std::iter::once(name.as_bytes()))
        .chain(key.iter().copied())
    {
        hasher.update((part.len() as u64).to_le_bytes());
        hasher.update(part);
    }
    let hash: String = hasher.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let dir = root.join(format!("{name}-{hash}"));
    // One build at a time in this process: threads wait for the first one instead of
    // compiling the same thing twice. Other processes may race; the rename settles it.
    let mut done = memo.lock().unwrap_or_else(|e| e.into_inner());
    if done.contains(&dir) || dir.join(".complete").is_file() {
        done.insert(dir.clone());
        return dir;
    }
    fs::create_dir_all(root).unwrap_or_else(|e| panic!("cannot create {}: {e}", root.display()));
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".tmp-{name}-"))
        .tempdir_in(root)
        .unwrap_or_else(|e| {
            panic!(
                "cannot create a temporary folder in {}: {e}",
                root.display()
            )
        });
    build(tmp.path());
    fs::write(tmp.path().join(".complete"), b"")
        .unwrap_or_else(|e| panic!("cannot write into {}: {e}", tmp.path().display()));
    let tmp = tmp.keep();
    if let Err(e) = fs::rename(&tmp, &dir) {
        // Another process finished the same fixture first: use theirs.
        let _ = fs::remove_dir_all(&tmp);
        assert!(
            dir.join(".complete").is_file(),
            "cannot move fixture {} to {}: {e}",
            tmp.display(),
            dir.display()
        );
    }
    // Remove older builds of the same fixture (same name, another 16-hex-digit hash).
    if let Ok(entries) = fs::read_dir(root) {
        for e in entries.flatten() {
            let file_name = e.file_name();
            let Some(other) = file_name.to_str() else {
                continue;
            };
            let is_sibling = other
                .strip_prefix(name)
                .and_then(|r| r.strip_prefix('-'))
                .is_some_and(|h| h.len() == 16 && h.bytes().all(|b| b.is_ascii_hexdigit()));
            if is_sibling && e.path() != dir {
                let _ = fs::remove_dir_all(e.path());
            }
        }
    }
    done.insert(dir.clone());
    dir
}

/// Compiles `lag.c` into a shared library at `out` with extra `-D` definitions.
fn compile_lag(work: &Path, out: &Path, defines: &[(&str, &str)]) {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        panic!("the C fixtures are built for binaries/linux64 (x86-64 Linux) only");
    }
    let src = work.join("src");
    fs::create_dir_all(&src).expect("create src/");
    fs::write(src.join("lag.c"), LAG_C).expect("write lag.c");
    fs::write(src.join("fmi2_min.h"), LAG_H).expect("write fmi2_min.h");
    // cc finds the C compiler like a build script would (honours $CC and $CFLAGS); it
    // only builds static libraries itself, so we take its command and link a shared
    // object with it.
    let mut build = cc::Build::new();
    build
        .target(TARGET)
        .host(TARGET)
        .opt_level(2)
        .debug(false)
        .pic(true)
        .warnings(true)
        .extra_warnings(true)
        .std("c99")
        .cargo_metadata(false)
        .cargo_warnings(false)
        .out_dir(work);
    for (name, value) in defines {
        build.define(name, Some(*value));
    }
    let compiler = build
        .try_get_compiler()
        .unwrap_or_else(|e| panic!("no C compiler for the Lag fixture: {e}"));
    let mut cmd = compiler.to_command();
    for (name, value) in defines {
        cmd.arg(format!("-D{name}={value}"));
    }
    cmd.args(["-fvisibility=hidden", "-shared", "-o"])
        .arg(out)
        .arg(src.join("lag.c"))
        .arg("-lm");
    let output = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {cmd:?}: {e}"));
    assert!(
        output.status.success(),
        "compiling the Lag fixture failed: {cmd:?}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    if !output.stderr.is_empty() {
        eprintln!(
            "C compiler warnings for the Lag fixture:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
}

/// Entries of a zip archive to write: name and content, or a symlink.
pub(crate) enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Symlink(&'a str, &'a str),
}

pub(crate) fn write_zip(path: &Path, entries: &[Entry<'_>]) {
    use zip::write::SimpleFileOptions;
    let file =
        fs::File::create(path).unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    for entry in entries {
        match entry {
            Entry::File(name, data) => {
                zip.start_file(*name, options)
                    .unwrap_or_else(|e| panic!("{}: cannot add {name}: {e}", path.display()));
                zip.write_all(data).expect("write zip entry");
            }
            Entry::Symlink(name, target) => {
                zip.add_symlink(*name, *target, options)
                    .unwrap_or_else(|e| {
                        panic!("{}: cannot add symlink {name}: {e}", path.display())
                    });
            }
        }
    }
    zip.finish()
        .unwrap_or_else(|e| panic!("cannot finish {}: {e}", path.display()));
}

fn read(path: &Path) -> Vec<u8> {
    fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The compiled `Lag.so`, normal or with one of the build switches of `lag.c`.
fn lag_binary(variant: &str, defines: &[(&str, &str)]) -> PathBuf {
    let flags: Vec<u8> = defines
        .iter()
        .flat_map(|(n, v)| format!("{n}={v};").into_bytes())
        .collect();
    let dir = cached(
        &format!("lag-so-{variant}"),
        &[LAG_C.as_bytes(), LAG_H.as_bytes(), &flags],
        |work| compile_lag(work, &work.join("Lag.so"), defines),
    );
    dir.join("Lag.so")
}

fn check_lag_sources() {
    assert!(
        LAG_C.contains(&format!("#define LAG_GUID \"{}\"", lag::GUID)),
        "lag.c and lag::GUID disagree"
    );
    assert!(
        LAG_MD.contains(&format!("guid=\"{}\"", lag::GUID)),
        "modelDescription.xml and lag::GUID disagree"
    );
}

/// Replaces exactly one occurrence of `from` (panics if there is none, so a fixture
/// cannot silently stop being broken when the description changes).
pub(crate) fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "fixture edit: {from:?} must occur once"
    );
    text.replacen(from, to, 1)
}

/// Packs a Lag FMU with the given description and binary; `with_resources` false
/// leaves `resources/` out.
fn pack_lag(out: &Path, md: &str, so: &Path, with_resources: bool) {
    let so = read(so);
    let mut entries = vec![
        Entry::File("modelDescription.xml", md.as_bytes()),
        Entry::File("binaries/linux64/Lag.so", &so),
        Entry::File("sources/lag.c", LAG_C.as_bytes()),
        Entry::File("sources/fmi2_min.h", LAG_H.as_bytes()),
    ];
    if with_resources {
        entries.push(Entry::File("resources/lag.txt", LAG_RESOURCE.as_bytes()));
    }
    write_zip(out, &entries);
}

/// `Lag.fmu`: the C first-order lag, packed as a third-party tool would.
///
/// - `T·der(y) = k·u − y`, exact discretisation `y ← k·u + (y − k·u)·exp(−h/T)` per
///   communication step (see [`lag::step`]); Real `u` (input), `y` (output), `T`, `k`,
///   `y0` (fixed parameters), `threshold` (tunable), Integer output `n` (steps done),
///   Boolean output `high` (`y > threshold`).
/// - Counts calls made in a state that does not allow them (each also returns
///   `fmi2Error` with an "illegal call sequence" message), and `fmi2FreeInstance` then
///   logs a warning with [`lag::ILLEGAL_CALLS`] and the first such call: a test can
///   check that the importer never made one, also where it ignores the status.
/// - Logs through the importer's variadic logger **with format arguments**
///   (`"fmi2DoStep: t=%g h=%g u=%g -> y=%.17g (step %d)"` when logging is on; always
///   one message in `fmi2Instantiate`, `fmi2Terminate` (with a `%%`) and
///   `fmi2FreeInstance`, so tests can see that those were called).
/// - Fails on demand in `fmi2DoStep`: `u > 1e12` → `fmi2Fatal` (logged with category
///   `logStatusFatal`; every later call of that instance, `fmi2FreeInstance` included,
///   is reported as [`lag::CALLED_AFTER_FATAL`] on stderr, in the file named by
///   [`lag::AFTER_FATAL_ENV`] and by [`lag::calls_after_fatal`]); `u > 1e6` →
///   `fmi2Error` (state error: the getters still answer); `u < −1e9` →
///   `fmi2Discard` with `fmi2Terminated` false; `−1e9 ≤ u < −1e6` → `fmi2Discard` with
///   `fmi2Terminated` true (the model ends the simulation).
/// - Does not declare `canHandleVariableCommunicationStepSize`, and `fmi2DoStep`
///   returns `fmi2Error` when the step size changes by more than 1e-9 relative.
/// - `fmi2Instantiate` reads `resources/lag.txt` through the resource URI (accepts
///   `file:/p`, `file:///p`, `file://localhost/p`, percent-escapes) and returns NULL
///   with a log message naming the path when it cannot; it also needs
///   `allocateMemory`/`freeMemory`.
/// - The hand-written `modelDescription.xml` has vendor annotations (with unknown
///   elements and attributes inside `<Tool>`, where the schema allows them), SourceFiles
///   and a `sources/` folder; it is schema-valid, so `fmpy.validate_fmu` finds no
///   problems. See [`lag_quirky_fmu`] for unknown attributes where the schema forbids
///   them.
pub fn lag_fmu() -> PathBuf {
    check_lag_sources();
    let so = lag_binary("normal", &[]);
    let dir = cached(
        "lag",
        &[&read(&so), LAG_MD.as_bytes(), LAG_RESOURCE.as_bytes()],
        |work| pack_lag(&work.join("Lag.fmu"), LAG_MD, &so, true),
    );
    dir.join("Lag.fmu")
}

/// The model description of [`lag_quirky_fmu`].
fn quirky_md() -> String {
    let md = replace_once(
        LAG_MD,
        "numberOfEventIndicators=\"0\">",
        "numberOfEventIndicators=\"0\"\n  xmlns:vnd=\"urn:example:vendor\" vnd:buildNumber=\"4711\" unknownRootAttribute=\"1\">",
    );
    let md = replace_once(
        &md,
        "canBeInstantiatedOnlyOncePerProcess=\"false\">",
        "canBeInstantiatedOnlyOncePerProcess=\"false\" vendorCanFly=\"true\">",
    );
    let md = replace_once(
        &md,
        "  <LogCategories>",
        "  <TypeDefinitions>\n    <SimpleType name=\"Time\"><Real quantity=\"Time\" unit=\"s\"/></SimpleType>\n  </TypeDefinitions>\n  <VendorSpecificElement foo=\"bar\"><Child/></VendorSpecificElement>\n  <LogCategories>",
    );
    let md = replace_once(
        &md,
        "description=\"input\" causality=\"input\"",
        "description=\"input\" vendorFlag=\"yes\" causality=\"input\"",
    );
    replace_once(
        &md,
        "<Real unit=\"s\" min=\"1e-9\" start=\"1\"/>",
        "<Real declaredType=\"Time\" vendorHint=\"seconds\" min=\"1e-9\" start=\"1\"/>",
    )
}

/// `LagQuirky.fmu`: the [`lag_fmu`] binary with a model description that a tolerant
/// importer must accept although it is not schema-valid: unknown attributes on
/// `fmiModelDescription` (also namespaced ones), `CoSimulation`, `ScalarVariable` and
/// `Real`, an unknown element between `TypeDefinitions` and `LogCategories`, and a
/// `declaredType`. FMPy runs it only with `validate=False`.
pub fn lag_quirky_fmu() -> PathBuf {
    check_lag_sources();
    let so = lag_binary("normal", &[]);
    let md = quirky_md();
    let dir = cached(
        "lag-quirky",
        &[&read(&so), md.as_bytes(), LAG_RESOURCE.as_bytes()],
        |work| pack_lag(&work.join("LagQuirky.fmu"), &md, &so, true),
    );
    dir.join("LagQuirky.fmu")
}

/// The model description of [`gain_fmu`]: Lag's, with y (and `high`) depending
/// directly on u (and k).
fn gain_md() -> String {
    let md = replace_once(LAG_MD, "modelName=\"Lag\"", "modelName=\"Gain\"");
    let md = replace_once(
        &md,
        &format!("guid=\"{}\"", lag::GUID),
        &format!("guid=\"{}\"", lag::GAIN_GUID),
    );
    let md = replace_once(
        &md,
        "description=\"First-order lag T*der(y) = k*u - y, exact discretisation per communication step\"",
        "description=\"Static gain y = k*u (lag.c built with -DLAG_GAIN)\"",
    );
    let md = replace_once(
        &md,
        "description=\"output, y = y0 at the start\"",
        "description=\"output, y = k*u\"",
    );
    let md = replace_once(
        &md,
        "<Unknown index=\"2\" dependencies=\"\"/>",
        "<Unknown index=\"2\" dependencies=\"1\"/>",
    );
    let md = replace_once(
        &md,
        "<Unknown index=\"8\" dependencies=\"\"/>",
        "<Unknown index=\"8\" dependencies=\"1\"/>",
    );
    let md = replace_once(
        &md,
        "<Unknown index=\"2\" dependencies=\"5\"/>",
        "<Unknown index=\"2\" dependencies=\"1 4\"/>",
    );
    replace_once(
        &md,
        "<Unknown index=\"8\" dependencies=\"5 6\"/>",
        "<Unknown index=\"8\" dependencies=\"1 4 6\"/>",
    )
}

/// `Gain.fmu`: `lag.c` compiled with `-DLAG_GAIN`, a static gain `y = k·u` at any time
/// (model identifier still `Lag`, its own GUID [`lag::GAIN_GUID`]), whose
/// `<ModelStructure>` declares the direct feedthrough from `u` to `y` and `high`. The
/// same variables, logging and failure modes as [`lag_fmu`]; `T` and `y0` are ignored.
pub fn gain_fmu() -> PathBuf {
    let guid = format!("\"{}\"", lag::GAIN_GUID);
    let so = lag_binary("gain", &[("LAG_GAIN", "1"), ("LAG_GUID", &guid)]);
    let md = gain_md();
    let dir = cached(
        "gain",
        &[&read(&so), md.as_bytes(), LAG_RESOURCE.as_bytes()],
        |work| pack_lag(&work.join("Gain.fmu"), &md, &so, true),
    );
    dir.join("Gain.fmu")
}

/// What [`misbehave_fmu`] does at its step `misbehave_step` (the value of its Integer
/// parameter `misbehave`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Misbehave {
    /// Steps like the lag.
    Nothing = 0,
    /// `fmi2Discard`, and `fmi2Terminated` false: the step cannot be completed.
    Discard = 1,
    /// `fmi2Error`.
    Error = 2,
    /// `fmi2Fatal`.
    Fatal = 3,
    /// Loops forever inside `fmi2DoStep`.
    Hang = 4,
    /// Calls `abort()` (the process gets SIGABRT).
    Abort = 5,
    /// Writes through a NULL pointer (SIGSEGV).
    Null = 6,
}

impl Misbehave {
    pub const ALL: [Misbehave; 7] = [
        Misbehave::Nothing,
        Misbehave::Discard,
        Misbehave::Error,
        Misbehave::Fatal,
        Misbehave::Hang,
        Misbehave::Abort,
        Misbehave::Null,
    ];

    /// The start value that asks for it, `misbehave=N`.
    pub fn start(self) -> String {
        format!("misbehave={}", self as i32)
    }
}

/// The model description of [`misbehave_fmu`]: Lag's, with the Integer parameters
/// `misbehave` and `misbehave_step`.
fn misbehave_md() -> String {
    let md = replace_once(LAG_MD, "modelName=\"Lag\"", "modelName=\"Misbehave\"");
    let md = replace_once(
        &md,
        &format!("guid=\"{}\"", lag::GUID),
        &format!("guid=\"{}\"", lag::MISBEHAVE_GUID),
    );
    let md = replace_once(
        &md,
        "description=\"First-order lag T*der(y) = k*u - y, exact discretisation per communication step\"",
        "description=\"The first-order lag, misbehaving on demand at a chosen step (lag.c built with -DLAG_MISBEHAVE)\"",
    );
    replace_once(
        &md,
        "  </ModelVariables>",
        r#"    <!-- index 9 -->
    <ScalarVariable name="misbehave" valueReference="1" description="what fmi2DoStep number misbehave_step does: 0 steps, 1 returns fmi2Discard, 2 fmi2Error, 3 fmi2Fatal, 4 loops forever, 5 calls abort(), 6 writes through NULL" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="6"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="misbehave_step" valueReference="2" description="the fmi2DoStep call that misbehaves (1 for the first)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1"/>
    </ScalarVariable>
  </ModelVariables>"#,
    )
}

/// `Misbehave.fmu`: `lag.c` compiled with `-DLAG_MISBEHAVE` (model identifier still
/// `Lag`, its own GUID [`lag::MISBEHAVE_GUID`]): the lag, which at its fmi2DoStep
/// number `misbehave_step` (default 1) does what `misbehave` asks ([`Misbehave`]),
/// after logging it as a warning ("fmi2DoStep: step 3 at t=0.2: misbehave = 6, so I
/// write through a NULL pointer"). With `misbehave = 0` (the default) it is the lag.
pub fn misbehave_fmu() -> PathBuf {
    let guid = format!("\"{}\"", lag::MISBEHAVE_GUID);
    let so = lag_binary("misbehave", &[("LAG_MISBEHAVE", "1"), ("LAG_GUID", &guid)]);
    let md = misbehave_md();
    let dir = cached(
        "misbehave",
        &[&read(&so), md.as_bytes(), LAG_RESOURCE.as_bytes()],
        |work| pack_lag(&work.join("Misbehave.fmu"), &md, &so, true),
    );
    dir.join("Misbehave.fmu")
}

// ------------------------------------------------------------------------------------
// Broken FMUs

/// One FMU per way the loader can be handed a broken archive. All but
/// [`BadFmu::NotAZip`] are built from the Lag sources, so each is broken in exactly
/// one respect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BadFmu {
    /// A text file named `.fmu`.
    NotAZip,
    /// A zip with binaries and resources but no `modelDescription.xml`.
    NoModelDescription,
    /// An FMI 1.0 Co-Simulation description (`fmiVersion="1.0"`).
    Fmi1,
    /// An FMI 3.0 description (`fmiVersion="3.0"`, `instantiationToken`, no `guid`,
    /// `binaries/x86_64-linux/`).
    Fmi3,
    /// A `<ModelExchange>` element and no `<CoSimulation>`.
    ModelExchangeOnly,
    /// Only `binaries/win64/Lag.dll`, no `binaries/linux64/Lag.so`.
    MissingBinary,
    /// `Lag.so` built without [`lag::OMITTED_FUNCTION`].
    MissingSymbol,
    /// `Lag.so` whose `fmi2Instantiate` calls [`lag::UNDEFINED_FUNCTION`], which no
    /// library defines: it loads with `RTLD_LAZY` and kills the process at that call
    /// ("symbol lookup error"); with `RTLD_NOW` (as ctypes, so FMPy, opens it) it fails
    /// to load, naming the symbol.
    UndefinedFunction,
    /// The binary of [`BadFmu::UndefinedFunction`] in an FMU with PythonFMU's layout
    /// (`resources/slavemodule.txt`): what a loader that takes any undefined symbol
    /// of a PythonFMU export for a Python one sees still missing once libpython is
    /// loaded.
    UndefinedInPythonLayout,
    /// The description declares [`lag::WRONG_GUID`]; the binary checks for
    /// [`lag::GUID`] and `fmi2Instantiate` returns NULL.
    GuidMismatch,
    /// No `resources/` folder: `fmi2Instantiate` cannot read `resources/lag.txt` and
    /// returns NULL, logging the path it tried.
    MissingResource,
    /// A complete, valid Lag FMU plus one entry that climbs out of the extraction
    /// folder, [`ZIP_SLIP_PARENT`] (inside `resources/`, so a check of the first
    /// component alone would miss it). Each zip-slip FMU has one kind of malicious
    /// entry only, so each check of the loader is tested on its own: the loader stops
    /// at the first refused entry.
    ZipSlipParent,
    /// A complete, valid Lag FMU plus the absolute entry [`ZIP_SLIP_ABSOLUTE`].
    ZipSlipAbsolute,
    /// A complete, valid Lag FMU plus the symlink [`ZIP_SLIP_SYMLINK`] →
    /// [`ZIP_SLIP_OUTSIDE`] and the file `resources/escape/through-symlink.txt`
    /// (which would be written through the link).
    ZipSlipSymlink,
}

/// Where the absolute and the symlink entries of the zip-slip FMUs point.
pub const ZIP_SLIP_OUTSIDE: &str = "/tmp/fmu-e2e-zip-slip";
/// The malicious entry of [`BadFmu::ZipSlipParent`].
pub const ZIP_SLIP_PARENT: &str = "resources/../../../../evil.txt";
/// The malicious entry of [`BadFmu::ZipSlipAbsolute`] (`<ZIP_SLIP_OUTSIDE>/absolute.txt`).
pub const ZIP_SLIP_ABSOLUTE: &str = "/tmp/fmu-e2e-zip-slip/absolute.txt";
/// The symlink entry of [`BadFmu::ZipSlipSymlink`].
pub const ZIP_SLIP_SYMLINK: &str = "resources/escape";

impl BadFmu {
    pub const ALL: [BadFmu; 14] = [
        BadFmu::NotAZip,
        BadFmu::NoModelDescription,
        BadFmu::Fmi1,
        BadFmu::Fmi3,
        BadFmu::ModelExchangeOnly,
        BadFmu::MissingBinary,
        BadFmu::MissingSymbol,
        BadFmu::UndefinedFunction,
        BadFmu::UndefinedInPythonLayout,
        BadFmu::GuidMismatch,
        BadFmu::MissingResource,
        BadFmu::ZipSlipParent,
        BadFmu::ZipSlipAbsolute,
        BadFmu::ZipSlipSymlink,
    ];

    /// The three zip-slip FMUs.
    pub const ZIP_SLIP: [BadFmu; 3] = [
        BadFmu::ZipSlipParent,
        BadFmu::ZipSlipAbsolute,
        BadFmu::ZipSlipSymlink,
    ];

    /// The entry a zip-slip FMU must be refused for (`None` for the others).
    pub fn malicious_entry(self) -> Option<&'static str> {
        match self {
            BadFmu::ZipSlipParent => Some(ZIP_SLIP_PARENT),
            BadFmu::ZipSlipAbsolute => Some(ZIP_SLIP_ABSOLUTE),
            BadFmu::ZipSlipSymlink => Some(ZIP_SLIP_SYMLINK),
            _ => None,
        }
    }

    /// The archive's file name (each broken FMU has its own, so that an error message
    /// that names the file can be checked).
    pub fn file_name(self) -> &'static str {
        match self {
            BadFmu::NotAZip => "NotAZip.fmu",
            BadFmu::NoModelDescription => "NoModelDescription.fmu",
            BadFmu::Fmi1 => "Fmi1.fmu",
            BadFmu::Fmi3 => "Fmi3.fmu",
            BadFmu::ModelExchangeOnly => "ModelExchangeOnly.fmu",
            BadFmu::MissingBinary => "MissingBinary.fmu",
            BadFmu::MissingSymbol => "MissingSymbol.fmu",
            BadFmu::UndefinedFunction => "UndefinedFunction.fmu",
            BadFmu::UndefinedInPythonLayout => "UndefinedInPythonLayout.fmu",
            BadFmu::GuidMismatch => "GuidMismatch.fmu",
            BadFmu::MissingResource => "MissingResource.fmu",
            BadFmu::ZipSlipParent => "ZipSlipParent.fmu",
            BadFmu::ZipSlipAbsolute => "ZipSlipAbsolute.fmu",
            BadFmu::ZipSlipSymlink => "ZipSlipSymlink.fmu",
        }
    }
}

const FMI1_MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="1.0" modelName="Lag" modelIdentifier="Lag"
  guid="{6f1d2c3e-8b7a-4e5f-9c0d-1a2b3c4d5e6f}" numberOfContinuousStates="0"
  numberOfEventIndicators="0" variableNamingConvention="flat">
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <Implementation>
    <CoSimulation_StandAlone>
      <Capabilities canHandleVariableCommunicationStepSize="false"/>
    </CoSimulation_StandAlone>
  </Implementation>
</fmiModelDescription>
"#;

const FMI3_MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Lag"
  instantiationToken="{6f1d2c3e-8b7a-4e5f-9c0d-1a2b3c4d5e6f}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Lag" canHandleVariableCommunicationStepSize="false"/>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="y" valueReference="2" causality="output"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
"#;

/// The broken FMU `kind`, `target/fixtures/bad-<hash>/<kind.file_name()>`.
pub fn bad_fmu(kind: BadFmu) -> PathBuf {
    check_lag_sources();
    let so = lag_binary("normal", &[]);
    let so_missing = lag_binary(
        "no-output-derivatives",
        &[("LAG_OMIT_GET_REAL_OUTPUT_DERIVATIVES", "1")],
    );
    let so_undefined = lag_binary(
        "call-undefined",
        &[("LAG_CALL_UNDEFINED", lag::UNDEFINED_FUNCTION)],
    );
    let binaries = Binaries {
        normal: &so,
        missing: &so_missing,
        undefined: &so_undefined,
    };
    let dir = cached(
        "bad",
        &[
            &read(&so),
            &read(&so_missing),
            &read(&so_undefined),
            LAG_MD.as_bytes(),
            LAG_RESOURCE.as_bytes(),
            FMI1_MD.as_bytes(),
            FMI3_MD.as_bytes(),
            ZIP_SLIP_OUTSIDE.as_bytes(),
            ZIP_SLIP_PARENT.as_bytes(),
            ZIP_SLIP_ABSOLUTE.as_bytes(),
            ZIP_SLIP_SYMLINK.as_bytes(),
        ],
        |work| {
            for kind in BadFmu::ALL {
                build_bad(work, kind, &binaries);
            }
        },
    );
    dir.join(kind.file_name())
}

/// The Lag binaries the broken FMUs are made of.
struct Binaries<'a> {
    normal: &'a Path,
    /// Without [`lag::OMITTED_FUNCTION`].
    missing: &'a Path,
    /// Calling [`lag::UNDEFINED_FUNCTION`].
    undefined: &'a Path,
}

fn build_bad(work: &Path, kind: BadFmu, binaries: &Binaries<'_>) {
    let out = work.join(kind.file_name());
    let so = binaries.normal;
    let so_bytes = read(so);
    match kind {
        BadFmu::NotAZip => {
            fs::write(&out, "This is a text file, not a zip archive.\n").expect("write")
        }
        BadFmu::NoModelDescription => write_zip(
            &out,
            &[
                Entry::File("binaries/linux64/Lag.so", &so_bytes),
                Entry::File("resources/lag.txt", LAG_RESOURCE.as_bytes()),
                Entry::File("model_description.xml", LAG_MD.as_bytes()),
            ],
        ),
        BadFmu::Fmi1 => write_zip(
            &out,
            &[
                Entry::File("modelDescription.xml", FMI1_MD.as_bytes()),
                Entry::File("binaries/linux64/Lag.so", &so_bytes),
            ],
        ),
        BadFmu::Fmi3 => write_zip(
            &out,
            &[
                Entry::File("modelDescription.xml", FMI3_MD.as_bytes()),
                Entry::File("binaries/x86_64-linux/Lag.so", &so_bytes),
            ],
        ),
        BadFmu::ModelExchangeOnly => {
            let start = LAG_MD.find("<CoSimulation").expect("<CoSimulation");
            let end =
                LAG_MD.find("</CoSimulation>").expect("</CoSimulation>") + "</CoSimulation>".len();
            let md = format!(
                "{}<ModelExchange modelIdentifier=\"Lag\"/>{}",
                &LAG_MD[..start],
                &LAG_MD[end..]
            );
            pack_lag(&out, &md, so, true);
        }
        BadFmu::MissingBinary => write_zip(
            &out,
            &[
                Entry::File("modelDescription.xml", LAG_MD.as_bytes()),
                Entry::File("binaries/win64/Lag.dll", b"MZ\x90\x00 not really a DLL"),
                Entry::File("resources/lag.txt", LAG_RESOURCE.as_bytes()),
            ],
        ),
        BadFmu::MissingSymbol => pack_lag(&out, LAG_MD, binaries.missing, true),
        BadFmu::UndefinedFunction => pack_lag(&out, LAG_MD, binaries.undefined, true),
        BadFmu::UndefinedInPythonLayout => write_zip(
            &out,
            &[
                Entry::File("modelDescription.xml", LAG_MD.as_bytes()),
                Entry::File("binaries/linux64/Lag.so", &read(binaries.undefined)),
                Entry::File("resources/lag.txt", LAG_RESOURCE.as_bytes()),
                // What PythonFMU writes there: the module of the model's class.
                Entry::File("resources/slavemodule.txt", b"Lag"),
            ],
        ),
        BadFmu::GuidMismatch => {
            let md = replace_once(
                LAG_MD,
                &format!("guid=\"{}\"", lag::GUID),
                &format!("guid=\"{}\"", lag::WRONG_GUID),
            );
            pack_lag(&out, &md, so, true);
        }
        BadFmu::MissingResource => pack_lag(&out, LAG_MD, so, false),
        BadFmu::ZipSlipParent | BadFmu::ZipSlipAbsolute | BadFmu::ZipSlipSymlink => {
            let mut entries = vec![
                Entry::File("modelDescription.xml", LAG_MD.as_bytes()),
                Entry::File("binaries/linux64/Lag.so", &so_bytes),
                Entry::File("resources/lag.txt", LAG_RESOURCE.as_bytes()),
            ];
            match kind {
                BadFmu::ZipSlipParent => entries.push(Entry::File(ZIP_SLIP_PARENT, b"zip slip\n")),
                BadFmu::ZipSlipAbsolute => {
                    entries.push(Entry::File(ZIP_SLIP_ABSOLUTE, b"zip slip\n"))
                }
                _ => entries.extend([
                    Entry::Symlink(ZIP_SLIP_SYMLINK, ZIP_SLIP_OUTSIDE),
                    Entry::File("resources/escape/through-symlink.txt", b"zip slip\n"),
                ]),
            }
            write_zip(&out, &entries);
        }
    }
}

// ------------------------------------------------------------------------------------
// PythonFMU

/// `Oscillator.fmu`, built by `python -m pythonfmu build -f Oscillator.py -d <dir>`
/// (PythonFMU 0.7.0 from the venv) from `tests/fixtures/python/Oscillator.py`: a damped
/// mass-spring (m = 1, c = 4, d = 0.4, x(0) = 1, v(0) = 0), one semi-implicit Euler
/// step per `doStep`, input `F`, outputs `x`, `v`, `steps`.
///
/// How its binary finds Python (measured with PythonFMU 0.7.0 on this machine's
/// pyenv CPython 3.11, built with `--enable-shared`):
///
/// - `binaries/linux64/Oscillator.so` is PythonFMU's generic C++ wrapper. It has **no
///   `DT_NEEDED` entry for libpython** (only libstdc++, libgcc_s, libc) but leaves
///   `Py_Initialize`, `_Py_NoneStruct`, … undefined, expecting them in the global
///   symbol scope of the process. Inside a Python process (FMPy) they are; in any other
///   `dlopen` fails with `undefined symbol: _Py_NoneStruct`. The runner then loads the
///   libpython of the `python3` on `PATH` globally first (`runner::python`).
/// - The wrapper then starts an embedded interpreter, which locates its standard
///   library from the program name `python3` looked up on `$PATH`: the same Python,
///   so libpython and standard library match. (A libpython of another installation
///   than the first `python3` on `PATH`, as `LD_PRELOAD` could give, fails in
///   `fmi2Instantiate` with `ModuleNotFoundError: No module named 'math'` unless
///   `PYTHONHOME` points at its prefix.) With the venv's `bin/` first on `PATH`
///   ([`venv_path`]), the interpreter finds the venv's `pyvenv.cfg` and its
///   site-packages; the model logs its `sys.prefix` to show it.
/// - It needs no `PYTHONPATH`: it imports the model from `resources/`, where the FMU
///   carries its own copy of the `pythonfmu` package (a model importing e.g. numpy
///   needs it in the environment of that `python3`).
/// - It strips a literal `file://` from the resource location, so `file:///p` works but
///   the equally valid `file:/p` makes `fmi2Instantiate` crash (SIGSEGV); importers must
///   pass `file:///`.
/// - It calls the logger with the message as the *format* (a `%` in a Python log
///   message is interpreted) and with a NULL category for messages without one.
pub fn python_fmu() -> PathBuf {
    let py = python();
    let dir = cached(
        "python-oscillator",
        &[OSCILLATOR_PY.as_bytes(), py.as_os_str().as_encoded_bytes()],
        |work| {
            let src = work.join("src");
            fs::create_dir_all(&src).expect("create src/");
            fs::write(src.join("Oscillator.py"), OSCILLATOR_PY).expect("write Oscillator.py");
            let out = Command::new(&py)
                .args(["-m", "pythonfmu", "build", "-f"])
                .arg(src.join("Oscillator.py"))
                .arg("-d")
                .arg(work)
                .current_dir(work)
                .output()
                .expect("cannot start the venv's python");
            assert!(
                out.status.success() && work.join("Oscillator.fmu").is_file(),
                "pythonfmu build failed ({}):\n{}\n{}",
                out.status,
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            let _ = fs::remove_dir_all(work.join("src").join("__pycache__"));
        },
    );
    dir.join("Oscillator.fmu")
}

/// `PATH` with the test venv's `bin/` first, then `/usr/bin:/bin`: its `python3` is
/// the one the runner asks for a libpython and the one PythonFMU's interpreter takes
/// its home from (see [`python_fmu`]).
pub fn venv_path() -> OsString {
    let bin = python()
        .parent()
        .expect("the venv python is in bin/")
        .to_path_buf();
    std::env::join_paths([bin, PathBuf::from("/usr/bin"), PathBuf::from("/bin")])
        .expect("no ':' in the venv path")
}

/// Clears the environment of `cmd` but for `PATH` = `path`, `HOME` and the runner's
/// cache variable ([`runner_cmd`]'s): no `LD_PRELOAD`, `PYTHONHOME`, `PYTHONPATH`,
/// `VIRTUAL_ENV` or anything else of the test process.
pub fn clean_env<'a>(cmd: &'a mut Command, path: &OsStr) -> &'a mut Command {
    cmd.env_clear()
        .env("PATH", path)
        .env("FMU_RUNNER_CACHE", runner_cache());
    if let Some(home) = std::env::var_os("HOME") {
        cmd.env("HOME", home);
    }
    cmd
}

// ------------------------------------------------------------------------------------
// The runner CLI

/// The `runner` executable of this workspace, for the profile the tests were built
/// with (`target/<profile>/runner`, derived from this test binary's own path,
/// `target/<profile>/deps/<test>-<hash>`).
///
/// It runs `cargo build -p runner-cli --bin runner --profile <profile>` once per test
/// process, so the binary is never stale; that is a no-op when it is up to date, and it
/// works under `cargo test` because Cargo releases the build lock before it runs tests.
pub fn runner_exe() -> PathBuf {
    static EXE: OnceLock<PathBuf> = OnceLock::new();
    EXE.get_or_init(|| {
        let me = std::env::current_exe().expect("current_exe");
        let profile_dir = me
            .parent()
            .filter(|d| d.file_name().is_some_and(|n| n == "deps"))
            .and_then(Path::parent)
            .unwrap_or_else(|| panic!("{} is not in target/<profile>/deps/", me.display()))
            .to_path_buf();
        let dir_name = profile_dir
            .file_name()
            .and_then(|n| n.to_str())
            .expect("profile dir name");
        let profile = if dir_name == "debug" { "dev" } else { dir_name };
        let target = profile_dir.parent().expect("target dir").to_path_buf();
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let out = Command::new(&cargo)
            .args([
                "build",
                "--quiet",
                "-p",
                "runner-cli",
                "--bin",
                "runner",
                "--profile",
                profile,
            ])
            .arg("--manifest-path")
            .arg(workspace_root().join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {cargo:?}: {e}"));
        assert!(
            out.status.success(),
            "cargo build -p runner-cli --profile {profile} failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let exe = profile_dir.join("runner");
        assert!(exe.is_file(), "{} missing after cargo build", exe.display());
        exe
    })
    .clone()
}

/// A `runner` command with `$FMU_RUNNER_CACHE` set to `target/fixtures/runner-cache`
/// (override it for tests that inspect the cache).
pub fn runner_cmd() -> Command {
    let mut cmd = Command::new(runner_exe());
    cmd.env("FMU_RUNNER_CACHE", runner_cache());
    cmd
}

fn runner_cache() -> PathBuf {
    target_dir().join("fixtures").join("runner-cache")
}

/// Runs `cmd` and returns its output with stdout and stderr as text.
pub fn output_text(cmd: &mut Command) -> (Output, String, String) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out, stdout, stderr)
}

/// The input file of [`lag_with_late_input`]: u = 1 up to t = 0.45, `u_after` from
/// t = 0.5 to 1.
pub fn late_input_csv(u_after: f64) -> String {
    format!("time,u\n0,1\n0.45,1\n0.5,{u_after:e}\n1,{u_after:e}\n")
}

/// `runner simulate Lag.fmu` until t = 1 (step 0.1) with u = 1 up to t = 0.45 and
/// `u_after` from t = 0.5, with `$LAG_AFTER_FATAL_LOG` set to `<dir>/after-fatal.log`;
/// returns the result, stdout + stderr, and the folder holding `out.csv` and the log.
pub fn lag_with_late_input(u_after: f64) -> (Output, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let input = input_csv(&late_input_csv(u_after));
    let args = [
        "--stop-time",
        "1",
        "--step-size",
        "0.1",
        "--input",
        input.to_str().unwrap(),
    ];
    let mut cmd = simulate_cmd(&lag_fmu(), &args, &dir.path().join("out.csv"));
    cmd.env(lag::AFTER_FATAL_ENV, dir.path().join("after-fatal.log"));
    let (status, stdout, stderr) = output_text(&mut cmd);
    (status, format!("{stdout}\n{stderr}"), dir)
}

/// `runner simulate <fmu> <args> --output <out>`, as a [`runner_cmd`].
pub fn simulate_cmd(fmu: &Path, args: &[impl AsRef<OsStr>], out: &Path) -> Command {
    let mut cmd = runner_cmd();
    cmd.arg("simulate")
        .arg(fmu)
        .args(args)
        .arg("--output")
        .arg(out);
    cmd
}

/// Runs `runner simulate <fmu> <args>` with `env` added, into a temporary CSV, and
/// returns its result table and its stdout + stderr. Panics unless it exits 0, and if
/// it made a call Lag counts as illegal.
pub fn runner_simulate(
    fmu: &Path,
    args: &[impl AsRef<OsStr> + std::fmt::Debug],
    env: &[(String, OsString)],
) -> (Table, String) {
    simulate_with(fmu, args, |cmd| {
        cmd.envs(env.iter().map(|(k, v)| (k, v)));
    })
}

/// `runner system FILE --output OUT`, which must succeed: the table it wrote and its
/// stderr.
pub fn runner_system(file: &Path, out: &Path) -> (Table, String) {
    let (status, stdout, stderr) = output_text(
        runner_cmd()
            .arg("system")
            .arg(file)
            .arg("--output")
            .arg(out),
    );
    assert!(
        status.status.success(),
        "runner system {} failed:\n{stdout}\n{stderr}",
        file.display()
    );
    (Table::read(out), stderr)
}

/// [`runner_simulate`] with nothing in the environment but `PATH` = `path`, `HOME` and
/// the cache variable ([`clean_env`]).
pub fn runner_simulate_clean(
    fmu: &Path,
    args: &[impl AsRef<OsStr> + std::fmt::Debug],
    path: &OsStr,
) -> (Table, String) {
    simulate_with(fmu, args, |cmd| {
        clean_env(cmd, path);
    })
}

fn simulate_with(
    fmu: &Path,
    args: &[impl AsRef<OsStr> + std::fmt::Debug],
    setup: impl FnOnce(&mut Command),
) -> (Table, String) {
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = dir.path().join("out.csv");
    let mut cmd = simulate_cmd(fmu, args, &out);
    setup(&mut cmd);
    let (status, stdout, stderr) = output_text(&mut cmd);
    let text = format!("{stdout}\n{stderr}");
    assert!(
        status.status.success(),
        "runner simulate {} {args:?} failed ({}):\n{text}",
        fmu.display(),
        status.status
    );
    // Lag counts calls made in a state that forbids them and reports them when freed.
    assert!(
        !text.contains(lag::ILLEGAL_CALLS) && !text.contains(lag::CALLED_AFTER_FATAL),
        "the runner made an illegal call:\n{text}"
    );
    (Table::read(&out), text)
}

// ------------------------------------------------------------------------------------
// Result tables and FMPy

/// A result CSV: column names (without quotes) and rows of numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads a CSV with a header row; booleans may be `0/1` or `true/false`.
    pub fn read(path: &Path) -> Table {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let names = reader
            .headers()
            .unwrap_or_else(|e| panic!("{}: bad header: {e}", path.display()))
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        let rows = reader
            .records()
            .enumerate()
            .map(|(i, r)| {
                let r = r.unwrap_or_else(|e| panic!("{}: row {}: {e}", path.display(), i + 2));
                r.iter()
                    .map(|s| match s.trim() {
                        "true" => 1.0,
                        "false" => 0.0,
                        s => s.parse().unwrap_or_else(|e| {
                            panic!("{}: row {}: {s:?}: {e}", path.display(), i + 2)
                        }),
                    })
                    .collect()
            })
            .collect();
        Table { names, rows }
    }

    /// The index of column `name`; panics with the available names.
    pub fn col(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name:?} in {:?}", self.names))
    }

    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = self.col(name);
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// A simulation experiment for [`fmpy_simulate`] and, through
/// [`runner_args`](Experiment::runner_args), for `runner simulate`.
#[derive(Debug, Clone, Default)]
pub struct Experiment<'a> {
    pub start_time: f64,
    pub stop_time: f64,
    /// The communication step (FMPy's `output_interval`, the runner's `--step-size`);
    /// `None` leaves it to the importer's default (from the DefaultExperiment).
    pub step: Option<f64>,
    /// Start values; the runner gets them as `name=value` with Rust's shortest
    /// round-trip text (a Boolean as `0` or `1`).
    pub start_values: &'a [(&'a str, f64)],
    /// An input CSV in FMPy's format (`time` first, then input names).
    pub input: Option<&'a Path>,
    /// `validate=` of `simulate_fmu`.
    pub validate: bool,
    /// Variables to record; empty = FMPy's default (outputs).
    pub outputs: &'a [&'a str],
}

impl Experiment<'_> {
    /// The same experiment as `runner simulate` options: `--start-time`,
    /// `--stop-time`, `--step-size` (if given), `--start name=value` for each start
    /// value, `--input` and `--output-variables` (if given).
    pub fn runner_args(&self) -> Vec<OsString> {
        let mut args: Vec<OsString> = vec![
            "--start-time".into(),
            self.start_time.to_string().into(),
            "--stop-time".into(),
            self.stop_time.to_string().into(),
        ];
        if let Some(step) = self.step {
            args.extend(["--step-size".into(), step.to_string().into()]);
        }
        for (name, value) in self.start_values {
            args.extend(["--start".into(), format!("{name}={value}").into()]);
        }
        if let Some(input) = self.input {
            args.extend(["--input".into(), input.into()]);
        }
        if !self.outputs.is_empty() {
            args.extend(["--output-variables".into(), self.outputs.join(",").into()]);
        }
        args
    }
}

/// Runs the experiment `e` on `fmu` with `runner simulate` (as [`runner_simulate`])
/// and with FMPy (as [`fmpy_simulate`]); returns the runner's table and FMPy's.
pub fn simulate_both(fmu: &Path, e: &Experiment<'_>) -> (Table, Table) {
    let (runner, _) = runner_simulate(fmu, &e.runner_args(), &[]);
    (runner, fmpy_simulate(fmu, e))
}

/// How closely a runner result must equal FMPy's, in [`compare`].
///
/// Both importers use the same time grid (`t_n = t0 + n·Δt`, step `t_{n+1} − t_n`),
/// set the same values before each `fmi2DoStep`, and the FMU does all the arithmetic,
/// so the results are **bit-identical** whenever the inputs are constant or sampled
/// exactly on the grid (an input file that writes its times with the grid's own
/// formula makes "interpolation" weigh 0 or 1).
#[derive(Debug, Clone, Copy)]
pub enum Bound {
    /// Identical bits.
    Exact,
    /// `|runner − FMPy| ≤ rel·max(|runner|, |FMPy|, 1)`: relative, absolute below
    /// magnitude 1. For inputs both importers interpolate; the test that chooses
    /// `rel` says why it is enough.
    Relative(f64),
}

/// Asserts that `runner`'s time column comes first and increases, that it equals
/// FMPy's bit for bit (same grid formula), and that `columns` agree within `bound`.
pub fn compare(what: &str, runner: &Table, fmpy: &Table, columns: &[&str], bound: Bound) {
    assert_eq!(
        runner.names[0], "time",
        "{what}: time must be the first column"
    );
    let t = runner.column("time");
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "{what}: time must increase"
    );
    assert_eq!(t, fmpy.column("time"), "{what}: time");
    for c in columns {
        let (a, b) = (runner.column(c), fmpy.column(c));
        assert_eq!(
            a.len(),
            b.len(),
            "{what}: {c}: {} rows vs {}",
            a.len(),
            b.len()
        );
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            let ok = match bound {
                Bound::Exact => x.to_bits() == y.to_bits(),
                Bound::Relative(rel) => (x - y).abs() <= rel * x.abs().max(y.abs()).max(1.0),
            };
            assert!(
                ok,
                "{what}: {c}, row {i}: runner {x:e} vs FMPy {y:e} (|Δ| = {:e}, {bound:?})",
                (x - y).abs()
            );
        }
    }
}

/// Communication step sizes exactly as an importer passed them: `t[i+1] − t[i]` of
/// its own time grid (FMPy and the runner compute `t_n = t0 + n·Δt` and step by the
/// difference, so the steps differ from Δt in the last bits; the recorded times
/// round-trip exactly).
pub fn steps(time: &[f64]) -> Vec<f64> {
    time.windows(2).map(|w| w[1] - w[0]).collect()
}

/// An input file in FMPy's CSV format (`time` first, then input names) with the
/// content `text`, as a temporary file that is removed when the result is dropped.
pub fn input_csv(text: &str) -> tempfile::TempPath {
    let file = tempfile::Builder::new()
        .prefix("in")
        .suffix(".csv")
        .tempfile()
        .expect("temporary input file");
    fs::write(file.path(), text)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", file.path().display()));
    file.into_temp_path()
}

/// Simulates `fmu` with FMPy and returns the result; values are printed with `repr`
/// so they round-trip exactly.
pub fn fmpy_simulate(fmu: &Path, e: &Experiment<'_>) -> Table {
    let out = tempfile::NamedTempFile::new().expect("temp file");
    let script = r#"
import json, sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.util import read_csv
fmu, out, cfg = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
kwargs = dict(start_time=cfg['start'], stop_time=cfg['stop'], output_interval=cfg['step'],
              start_values=dict(cfg['start_values']), validate=cfg['validate'], fmi_type='CoSimulation')
if cfg['input']:
    kwargs['input'] = read_csv(cfg['input'])
if cfg['outputs']:
    kwargs['output'] = cfg['outputs']
r = simulate_fmu(fmu, **kwargs)
names = r.dtype.names
with open(out, 'w') as f:
    f.write(','.join('"%s"' % n for n in names) + '\n')
    for row in r:
        f.write(','.join(repr(float(row[n])) for n in names) + '\n')
"#;
    let cfg = serde_json::json!({
        "start": e.start_time,
        "stop": e.stop_time,
        "step": e.step,
        "start_values": e.start_values.iter().map(|(n, v)| (n.to_string(), *v)).collect::<Vec<_>>(),
        "input": e.input.map(|p| p.to_string_lossy().into_owned()),
        "validate": e.validate,
        "outputs": e.outputs,
    });
    python_with_private_tmp(
        script,
        &[
            &fmu.to_string_lossy(),
            &out.path().to_string_lossy(),
            &cfg.to_string(),
        ],
    );
    Table::read(out.path())
}

/// Like [`run_python`], with `TMPDIR` pointing at a temporary folder that is removed
/// afterwards: FMPy extracts each FMU below `TMPDIR` and leaves the folder behind when
/// the simulation fails.
pub fn python_with_private_tmp(script: &str, args: &[&str]) -> Output {
    let tmp = tempfile::tempdir().expect("temporary folder");
    let out = Command::new(python())
        .arg("-c")
        .arg(script)
        .args(args)
        .env("TMPDIR", tmp.path())
        .output()
        .expect("cannot start the venv's python");
    assert!(
        out.status.success(),
        "python failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `simulate_fmu` on an FMU that FMPy must refuse; returns FMPy's error text
/// (stderr and stdout). Panics if FMPy accepts it.
pub fn fmpy_error(fmu: &Path) -> String {
    let tmp = tempfile::tempdir().expect("temporary folder");
    let out = Command::new(python())
        .arg("-c")
        .arg("import sys\nfrom fmpy import simulate_fmu\nsimulate_fmu(sys.argv[1], fmi_type='CoSimulation', stop_time=1.0, output_interval=0.1)")
        .arg(fmu)
        .env("TMPDIR", tmp.path())
        .output()
        .expect("cannot start the venv's python");
    assert!(!out.status.success(), "FMPy accepted {}", fmu.display());
    String::from_utf8_lossy(&out.stderr).into_owned()
        + String::from_utf8_lossy(&out.stdout).as_ref()
}

/// `fmpy.validate_fmu(fmu)`: the list of problems (empty = "No problems found").
pub fn fmpy_validate(fmu: &Path) -> Vec<String> {
    let out = run_python(
        "import json, sys\nfrom fmpy.validation import validate_fmu\nprint(json.dumps(validate_fmu(sys.argv[1])))",
        &[&fmu.to_string_lossy()],
    );
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("validate_fmu printed {out:?}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn a_fixture_is_built_once_and_found_again_by_its_complete_marker() {
        let root = tempfile::tempdir().unwrap();
        let builds = Cell::new(0);
        let build = |dir: &Path| {
            builds.set(builds.get() + 1);
            fs::write(dir.join("out.txt"), "built").unwrap();
        };
        let memo = Mutex::new(HashSet::new());
        let a = cached_in(&memo, root.path(), "thing", &[b"v1"], build);
        assert_eq!(fs::read_to_string(a.join("out.txt")).unwrap(), "built");
        assert!(a.join(".complete").is_file());
        // Again in this process: from the memo, no second build.
        assert_eq!(cached_in(&memo, root.path(), "thing", &[b"v1"], build), a);
        assert_eq!(builds.get(), 1);
        // A new process (an empty memo) finds the folder by its `.complete` marker.
        let fresh = Mutex::new(HashSet::new());
        assert_eq!(cached_in(&fresh, root.path(), "thing", &[b"v1"], build), a);
        assert_eq!(builds.get(), 1);
        // Positive control of the counter: with the folder gone it builds again.
        fs::remove_dir_all(&a).unwrap();
        let fresh = Mutex::new(HashSet::new());
        let again = cached_in(&fresh, root.path(), "thing", &[b"v1"], build);
        assert_eq!(builds.get(), 2);
        assert!(again.join(".complete").is_file());
        // Another key: another folder, built, and the old build of the name removed.
        let b = cached_in(&fresh, root.path(), "thing", &[b"v2"], build);
        assert_ne!(b, a);
        assert_eq!(builds.get(), 3);
        let left: Vec<_> = fs::read_dir(root.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(left, [b], "only the newest build of \"thing\"");
    }
}
