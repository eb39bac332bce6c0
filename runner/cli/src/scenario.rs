//! `runner run` and `runner test`: scenario scripts through the dsl crate.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dsl::{Options, Verdict};

use crate::shard::ShardArgs;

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
            ..Options::default()
        }
    }

    /// The options with the shard (said on stdout) and --resume; none on a bad shard.
    fn sharded(&self, echo: bool, shard: &ShardArgs) -> Result<Options, ExitCode> {
        let mut options = self.options(echo);
        options.resume = shard.resume;
        options.shard = shard.assigned().map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })?;
        if let Some(a) = &options.shard {
            println!("shard {} ({})", a.shard, a.source);
        }
        Ok(options)
    }
}

pub fn exit(verdict: Verdict) -> ExitCode {
    ExitCode::from(match verdict {
        Verdict::Pass => 0,
        Verdict::Fail => 1,
        Verdict::Error => 2,
    })
}

pub fn run(
    script: &Path,
    results: Option<PathBuf>,
    options: &ScriptOptions,
    shard: &ShardArgs,
) -> ExitCode {
    let results = results.unwrap_or_else(|| {
        let stem = script.file_stem().unwrap_or_default();
        Path::new("results").join(stem)
    });
    let options = match options.sharded(true, shard) {
        Ok(o) => o,
        Err(code) => return code,
    };
    let outcome = dsl::run_script(script, &results, &options);
    crate::merge::finish(&outcome, options.shard.as_ref().map(|a| &a.shard))
}

pub fn test(
    dir: &Path,
    results: Option<PathBuf>,
    junit: Option<PathBuf>,
    options: &ScriptOptions,
    shard: &ShardArgs,
) -> ExitCode {
    let results = results.unwrap_or_else(|| Path::new("results").join("test"));
    let options = match options.sharded(false, shard) {
        Ok(o) => o,
        Err(code) => return code,
    };
    let suite = match dsl::suite::run_suite(dir, &results, &options) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    report_suite(&suite, junit)
}

/// Prints the summary table, writes the JUnit XML, exits with the suite's verdict.
pub fn report_suite(suite: &dsl::suite::Suite, junit: Option<PathBuf>) -> ExitCode {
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
