//! `runner run` and `runner test`: scenario scripts through the dsl crate.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dsl::{Options, Verdict};

/// Options of every script run.
#[derive(clap::Args)]
pub struct ScriptOptions {
    /// Threads for sweeps. Default: one per core.
    #[arg(long)]
    threads: Option<usize>,
    /// Rhai operations a script (and each sweep point) may take before it is stopped
    /// as a runaway.
    #[arg(long, default_value_t = dsl::context::MAX_OPERATIONS)]
    max_operations: u64,
}

impl ScriptOptions {
    fn options(&self, echo: bool) -> Options {
        Options {
            threads: self.threads,
            max_operations: self.max_operations,
            progress: echo,
            echo,
        }
    }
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

fn exit(verdict: Verdict) -> ExitCode {
    ExitCode::from(match verdict {
        Verdict::Pass => 0,
        Verdict::Fail => 1,
        Verdict::Error => 2,
    })
}

pub fn run(script: &Path, results: Option<PathBuf>, options: &ScriptOptions) -> ExitCode {
    let results = results.unwrap_or_else(|| {
        let stem = script.file_stem().unwrap_or_default();
        Path::new("results").join(stem)
    });
    let outcome = dsl::run_script(script, &results, &options.options(true));
    print!("{}", outcome.report.text(&results));
    exit(outcome.report.verdict())
}

pub fn test(
    dir: &Path,
    results: Option<PathBuf>,
    junit: Option<PathBuf>,
    options: &ScriptOptions,
) -> ExitCode {
    let results = results.unwrap_or_else(|| Path::new("results").join("test"));
    let suite = match dsl::suite::run_suite(dir, &results, &options.options(false)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    print!("{}", suite.table());
    if let Some(path) = junit {
        match std::fs::write(&path, suite.junit()) {
            Ok(()) => println!("JUnit XML: {}", path.display()),
            Err(e) => {
                eprintln!("error: {}: cannot write the JUnit XML: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    exit(suite.verdict())
}
