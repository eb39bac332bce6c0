//! Running one script: its results folder, its engine, its errors, its
//! `summary.json` (the same bytes on every run), `timing.json` (wall times) and
//! `manifest.json` (what made the folder, for `runner merge`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use rhai::Engine;

use crate::context::{Context, Early, Options};
use crate::errors::{shown, Describer, FileError};
use crate::manifest::{result_options, Manifest};
use crate::report::{write_atomic, Report};
use crate::sandbox::{Sandbox, SandboxError};
use crate::shard::{Shard, Stop};

/// The file in a results folder that marks it as the runner's: such a folder is
/// emptied before a run; a non-empty folder without it is refused.
pub const MARKER: &str = ".runner-results";

/// Why a script could not run, or stopped: its own error is the report's, described
/// as `file:line:col: message` in one place ([`Describer`]).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Sandbox(#[from] SandboxError),
    #[error("{}: no such script", .0.display())]
    NoScript(PathBuf),
    #[error("{} is not empty and was not made by the runner (it has no {MARKER}); choose another results folder with --results", .0.display())]
    NotResults(PathBuf),
    /// A resumed shard of another count than the results folder holds.
    #[error("{} holds the results of shard {before}, and this run is shard {now} ({from}): a resumed shard must be the same part of the same count; resubmit the whole array, or give --shard {before}", results.display())]
    OtherShard {
        results: PathBuf,
        before: Shard,
        now: Shard,
        /// Where this run's shard came from.
        from: String,
    },
    #[error("cannot start the sweep threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    #[error("cannot take the standard output for the supervisor: {0}")]
    Stdout(std::io::Error),
    #[error("cannot make a scratch folder: {0}")]
    Scratch(std::io::Error),
    /// The script's error, described, in a worker process.
    #[error("{0}")]
    Script(String),
    /// A worker's script that ran to its end without reaching the sweep it serves.
    #[error(
        "the script ended without reaching sweep {0}: a script must do the same every time it runs"
    )]
    SweepNotReached(String),
}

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

/// The script whose results the folder `dir` holds, as its marker names it (`None`:
/// no marker, or one that names no script, such as a `runner test` root's).
pub fn results_owner(dir: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(dir.join(MARKER)).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("script: "))
        .map(PathBuf::from)
}

/// Makes `dir` an empty results folder for `script` (named in its marker; `None` for
/// a `runner test` root): creates it, or empties one the runner made before (so no
/// result of an earlier run passes for this one's).
pub fn prepare_results(dir: &Path, script: Option<&Path>) -> Result<(), RunError> {
    prepare_results_keeping(dir, script, &[])
}

/// [`prepare_results`], keeping the entries named in `keep` (the point records of
/// `sweeps/` for `--resume`).
pub fn prepare_results_keeping(
    dir: &Path,
    script: Option<&Path>,
    keep: &[&str],
) -> Result<(), RunError> {
    let marker = dir.join(MARKER);
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir)
            .map_err(FileError::io("read the results folder", dir))?
            .flatten()
            .peekable();
        if entries.peek().is_some() && !marker.is_file() {
            return Err(RunError::NotResults(dir.to_path_buf()));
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
            removed.map_err(FileError::io("remove it", &path))?;
        }
    }
    std::fs::create_dir_all(dir).map_err(FileError::io("create the results folder", dir))?;
    let mut text = String::from("made by the runner; emptied at each run\n");
    if let Some(script) = script {
        let script = script
            .canonicalize()
            .unwrap_or_else(|_| script.to_path_buf());
        text.push_str(&format!("script: {}\n", script.display()));
    }
    std::fs::write(&marker, text).map_err(FileError::io("write", &marker))?;
    Ok(())
}

/// Compiles and runs the script of `ctx`: `Ok(None)` when the script ran to its end
/// or stopped early as planned ([`Context::early`]: a worker process has served its
/// sweep, a shard has computed its part), else the error that stopped it, described
/// (`file:line:col: message`). The outer error: the script could not be read.
fn execute(ctx: &Context, engine: &Engine, script: &Path) -> Result<Option<String>, RunError> {
    let describer = Describer {
        engine,
        main: script,
        limits: crate::limits::Limits::new(ctx.options.max_operations),
    };
    let text = std::fs::read_to_string(script).map_err(FileError::io("read the script", script))?;
    ctx.compiling(&text);
    Ok(match engine.compile(&text) {
        Err(e) => Some(describer.parse(&e, &shown(script))),
        Ok(mut ast) => {
            let source = script
                .canonicalize()
                .unwrap_or_else(|_| script.to_path_buf());
            ast.set_source(source.display().to_string());
            match engine.run_ast(&ast) {
                Ok(()) => None,
                Err(_) if ctx.early().is_some() => None,
                Err(e) => Some(describer.runtime(&e)),
            }
        }
    })
}

/// A worker process of a sweep (see [`crate::worker`]). It runs the script at
/// `script` quietly, its files going to a scratch folder, up to the sweep `sweep`.
/// There it computes the points its supervisor asks for (standard input) into
/// `results` and answers on standard output. Its FMUs' log goes to standard error.
pub fn serve_sweep(
    script: &Path,
    results: &Path,
    options: &Options,
    sweep: &str,
    points_hash: &str,
) -> Result<(), RunError> {
    runner::process::die_with_parent();
    let answers = runner::process::take_stdout().map_err(RunError::Stdout)?;
    let scratch = tempfile::Builder::new()
        .prefix("runner-worker-")
        .tempdir()
        .map_err(RunError::Scratch)?;
    let sandbox = Sandbox::new(script, scratch.path())?;
    let options = Options {
        echo: false,
        progress: false,
        isolation: crate::context::Isolation::InProcess,
        // Its standard error is its supervisor's record of the FMU's log.
        fmu_log: true,
        ..options.clone()
    };
    let mut ctx = Context::new(script, sandbox, options)?;
    ctx.serve = Some(crate::context::Serve {
        sweep: sweep.to_string(),
        points_hash: points_hash.to_string(),
        results: results
            .canonicalize()
            .map_err(FileError::io("find the results folder", results))?,
        answers: std::sync::Mutex::new(answers),
    });
    let ctx = Arc::new(ctx);
    match (
        execute(&ctx, &crate::engine::build(&ctx), script)?,
        ctx.early(),
    ) {
        (None, Some(Early::Served)) => Ok(()),
        (Some(e), _) => Err(RunError::Script(e)),
        (None, _) => Err(RunError::SweepNotReached(sweep.to_string())),
    }
}

/// Runs the script at `script`, writing into `results`; never fails: what went wrong
/// is the report's error.
pub fn run_script(script: &Path, results: &Path, options: &Options) -> Outcome {
    let clock = Instant::now();
    let done = prepare(script, results, options)
        .and_then(|()| Session::set_up(script, results, options))
        .and_then(|session| session.run_prepared(&clock));
    outcome(script, results, done, &clock)
}

/// A script set up once to run again and again into the same results folder with
/// the same options: what [`run_script`] builds for every run (the sandbox, the
/// context, the engine with every script function registered) is built once. Each
/// [`Session::run`] reads the script and its modules afresh, empties the results
/// folder and starts from a clean context ([`Context::reset`]). So its outcome is
/// [`run_script`]'s. Only the folders are found once: the library folder the script
/// imports from and the results folder (by its canonical path). The
/// engine's set-up is most of what a short script costs (the script fuzz target runs
/// its inputs this way).
pub struct Session {
    ctx: Arc<Context>,
    engine: Engine,
    /// The results folder as it was named (for messages).
    results: PathBuf,
}

impl Session {
    /// Makes `results` a results folder for `script` and sets the run up.
    pub fn new(script: &Path, results: &Path, options: &Options) -> Result<Session, RunError> {
        prepare(script, results, options)?;
        Session::set_up(script, results, options)
    }

    /// The sandbox, context and engine of a run into the prepared folder `results`.
    fn set_up(script: &Path, results: &Path, options: &Options) -> Result<Session, RunError> {
        let sandbox = Sandbox::new(script, results)?;
        let ctx = Arc::new(Context::new(script, sandbox, options.clone())?);
        let engine = crate::engine::build(&ctx);
        Ok(Session {
            ctx,
            engine,
            results: results.to_path_buf(),
        })
    }

    /// Runs the script once more; never fails: what went wrong is the report's error.
    /// (`&mut`: one run at a time, since each starts by clearing the last one's state
    /// and folder.)
    pub fn run(&mut self) -> Outcome {
        let clock = Instant::now();
        let (script, results) = (&self.ctx.script, &self.results);
        self.ctx.reset();
        let done = prepare(script, &self.ctx.sandbox.results, &self.ctx.options)
            .and_then(|()| self.run_prepared(&clock));
        outcome(script, results, done, &clock)
    }

    /// Runs the script into its prepared results folder and writes `summary.json`,
    /// `timing.json` and `manifest.json` there.
    fn run_prepared(&self, clock: &Instant) -> Result<(Report, Option<Stop>), RunError> {
        let (ctx, script) = (&self.ctx, &self.ctx.script);
        let error = execute(ctx, &self.engine, script)?;
        let stopped = match ctx.early() {
            Some(Early::Shard(stop)) => Some(stop),
            _ => None,
        };
        let mut report = ctx.report().clone();
        report.error = error;
        report.seconds = clock.elapsed().as_secs_f64();
        let dir = &ctx.sandbox.results;
        let write = |name: &str, value: &serde_json::Value| {
            let path = dir.join(name);
            let text = serde_json::to_vec_pretty(value).map_err(FileError::unwritable(&path))?;
            write_atomic(&path, &text).map_err(FileError::io("write", &path))
        };
        // A stopped shard has no summary: its checks and figures come at the merge.
        if stopped.is_none() {
            report.files.push("summary.json".into());
            write("summary.json", &report.summary(script))?;
        }
        write("timing.json", &report.timing())?;
        let options = &ctx.options;
        Manifest {
            kind: "run".into(),
            script: script.to_path_buf(),
            script_hash: ctx.script_hash(),
            shard: options.shard.as_ref().map(|a| a.shard.clone()),
            shard_source: options.shard.as_ref().map(|a| a.source.clone()),
            options: result_options(options),
            stopped: stopped.clone(),
            scenarios: Vec::new(),
            baseline: None,
        }
        .write(dir)?;
        Ok((report, stopped))
    }
}

/// The outcome of a run that started at `clock` and ended with `done`.
fn outcome(
    script: &Path,
    results: &Path,
    done: Result<(Report, Option<Stop>), RunError>,
    clock: &Instant,
) -> Outcome {
    let mut outcome = Outcome {
        script: script.to_path_buf(),
        results: results.to_path_buf(),
        report: Report::default(),
        stopped: None,
    };
    match done {
        Ok((report, stopped)) => {
            outcome.report = report;
            outcome.stopped = stopped;
        }
        Err(e) => outcome.report.error = Some(e.to_string()),
    }
    outcome.report.seconds = clock.elapsed().as_secs_f64();
    outcome
}

/// A shard resumed in its results folder is the shard that folder holds. A Slurm
/// task submitted again on its own gets another array (`--array=3` has one task,
/// shard 0/1). It would compute the whole sweep into one shard's folder and then fail
/// the merge.
fn check_resumed_shard(results: &Path, options: &Options) -> Result<(), RunError> {
    let Ok(before) = Manifest::read(results) else {
        return Ok(());
    };
    let now = options.shard.as_ref().map(|a| &a.shard);
    match (&before.shard, now) {
        (Some(b), Some(n)) if b.count != n.count => Err(RunError::OtherShard {
            results: results.to_path_buf(),
            before: b.clone(),
            now: n.clone(),
            from: options
                .shard
                .as_ref()
                .map_or(String::new(), |a| a.source.clone()),
        }),
        _ => Ok(()),
    }
}

/// Checks that `script` can run into `results` with `options`, and makes `results`
/// its results folder (keeping the point records where it resumes or merges).
fn prepare(script: &Path, results: &Path, options: &Options) -> Result<(), RunError> {
    if !script.is_file() {
        return Err(RunError::NoScript(script.to_path_buf()));
    }
    if options.resume && !options.merge {
        check_resumed_shard(results, options)?;
    }
    if options.resume || options.merge {
        prepare_results_keeping(results, Some(script), &["sweeps"])?;
    } else {
        prepare_results(results, Some(script))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(path: &Path) -> String {
        std::fs::read_to_string(path).unwrap()
    }

    /// A session's runs are fresh runs: the same summary as [`run_script`]'s, with no
    /// check, figure, claimed name or module carried over from the run before.
    #[test]
    fn a_session_runs_as_run_script_does() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().canonicalize().unwrap();
        let script = dir.join("s.rhai");
        std::fs::write(dir.join("geo.rhai"), "fn half(x) { x / 2.0 }\n").unwrap();
        std::fs::write(
            &script,
            r#"import "geo" as g;
check("half of 4", g::half(4.0) == 2.0);
report("half of 3", g::half(3.0));
write_csv("rows.csv", [#{ x: 1 }], ["x"]);
let rows = sweep("halves", grid(#{ x: [1.0, 2.0, 3.0] }), |p| #{ h: g::half(p.x) });
report("halves", rows.len());
"#,
        )
        .unwrap();
        let options = Options {
            threads: Some(1),
            isolation: crate::context::Isolation::InProcess,
            ..Default::default()
        };
        let once = run_script(&script, &dir.join("once"), &options);
        assert_eq!(once.report.error, None);
        assert_eq!(once.report.checks.len(), 1);
        let expected = read(&dir.join("once/summary.json"));
        let hash = Manifest::read(&dir.join("once")).unwrap().script_hash;

        let results = dir.join("again");
        let mut session = Session::new(&script, &results, &options).unwrap();
        for _ in 0..2 {
            let outcome = session.run();
            assert_eq!(outcome.report.error, None);
            assert_eq!(read(&results.join("summary.json")), expected);
            assert_eq!(Manifest::read(&results).unwrap().script_hash, hash);
        }

        // A module changed between runs is read again, and the hash covers it.
        std::fs::write(dir.join("geo.rhai"), "fn half(x) { x * 0.5 + 1.0 }\n").unwrap();
        let outcome = session.run();
        assert_eq!(outcome.report.error, None);
        assert_eq!(outcome.report.verdict(), crate::report::Verdict::Fail);
        assert_ne!(Manifest::read(&results).unwrap().script_hash, hash);
        // And the script itself is read afresh too; its error is reported.
        std::fs::write(&script, "check(\"typo\", undefined_thing);\n").unwrap();
        let outcome = session.run();
        let error = outcome.report.error.unwrap();
        assert!(error.contains("s.rhai:1:"), "{error}");
        assert!(!results.join("rows.csv").exists(), "the folder was emptied");
    }
}
