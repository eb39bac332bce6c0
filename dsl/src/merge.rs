//! `runner merge` of `runner test` shards: their scenarios' results gathered into
//! one results root, as the suite one machine would have run.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::baseline::BaselineUse;
use crate::context::Options;
use crate::errors::FileError;
use crate::manifest::Manifest;
use crate::report::Report;
use crate::scenario::Outcome;
use crate::suite::{test_manifest, Suite, SuiteError};

/// `dest` as a hard link to `src` (results are written once, by rename, and never
/// changed), or a copy where the two are on different file systems.
fn link_or_copy(src: &Path, dest: &Path) -> Result<(), FileError> {
    if std::fs::hard_link(src, dest).is_err() {
        std::fs::copy(src, dest).map_err(FileError::io("copy it from the shard's folder", dest))?;
    }
    Ok(())
}

/// Copies the folder `from` into `to` (hard links where it can: results are written
/// once, by rename, and never changed).
fn copy_tree(from: &Path, to: &Path) -> Result<(), FileError> {
    std::fs::create_dir_all(to).map_err(FileError::io("create the folder", to))?;
    for entry in std::fs::read_dir(from).map_err(FileError::io("read the folder", from))? {
        let entry = entry.map_err(FileError::io("read the folder", from))?;
        let (src, dest) = (entry.path(), to.join(entry.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dest)?;
        } else {
            link_or_copy(&src, &dest)?;
        }
    }
    Ok(())
}

/// Merges the results roots of `runner test` shards (checked by [`crate::manifest::check_shards`])
/// into `out`: the union of their scenarios, as the suite one machine would have run.
pub fn merge_tests(shards: &[(PathBuf, Manifest)], out: &Path) -> Result<Suite, SuiteError> {
    let first = &shards[0].1;
    // Each scenario in one shard and, where the suite's folder is here, each of its
    // scenarios in some shard. Shards of another version of the folder (a file added
    // or removed between them) would drop a scenario or count it twice.
    let mut names: Vec<&String> = shards.iter().flat_map(|(_, m)| &m.scenarios).collect();
    // The order of `runner test`: the files sorted by path.
    let file = |name: &str| PathBuf::from(format!("{name}.rhai"));
    names.sort_by_key(|n| file(n));
    if let Some(twice) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(SuiteError::ScenarioTwice {
            name: twice[0].clone(),
            suite: first.script.clone(),
        });
    }
    if first.script.is_dir() {
        let suite: Vec<String> = crate::suite::discover(&first.script)?
            .iter()
            .map(|s| crate::suite::scenario_name(&first.script, s))
            .collect();
        let missing: Vec<String> = suite
            .iter()
            .filter(|n| !names.contains(n))
            .cloned()
            .collect();
        let extra: Vec<String> = names
            .iter()
            .filter(|n| !suite.contains(n))
            .map(|n| n.to_string())
            .collect();
        if !missing.is_empty() || !extra.is_empty() {
            return Err(SuiteError::ScenariosChanged {
                suite: first.script.clone(),
                missing,
                extra,
            });
        }
    }
    crate::scenario::prepare_results(out, None)?;
    for (dir, m) in shards {
        for name in &m.scenarios {
            copy_tree(&dir.join(name), &out.join(name))?;
        }
    }
    let names: Vec<String> = names.into_iter().cloned().collect();
    let mut scenarios = Vec::new();
    for name in names {
        let results = out.join(&name);
        let summary = results.join("summary.json");
        let report = Report::read(&summary).unwrap_or_else(|e| Report {
            error: Some(format!(
                "the shard's folder holds no readable summary.json of the scenario (it could not be written, or the folder changed after the shard ran): {e}"
            )),
            ..Report::default()
        });
        let outcome = Outcome {
            script: first.script.join(format!("{name}.rhai")),
            results,
            report,
            stopped: None,
        };
        scenarios.push((name, outcome));
    }
    let mut suite = Suite {
        dir: first.script.clone(),
        scenarios,
        baseline: None,
    };
    let mut options = Options::default();
    if let Some(m) = first.options.get("max_operations").and_then(Value::as_u64) {
        options.max_operations = m;
    }
    // As the shards did (they agree: check_shards compares their manifests); the
    // default for shards of before the baseline was kept.
    let baseline = first
        .baseline
        .clone()
        .unwrap_or_else(|| BaselineUse::of(&first.script, None, false, false));
    suite.apply_baseline(&baseline)?;
    test_manifest(&suite, out, &options, &baseline)?;
    Ok(suite)
}
