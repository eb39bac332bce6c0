//! What a sweep's bookkeeping costs per point: the trivial function `|p| #{ y: p.x * 2.0 }`
//! over 10^4, 10^5 and 10^6 points. It runs by `runner run` in worker processes and
//! `--in-process`, each under `/usr/bin/time`. The reference is the same script without the
//! sweep (its points made, the same rows made by `map`), which is what the script itself
//! costs:
//!
//! - µs a point: (wall time of the sweep's run − the script alone's) / points. Also the
//!   same of the CPU time (user and system, the workers' included), which the load of a
//!   shared machine does not inflate;
//! - peak RSS of the largest process, and that of the script alone. That is
//!   `/usr/bin/time`'s %M of the supervisor or a worker, each of which holds the script's
//!   points;
//! - bytes a point on disk: the records' files / points, as their lengths add up and as the
//!   file system allocates them (blocks: a file takes 4 KiB at least);
//! - syncs: the `fdatasync`/`fsync` calls of the run (`strace -c -f`, up to 10^5 points,
//!   where strace is installed).
//!
//! `SWEEP_COST_POINTS` (default `10000,100000,1000000`) sets the sizes;
//! `SWEEP_COST_RUNNER` measures another `runner` (an older build, for the figures
//! before a change). `cargo bench -p e2e --bench sweep_cost`; nothing is asserted.

use std::path::{Path, PathBuf};
use std::process::Command;

use e2e::fixtures::runner_exe;

/// Wall seconds, CPU seconds (user and system, of the runner and its workers) and
/// peak RSS (MiB) of `runner ARGS` under /usr/bin/time; the run must pass.
fn timed(runner: &Path, args: &[&str], results: &Path) -> (f64, f64, f64) {
    let out = Command::new("/usr/bin/time")
        .args(["-f", "%e %U %S %M"])
        .arg(runner)
        .args(args)
        .arg("--results")
        .arg(results)
        .output()
        .expect("/usr/bin/time (Debian: apt-get install time)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stdout.contains("verdict: PASS"),
        "{args:?}:\n{stdout}\n{stderr}"
    );
    let last = stderr.lines().last().unwrap_or_default();
    let mut words = last.split_whitespace();
    let mut next = || -> f64 {
        words
            .next()
            .and_then(|w| w.parse().ok())
            .unwrap_or(f64::NAN)
    };
    let (seconds, user, system, kib) = (next(), next(), next(), next());
    (seconds, user + system, kib / 1024.0)
}

/// The `fdatasync` and `fsync` calls of `runner ARGS` and its workers, by strace;
/// `None` without strace.
fn syncs(runner: &Path, args: &[&str], results: &Path) -> Option<u64> {
    let log = results.with_extension("strace");
    let status = Command::new("strace")
        .args(["-c", "-f", "-o"])
        .arg(&log)
        .arg(runner)
        .args(args)
        .arg("--results")
        .arg(results)
        .output()
        .ok()?;
    if !status.status.success() {
        return None;
    }
    let text = std::fs::read_to_string(&log).ok()?;
    Some(
        text.lines()
            .filter(|l| l.ends_with(" fdatasync") || l.ends_with(" fsync"))
            .filter_map(|l| l.split_whitespace().nth(3)?.parse::<u64>().ok())
            .sum(),
    )
}

/// The bytes of the files under `dir`: their lengths, and the blocks allocated.
fn bytes(dir: &Path) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (0, 0);
    };
    entries
        .flatten()
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                bytes(&p)
            } else {
                e.metadata().map_or((0, 0), |m| (m.len(), m.blocks() * 512))
            }
        })
        .fold((0, 0), |(a, b), (c, d)| (a + c, b + d))
}

fn main() {
    let runner: PathBuf =
        std::env::var_os("SWEEP_COST_RUNNER").map_or_else(runner_exe, PathBuf::from);
    let sizes: Vec<usize> = std::env::var("SWEEP_COST_POINTS")
        .unwrap_or_else(|_| "10000,100000,1000000".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let tmp = tempfile::tempdir().expect("tempdir");
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at the start: {}", load.trim());
    }
    println!("runner: {}", runner.display());
    println!(
        "{:>9} {:>11} {:>8} {:>8} {:>8} {:>7} {:>9} {:>9} {:>9} {:>8} {:>9} {:>6}",
        "points",
        "mode",
        "wall s",
        "alone s",
        "µs/pt",
        "CPU s",
        "CPU µs/pt",
        "RSS MiB",
        "alone MiB",
        "B/pt",
        "disk B/pt",
        "syncs"
    );
    for &n in &sizes {
        let script = tmp.path().join(format!("sweep{n}.rhai"));
        std::fs::write(
            &script,
            format!(
                "let rows = sweep(\"t\", grid(#{{ x: linspace(0.0, 1.0, {n}) }}), |p| #{{ y: p.x * 2.0 }});\n\
                 check(\"every point\", rows.len() == {n} && rows[{n} - 1].y == 2.0);\n"
            ),
        )
        .unwrap();
        // The same points and rows without a sweep: what the script costs by itself.
        let alone = tmp.path().join(format!("alone{n}.rhai"));
        std::fs::write(
            &alone,
            format!(
                "let rows = grid(#{{ x: linspace(0.0, 1.0, {n}) }}).map(|p| #{{ x: p.x, y: p.x * 2.0, ok: true }});\n\
                 check(\"every point\", rows.len() == {n} && rows[{n} - 1].y == 2.0);\n"
            ),
        )
        .unwrap();
        let alone = alone.to_str().unwrap();
        let (alone_s, alone_cpu, alone_mib) =
            timed(&runner, &["run", alone], &tmp.path().join("alone"));
        for mode in ["workers", "in-process"] {
            let mut args = vec!["run", script.to_str().unwrap()];
            if mode == "in-process" {
                args.push("--in-process");
            }
            let results = tmp.path().join(format!("r{n}-{mode}"));
            let (s, cpu, mib) = timed(&runner, &args, &results);
            let disk = bytes(&results.join("sweeps"));
            let synced = if n <= 100_000 {
                syncs(&runner, &args, &tmp.path().join(format!("s{n}-{mode}")))
            } else {
                None
            };
            println!(
                "{n:>9} {mode:>11} {s:>8.2} {alone_s:>8.2} {:>8.2} {cpu:>7.2} {:>9.2} {mib:>9.1} {alone_mib:>9.1} {:>8.1} {:>9.1} {:>6}",
                (s - alone_s) / n as f64 * 1e6,
                (cpu - alone_cpu) / n as f64 * 1e6,
                disk.0 as f64 / n as f64,
                disk.1 as f64 / n as f64,
                synced.map_or("-".to_string(), |c| c.to_string())
            );
            let _ = std::fs::remove_dir_all(&results);
        }
    }
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at the end: {}", load.trim());
    }
}
