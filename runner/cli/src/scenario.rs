//! `runner run` and `runner test`: scenario scripts through the dsl crate.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use dsl::shard::Shard;
use dsl::{Isolation, Options, Outcome, Runner, Verdict};

use crate::shard::ShardArgs;

/// Options of every script run.
#[derive(clap::Args)]
pub struct ScriptOptions {
    /// Sweep points computed at once (worker processes, or threads with
    /// --in-process). Default: one per core.
    #[arg(long)]
    threads: Option<usize>,
    /// Rhai operations a script (and each sweep point) may take before it is stopped
    /// as a runaway.
    #[arg(long, default_value_t = dsl::limits::MAX_OPERATIONS)]
    max_operations: u64,
    /// Seconds a sweep point (`runner run`) or a scenario (`runner test`) may take.
    ///
    /// One that takes longer is killed and fails with "timed out". Default: no limit.
    #[arg(long, value_name = "SECONDS", value_parser = seconds)]
    timeout: Option<f64>,
    /// Compute sweep points in threads of this process, as a debugger likes it.
    ///
    /// `runner test` then runs its scenarios in it too, and an FMU that crashes ends the
    /// whole run. By default each point (or scenario) runs in a worker process and fails
    /// alone. Boundary searches always run in this process.
    #[arg(long, conflicts_with = "timeout")]
    in_process: bool,
}

impl ScriptOptions {
    /// The options of a run that prints (`echo`), or of a quiet one (a scenario of
    /// `runner test`), which prints its FMUs' log to stderr for its parent.
    fn options(&self, echo: bool) -> Result<Options, String> {
        let isolation = if self.in_process {
            Isolation::InProcess
        } else {
            let program = std::env::current_exe()
                .map_err(|e| format!("cannot find the runner's own executable: {e}"))?;
            Isolation::Workers(Runner {
                program,
                args: vec![
                    OsString::from("--max-operations"),
                    OsString::from(self.max_operations.to_string()),
                ],
                timeout: self.timeout.map(Duration::from_secs_f64),
            })
        };
        Ok(Options {
            threads: self.threads,
            max_operations: self.max_operations,
            progress: echo,
            echo,
            isolation,
            fmu_log: !echo,
            ..Options::default()
        })
    }

    /// The options with the shard (said on stdout) and --resume.
    fn sharded(&self, echo: bool, shard: &ShardArgs) -> Result<Options, String> {
        let mut options = self.options(echo)?;
        options.resume = shard.resume;
        options.shard = shard.assigned()?;
        if let Some(a) = &options.shard {
            println!("shard {} ({})", a.shard, a.source);
        }
        Ok(options)
    }
}

/// The hidden options of `runner run` that the runner gives its own child processes.
#[derive(clap::Args)]
pub struct Hidden {
    /// A worker process of a sweep: compute its points (see dsl::worker).
    #[arg(
        long = "serve-sweep",
        hide = true,
        requires = "points_hash",
        requires = "results"
    )]
    serve_sweep: Option<String>,
    #[arg(long = "points-hash", hide = true)]
    points_hash: Option<String>,
    /// A scenario of `runner test`: print nothing, only write the results folder.
    #[arg(long, hide = true)]
    quiet: bool,
}

/// A `--timeout`: seconds, a positive number.
pub fn seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s > 0.0 && s.is_finite() => Ok(s),
        _ => Err(format!(
            "\"{text}\" is not a time: give a positive number of seconds, such as 60 or 0.5"
        )),
    }
}

pub fn exit(verdict: Verdict) -> ExitCode {
    ExitCode::from(match verdict {
        Verdict::Pass => 0,
        Verdict::Fail => 1,
        Verdict::Error => 2,
    })
}

/// `results/<script name>`, unless it holds the results of another script of the same
/// name (which a run would replace).
/// Prints what a script run found and exits with its verdict; a shard that stopped
/// at an incomplete sweep says so and exits 0 (its part is done).
pub fn finish(outcome: &Outcome, shard: Option<&Shard>) -> ExitCode {
    let Some(stop) = &outcome.stopped else {
        print!("{}", outcome.report.text(&outcome.results));
        return exit(outcome.report.verdict());
    };
    let who = shard.map_or("merge".to_string(), |s| format!("shard {s}"));
    let next = if shard.is_some() {
        "the rest of the script runs at `runner merge`"
    } else {
        "no shard has computed it yet: run the shards of this stage with --resume on copies of this folder, then merge them"
    };
    println!(
        "{who}: sweep {}: {} of {} points; {next}",
        stop.sweep, stop.points, stop.of
    );
    println!("results in {}", outcome.results.display());
    ExitCode::SUCCESS
}

fn default_results(script: &Path) -> Result<PathBuf, String> {
    let stem = script.file_stem().unwrap_or_default();
    let dir = Path::new("results").join(stem);
    let this = script
        .canonicalize()
        .unwrap_or_else(|_| script.to_path_buf());
    match dsl::scenario::results_owner(&dir) {
        Some(owner) if owner != this => Err(format!(
            "{} holds the results of {}, another script of the same name; give this one its own folder with --results (or remove that one)",
            dir.display(),
            owner.display()
        )),
        _ => Ok(dir),
    }
}

fn error(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

pub fn run(
    script: &Path,
    results: Option<PathBuf>,
    options: &ScriptOptions,
    shard: &ShardArgs,
    hidden: &Hidden,
) -> ExitCode {
    let results = match results {
        Some(dir) => dir,
        None => match default_results(script) {
            Ok(dir) => dir,
            Err(e) => return error(e),
        },
    };
    if let (Some(sweep), Some(hash)) = (&hidden.serve_sweep, &hidden.points_hash) {
        let settings = match options.options(false) {
            Ok(o) => o,
            Err(e) => return error(e),
        };
        return match dsl::scenario::serve_sweep(script, &results, &settings, sweep, hash) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => error(e),
        };
    }
    if hidden.quiet {
        // A scenario of `runner test`, which chose the files of its shard: this run
        // is whole, whatever a batch engine's environment says.
        let settings = match options.options(false) {
            Ok(o) => Options {
                resume: shard.resume,
                ..o
            },
            Err(e) => return error(e),
        };
        let outcome = dsl::run_script(script, &results, &settings);
        return exit(outcome.report.verdict());
    }
    let settings = match options.sharded(true, shard) {
        Ok(o) => o,
        Err(e) => return error(e),
    };
    let outcome = dsl::run_script(script, &results, &settings);
    finish(&outcome, settings.shard.as_ref().map(|a| &a.shard))
}

/// What `runner test` compares each scenario's results with (see dsl/README.md,
/// "Reference results").
#[derive(clap::Args)]
pub struct BaselineArgs {
    /// Compare each scenario's figures and CSV files with the references under BASE
    /// (BASE/<scenario>/). Default: DIR/baseline, where it exists.
    #[arg(long, value_name = "BASE")]
    baseline: Option<PathBuf>,
    /// Write each passing scenario's results as its reference (under --baseline, or
    /// DIR/baseline).
    ///
    /// This accepts a deliberate change; review it with `git diff`.
    #[arg(
        long,
        visible_alias = "update-baseline",
        conflicts_with = "no_baseline"
    )]
    bless: bool,
    /// Compare with no reference.
    #[arg(long, conflicts_with = "baseline")]
    no_baseline: bool,
}

/// Where a suite's results go besides the terminal.
pub struct Outputs {
    /// JUnit XML.
    pub junit: Option<PathBuf>,
    /// One static HTML page.
    pub report: Option<PathBuf>,
}

pub fn test(
    dir: &Path,
    results: Option<PathBuf>,
    outputs: Outputs,
    options: &ScriptOptions,
    shard: &ShardArgs,
    baseline: &BaselineArgs,
    jobs: usize,
) -> ExitCode {
    let results = results.unwrap_or_else(|| Path::new("results").join("test"));
    let settings = match options.sharded(false, shard) {
        // The suite prints no FMU log: its scenario processes do, for it.
        Ok(o) => Options {
            fmu_log: false,
            ..o
        },
        Err(e) => return error(e),
    };
    let how = dsl::baseline::BaselineUse::of(
        dir,
        baseline.baseline.clone(),
        baseline.bless,
        baseline.no_baseline,
    );
    let suite = match dsl::suite::run_suite(dir, &results, &settings, jobs, &how) {
        Ok(s) => s,
        Err(e) => return error(e),
    };
    report_suite(&suite, outputs)
}

/// Prints the summary table, writes the JUnit XML and the HTML page, exits with the
/// suite's verdict.
pub fn report_suite(suite: &dsl::suite::Suite, outputs: Outputs) -> ExitCode {
    print!("{}", suite.table());
    type Render = fn(&dsl::suite::Suite) -> String;
    let files: [(_, _, Render); 2] = [
        (outputs.junit, "JUnit XML", dsl::suite::Suite::junit),
        (outputs.report, "report", dsl::html::page),
    ];
    for (path, what, text) in files {
        let Some(path) = path else { continue };
        match std::fs::write(&path, text(suite)) {
            Ok(()) => println!("{what}: {}", path.display()),
            Err(e) => {
                eprintln!("error: {}: cannot write the {what}: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    exit(suite.verdict())
}
