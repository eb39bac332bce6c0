//! Run time and FMU state size of the Crash FMU's barrier impact (mode 1, the default
//! parameters: 1000 kg at 13.42 m/s) against its largest RK4 step `h_max`.
//!
//! Each case builds the model through the export kit's instance code (`fmu_export::Direct`,
//! the same state machine as the C ABI). It steps it in communication steps of 1 ms for the
//! case's duration. It prints the wall time of the stepping loop and the size of the
//! serialised FMU state at the end. Nothing is asserted: speed is measured here, never in
//! tests.
//!
//! `cargo bench -p crash --bench h_max` runs the default cases; `CRASH_BENCH_CASES`
//! overrides them as a comma-separated list of `h_max:duration` in seconds, e.g.
//! `CRASH_BENCH_CASES=1e-6:0.05,1e-7:0.001`. A case whose parameters the FMU refuses
//! prints the refusal.

// A benchmark binary: a failed set-up should stop it loudly, not be handled.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use crash::{Crash, H_MAX, MODE};
use fmu_export::Direct;
use std::time::Instant;

/// The default cases: the whole impact (0.3 s, until well after the structure has
/// left the barrier) at the FMU's default step and at ten and a hundred times finer.
const DEFAULT_CASES: &str = "1e-4:0.3,1e-5:0.3,1e-6:0.3";

/// The communication step of every case.
const STEP: f64 = 1e-3;

fn main() {
    let cases = std::env::var("CRASH_BENCH_CASES").unwrap_or_else(|_| DEFAULT_CASES.into());
    println!("Crash mode 1 (defaults), communication steps of {STEP} s:");
    for case in cases.split(',') {
        let (h_max, duration) = case
            .split_once(':')
            .map(|(h, d)| {
                (
                    h.trim().parse::<f64>().unwrap(),
                    d.trim().parse::<f64>().unwrap(),
                )
            })
            .unwrap_or_else(|| panic!("case {case:?} is not h_max:duration"));
        let mut fmu = match Direct::<Crash>::build(&[(MODE, 1.0), (H_MAX, h_max)], &[], None) {
            Ok(fmu) => fmu,
            Err(e) => {
                println!("  h_max = {h_max:e} s: refused: {e}");
                continue;
            }
        };
        let steps = (duration / STEP).round() as usize;
        let start = Instant::now();
        for _ in 0..steps {
            fmu.step(STEP).unwrap();
        }
        let seconds = start.elapsed().as_secs_f64();
        let bytes = fmu.serialize().unwrap().len();
        println!(
            "  h_max = {h_max:e} s, {:.0} ms of impact: {seconds:.3} s, FMU state {bytes} bytes",
            duration * 1e3
        );
    }
}
