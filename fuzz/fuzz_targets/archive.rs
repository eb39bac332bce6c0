//! An .fmu archive from any bytes, unpacked into a private cache: refused or
//! extracted, never a panic, and nothing lands outside the cache entry (no links, no
//! escaping names), nor more than the limits allow (compression bombs: here 64 MiB in
//! all and 1 000 entries, so that the fuzzer's bombs are refused quickly).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

struct Dirs {
    cache: PathBuf,
    input: PathBuf,
}

fn dirs() -> &'static Dirs {
    static DIRS: OnceLock<Dirs> = OnceLock::new();
    DIRS.get_or_init(|| {
        let keep = fuzz::scratch_dir("fuzz-archive-", &std::env::temp_dir());
        let cache = keep.join("cache");
        let input = keep.join("in.fmu");
        // SAFETY: set once, before any other thread of this process reads it.
        unsafe { std::env::set_var("FMU_RUNNER_CACHE", &cache) };
        Dirs { cache, input }
    })
}

fn check_inside(root: &Path, dir: &Path) {
    for entry in std::fs::read_dir(dir).expect("readable") {
        let path = entry.expect("entry").path();
        let meta = std::fs::symlink_metadata(&path).expect("metadata");
        assert!(
            !meta.file_type().is_symlink(),
            "a link was extracted: {}",
            path.display()
        );
        assert!(
            path.starts_with(root),
            "{} escaped {}",
            path.display(),
            root.display()
        );
        if meta.is_dir() {
            check_inside(root, &path);
        }
    }
}

/// The bytes of the files under `dir`.
fn size_of(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .expect("readable")
        .map(|e| {
            let path = e.expect("entry").path();
            let meta = std::fs::symlink_metadata(&path).expect("metadata");
            if meta.is_dir() {
                size_of(&path)
            } else {
                meta.len()
            }
        })
        .sum()
}

fuzz_target!(|data: &[u8]| {
    let d = dirs();
    std::fs::write(&d.input, data).expect("write the input");
    let limits = runner::fmu::UnpackLimits {
        entries: 1_000,
        entry_bytes: 16 << 20,
        total_bytes: 64 << 20,
    };
    if let Ok(dir) = runner::fmu::unpack_with(&d.input, &limits) {
        check_inside(&dir, &dir);
        assert!(
            size_of(&dir) <= limits.total_bytes,
            "unpacked beyond the limit"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
    // Nothing is left in the cache but the (removed) entry: no staging folders.
    let left: Vec<_> = std::fs::read_dir(&d.cache)
        .map(|r| r.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "left in the cache: {left:?}");
});
