//! Running one script: its results folder, its engine, its errors, its
//! `summary.json` (the same bytes on every run), `timing.json` (wall times) and
//! `manifest.json` (what made the folder, for `runner merge`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::context::{Context, Options};
use crate::errors::{shown, Describer};
use crate::report::{write_atomic, Report};
use crate::sandbox::Sandbox;
use crate::shard::{result_options, Manifest, Stop};

/// The file in a results folder that marks it as the runner's: such a folder is
/// emptied before a run; a non-empty folder without it is refused.
pub const MARKER: &str = ".runner-results";

/// What a script run left.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The script, as it was named.
    pub script: PathBuf,
    /// The results folder.
    pub results: PathBuf,
    pub report: Report,
    /// Where a shard stopped: at an incomplete sweep, its part computed.
    pub stopped: Option<Stop>,
}

/// Makes `dir` an empty results folder: creates it, or empties one the runner made
/// before (so no result of an earlier run passes for this one's).
pub fn prepare_results(dir: &Path) -> Result<(), String> {
    prepare_results_keeping(dir, &[])
}

/// [`prepare_results`], keeping the entries named in `keep` (the point records of
/// `sweeps/` for `--resume`).
pub fn prepare_results_keeping(dir: &Path, keep: &[&str]) -> Result<(), String> {
    let marker = dir.join(MARKER);
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: cannot read the results folder: {e}", dir.display()))?
            .flatten()
            .peekable();
        if entries.peek().is_some() && !marker.is_file() {
            return Err(format!(
                "{} is not empty and was not made by the runner (it has no {MARKER}); choose another results folder with --results",
                dir.display()
            ));
        }
        for entry in entries {
            let path = entry.path();
            if path == marker || keep.iter().any(|k| entry.file_name() == *k) {
                continue;
            }
            let removed = if path.is_dir() && !path.is_symlink() {
                std::fs::remove_dir_all(&path)
            } else {
                std::fs::remove_file(&path)
            };
            removed.map_err(|e| format!("{}: cannot remove it: {e}", path.display()))?;
        }
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot create the results folder: {e}", dir.display()))?;
    std::fs::write(&marker, b"made by `runner run`; emptied at each run\n")
        .map_err(|e| format!("{}: {e}", marker.display()))
}

/// Runs the script at `script`, writing into `results`; never fails: what went wrong
/// is the report's error.
pub fn run_script(script: &Path, results: &Path, options: &Options) -> Outcome {
    let clock = Instant::now();
    let mut outcome = Outcome {
        script: script.to_path_buf(),
        results: results.to_path_buf(),
        report: Report::default(),
        stopped: None,
    };
    match run_in(script, results, options, &clock) {
        Ok((report, stopped)) => {
            outcome.report = report;
            outcome.stopped = stopped;
        }
        Err(e) => outcome.report.error = Some(e),
    }
    outcome.report.seconds = clock.elapsed().as_secs_f64();
    outcome
}

fn run_in(
    script: &Path,
    results: &Path,
    options: &Options,
    clock: &Instant,
) -> Result<(Report, Option<Stop>), String> {
    if !script.is_file() {
        return Err(format!("{}: no such script", script.display()));
    }
    if options.resume || options.merge {
        prepare_results_keeping(results, &["sweeps"])?;
    } else {
        prepare_results(results)?;
    }
    let sandbox = Sandbox::new(script, results)?;
    let ctx = Arc::new(Context::new(script, sandbox, options.clone())?);
    let engine = crate::engine::build(&ctx);
    let describer = Describer {
        engine: &engine,
        main: script,
        limits: crate::engine::limits(&ctx),
    };
    let text = std::fs::read_to_string(script)
        .map_err(|e| format!("{}: cannot read the script: {e}", script.display()))?;
    let error = match engine.compile(&text) {
        Err(e) => Some(describer.parse(&e, &shown(script))),
        Ok(mut ast) => {
            let source = script
                .canonicalize()
                .unwrap_or_else(|_| script.to_path_buf());
            ast.set_source(source.display().to_string());
            engine.run_ast(&ast).err().map(|e| describer.runtime(&e))
        }
    };
    let stopped = ctx
        .stopped
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone();
    let mut report = ctx.report().clone();
    // A shard that stopped at an incomplete sweep ended as planned.
    report.error = if stopped.is_some() { None } else { error };
    report.seconds = clock.elapsed().as_secs_f64();
    let dir = &ctx.sandbox.results;
    let write = |name: &str, value: &serde_json::Value| {
        let text = serde_json::to_vec_pretty(value).map_err(|e| e.to_string())?;
        write_atomic(&dir.join(name), &text)
            .map_err(|e| format!("{}: cannot write {name}: {e}", results.display()))
    };
    // A stopped shard has no summary: its checks and figures come at the merge.
    if stopped.is_none() {
        report.files.push("summary.json".into());
        write("summary.json", &report.summary(script))?;
    }
    write("timing.json", &report.timing())?;
    Manifest {
        kind: "run".into(),
        script: script.to_path_buf(),
        script_hash: ctx.script_hash()?,
        shard: options.shard.as_ref().map(|a| a.shard.clone()),
        shard_source: options.shard.as_ref().map(|a| a.source.clone()),
        options: result_options(options),
        stopped: stopped.clone(),
        scenarios: Vec::new(),
    }
    .write(dir)?;
    Ok((report, stopped))
}
