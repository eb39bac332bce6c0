//! Opening an FMU's shared library, and copying the strings it returns, the same way
//! for every FMI version.

use std::ffi::{c_char, CStr};
use std::path::Path;

use crate::error::{Error, Result};

/// Opens the shared library at `path`; an error names it and says why the loader
/// refused it. Loading runs the library's initialisers: an FMU is trusted code.
pub(crate) fn open(path: &Path) -> Result<libloading::Library> {
    dlopen(path).map_err(|e| Error::Load {
        library: path.to_path_buf(),
        // libloading puts dlerror()'s text, the useful part, in the source.
        reason: match std::error::Error::source(&e) {
            Some(source) => format!("{e}: {source}"),
            None => e.to_string(),
        },
    })
}

/// `dlopen(path, RTLD_NOW | RTLD_LOCAL)`, as Python's ctypes (and so FMPy) opens FMU
/// binaries. With libloading's default `RTLD_LAZY` a function that nothing provides would
/// load fine, and end the process ("symbol lookup error") when first called. `RTLD_LOCAL`
/// keeps one FMU's symbols from serving another's.
#[cfg(unix)]
fn dlopen(path: &Path) -> Result<libloading::Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: loading native code is inherently trusting it (see `open`).
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
}

/// `LoadLibraryExW` of the absolute path, its dependencies looked for in the DLL's own folder
/// (`binaries/win64`, where an FMU ships them) and the system's. That is how Python's ctypes
/// (and so FMPy) loads FMU binaries since Python 3.8: not on `PATH` nor in the current
/// folder.
#[cfg(windows)]
fn dlopen(path: &Path) -> Result<libloading::Library, libloading::Error> {
    use libloading::os::windows::{
        Library, LOAD_LIBRARY_SEARCH_DEFAULT_DIRS, LOAD_LIBRARY_SEARCH_DLL_LOAD_DIR,
    };
    // The DLL's folder is searched only for an absolute path.
    let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let flags = LOAD_LIBRARY_SEARCH_DLL_LOAD_DIR | LOAD_LIBRARY_SEARCH_DEFAULT_DIRS;
    // SAFETY: loading native code is inherently trusting it (see `open`).
    unsafe { Library::load_with_flags(path, flags) }.map(Into::into)
}

/// Copies the strings an FMU returned (NULL as empty).
pub(crate) fn copy_strings(ptrs: &[*const c_char]) -> Vec<String> {
    ptrs.iter()
        .map(|&p| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        })
        .collect()
}
