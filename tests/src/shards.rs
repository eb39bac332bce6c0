//! Sharded runs through the `runner` binary: the Fig. 17 sweep whole, in shards, and
//! merged, and the comparison of two results folders file by file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

use crate::fixtures::runner_cmd;
use crate::scenario::{output_within, LIMIT};
use crate::workspace_root;

/// The Fig. 17 script as every run here names it (relative to the workspace root,
/// the runs' current folder): `summary.json` holds the script as it was named.
pub const FIG17: &str = "scenarios/overtaking/fig17_power.rhai";

/// `runner <args>` in the workspace root.
pub fn runner(args: &[&str]) -> Command {
    let mut cmd = runner_cmd();
    cmd.current_dir(workspace_root()).args(args);
    cmd
}

/// Runs `cmd` (within the scenario limit); returns its exit code and stdout + stderr.
pub fn run(mut cmd: Command) -> (Option<i32>, String) {
    let out: Output = output_within(&mut cmd, LIMIT);
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

/// `runner run FIG17 --results DIR ARGS`.
pub fn fig17(results: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut cmd = runner(&["run", FIG17, "--results"]);
    cmd.arg(results).args(args);
    run(cmd)
}

/// `runner merge DIRS --results OUT`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> (Option<i32>, String) {
    let mut cmd = runner(&["merge"]);
    cmd.args(dirs).arg("--results").arg(out);
    run(cmd)
}

/// The files under `dir`, relative, sorted.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// The records of sweep `sweep` in the results folder `results`, as its journals hold them:
/// whole lines only, the later of two records of a point. By index, each with the script
/// hash of its journal and the record as JSON.
pub fn records(results: &Path, sweep: &str) -> BTreeMap<usize, (String, Value)> {
    let mut out = BTreeMap::new();
    dsl::journal::read(
        &dsl::records::sweep_dir(results, sweep),
        |header, record| {
            assert_eq!(header.sweep, sweep);
            let json = serde_json::to_value(&record).unwrap();
            out.insert(record.index, (header.script_hash.clone(), json));
        },
    )
    .unwrap();
    out
}

/// Asserts that two results folders hold the same files with the same bytes, except what
/// says how and when each was made: `manifest.json` (which shard), `timing.json` (wall
/// times). The sweeps' journals must hold the same point records, whichever journal and line
/// each is in, but for its wall time `seconds`. Returns the number of files and records
/// compared.
pub fn assert_same_results(a: &Path, b: &Path) -> usize {
    let made = |p: &PathBuf| {
        p != Path::new("manifest.json") && p != Path::new("timing.json") && !p.starts_with("sweeps")
    };
    let fa: Vec<PathBuf> = files(a).into_iter().filter(made).collect();
    let fb: Vec<PathBuf> = files(b).into_iter().filter(made).collect();
    assert_eq!(
        fa,
        fb,
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for f in &fa {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            x == y,
            "{} differs between {} and {}",
            f.display(),
            a.display(),
            b.display()
        );
    }
    assert!(fa.iter().any(|f| f.ends_with("summary.json")));
    let sweeps = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir.join("sweeps"))
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    };
    assert_eq!(sweeps(a), sweeps(b), "the sweeps with records");
    let mut compared = fa.len();
    for sweep in sweeps(a) {
        let strip = |dir: &Path| -> Vec<(usize, String, Value)> {
            records(dir, &sweep)
                .into_iter()
                .map(|(i, (hash, mut r))| {
                    assert!(r["seconds"].as_f64().unwrap() >= 0.0);
                    r.as_object_mut().unwrap().remove("seconds");
                    (i, hash, r)
                })
                .collect()
        };
        let (ra, rb) = (strip(a), strip(b));
        assert_eq!(ra, rb, "the records of sweep {sweep} differ");
        compared += ra.len();
    }
    compared
}
