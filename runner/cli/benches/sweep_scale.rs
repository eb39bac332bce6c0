//! What sweeps cost at scale, through the scenario language. Its sweep points run in
//! worker processes (the `runner` of this build, as `runner run` does) and in threads
//! of one process (`--in-process`):
//!
//! - isolation: the Fig. 17 sweep's wall time both ways (2 gears x 40 powers, Engine +
//!   Driveline for 10 s at 1 ms), median of the repetitions, interleaved;
//! - memory per point: the peak resident memory (VmHWM) of the process running the script.
//!   It is taken after a sweep of 1 000 points (Engine alone for 0.1 s each), after nine
//!   more (10 000 points computed), and after one of 10 000 points. Also the largest
//!   worker's peak, and the file descriptors and the FMU binaries mapped before and after
//!   (every file and library handle closed).
//!
//! Each mode of the memory figures runs in a process of its own (this bench again),
//! so that one mode's peak is not the other's. `cargo xtask bench` runs it (after
//! packing the FMUs); `SWEEP_SCALE_REPS` overrides the repetitions of Fig. 17
//! (default 5). Nothing is asserted: the figures are printed.

// A benchmark fails loudly on a broken setup.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

use dsl::{run_script, Isolation, Options, Runner, Verdict};
use runner::process::{open_files, peak_rss_kib};

fn isolation(workers: bool) -> Isolation {
    if workers {
        Isolation::Workers(Runner {
            program: PathBuf::from(env!("CARGO_BIN_EXE_runner")),
            args: vec![
                "--max-operations".into(),
                dsl::limits::MAX_OPERATIONS.to_string().into(),
            ],
            timeout: None,
        })
    } else {
        Isolation::InProcess
    }
}

fn options(workers: bool) -> Options {
    Options {
        threads: None,
        echo: false,
        isolation: isolation(workers),
        ..Options::default()
    }
}

/// Runs `script`, which must pass; returns the wall time of its first sweep.
fn run(script: &Path, results: &Path, workers: bool) -> f64 {
    let outcome = run_script(script, results, &options(workers));
    let r = &outcome.report;
    if r.verdict() != Verdict::Pass {
        eprintln!("{} did not pass:\n{}", script.display(), r.text(results));
        std::process::exit(2);
    }
    r.sweeps[0].seconds
}

/// The peak resident memory of the largest child process this one has waited for
/// (the largest worker), in KiB.
fn largest_child_kib() -> i64 {
    // SAFETY: getrusage writes into the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: as above; RUSAGE_CHILDREN is a valid `who`.
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    usage.ru_maxrss
}

/// The FMU binaries mapped into this process (lines of /proc/self/maps naming a
/// `binaries/` folder of the cache).
fn fmu_binaries_mapped() -> usize {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap_or_default();
    let mut names: Vec<&str> = maps
        .lines()
        .filter_map(|l| l.split_whitespace().nth(5))
        .filter(|p| p.contains("/binaries/"))
        .collect();
    names.sort();
    names.dedup();
    names.len()
}

/// The memory figures of one mode, in this process.
fn memory(workers: bool) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let kib = |k: u64| k as f64 / 1024.0;
    let fds_before = open_files().unwrap_or(0);
    let rss_before = peak_rss_kib(std::process::id()).unwrap_or(0);
    let mut line = format!(
        "{}: at the start VmHWM {:6.1} MiB, {fds_before} fds",
        if workers { "workers" } else { "in-process" },
        kib(rss_before)
    );
    // A sweep of 1 000 points, then nine more: 10 000 points computed, 1 000 held at a time, so
    // a leak per point computed shows here. Then one of 10 000: 10 000 held, the rows, records
    // and points a sweep keeps until the script is done with them.
    let stages = [
        (1_000, 1, "1 sweep of 1 000"),
        (1_000, 9, "9 more of 1 000"),
        (10_000, 1, "1 of 10 000"),
    ];
    for (k, (points, times, what)) in stages.into_iter().enumerate() {
        let script = dir.path().join(format!("memory{points}.rhai"));
        std::fs::write(
            &script,
            format!(
                r#"let sys = system();
sys.add("e", "Engine");
sys.stop_time = 0.1;
let rows = sweep("memory", grid(#{{ P_emax: linspace(40e3, 80e3, {points}) }}), |p| {{
    #{{ n: sys.run(#{{ P_emax: p.P_emax }}).final("n") }}
}});
check("every point ran", rows.all(|r| r.ok));
"#
            ),
        )
        .unwrap();
        let mut seconds = 0.0;
        for i in 0..times {
            seconds += run(&script, &dir.path().join(format!("r{k}-{i}")), workers);
        }
        let rss = peak_rss_kib(std::process::id()).unwrap_or(0);
        line.push_str(&format!(
            "\n  after {what:<16} ({seconds:5.1} s): VmHWM {:6.1} MiB, {} fds, {} FMU binaries mapped",
            kib(rss),
            open_files().unwrap_or(0),
            fmu_binaries_mapped()
        ));
        if workers {
            line.push_str(&format!(
                "; largest worker so far {:.1} MiB",
                largest_child_kib() as f64 / 1024.0
            ));
        }
    }
    println!("{line}");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(mode) = args
        .iter()
        .position(|a| a == "--memory")
        .and_then(|i| args.get(i + 1))
    {
        memory(mode == "workers");
        return;
    }
    let reps: usize = std::env::var("SWEEP_SCALE_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let script = root.join("scenarios/overtaking/fig17_power.rhai");
    let results = tempfile::tempdir().expect("a temporary folder");
    let mut times: [Vec<f64>; 2] = Default::default();
    for rep in 0..=reps {
        for (k, workers) in [false, true].into_iter().enumerate() {
            let t = run(
                &script,
                &results.path().join(format!("w{workers}")),
                workers,
            );
            // The first round warms the FMU cache and the page cache.
            if rep > 0 {
                times[k].push(t);
            }
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (threads, workers) = (median(times[0].clone()), median(times[1].clone()));
    println!("Fig. 17 sweep (80 points) on {cores} cores, median of {reps}, interleaved:");
    println!(
        "  in-process {threads:.3} s   workers {workers:.3} s   ratio {:.2}",
        workers / threads
    );
    println!("memory per point (Engine alone, 0.1 s at its default step, per point):");
    let exe = std::env::current_exe().unwrap();
    for mode in ["in-process", "workers"] {
        let status = Command::new(&exe)
            .args(["--memory", mode])
            .status()
            .unwrap();
        assert!(status.success(), "the memory run of {mode} failed");
    }
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        let load: Vec<&str> = load.split_whitespace().take(3).collect();
        println!("  load average while measured: {}", load.join(" "));
    }
}
