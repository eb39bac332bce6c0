//! The runner built for Windows (`runner.exe`, tests/src/windows.rs) run under Wine
//! against the Linux runner, on the same FMU archives (their `win64` and `linux64`
//! binaries, built from the same Rust):
//!
//! - `runner.exe simulate` of each of our four FMUs writes the CSV the Linux runner writes.
//!   Where the two differ, they differ within the bound of tests/windows.rs: 1e-12 of each
//!   column's largest magnitude, or of 1. That covers the C libraries' transcendental
//!   functions, glibc's and Wine's, each faithfully rounded. The test prints how many
//!   numbers differ at all. The FMUs land in the cache under
//!   `%LOCALAPPDATA%\fmu-runner\<sha256>` (the Wine prefix's), the SHA-256 of each archive
//!   computed here.
//! - a path of more than 260 characters with spaces and non-ASCII letters, for the FMU, its
//!   input CSV (written with CRLF line ends) and the result. It gives the same CSV as the
//!   Linux runner's with the same input written with LF.
//! - `runner.exe run scenarios/overtaking/fig17_power.rhai` writes the same `summary.json`
//!   as the Linux runner, but for the script's path; numbers compared under the same bound.
//!   Its sweep runs in worker processes that answer on a standard output taken from the
//!   FMU's.
//! - `Misbehave.fmu` with a `win64` DLL, each case with the rows before it: a write through
//!   NULL is reported as an access violation (0xC0000005) with the last good time.
//!   `abort()` is reported as such (exit code 3, the C runtime's), and an endless loop ends
//!   at `--timeout`. In a sweep the crashing and the hanging point fail alone and the
//!   others finish.
//! - the cache's locks (LockFileEx on `<entry>.lock`): `runner cache clean` keeps the
//!   entry that a running simulation has loaded and removes the idle one.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use e2e::fixtures::{lag, runner_cmd};
use e2e::prerequisites::not_run;
use e2e::scenario::output_within;
use e2e::which;
use e2e::windows::{misbehave_fmu_windows, runner_windows, wine_command, wine_path, zig_python};
use e2e::{packed_fmus, target_dir, workspace_root};
use sha2::{Digest, Sha256};

/// The bound of tests/windows.rs, for the same reason (see there).
const BOUND: f64 = 1e-12;

/// How long one run under Wine may take: the Fig. 17 sweep is the longest.
const LIMIT: Duration = Duration::from_secs(300);

/// Wine and `runner.exe`, or the test says why it cannot run.
struct Wine {
    wine: PathBuf,
    exe: PathBuf,
}

impl Wine {
    fn find(test: &str) -> Option<Wine> {
        let Some(wine) = which("wine").or_else(|| which("wine64")) else {
            not_run(
                test,
                "no Wine here",
                "`sudo apt-get install wine64`, then `cargo xtask test`",
            );
            return None;
        };
        if !zig_python().is_file() {
            not_run(
                test,
                "no cross toolchain (target/cross-venv), which builds runner.exe",
                "`cargo xtask pack` (it installs it), then `cargo xtask test`",
            );
            return None;
        }
        let fmus = packed_fmus();
        if let Some(fmu) = fmus.iter().find(|f| !has_entry(f, "binaries/win64/")) {
            not_run(
                test,
                &format!("{} carries no win64 binary", fmu.display()),
                "`cargo xtask pack` (all platforms), then `cargo xtask test`",
            );
            return None;
        }
        Some(Wine {
            wine,
            exe: runner_windows().join("runner.exe"),
        })
    }

    /// `runner.exe ARGS` under Wine, with `env` set (paths in it as Windows sees them).
    fn run(&self, args: &[OsString], env: &[(&str, String)]) -> Output {
        let mut cmd = wine_command(&self.wine, &self.exe);
        cmd.args(args);
        for (name, value) in env {
            cmd.env(name, value);
        }
        output_within(&mut cmd, LIMIT)
    }
}

fn has_entry(fmu: &Path, prefix: &str) -> bool {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    (0..zip.len()).any(|i| zip.by_index(i).unwrap().name().unwrap().starts_with(prefix))
}

/// A path as an argument for `runner.exe`.
fn win(path: &Path) -> OsString {
    wine_path(path).into()
}

fn args(list: &[&str]) -> Vec<OsString> {
    list.iter().map(OsString::from).collect()
}

fn text(out: &[u8]) -> String {
    String::from_utf8_lossy(out).into_owned()
}

fn succeeded(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// The Linux runner's `simulate FMU --output OUT EXTRA`.
fn simulate_linux(fmu: &Path, out: &Path, extra: &[&str]) {
    let mut cmd = runner_cmd();
    cmd.arg("simulate")
        .arg(fmu)
        .arg("--output")
        .arg(out)
        .args(extra);
    succeeded("the Linux runner", &output_within(&mut cmd, LIMIT));
}

/// Compares two result CSVs: the same header and times, the values within
/// [`BOUND`]; returns how many values differ at all, and of how many.
fn same_csv(what: &str, linux: &str, windows: &str) -> (usize, usize) {
    let (lh, lrows) = linux.split_once('\n').unwrap();
    let (wh, wrows) = windows.split_once('\n').unwrap();
    assert_eq!(lh, wh, "{what}: the header");
    let parse = |rows: &str| -> Vec<Vec<f64>> {
        rows.lines()
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect()
    };
    let (l, w) = (parse(lrows), parse(wrows));
    assert_eq!(l.len(), w.len(), "{what}: rows");
    let columns = l[0].len();
    let mut differ = 0;
    for j in 0..columns {
        let scale = l.iter().map(|r| r[j].abs()).fold(1.0, f64::max);
        for (k, (a, b)) in l.iter().zip(&w).enumerate() {
            if j == 0 {
                assert_eq!(
                    a[0].to_bits(),
                    b[0].to_bits(),
                    "{what}: the time of row {k}"
                );
            }
            differ += usize::from(a[j].to_bits() != b[j].to_bits());
            assert!(
                (a[j] - b[j]).abs() <= BOUND * scale,
                "{what}: column {j}, row {k}: Linux {} against Windows {} (bound {BOUND} of {scale})",
                a[j],
                b[j]
            );
        }
    }
    (differ, l.len() * columns)
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn runner_exe_simulates_each_fmu_as_the_linux_runner_does() {
    const TEST: &str = "runner.exe simulate under Wine (tests/runner_windows.rs)";
    let Some(wine) = Wine::find(TEST) else {
        return;
    };
    let started = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    for fmu in packed_fmus() {
        let id = fmu.file_stem().unwrap().to_string_lossy().into_owned();
        let (l, w) = (
            tmp.path().join(format!("{id}-linux.csv")),
            tmp.path().join(format!("{id}-windows.csv")),
        );
        simulate_linux(&fmu, &l, &[]);
        // The default cache: %LOCALAPPDATA%\fmu-runner of the Wine prefix's user.
        let out = wine.run(
            &["simulate".into(), win(&fmu), "--output".into(), win(&w)],
            &[],
        );
        succeeded(&format!("runner.exe simulate {id}"), &out);
        let (linux, windows) = (
            std::fs::read_to_string(&l).unwrap(),
            std::fs::read_to_string(&w).unwrap(),
        );
        let (differ, of) = same_csv(&id, &linux, &windows);
        println!(
            "{id}: {} rows; {} ({differ} of {of} numbers not bit-identical, bound {BOUND})",
            linux.lines().count() - 1,
            if linux == windows {
                "byte for byte the Linux runner's CSV"
            } else {
                "the Linux runner's CSV within the bound"
            }
        );
        let hash = sha256_hex(&std::fs::read(&fmu).unwrap());
        let users = target_dir().join("wine-prefix/drive_c/users");
        let cached = std::fs::read_dir(&users)
            .unwrap()
            .flatten()
            .map(|u| u.path().join("AppData/Local/fmu-runner").join(&hash))
            .find(|p| p.join("modelDescription.xml").is_file());
        assert!(
            cached.is_some(),
            "{id}: no cache entry {hash} under {}/*/AppData/Local/fmu-runner",
            users.display()
        );
    }
    println!("under Wine: {:.1} s", started.elapsed().as_secs_f64());
}

#[test]
fn long_paths_with_spaces_and_non_ascii_names_and_a_crlf_input() {
    const TEST: &str = "runner.exe with long, spaced, non-ASCII paths (tests/runner_windows.rs)";
    let Some(wine) = Wine::find(TEST) else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut dir = tmp.path().join("with spaces").join("Übergänge ünd Ωmega");
    while wine_path(&dir).chars().count() < 280 {
        dir = dir.join("a folder with a long name, to pass MAX_PATH");
    }
    std::fs::create_dir_all(&dir).unwrap();
    let fmu = dir.join("Engine (Kopie) Ω.fmu");
    std::fs::copy(e2e::fmu("Engine"), &fmu).unwrap();
    // A throttle ramp: the same rows, with CRLF and with LF line ends.
    let rows = ["time,throttle", "0,0.1", "2,0.9", "5,0.5", "10,0.5"];
    let (crlf, lf) = (dir.join("gas pedal ü.csv"), tmp.path().join("input.csv"));
    std::fs::write(&crlf, rows.join("\r\n") + "\r\n").unwrap();
    std::fs::write(&lf, rows.join("\n") + "\n").unwrap();
    let (w, l) = (dir.join("résultat.csv"), tmp.path().join("linux.csv"));
    let out = wine.run(
        &[
            "simulate".into(),
            win(&fmu),
            "--input".into(),
            win(&crlf),
            "--output".into(),
            win(&w),
        ],
        &[],
    );
    succeeded("runner.exe simulate in a long path", &out);
    assert!(
        wine_path(&w).chars().count() > 260,
        "the result's path is over MAX_PATH"
    );
    let input = lf.display().to_string();
    simulate_linux(&e2e::fmu("Engine"), &l, &["--input", &input]);
    let (linux, windows) = (
        std::fs::read_to_string(&l).unwrap(),
        std::fs::read_to_string(&w).unwrap(),
    );
    let (differ, of) = same_csv("Engine with the CRLF input", &linux, &windows);
    // The input moved the throttle: the run is not the default experiment's.
    let mut default = runner_cmd();
    let d = tmp.path().join("default.csv");
    default
        .arg("simulate")
        .arg(e2e::fmu("Engine"))
        .arg("--output")
        .arg(&d);
    succeeded("the default run", &output_within(&mut default, LIMIT));
    assert_ne!(
        std::fs::read_to_string(&d).unwrap(),
        linux,
        "the input did nothing"
    );
    println!(
        "a path of {} characters: {} ({differ} of {of} numbers not bit-identical)",
        wine_path(&w).chars().count(),
        if linux == windows {
            "byte for byte the Linux runner's CSV with the LF input"
        } else {
            "the Linux runner's CSV with the LF input within the bound"
        }
    );
}

/// Every number in `a` and `b` (JSON) within [`BOUND`] relative (of the larger
/// magnitude, or of 1), everything else equal; returns how many numbers differ.
fn same_json(at: &str, a: &serde_json::Value, b: &serde_json::Value) -> usize {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let scale = x.abs().max(y.abs()).max(1.0);
            assert!(
                (x - y).abs() <= BOUND * scale,
                "{at}: Linux {x} against Windows {y}"
            );
            usize::from(x.to_bits() != y.to_bits())
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            x.iter()
                .zip(y)
                .enumerate()
                .map(|(i, (x, y))| same_json(&format!("{at}[{i}]"), x, y))
                .sum()
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |o: &serde_json::Map<String, Value>| o.keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(x), keys(y), "{at}: keys");
            x.iter()
                .map(|(k, v)| same_json(&format!("{at}.{k}"), v, &y[k]))
                .sum()
        }
        _ => {
            assert_eq!(a, b, "{at}");
            0
        }
    }
}

#[test]
fn fig17_power_gives_the_same_summary_under_wine() {
    const TEST: &str = "runner.exe run fig17_power.rhai under Wine (tests/runner_windows.rs)";
    let Some(wine) = Wine::find(TEST) else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let script = workspace_root().join("scenarios/overtaking/fig17_power.rhai");
    let (l, w) = (tmp.path().join("linux"), tmp.path().join("windows"));
    let mut linux = runner_cmd();
    linux.arg("run").arg(&script).arg("--results").arg(&l);
    succeeded("the Linux runner", &output_within(&mut linux, LIMIT));
    let started = Instant::now();
    let out = wine.run(
        &["run".into(), win(&script), "--results".into(), win(&w)],
        &[("RUNNER_FMU_PATH", wine_path(&target_dir().join("fmu")))],
    );
    let seconds = started.elapsed().as_secs_f64();
    succeeded("runner.exe run fig17_power.rhai", &out);
    let read = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let (mut ls, mut ws) = (read(&l), read(&w));
    // The script's path is each platform's spelling of the same file.
    let (lp, wp) = (ls["script"].take(), ws["script"].take());
    assert_eq!(lp.as_str(), Some(script.to_str().unwrap()));
    let wp = wp.as_str().unwrap().to_string();
    assert!(
        wp.ends_with(&wine_path(&script)),
        "Windows' script path {wp} is not {}",
        wine_path(&script)
    );
    let differ = same_json("summary", &ls, &ws);
    assert_eq!(ls["verdict"], "pass", "{ls}");
    println!(
        "fig17_power: the same summary.json under Wine ({differ} numbers not bit-identical, bound {BOUND}); {seconds:.1} s under Wine"
    );
}

/// `runner.exe simulate Misbehave.fmu`, misbehaving (`misbehave=how`) at its third
/// step, with `extra` arguments: the output and the times of the rows kept.
fn misbehave(wine: &Wine, how: i32, extra: &[&str]) -> (Output, Vec<f64>) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.csv");
    let mut list = vec!["simulate".into(), win(&misbehave_fmu_windows())];
    list.extend(args(&["--start", &format!("misbehave={how}")]));
    list.extend(args(&["--start", "misbehave_step=3", "--output"]));
    list.push(win(&out));
    list.extend(args(extra));
    let ran = wine.run(&list, &[]);
    let partial = std::fs::read_to_string(tmp.path().join("out.csv.partial")).unwrap_or_default();
    let times = partial
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    (ran, times)
}

#[test]
fn a_crash_is_an_access_violation_and_a_hang_ends_at_the_timeout() {
    const TEST: &str = "runner.exe and a crashing FMU under Wine (tests/runner_windows.rs)";
    let Some(wine) = Wine::find(TEST) else {
        return;
    };
    // Rows t = 0, 0.1, 0.2 come before the third step.
    let before = [0.0, 0.1, 0.2];
    let (ran, times) = misbehave(&wine, 6, &[]);
    let stderr = text(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "error: the FMU crashed: access violation (exception 0xC0000005) after t = 0.2 (the last row written)"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("so I write through a NULL pointer"),
        "{stderr}"
    );
    assert_eq!(times, before, "every row before the crash");

    // abort() of the C runtime ends a process with exit code 3, not an exception.
    let (ran, times) = misbehave(&wine, 5, &[]);
    let stderr = text(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "error: the FMU crashed: abort() (exit code 3) after t = 0.2 (the last row written)"
        ),
        "{stderr}"
    );
    assert_eq!(times, before, "every row before abort()");

    let started = Instant::now();
    let (ran, times) = misbehave(&wine, 4, &["--timeout", "1.5"]);
    let stderr = text(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "error: the simulation did not finish within 1.5 s (--timeout) and was stopped after t = 0.2 (the last row written)"
        ),
        "{stderr}"
    );
    assert_eq!(times, before, "every row before the hang");
    println!(
        "a write through NULL: access violation reported; a hang stopped at --timeout 1.5 in {:.1} s",
        started.elapsed().as_secs_f64()
    );

    // In a sweep, the crashing and the hanging point fail alone.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(misbehave_fmu_windows(), tmp.path().join("Misbehave.fmu")).unwrap();
    let script = tmp.path().join("sweep.rhai");
    std::fs::write(
        &script,
        r#"let rows = sweep("m", grid(#{ how: [0, 6, 4, 0] }), |p| {
    let s = system();
    s.add("lag", "Misbehave.fmu");
    s.set("lag.misbehave", p.how);
    s.set("lag.misbehave_step", 3);
    s.set("lag.u", 1.0);
    s.stop_time = 1.0;
    s.step_size = 0.1;
    #{ y: s.run().final("lag.y") }
});
report("failed", rows.filter(|r| !r.ok).len());
"#,
    )
    .unwrap();
    let results = tmp.path().join("results");
    let ran = wine.run(
        &[
            "run".into(),
            win(&script),
            "--results".into(),
            win(&results),
            "--timeout".into(),
            "2".into(),
        ],
        &[],
    );
    assert_eq!(ran.status.code(), Some(1), "{}", text(&ran.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("summary.json")).unwrap())
            .unwrap();
    let failed: Vec<(u64, String)> = summary["sweeps"][0]["failed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["index"].as_u64().unwrap(),
                p["error"].as_str().unwrap().into(),
            )
        })
        .collect();
    assert_eq!(failed.len(), 2, "{failed:?}");
    assert_eq!(failed[0].0, 1);
    assert!(
        failed[0]
            .1
            .contains("its worker process died: access violation (exception 0xC0000005)"),
        "{failed:?}"
    );
    assert_eq!(failed[1].0, 2);
    assert!(failed[1].1.contains("timed out after 2 s"), "{failed:?}");
    // The others finished: y(1) of the lag, 1 - e^-1 (tests/sweep_isolation.rs).
    let y = lag::closed_form(1.0, 1.0, lag::K, lag::T, lag::Y0);
    let records = e2e::shards::records(&results, "m");
    for index in [0, 3] {
        let record = &records[&index].1;
        let got = record["result"]["y"].as_f64().unwrap_or(f64::NAN);
        assert!((got - y).abs() < 1e-12, "point {index}: {record}");
    }
}

#[test]
fn cache_clean_keeps_what_a_running_simulation_has_loaded() {
    const TEST: &str = "runner.exe cache locks under Wine (tests/runner_windows.rs)";
    let Some(wine) = Wine::find(TEST) else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let env = [("FMU_RUNNER_CACHE", wine_path(&cache))];
    let out = tmp.path().join("engine.csv");
    let ran = wine.run(
        &[
            "simulate".into(),
            win(&e2e::fmu("Engine")),
            "--output".into(),
            win(&out),
        ],
        &env,
    );
    succeeded("runner.exe simulate Engine", &ran);
    // A simulation that hangs, holding its entry, while the cache is cleaned.
    let hang_out = tmp.path().join("hang.csv");
    let mut hang = wine_command(&wine.wine, &wine.exe);
    hang.arg("simulate")
        .arg(win(&misbehave_fmu_windows()))
        .args(["--start", "misbehave=4", "--start", "misbehave_step=3"])
        .arg("--output")
        .arg(win(&hang_out))
        .args(["--timeout", "10"])
        .env("FMU_RUNNER_CACHE", wine_path(&cache));
    // Ended by its own --timeout: killing the Wine process would leave its child.
    let hang = std::thread::spawn(move || output_within(&mut hang, LIMIT));
    let partial = tmp.path().join("hang.csv.partial");
    let start = Instant::now();
    while !std::fs::read_to_string(&partial).is_ok_and(|t| t.lines().count() > 1) {
        assert!(
            start.elapsed() < LIMIT,
            "the hanging simulation never started"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let listed = wine.run(&args(&["cache", "list"]), &env);
    succeeded("runner.exe cache list", &listed);
    let list = text(&listed.stdout);
    assert!(list.contains("2 unpacked FMUs"), "{list}");
    let engine_line = list.lines().find(|l| l.contains("Engine")).expect(&list);
    let misbehave_line = list.lines().find(|l| l.contains("Misbehave")).expect(&list);
    assert!(!engine_line.ends_with("in use"), "{list}");
    assert!(misbehave_line.ends_with("in use"), "{list}");
    let cleaned = wine.run(&args(&["cache", "clean"]), &env);
    succeeded("runner.exe cache clean", &cleaned);
    let summary = text(&cleaned.stdout);
    assert!(
        summary.contains("removed 1 unpacked FMU") && summary.contains("kept 1 in use"),
        "{summary}"
    );
    let misbehave_hash = sha256_hex(&std::fs::read(misbehave_fmu_windows()).unwrap());
    let engine_hash = sha256_hex(&std::fs::read(e2e::fmu("Engine")).unwrap());
    assert!(cache
        .join(&misbehave_hash)
        .join("modelDescription.xml")
        .is_file());
    assert!(!cache.join(&engine_hash).exists());
    let hung = hang.join().unwrap();
    assert!(
        text(&hung.stderr).contains("did not finish within 10 s (--timeout)"),
        "{}",
        text(&hung.stderr)
    );
    println!("cache clean under Wine: {summary}");
}
