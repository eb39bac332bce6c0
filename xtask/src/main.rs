//! Project tasks, run as `cargo xtask <task>` (alias in `.cargo/config.toml`):
//!
//! - `pack`: build every model crate (a `cdylib` under `fmu/`) in release mode and
//!   write `target/fmu/<modelIdentifier>.fmu` for each, with the files of the crate's
//!   `resources/` folder as the FMU's `resources/`.
//! - `demo`: pack, then run the flagship experiment, paper 1's Fig. 17
//!   (`scenarios/overtaking/fig17_power.rhai`), with `runner run`; the results (CSV,
//!   plots, summary.json) go to `target/demo/fig17_power/`.
//! - `venv`: create `target/venv` with the Python tools of `tests/requirements.txt`.
//! - `test`: pack, venv, then `cargo test --workspace --release --no-fail-fast` with
//!   `FMPY_PYTHON` set, ending with one summary of what failed and what could not run
//!   here (see [`mod@test`]).
//! - `fuzz [--seconds S | --runs N] [TARGET...]`: pack, then run every fuzz target
//!   of `fuzz/` (or the ones named) with cargo-fuzz on the stable toolchain
//!   (`--sanitizer none`), S seconds (default 15) or N executions each, corpus in
//!   `fuzz/corpus/<target>` seeded from `fuzz/seeds/<target>` and the repository's own
//!   scripts, systems and model descriptions; fails on any crash,
//!   panic or hang and prints the executions per target.
//! - `bench`: pack, venv, then the benchmarks (`FMPY_PYTHON` set): `step_overhead`
//!   (time per communication step of the Engine called directly, through the runner
//!   and through FMPy), `events_overhead` (what condition events cost per step) and
//!   `fig17_sweep` (the Fig. 17 sweep on 1 thread and on all cores), and
//!   `csv_rows` (what writing every row to CSV costs against formatting alone).

mod test;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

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

/// Creates (once) `target/venv` and installs the pinned requirements into it; returns
/// its python. Reinstalls only when the requirements file changed.
fn venv() -> Result<PathBuf> {
    let venv = target_dir().join("venv");
    let python = venv.join("bin").join("python");
    let requirements = root().join("tests").join("requirements.txt");
    let wanted = std::fs::read_to_string(&requirements)
        .map_err(|e| format!("{}: {e}", requirements.display()))?;
    let stamp = venv.join("installed-requirements.txt");
    if python.is_file() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(&wanted) {
        return Ok(python);
    }
    let base = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    run(Command::new(&base).args(["-m", "venv"]).arg(&venv))?;
    run(Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "-r"])
        .arg(&requirements))?;
    std::fs::write(&stamp, wanted).map_err(|e| format!("{}: {e}", stamp.display()))?;
    Ok(python)
}

/// A model crate: its package name and its folder.
struct ModelCrate {
    name: String,
    dir: PathBuf,
}

/// The model crates: workspace packages whose library is a `cdylib`.
fn model_crates() -> Result<Vec<ModelCrate>> {
    let out = cargo()
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .current_dir(root())
        .output()
        .map_err(|e| format!("cargo metadata: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo metadata failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let meta: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("cargo metadata output: {e}"))?;
    let mut names = Vec::new();
    for p in meta["packages"].as_array().into_iter().flatten() {
        let is_model = p["targets"].as_array().into_iter().flatten().any(|t| {
            t["kind"]
                .as_array()
                .into_iter()
                .flatten()
                .any(|k| k == "cdylib")
        });
        if is_model {
            let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap_or_default());
            names.push(ModelCrate {
                name: p["name"].as_str().unwrap_or_default().to_string(),
                dir: manifest.parent().map(Path::to_path_buf).unwrap_or_default(),
            });
        }
    }
    names.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(names)
}

/// The model description that the binary itself reports (`fmuExportModelDescription`,
/// generated by `fmu_export::export_fmu!`), so the packed XML always matches the
/// packed binary.
fn description_of(so: &Path) -> Result<String> {
    // SAFETY: loading our own model library, which has no initialisers with effects.
    let lib =
        unsafe { libloading::Library::new(so) }.map_err(|e| format!("{}: {e}", so.display()))?;
    // SAFETY: the symbol has this signature in every binary made by export_fmu!, and
    // returns a static NUL-terminated string or NULL.
    let xml = unsafe {
        let f: libloading::Symbol<unsafe extern "C" fn() -> *const std::ffi::c_char> = lib
            .get(b"fmuExportModelDescription")
            .map_err(|e| format!("{}: {e}", so.display()))?;
        let p = f();
        (!p.is_null()).then(|| std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned())
    };
    xml.ok_or_else(|| {
        format!(
            "{}: the binary cannot write its model description",
            so.display()
        )
    })
}

/// The files under `dir`, as (path inside `resources/`, file), sorted.
fn resource_files(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) -> Result<()> {
        let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for entry in entries {
            let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
            if path.is_dir() {
                walk(root, &path, out)?;
            } else {
                let rel = path.strip_prefix(root).map_err(|e| e.to_string())?;
                let name = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy())
                    .collect::<Vec<_>>()
                    .join("/");
                out.push((name, path));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    if dir.is_dir() {
        walk(dir, dir, &mut out)?;
    }
    out.sort();
    Ok(out)
}

fn write_fmu(path: &Path, xml: &str, identifier: &str, so: &Path, resources: &Path) -> Result<()> {
    use std::io::Write;
    let binary = std::fs::read(so).map_err(|e| format!("{}: {e}", so.display()))?;
    let tmp = path.with_extension("fmu.tmp");
    let file = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, data: &[u8]| -> Result<()> {
        zip.start_file(name, options)
            .map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(data).map_err(|e| format!("{name}: {e}"))
    };
    add("modelDescription.xml", xml.as_bytes())?;
    add(&format!("binaries/linux64/{identifier}.so"), &binary)?;
    for (name, file) in resource_files(resources)? {
        let data = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        add(&format!("resources/{name}"), &data)?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Builds and packs every model; returns the written `.fmu` paths.
fn pack() -> Result<Vec<PathBuf>> {
    let crates = model_crates()?;
    let mut build = cargo();
    build
        .args(["build", "--release", "--lib"])
        .current_dir(root());
    for c in &crates {
        build.args(["--package", &c.name]);
    }
    run(&mut build)?;
    let out_dir = target_dir().join("fmu");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let mut written = Vec::new();
    for c in &crates {
        let so = target_dir()
            .join("release")
            .join(format!("lib{}.so", c.name.replace('-', "_")));
        let xml = description_of(&so)?;
        let md =
            fmi2::md::ModelDescription::from_xml(&xml).map_err(|e| format!("{}: {e}", c.name))?;
        let id = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone())
            .ok_or_else(|| format!("{}: the model description has no <CoSimulation>", c.name))?;
        let fmu = out_dir.join(format!("{id}.fmu"));
        write_fmu(&fmu, &xml, &id, &so, &c.dir.join("resources"))?;
        println!("packed {}", fmu.display());
        written.push(fmu);
    }
    Ok(written)
}

/// The flagship experiment: paper 1, Fig. 17 — the overtaking margin against engine
/// power in 3rd and 4th gear (`scenarios/overtaking/fig17_power.rhai`), run by
/// `runner run`, which prints the checks, the figures P_emax_min_gear3/4 and the plot
/// files (in `target/demo/fig17_power/`).
fn demo() -> Result<()> {
    pack()?;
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
    pack()?;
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
    pack()?; // the system_json target loads target/fmu/Engine.fmu
    let fuzz_dir = root().join("fuzz");
    for t in &targets {
        let corpus = fuzz_dir.join("corpus").join(t);
        std::fs::create_dir_all(&corpus).map_err(|e| format!("{}: {e}", corpus.display()))?;
        // Seeds: fuzz/seeds/<target>, and the repository's own files of the target's
        // kind where it has them, read in place rather than copied (libFuzzer reads a
        // corpus folder recursively and writes only into the first).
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
    pack()?;
    let python = venv()?;
    for (package, bench) in [
        ("runner", "step_overhead"),
        ("runner", "events_overhead"),
        ("runner", "csv_rows"),
        ("dsl", "fig17_sweep"),
        ("e2e", "shard_cost"),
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
        Some("pack") => pack().map(|_| ()),
        Some("demo") => demo(),
        Some("venv") => venv().map(|p| println!("{}", p.display())),
        Some("test") => test(&args[1..]),
        Some("bench") => bench(),
        Some("fuzz") => fuzz(&args[1..]),
        _ => Err("usage: cargo xtask <demo|pack|venv|test|bench|fuzz> [args]".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
