//! What the fuzz targets share: scratch folders that do not outlive the fuzzer.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Every scratch folder made in this process, removed when it exits.
static SCRATCH: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

extern "C" fn remove_scratch() {
    if let Ok(dirs) = SCRATCH.lock() {
        for dir in dirs.iter() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

/// A new folder under `base`, named `prefix` and a random suffix, removed when the
/// process exits. A `static` is never dropped, so a `TempDir` kept in one would leave
/// its folder behind on every run; libFuzzer ends a run with `exit`, which runs the
/// `atexit` handlers. A crash (`_Exit` from the signal handler) keeps the folder for
/// the post-mortem.
pub fn scratch_dir(prefix: &str, base: &Path) -> PathBuf {
    let dir = tempfile::Builder::new()
        .prefix(prefix)
        .tempdir_in(base)
        .expect("a temporary folder")
        .keep();
    let mut dirs = SCRATCH.lock().expect("the scratch list");
    if dirs.is_empty() {
        // SAFETY: `remove_scratch` is an `extern "C" fn()` that does not unwind (it
        // ignores every error), as `atexit` requires.
        let registered = unsafe { libc::atexit(remove_scratch) };
        assert_eq!(registered, 0, "atexit");
    }
    dirs.push(dir.clone());
    dir
}
