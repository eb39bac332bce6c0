//! Project tasks, run as `cargo xtask <task>` (alias in `.cargo/config.toml`):
//!
//! - `pack [--host-only]`: build every model crate for Linux, Windows and macOS (or
//!   Linux alone) and write `target/fmu/<modelIdentifier>.fmu` for each (see
//!   [`mod@pack`]).
//! - `dist`: pack, then build the `runner` for Linux, Windows and macOS in release
//!   mode. Each binary goes into `target/dist/runner-<version>-<target>.zip` (Windows)
//!   or `.tar.gz`, with the FMUs, a README, the LICENSE and checksums (see [`mod@dist`]).
//! - `demo`: pack for Linux, then run the flagship experiment, paper 1's Fig. 17
//!   (`scenarios/overtaking/fig17_power.rhai`), with `runner run`; the results (CSV,
//!   plots, summary.json) go to `target/demo/fig17_power/`.
//! - `venv`: create `target/venv` with the Python tools of `tests/requirements.txt`.
//! - `test`: dist (so pack, all platforms), venv, then `cargo test --workspace --release
//!   --no-fail-fast` with `FMPY_PYTHON` set. It ends with one summary of what failed and
//!   what could not run here (see [`mod@test`]).
//! - `fuzz [--seconds S | --runs N] [TARGET...]`: pack, then run every fuzz target of
//!   `fuzz/` (or the ones named) with cargo-fuzz on the stable toolchain (`--sanitizer
//!   none`). Each runs S seconds (default 15) or N executions. The corpus is
//!   `fuzz/corpus/<target>`, seeded from `fuzz/seeds/<target>` and the repository's own
//!   scripts, systems and model descriptions. It fails on any crash, panic or hang and
//!   prints the executions per target.
//! - `bench`: pack, venv, then the benchmarks (`FMPY_PYTHON` set); see BENCHMARKS.md:
//!   - `fmu_steps`: the table of BENCHMARKS.md, ns and instructions per step of every FMU
//!     and of the Fig. 17 system, called directly and through the runner;
//!   - `step_overhead`: time per communication step of the Engine called directly, through
//!     the runner and through FMPy;
//!   - `events_overhead`: what condition events cost per step;
//!   - `fig17_sweep`: the Fig. 17 sweep on 1 thread and on all cores;
//!   - `csv_rows`: what writing every row to CSV costs against formatting alone;
//!   - `shard_cost`: a shard's fixed cost, a merge of many;
//!   - `sweep_cost`: a sweep's bookkeeping per point at 10^4 to 10^6 points;
//!   - `sweep_scale`: isolation's cost, memory per point.

mod dist;
mod pack;
mod test;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use pack::{pack, Platforms};

type Result<T> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask/ has a parent")
        .to_path_buf()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

fn run(cmd: &mut Command) -> Result<()> {
    let status = cmd
        .status()
        .map_err(|e| format!("cannot start {:?}: {e}", cmd.get_program()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed: {status}"))
    }
}

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// Creates (once) `target/venv` with the Python tools of `tests/requirements.txt`;
/// returns its python.
fn venv() -> Result<PathBuf> {
    python_env("venv", &root().join("tests").join("requirements.txt"))
}

/// Creates (once) `target/<name>`, a virtual environment with the pinned
/// `requirements` installed; returns its python. Reinstalls only when the
/// requirements file changed.
fn python_env(name: &str, requirements: &Path) -> Result<PathBuf> {
    let venv = target_dir().join(name);
    let python = venv.join("bin").join("python");
    let wanted = std::fs::read_to_string(requirements)
        .map_err(|e| format!("{}: {e}", requirements.display()))?;
    let stamp = venv.join("installed-requirements.txt");
    if python.is_file() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(&wanted) {
        return Ok(python);
    }
    let base = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    run(Command::new(&base).args(["-m", "venv"]).arg(&venv))?;
    run(Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "-r"])
        .arg(requirements))?;
    std::fs::write(&stamp, wanted).map_err(|e| format!("{}: {e}", stamp.display()))?;
    Ok(python)
}

/// The flagship experiment, paper 1's Fig. 17: the overtaking margin against engine
/// power in 3rd and 4th gear (`scenarios/overtaking/fig17_power.rhai`). `runner run`
/// runs it and prints the checks, the figures P_emax_min_gear3/4 and the plot files
/// (in `target/demo/fig17_power/`).
fn demo() -> Result<()> {
    pack(Platforms::Host)?;
    let results = target_dir().join("demo").join("fig17_power");
    run(cargo()
        .args([
            "run",
            "--quiet",
            "--release",
            "--package",
            "runner-cli",
            "--",
            "run",
        ])
        .arg(root().join("scenarios/overtaking/fig17_power.rhai"))
        .arg("--results")
        .arg(&results)
        .current_dir(root()))
}

fn test(extra: &[String]) -> Result<()> {
    // The archives' test (tests/tests/dist.rs) reads them; dist packs the FMUs first.
    dist::dist()?;
    let python = venv()?;
    test::run(extra, &python)
}

/// The fuzz targets of `fuzz/fuzz_targets/`, by file name.
fn fuzz_targets() -> Result<Vec<String>> {
    let dir = root().join("fuzz").join("fuzz_targets");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_suffix(".rs").map(str::to_string)
        })
        .collect();
    names.sort();
    Ok(names)
}

/// `cargo xtask fuzz`: see the module docs.
fn fuzz(args: &[String]) -> Result<()> {
    let mut limit = "-max_total_time=15".to_string();
    let mut chosen = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seconds" | "--runs" => {
                let n: u64 = it
                    .next()
                    .and_then(|n| n.parse().ok())
                    .ok_or(format!("{a} takes a whole number"))?;
                limit = if a == "--seconds" {
                    format!("-max_total_time={n}")
                } else {
                    format!("-runs={n}")
                };
            }
            t => chosen.push(t.to_string()),
        }
    }
    let all = fuzz_targets()?;
    if let Some(unknown) = chosen.iter().find(|t| !all.contains(t)) {
        return Err(format!(
            "no fuzz target {unknown}; there are {}",
            all.join(", ")
        ));
    }
    let targets = if chosen.is_empty() { all } else { chosen };
    let have = cargo()
        .args(["fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        return Err("cargo-fuzz is not installed: `cargo install cargo-fuzz --locked`".into());
    }
    pack(Platforms::Host)?; // the system_json target loads target/fmu/Engine.fmu
    let fuzz_dir = root().join("fuzz");
    for t in &targets {
        let corpus = fuzz_dir.join("corpus").join(t);
        std::fs::create_dir_all(&corpus).map_err(|e| format!("{}: {e}", corpus.display()))?;
        // Seeds: fuzz/seeds/<target>, and the repository's own files of the target's
        // kind where it has them. Those are read in place rather than copied: libFuzzer
        // reads a corpus folder recursively and writes only into the first.
        let own: &[&str] = match t.as_str() {
            "script" | "system_json" => &["scenarios"],
            "model_description" => &["tests/fixtures/lag"],
            _ => &[],
        };
        let seeds = std::iter::once(fuzz_dir.join("seeds").join(t))
            .chain(own.iter().map(|d| root().join(d)))
            .filter(|d| d.is_dir());
        let out = cargo()
            .args(["fuzz", "run", "--sanitizer", "none", "-O", t])
            .arg(&corpus)
            .args(seeds)
            // A hang is an input that takes 10 s; memory beyond 2 GiB is a failure too.
            .args([
                "--",
                &limit,
                "-timeout=10",
                "-rss_limit_mb=2048",
                "-print_final_stats=1",
            ])
            .current_dir(&fuzz_dir)
            .output()
            .map_err(|e| format!("cargo fuzz: {e}"))?;
        let log = String::from_utf8_lossy(&out.stderr).into_owned();
        let runs = log
            .lines()
            .find_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
            .map(|n| n.trim().to_string())
            .unwrap_or_else(|| "?".into());
        // A long run stopped by SIGINT to the fuzzer (libFuzzer prints its figures
        // and exits non-zero) is no finding; say how far it went.
        if log.contains("libFuzzer: run interrupted") {
            return Err(format!(
                "fuzz {t}: interrupted after {runs} executions, no crash, panic or hang"
            ));
        }
        if !out.status.success() {
            eprintln!("{log}");
            return Err(format!(
                "fuzz target {t} failed (artifacts in fuzz/artifacts/{t})"
            ));
        }
        println!("fuzz {t}: {runs} executions, no crash, panic or hang");
    }
    Ok(())
}

/// The benchmarks (their options are environment variables, e.g.
/// `STEP_OVERHEAD_REPS`, `CSV_ROWS_REPS`).
fn bench() -> Result<()> {
    pack(Platforms::Host)?;
    let python = venv()?;
    for (package, bench) in [
        ("runner", "fmu_steps"),
        ("runner", "step_overhead"),
        ("runner", "events_overhead"),
        ("runner", "csv_rows"),
        ("dsl", "fig17_sweep"),
        ("e2e", "shard_cost"),
        ("e2e", "sweep_cost"),
        ("runner-cli", "sweep_scale"),
    ] {
        run(cargo()
            .args(["bench", "-p", package, "--bench", bench])
            .current_dir(root())
            .env("FMPY_PYTHON", &python))?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("pack") => match args.get(1).map(String::as_str) {
            None => pack(Platforms::All).map(|_| ()),
            Some("--host-only") => pack(Platforms::Host).map(|_| ()),
            Some(other) => Err(format!("pack takes --host-only or nothing, not {other}")),
        },
        Some("dist") => dist::dist().map(|_| ()),
        Some("demo") => demo(),
        Some("venv") => venv().map(|p| println!("{}", p.display())),
        Some("test") => test(&args[1..]),
        Some("bench") => bench(),
        Some("fuzz") => fuzz(&args[1..]),
        _ => Err("usage: cargo xtask <demo|pack|dist|venv|test|bench|fuzz> [args]".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
