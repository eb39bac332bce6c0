//! What the benches share: where the workspace's `target/` is, a recorder that costs
//! nothing, and the median of repetitions.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use runner::results::Recorder;

/// `target/` of the workspace (honours `CARGO_TARGET_DIR`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .parent()
                .expect("runner/ has a parent")
                .join("target")
        })
}

/// `target/fmu/Engine.fmu`, or exit with what to run first.
pub fn engine_fmu() -> PathBuf {
    let path = target_dir().join("fmu/Engine.fmu");
    if !path.is_file() {
        eprintln!(
            "{} is missing: run `cargo xtask pack` (or `cargo xtask bench`)",
            path.display()
        );
        std::process::exit(2);
    }
    path
}

/// Counts the rows and lets each one escape to the optimiser, as the other variants do with
/// their outputs. It is a recorder that costs nothing, so that the figure is the master's.
/// (Copying every row out with `copy_from_slice` instead costs measurably per step. A wide
/// `memcpy` load of values the FMU has just stored waits for those stores to commit, a cost
/// neither the direct nor the `Instance` variant pays. The last row is read from
/// `Simulation::row` instead.)
pub struct CountRows {
    pub rows: u64,
}

impl Recorder for CountRows {
    fn header(&mut self, _: &[String]) -> runner::Result<()> {
        Ok(())
    }
    fn row(&mut self, time: f64, values: &[f64]) -> runner::Result<()> {
        self.rows += 1;
        black_box((time, values));
        Ok(())
    }
}

/// Median, min and max.
pub fn stats(mut xs: Vec<f64>) -> (f64, f64, f64) {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    let median = if n % 2 == 1 {
        xs[n / 2]
    } else {
        (xs[n / 2 - 1] + xs[n / 2]) / 2.0
    };
    (median, xs[0], xs[n - 1])
}

/// The number of repetitions: `$name`, else `default` (at least 1).
pub fn repetitions(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
        .max(1)
}
