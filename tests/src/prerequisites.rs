//! Tests that need more than the README's prerequisites (Slurm, Chromium, Wine, the cross
//! toolchain) are never skipped in silence. Where what they need is missing, such a test
//! calls [`not_run`] and returns. It passes, says so on the terminal, and leaves a line in
//! `target/not-run/`. `cargo xtask test` lists those lines at the end with why and how to
//! make the test run. With `REQUIRE_ALL_TESTS=1` (CI sets it) it fails instead.

use std::io::Write;

use crate::target_dir;

/// The environment variable that turns every "not run" into a failure (the name
/// `cargo xtask test` reads too).
pub const REQUIRE_ALL: &str = "REQUIRE_ALL_TESTS";

/// Reports that `test` cannot run here: `why` names what is missing, `how` the
/// command that provides it. Panics if [`REQUIRE_ALL`] is `1`; the caller returns
/// otherwise.
pub fn not_run(test: &str, why: &str, how: &str) {
    let line = format!("{test}: {why}; to run it: {how}");
    if std::env::var(REQUIRE_ALL).is_ok_and(|v| v == "1") {
        panic!("{line}; {REQUIRE_ALL}=1 makes a test that cannot run a failure");
    }
    // libtest keeps what print! and eprint! write in a passing test to itself; a
    // write to the stream is shown at once.
    let _ = writeln!(std::io::stderr(), "not run: {line}");
    let dir = target_dir().join("not-run");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let file: String = test
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let path = dir.join(format!("{file}.txt"));
    std::fs::write(&path, format!("{line}\n"))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}
