//! What a shard costs against a sweep point, and what a merge of many shards costs
//! (`cargo bench -p e2e --bench shard_cost`, also in `cargo xtask bench`; figures in
//! BENCHMARKS.md).
//!
//! - process start: `runner --version`;
//! - FMU unpack from a cold cache: a one-step Florida run (Engine + Driveline) with an
//!   empty `$FMU_RUNNER_CACHE`, less the same run with a warm one;
//! - first step: the warm one-step run less the process start (script, instantiate,
//!   initialize, one step of each FMU);
//! - a sweep point: the Fig. 17 sweep on one thread, its wall time over its 80 points;
//! - the merge of 1 000 000 points in 1 000 shards, merged by `runner merge`: wall time and
//!   peak RSS from /usr/bin/time. The shard folders are synthetic: journals as a shard
//!   writes them, of a script whose function doubles its parameter.
//!
//! Each time is the median of `SHARD_COST_REPS` runs (default 11).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use e2e::fixtures::runner_exe;
use e2e::workspace_root;

fn reps() -> usize {
    std::env::var("SHARD_COST_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(11)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Wall seconds of `cmd`, which must succeed.
fn timed(cmd: &mut Command) -> f64 {
    let t = Instant::now();
    let out = cmd.output().expect("run");
    let s = t.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "{cmd:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    s
}

const ONE_STEP: &str = r#"import "overtaking" as ot;
import "florida" as fl;
let road = ot::two_way(ot::florida_set());
let sys = fl::vehicle(road, 4, fl::florida_engine());
sys.stop_time = sys.step_size;
report("s", sys.run().final("car.s"), "m");
"#;

fn main() {
    let exe = runner_exe();
    let tmp = tempfile::tempdir().expect("tempdir");
    let n = reps();

    let start = median(
        (0..n)
            .map(|_| timed(Command::new(&exe).arg("--version")))
            .collect(),
    );

    // The one-step script next to a copy of the scenario library.
    let dir = tmp.path().join("one");
    std::fs::create_dir_all(dir.join("lib")).unwrap();
    for m in ["florida.rhai", "overtaking.rhai"] {
        std::fs::copy(
            workspace_root().join("scenarios/lib").join(m),
            dir.join("lib").join(m),
        )
        .unwrap();
    }
    std::fs::write(dir.join("one.rhai"), ONE_STEP).unwrap();
    let one = |cache: &Path| {
        let mut cmd = Command::new(&exe);
        cmd.arg("run")
            .arg(dir.join("one.rhai"))
            .arg("--results")
            .arg(tmp.path().join("one-results"))
            .env("FMU_RUNNER_CACHE", cache);
        timed(&mut cmd)
    };
    let cold = median(
        (0..n)
            .map(|i| one(&tmp.path().join(format!("cold-cache-{i}"))))
            .collect(),
    );
    let warm_cache = tmp.path().join("warm-cache");
    one(&warm_cache);
    let warm = median((0..n).map(|_| one(&warm_cache)).collect());

    // A sweep point: Fig. 17 on one thread.
    let results = tmp.path().join("fig17");
    let mut points = Vec::new();
    for _ in 0..n.min(5) {
        let mut cmd = Command::new(&exe);
        cmd.current_dir(workspace_root())
            .args([
                "run",
                "scenarios/overtaking/fig17_power.rhai",
                "--threads",
                "1",
                "--results",
            ])
            .arg(&results)
            .env("FMU_RUNNER_CACHE", &warm_cache);
        timed(&mut cmd);
        let timing: serde_json::Value =
            serde_json::from_slice(&std::fs::read(results.join("timing.json")).unwrap()).unwrap();
        points.push(timing["sweeps"]["fig17_power"].as_f64().unwrap() / 80.0);
    }
    let point = median(points);
    let overhead = cold;
    println!("shard cost (median of {n}):");
    println!(
        "  process start (runner --version)       {:8.1} ms",
        start * 1e3
    );
    println!(
        "  FMU unpack, cold cache (Engine+Driveline) {:5.1} ms",
        (cold - warm) * 1e3
    );
    println!(
        "  first step (script, instantiate, 1 step) {:6.1} ms",
        (warm - start) * 1e3
    );
    println!(
        "  a new shard in all (cold one-step run)  {:7.1} ms",
        overhead * 1e3
    );
    println!(
        "  a Fig. 17 sweep point (1 thread)        {:7.1} ms",
        point * 1e3
    );
    println!(
        "  overhead = work at {:.1} points a shard (below that, overhead dominates)",
        overhead / point
    );

    // 10 000 points also run whole on one machine: what the merge holds against it.
    merge_bench(&exe, tmp.path(), &warm_cache, 10_000, 100, true);
    merge_bench(&exe, tmp.path(), &warm_cache, 1_000_000, 1_000, false);
}

/// `/usr/bin/time` of `runner ARGS`: its last line of stderr (wall time, peak RSS)
/// and its stdout.
fn measured(exe: &Path, args: &mut dyn FnMut(&mut Command), cache: &Path) -> (String, String) {
    let mut cmd = Command::new("/usr/bin/time");
    cmd.args(["-f", "%e s %M KiB"])
        .arg(exe)
        .env("FMU_RUNNER_CACHE", cache);
    args(&mut cmd);
    let out = cmd
        .output()
        .expect("/usr/bin/time (Debian: apt-get install time)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{cmd:?} failed:\n{stdout}\n{stderr}");
    assert!(stdout.contains("verdict: PASS"), "{stdout}");
    (
        stderr.lines().last().unwrap_or_default().to_string(),
        stdout,
    )
}

/// POINTS points in SHARDS shards of a doubling script, merged (and run whole).
fn merge_bench(exe: &Path, tmp: &Path, cache: &Path, points: usize, shards: usize, whole: bool) {
    #[allow(non_snake_case)]
    let (POINTS, SHARDS) = (points, shards);
    let dir = tmp.join(format!("big-{POINTS}"));
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("big.rhai");
    std::fs::write(
        &script,
        format!(
            "let rows = sweep(\"big\", grid(#{{ x: linspace(0.0, 1.0, {POINTS}) }}), |p| #{{ y: 2.0 * p.x }});\n\
             let ys = column(rows, \"y\");\n\
             report(\"last\", ys[ys.len() - 1], \"1\");\n\
             check(\"every point\", rows.len() == {POINTS});\n"
        ),
    )
    .unwrap();
    // Shard 0 for real: its manifest and records are the pattern of the others.
    let shard0 = dir.join("shard-0");
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg(&script)
        .arg("--shard")
        .arg(format!("0/{SHARDS}"))
        .arg("--results")
        .arg(&shard0)
        .env("FMU_RUNNER_CACHE", cache);
    timed(&mut cmd);
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(shard0.join("manifest.json")).unwrap()).unwrap();
    let mut hash = String::new();
    dsl::journal::read(&shard0.join("sweeps/big"), |h, _| {
        hash.clone_from(&h.script_hash)
    })
    .unwrap();
    let header = dsl::journal::Header::new("big", &hash, POINTS);
    // The points as linspace makes them (the last exactly 1).
    let step = 1.0 / (POINTS - 1) as f64;
    let generated = Instant::now();
    for k in 1..SHARDS {
        let d = dir.join(format!("shard-{k}"));
        let records = d.join("sweeps/big");
        std::fs::create_dir_all(&records).unwrap();
        std::fs::write(d.join(".runner-results"), b"made by the shard_cost bench\n").unwrap();
        let mut m = manifest.clone();
        m["shard"]["index"] = k.into();
        std::fs::write(
            d.join("manifest.json"),
            serde_json::to_vec_pretty(&m).unwrap(),
        )
        .unwrap();
        let lines: Vec<Vec<u8>> = (k..POINTS)
            .step_by(SHARDS)
            .map(|i| {
                let x = if i == POINTS - 1 {
                    1.0
                } else {
                    i as f64 * step
                };
                let point = serde_json::json!({ "x": x });
                let y = serde_json::json!({ "y": 2.0 * x });
                let outcome = dsl::records::Outcome::new(Ok(y), 0.0);
                serde_json::to_vec(&dsl::PointRecord::new(i, point, outcome)).unwrap()
            })
            .collect();
        dsl::journal::write_whole(
            &records.join("000001.journal"),
            &header,
            lines.iter().map(Vec::as_slice),
        )
        .unwrap();
    }
    let generated = generated.elapsed().as_secs_f64();
    let (merge, _) = measured(
        exe,
        &mut |c| {
            c.arg("merge")
                .args((0..SHARDS).map(|k| dir.join(format!("shard-{k}"))))
                .arg("--results")
                .arg(dir.join("merged"));
        },
        cache,
    );
    println!("{POINTS} points in {SHARDS} shards (records generated in {generated:.1} s):");
    println!("  runner merge:        {merge} (wall time, peak RSS)");
    if whole {
        let (run, _) = measured(
            exe,
            &mut |c| {
                c.arg("run")
                    .arg(&script)
                    .arg("--results")
                    .arg(dir.join("whole"));
            },
            cache,
        );
        println!("  runner run, whole:   {run}");
    }
}
