//! The Python that an FMU exported by PythonFMU needs, found and loaded so that the
//! FMU runs with no environment to set.
//!
//! PythonFMU's binary (`binaries/linux64/<id>.so`, its generic C++ wrapper) embeds a Python
//! interpreter but does not link libpython. It leaves `Py_Initialize`, `_Py_NoneStruct`, …
//! undefined and expects them in the process's global symbol scope. Inside a Python process
//! (FMPy) they are; in the runner `dlopen` fails with `undefined symbol: _Py_NoneStruct`. A
//! binary can fail so with an undefined `Py*` symbol, or with any undefined symbol in an FMU
//! with PythonFMU's layout (`resources/slavemodule.txt`). Then [`Fmu::load`](crate::Fmu::load)
//! asks the `python3` on `PATH` where its shared libpython is (`sysconfig`'s `LIBDIR` and
//! `INSTSONAME`/`LDLIBRARY`, else `<sys.base_prefix>/lib`). It loads that with `RTLD_GLOBAL`
//! (once per process, never unloaded) and loads the binary again. A free-threaded or debug
//! build of Python is refused: its objects are laid out differently from those of the
//! regular build that PythonFMU's binary is compiled for.
//!
//! The undefined symbol is read from the loader's message: glibc's ("undefined symbol:
//! NAME") or macOS dyld's ("symbol not found in flat namespace '_NAME'"). Windows' loader
//! names no missing DLL. So a binary of PythonFMU's layout that fails to load for a missing
//! module is taken to want the Python DLL. That DLL is loaded first by its full path
//! (`sys.dllhandle` of `python` on `PATH`), so that the binary's import of `pythonXY.dll`
//! resolves to it. Only Linux is tested (tests/runner_python.rs); macOS and Windows have the
//! unit tests of the messages below.
//!
//! Why that Python: the embedded interpreter finds its standard library from the
//! program name `python3` looked up on `PATH`, since PythonFMU sets no home. So the
//! first `python3` on `PATH` is the one whose libpython matches it. For a virtual
//! environment first on `PATH` that is the environment's base Python, and the
//! interpreter sees the environment's site-packages too (its `pyvenv.cfg`): the model's
//! own imports resolve as they do in that environment. (PythonFMU carries its own
//! `pythonfmu` package in `resources/`.) Where none can be found the error says what
//! to install or set; `LD_PRELOAD` of a libpython and `PYTHONHOME` still work as
//! before, since the binary then loads at the first attempt.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The libpython loaded into this process for PythonFMU binaries.
#[derive(Debug)]
pub struct LoadedPython {
    /// The shared library, e.g. `/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0`.
    pub library: PathBuf,
    /// `sys.executable` of the `python3` on `PATH` it belongs to.
    pub python: PathBuf,
    /// `major.minor.micro`.
    pub version: String,
}

/// The libpython this process loaded for a PythonFMU binary, if it did.
pub fn loaded() -> Option<&'static LoadedPython> {
    LOADED.get().and_then(|r| r.as_ref().ok())
}

/// What an attempt to load libpython gave: kept for the process, since it would give
/// the same again.
static LOADED: OnceLock<Result<LoadedPython, String>> = OnceLock::new();

/// Why the binary of the FMU unpacked in `dir` would load with Python's C API in the
/// process: a sentence for messages, if the loader's `reason` says so.
pub(crate) fn needed(reason: &str, dir: &Path) -> Option<String> {
    let pythonfmu = dir.join("resources").join("slavemodule.txt").is_file();
    let Some(symbol) = undefined_symbol(reason) else {
        return (pythonfmu && missing_module(reason)).then(|| {
            "the FMU was exported by PythonFMU and its binary needs the Python DLL, which \
             the loader did not find"
                .to_string()
        });
    };
    match (is_python_symbol(symbol), pythonfmu) {
        (_, true) => Some(format!(
            "the FMU was exported by PythonFMU and its binary needs the Python C API (undefined symbol {symbol})"
        )),
        (true, false) => Some(format!(
            "the binary needs the Python C API (undefined symbol {symbol})"
        )),
        (false, false) => None,
    }
}

/// What to say when the binary still fails to load with `python` loaded: the loader's
/// `reason`, and whether it is the Python or something else that it lacks.
pub(crate) fn still_failing(reason: &str, python: &LoadedPython) -> String {
    let loaded = format!(
        "although {} (Python {}, of the python3 on PATH: {}) was loaded first for it",
        python.library.display(),
        python.version,
        python.python.display()
    );
    match undefined_symbol(reason) {
        Some(symbol) if is_python_symbol(symbol) => format!(
            "{reason}, {loaded}: the binary needs another Python, one that defines {symbol}; \
             put that one first on PATH"
        ),
        Some(symbol) => format!(
            "{reason}, {loaded}: {symbol} is not Python's, so the binary needs another library \
             too, which neither the FMU nor the system provides"
        ),
        None => format!("{reason}, {loaded}"),
    }
}

/// The symbol in glibc's `dlopen` message "…: undefined symbol: NAME", or in dyld's
/// "… symbol not found in flat namespace '_NAME'" (Mach-O's leading underscore
/// dropped), if it is one.
fn undefined_symbol(reason: &str) -> Option<&str> {
    fn name(rest: &str) -> Option<&str> {
        rest.split(|c: char| c.is_whitespace() || matches!(c, ',' | ')' | '\''))
            .next()
            .filter(|s| !s.is_empty())
    }
    if let Some(rest) = reason.split("undefined symbol: ").nth(1) {
        return name(rest);
    }
    let rest = reason
        .split("symbol not found in flat namespace '")
        .nth(1)
        .or_else(|| reason.split("Symbol not found: ").nth(1))?;
    name(rest).map(|s| s.strip_prefix('_').unwrap_or(s))
}

/// Whether Windows' loader said that a DLL the binary imports is missing
/// (ERROR_MOD_NOT_FOUND).
fn missing_module(reason: &str) -> bool {
    reason.contains("(os error 126)")
}

/// Whether `symbol` belongs to Python's C API (`Py…`, `_Py…`).
fn is_python_symbol(symbol: &str) -> bool {
    symbol.starts_with("Py") || symbol.starts_with("_Py")
}

/// Loads libpython into the global symbol scope (once per process); `Err` says what
/// to install or set.
pub(crate) fn load() -> Result<&'static LoadedPython, String> {
    LOADED
        .get_or_init(find_and_load)
        .as_ref()
        .map_err(Clone::clone)
}

/// What `python3` reports about itself (see [`QUERY`]).
#[derive(Debug, serde::Deserialize)]
struct Report {
    executable: String,
    version: String,
    major_minor: String,
    base_prefix: String,
    libdir: Option<String>,
    instsoname: Option<String>,
    ldlibrary: Option<String>,
    shared: bool,
    /// A free-threaded build (3.13t and later): another object layout and C ABI.
    gil_disabled: bool,
    /// A debug build (`--with-pydebug`): another object layout and C ABI.
    debug: bool,
    /// Windows: the path of the Python DLL the interpreter runs on.
    #[serde(default)]
    dll: Option<String>,
}

/// Run with `python3 -I`: isolated, so that neither the current folder (which `-c`
/// would put first on `sys.path`: a `json.py` there would run, and could name any
/// library to load) nor `PYTHON*` variables nor the user's site-packages take part.
/// What it reports is fixed when Python is built and needs none of them.
const QUERY: &str = "import json, sys, sysconfig\n\
v = sysconfig.get_config_var\n\
print(json.dumps({'executable': sys.executable, 'version': '%d.%d.%d' % sys.version_info[:3],\n\
  'major_minor': '%d.%d' % sys.version_info[:2], 'base_prefix': sys.base_prefix,\n\
  'libdir': v('LIBDIR'), 'instsoname': v('INSTSONAME'), 'ldlibrary': v('LDLIBRARY'),\n\
  'shared': bool(v('Py_ENABLE_SHARED')), 'gil_disabled': bool(v('Py_GIL_DISABLED')),\n\
  'debug': bool(v('Py_DEBUG')) or hasattr(sys, 'gettotalrefcount'),\n\
  'dll': __import__('_winapi').GetModuleFileName(sys.dllhandle) if hasattr(sys, 'dllhandle') else None}))";

/// The Python on `PATH`: `python3`, or `python` on Windows (where python.org's
/// installer puts no `python3`).
const PYTHON: &str = if cfg!(windows) { "python" } else { "python3" };

/// What a user without a usable Python can do, after the reason.
const OTHERWISE: &str = "or set LD_PRELOAD to a shared libpython3.X.so and PYTHONHOME to \
that Python's prefix (sys.base_prefix)";

fn find_and_load() -> Result<LoadedPython, String> {
    let out = match Command::new(PYTHON).args(["-I", "-c", QUERY]).output() {
        Ok(out) => out,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!(
                "no python3 was found on PATH to provide it: install Python 3 with its shared \
                 library (Debian/Ubuntu: apt install python3 libpython3-dev) and put it on PATH \
                 (a virtual environment's bin/ first on PATH works too), {OTHERWISE}"
            ))
        }
        Err(e) => return Err(format!("cannot run the python3 on PATH: {e}; {OTHERWISE}")),
    };
    let report: Report = serde_json::from_slice(&out.stdout).map_err(|_| {
        format!(
            "the python3 on PATH did not say where its libpython is ({}): {}; {OTHERWISE}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )
    })?;
    if let Some(build) = unusable_build(&report) {
        return Err(format!(
            "the python3 on PATH ({}, Python {}) is a {build}, whose C API differs from that of \
             the regular build PythonFMU's binary is compiled for (loading it would corrupt \
             memory): put a regular Python 3 with its shared library first on PATH, {OTHERWISE}",
            report.executable, report.version
        ));
    }
    let candidates = candidates(&report);
    let Some(library) = candidates.iter().find(|p| p.is_file()) else {
        let built = if report.shared {
            ""
        } else {
            " (it was built without --enable-shared)"
        };
        let looked = if candidates.is_empty() {
            "sysconfig names a static library only".to_string()
        } else {
            let tried: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
            format!("none of {} exists", tried.join(", "))
        };
        return Err(format!(
            "the python3 on PATH ({}, Python {}) has no shared library libpython{}{built}: \
             {looked}. Install it (Debian/Ubuntu: apt install libpython{}; pyenv: \
             PYTHON_CONFIGURE_OPTS=--enable-shared pyenv install {}), or put a Python that has \
             one first on PATH, {OTHERWISE}",
            report.executable,
            report.version,
            report.major_minor,
            report.major_minor,
            report.version
        ));
    };
    open_global(library).map_err(|e| {
        format!(
            "cannot load {} (the libpython of the python3 on PATH, {}): {e}; {OTHERWISE}",
            library.display(),
            report.executable
        )
    })?;
    Ok(LoadedPython {
        library: library.clone(),
        python: PathBuf::from(report.executable),
        version: report.version,
    })
}

/// What kind of build `report` is, if it is one whose libpython must not be loaded.
fn unusable_build(report: &Report) -> Option<&'static str> {
    match (report.gil_disabled, report.debug) {
        (true, _) => Some("free-threaded build (Py_GIL_DISABLED)"),
        (false, true) => Some("debug build (Py_DEBUG)"),
        (false, false) => None,
    }
}

/// Where the shared libpython of `report` may be: `LIBDIR` (the build's), then
/// `<base prefix>/lib` (for an installation moved since), each with the run-time
/// name (`INSTSONAME`) first, then the link-time one (`LDLIBRARY`).
fn candidates(report: &Report) -> Vec<PathBuf> {
    if cfg!(windows) {
        // The DLL the interpreter itself runs on, else the installer's layout.
        let installed = Path::new(&report.base_prefix)
            .join(format!("python{}.dll", report.major_minor.replace('.', "")));
        return report
            .dll
            .iter()
            .map(PathBuf::from)
            .chain([installed])
            .collect();
    }
    // A framework build (macOS) names the framework; its LIBDIR has the dylib too.
    let dylib = cfg!(target_os = "macos").then(|| format!("libpython{}.dylib", report.major_minor));
    let names = [&report.instsoname, &report.ldlibrary, &dylib];
    let dirs = [
        report.libdir.as_ref().map(PathBuf::from),
        Some(Path::new(&report.base_prefix).join("lib")),
    ];
    let mut found: Vec<PathBuf> = Vec::new();
    for dir in dirs.iter().flatten() {
        // A static library (libpython3.X.a) cannot be loaded.
        for name in names
            .iter()
            .copied()
            .flatten()
            .filter(|n| !n.ends_with(".a"))
        {
            let path = dir.join(name);
            if !found.contains(&path) {
                found.push(path);
            }
        }
    }
    found
}

/// `dlopen(path, RTLD_NOW | RTLD_GLOBAL)`, never closed: the FMU binaries loaded
/// after it resolve their Python symbols against it, and an interpreter cannot be
/// unloaded.
#[cfg(unix)]
fn open_global(path: &Path) -> Result<(), String> {
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: loading libpython runs its initialisers, which only set up the library; the
    // interpreter starts when an FMU calls Py_Initialize. Its symbols are global from now on,
    // for the rest of the process. A binary loaded later that links another libpython itself
    // (DT_NEEDED) has its Py* references bound to this one, since the global scope is searched
    // first. So two FMUs that need two different Pythons cannot run in one process; the first
    // one's Python wins.
    let library = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }.map_err(|e| {
        match std::error::Error::source(&e) {
            Some(source) => format!("{e}: {source}"),
            None => e.to_string(),
        }
    })?;
    std::mem::forget(library);
    Ok(())
}

/// `LoadLibraryExW` of the Python DLL, never freed: the FMU's binary loaded after it
/// imports `pythonXY.dll` by name, which Windows resolves to the module already loaded.
#[cfg(windows)]
fn open_global(path: &Path) -> Result<(), String> {
    use libloading::os::windows::{Library, LOAD_WITH_ALTERED_SEARCH_PATH};
    // SAFETY: loading the Python DLL runs its initialisers, which only set up the
    // library; the interpreter starts when an FMU calls Py_Initialize.
    let library = unsafe { Library::load_with_flags(path, LOAD_WITH_ALTERED_SEARCH_PATH) }
        .map_err(|e| match std::error::Error::source(&e) {
            Some(source) => format!("{e}: {source}"),
            None => e.to_string(),
        })?;
    std::mem::forget(library);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_symbols_and_pythonfmu_layouts_are_recognised() {
        let tmp = tempfile::tempdir().unwrap();
        let glibc = "/c/binaries/linux64/Oscillator.so: undefined symbol: _Py_NoneStruct";
        let why = needed(glibc, tmp.path()).unwrap();
        assert!(why.contains("needs the Python C API (undefined symbol _Py_NoneStruct)"));
        assert!(needed("x.so: undefined symbol: PyFloat_AsDouble", tmp.path()).is_some());
        // Another undefined symbol, or another failure: not Python's business ...
        assert_eq!(
            needed("x.so: undefined symbol: cblas_dgemm", tmp.path()),
            None
        );
        assert_eq!(
            needed("libstdc++.so.6: cannot open shared object file", tmp.path()),
            None
        );
        // ... unless the FMU is PythonFMU's, whose binary gets its symbols so.
        std::fs::create_dir(tmp.path().join("resources")).unwrap();
        std::fs::write(tmp.path().join("resources/slavemodule.txt"), "M").unwrap();
        let why = needed("x.so: undefined symbol: _ZN5pybind", tmp.path()).unwrap();
        assert!(why.contains("exported by PythonFMU"), "{why}");
    }

    /// The messages of macOS's dyld and Windows' loader, as they name what is missing.
    #[test]
    fn dyld_and_windows_messages_are_read_too() {
        let tmp = tempfile::tempdir().unwrap();
        let dyld = "dlopen(/c/binaries/darwin64/Oscillator.dylib, 0x0006): symbol not found in flat namespace '__Py_NoneStruct'";
        assert_eq!(undefined_symbol(dyld), Some("_Py_NoneStruct"));
        let old =
            "dlopen(x.dylib, 6): Symbol not found: _PyFloat_AsDouble\n  Referenced from: x.dylib";
        assert_eq!(undefined_symbol(old), Some("PyFloat_AsDouble"));
        assert!(needed(dyld, tmp.path()).is_some());
        let windows =
            "LoadLibraryExW failed: The specified module could not be found. (os error 126)";
        assert_eq!(needed(windows, tmp.path()), None, "not PythonFMU's layout");
        std::fs::create_dir(tmp.path().join("resources")).unwrap();
        std::fs::write(tmp.path().join("resources/slavemodule.txt"), "M").unwrap();
        let why = needed(windows, tmp.path()).unwrap();
        assert!(why.contains("needs the Python DLL"), "{why}");
        let other = "LoadLibraryExW failed: %1 is not a valid Win32 application. (os error 193)";
        assert_eq!(needed(other, tmp.path()), None);
    }

    #[test]
    fn a_second_failure_says_whether_python_or_something_else_is_missing() {
        let python = LoadedPython {
            library: "/opt/py/lib/libpython3.11.so.1.0".into(),
            python: "/opt/py/bin/python3".into(),
            version: "3.11.7".into(),
        };
        let py = still_failing("x.so: undefined symbol: PyUnicode_AsUTF8", &python);
        assert!(
            py.contains("/opt/py/lib/libpython3.11.so.1.0 (Python 3.11.7")
                && py.contains("needs another Python, one that defines PyUnicode_AsUTF8"),
            "{py}"
        );
        let other = still_failing("x.so: undefined symbol: cblas_dgemm", &python);
        assert!(
            other.contains("cblas_dgemm is not Python's") && !other.contains("another Python"),
            "{other}"
        );
        let no_symbol = still_failing("libfoo.so.1: cannot open shared object file", &python);
        assert!(!no_symbol.contains("another"), "{no_symbol}");
    }

    #[test]
    fn libpython_is_looked_for_where_sysconfig_and_the_prefix_say() {
        let report = Report {
            executable: "/v/bin/python3".into(),
            version: "3.11.7".into(),
            major_minor: "3.11".into(),
            base_prefix: "/opt/py".into(),
            libdir: Some("/opt/py/lib".into()),
            instsoname: Some("libpython3.11.so.1.0".into()),
            ldlibrary: Some("libpython3.11.so".into()),
            shared: true,
            gil_disabled: false,
            debug: false,
            dll: None,
        };
        assert_eq!(
            candidates(&report),
            [
                PathBuf::from("/opt/py/lib/libpython3.11.so.1.0"),
                PathBuf::from("/opt/py/lib/libpython3.11.so"),
            ]
        );
        let debian = Report {
            base_prefix: "/usr".into(),
            libdir: Some("/usr/lib/x86_64-linux-gnu".into()),
            ldlibrary: Some("libpython3.11.a".into()),
            ..report
        };
        assert_eq!(
            candidates(&debian),
            [
                PathBuf::from("/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0"),
                PathBuf::from("/usr/lib/libpython3.11.so.1.0"),
            ]
        );
    }
}
