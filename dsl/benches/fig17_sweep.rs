//! The Fig. 17 sweep (`scenarios/overtaking/fig17_power.rhai`) run by the scenario
//! language on 1 thread and on all cores, interleaved. It is 2 gears x 40 powers, each
//! Engine + Driveline for 10 s at 1 ms: 80 x 10 000 steps. Printed: the sweep's wall
//! time (from `summary.json`), the whole script's, and the parallel speed-up. Goal:
//! under 1 s on 2 cores, speed-up >= 1.8.
//!
//! `cargo xtask bench` runs it (after packing the FMUs); `FIG17_SWEEP_REPS` overrides
//! the repetitions (default 5). Nothing is asserted: the figures are printed.

// A benchmark fails loudly on a broken setup.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::Path;

/// This process's CPU time (user + system) from /proc/self/stat, in seconds: on a
/// machine shared with other work the wall-clock speed-up depends on what else runs;
/// the CPU time shows whether running in parallel made the work itself cost more.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses): utime is the 12th.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Clock ticks are 100 per second on Linux (sysconf(_SC_CLK_TCK)).
    (ticks(11) + ticks(12)) / 100.0
}

use dsl::{run_script, Options, Verdict};

fn main() {
    let reps: usize = std::env::var("FIG17_SWEEP_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let script = root.join("scenarios/overtaking/fig17_power.rhai");
    let results = tempfile::tempdir().expect("a temporary folder");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let configs = [1, cores];
    let mut sweep: [Vec<f64>; 2] = Default::default();
    let mut whole: [Vec<f64>; 2] = Default::default();
    let mut cpu: [Vec<f64>; 2] = Default::default();
    for rep in 0..=reps {
        for (k, threads) in configs.iter().enumerate() {
            let options = Options {
                threads: Some(*threads),
                echo: false,
                ..Options::default()
            };
            let cpu_before = cpu_seconds();
            let outcome = run_script(
                &script,
                &results.path().join(format!("t{threads}")),
                &options,
            );
            let r = &outcome.report;
            if r.verdict() != Verdict::Pass {
                eprintln!(
                    "fig17_power.rhai did not pass:\n{}",
                    r.text(&outcome.results)
                );
                std::process::exit(2);
            }
            if rep > 0 {
                // The first round warms the FMU cache and the page cache.
                sweep[k].push(r.sweeps[0].seconds);
                whole[k].push(r.seconds);
                cpu[k].push(cpu_seconds() - cpu_before);
            }
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (s1, sn) = (median(sweep[0].clone()), median(sweep[1].clone()));
    let (w1, wn) = (median(whole[0].clone()), median(whole[1].clone()));
    let (c1, cn) = (median(cpu[0].clone()), median(cpu[1].clone()));
    println!(
        "Fig. 17 sweep: 80 points (2 gears x 40 powers), Engine + Driveline, 10 s at 1 ms each"
    );
    println!("median of {reps} repetitions, interleaved");
    println!(
        "  1 thread    sweep {s1:.3} s   script {w1:.3} s   CPU {c1:.2} s   ({:.2} us per system step)",
        s1 / 800_000.0 * 1e6
    );
    println!(
        "  {cores} threads   sweep {sn:.3} s   script {wn:.3} s   CPU {cn:.2} s   (goal: under 1 s on 2 cores)"
    );
    println!(
        "  parallel speed-up {:.2} on {cores} cores (goal >= 1.8 on 2)",
        s1 / sn
    );
    println!(
        "  CPU time on {cores} threads / on 1: {:.2} (1.00: running in parallel costs no extra work; the wall-clock speed-up then depends on the cores being free)",
        cn / c1
    );
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        let load: Vec<&str> = load.split_whitespace().take(3).collect();
        println!("  load average while measured: {}", load.join(" "));
    }
}
