//! `runner merge DIR...`: the results folders of the shards of one `runner run` (or
//! `runner test`) made into what one machine would have written. For a script, every
//! shard's point records are gathered into one journal per sweep. The script then runs
//! there with no point recomputed, so its figures, checks, CSV, plots and `summary.json`
//! come from the same code as on one machine. For a suite: the union of the scenarios' results,
//! with the summary table, JUnit XML and exit code of one machine.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dsl::manifest::check_shards;
use dsl::merge::merge_tests;
use dsl::shard::Shard;
use dsl::Options;

use crate::scenario::{finish, report_suite, Outputs};

pub fn merge(dirs: &[PathBuf], results: Option<PathBuf>, outputs: Outputs) -> ExitCode {
    match try_merge(dirs, results, outputs) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn try_merge(
    dirs: &[PathBuf],
    results: Option<PathBuf>,
    outputs: Outputs,
) -> Result<ExitCode, String> {
    let shards = check_shards(dirs).map_err(|e| e.to_string())?;
    let first = shards[0].1.clone();
    let out = results.unwrap_or_else(|| {
        let stem = first.script.file_stem().unwrap_or_default();
        Path::new("results").join(if first.kind == "test" {
            "test".as_ref()
        } else {
            stem
        })
    });
    // Preparing the output empties it: it must neither be one of the inputs nor hold one.
    let inside = |shard: &Path, out: &Path| match (shard.canonicalize(), out.canonicalize()) {
        (Ok(shard), Ok(out)) => shard.starts_with(out),
        _ => false,
    };
    if let Some((d, _)) = shards.iter().find(|(d, _)| inside(d, &out)) {
        return Err(format!(
            "the merged results folder {} is, or holds, one of the shards' ({}); choose another with --results",
            out.display(),
            d.display()
        ));
    }
    if first.kind == "test" {
        // Compared (or blessed) as the shards were.
        let suite = merge_tests(&shards, &out).map_err(|e| e.to_string())?;
        return Ok(report_suite(&suite, outputs));
    }
    if outputs.junit.is_some() || outputs.report.is_some() {
        return Err(
            "--junit and --report are for merging `runner test` shards; these are of `runner run`"
                .into(),
        );
    }
    if !first.script.is_file() {
        return Err(format!(
            "{}: no such script; run `runner merge` from the folder the shards ran in (the script path is as they named it)",
            first.script.display()
        ));
    }
    dsl::scenario::prepare_results(&out, Some(&first.script)).map_err(|e| e.to_string())?;
    let owners: Vec<(PathBuf, Shard)> = shards
        .iter()
        .map(|(dir, m)| {
            let own = m.shard.clone().unwrap_or(Shard { index: 0, count: 1 });
            (dir.clone(), own)
        })
        .collect();
    let records = dsl::journal::gather(&owners, &out).map_err(|e| e.to_string())?;
    println!(
        "merge: {} shards of {}, {records} point records",
        shards.len(),
        first.script.display()
    );
    let mut options = Options {
        merge: true,
        shards_stopped_at: first.stopped.as_ref().map(|s| s.sweep.clone()),
        ..Options::default()
    };
    if let Some(m) = first.options.get("max_operations").and_then(|v| v.as_u64()) {
        options.max_operations = m;
    }
    let outcome = dsl::run_script(&first.script, &out, &options);
    Ok(finish(&outcome, None))
}
