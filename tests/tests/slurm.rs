//! A real batch engine, no mock: the Fig. 17 sweep submitted to Slurm as a job array
//! (`sbatch --array=0-2 --wait` with deploy/slurm/sweep.sbatch, the template users
//! copy), its 3 parts merged with `runner merge` and compared, file by file, with the
//! sweep run whole. The cluster is a single node from Debian's packages that `.ci/run`
//! starts (deploy/slurm/local-cluster.sh); without one the test fails and says how
//! to start it.

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use e2e::fixtures::runner_exe;
use e2e::scenario::output_within;
use e2e::shards::{assert_same_results, fig17, merge, FIG17};
use e2e::workspace_root;

/// Fails, saying how to start a cluster, unless a Slurm controller answers with a
/// node that takes jobs.
fn require_cluster() {
    const HOW: &str = "start a single-node cluster with `sudo deploy/slurm/local-cluster.sh` (it needs Debian's slurm-wlm and munge: `sudo apt-get install slurm-wlm munge`); .ci/run does both";
    let out = Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .unwrap_or_else(|e| panic!("no Slurm here (sinfo: {e}): {HOW}"));
    let states = String::from_utf8_lossy(&out.stdout).to_string();
    let up = states
        .split_whitespace()
        .any(|s| s.starts_with("idle") || s.starts_with("mix") || s.starts_with("alloc"));
    assert!(
        out.status.success() && up,
        "no Slurm cluster answers (sinfo: {}{}): {HOW}",
        states.trim(),
        String::from_utf8_lossy(&out.stderr).trim()
    );
}

#[test]
fn fig17_as_a_slurm_job_array_merges_to_the_whole_run() {
    require_cluster();
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let (code, text) = fig17(&whole, &[]);
    assert_eq!(code, Some(0), "{text}");
    let root = tmp.path().join("slurm");
    let mut sbatch = Command::new("sbatch");
    sbatch
        .current_dir(workspace_root())
        .arg("--array=0-2")
        .arg("--wait")
        .arg(format!("--output={}/task-%a.out", tmp.path().display()))
        // The tasks run the runner of this build, with the test's FMU cache.
        .env("RUNNER", runner_exe())
        .arg(workspace_root().join("deploy/slurm/sweep.sbatch"))
        .arg(FIG17)
        .arg(&root);
    // Scheduling and three short tasks; the limit is for a loaded machine.
    let out = output_within(&mut sbatch, Duration::from_secs(600));
    let logs: String = (0..3)
        .map(|k| {
            let p = tmp.path().join(format!("task-{k}.out"));
            format!(
                "--- task {k}\n{}",
                std::fs::read_to_string(&p).unwrap_or_default()
            )
        })
        .collect();
    assert!(
        out.status.success(),
        "sbatch failed: {}\n{}\n{logs}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // Each task found its part in the job array's environment.
    for k in 0..3 {
        assert!(
            logs.contains(&format!(
                "shard {k}/3 (Slurm job array: SLURM_ARRAY_TASK_ID={k}, SLURM_ARRAY_TASK_COUNT=3)"
            )),
            "{logs}"
        );
    }
    let shards: Vec<PathBuf> = (0..3).map(|k| root.join(format!("shard-{k}"))).collect();
    let merged = tmp.path().join("merged");
    let (merged_code, text) = merge(&shards, &merged);
    assert_eq!(merged_code, code, "{text}");
    let n = assert_same_results(&whole, &merged);
    println!("Slurm job array of 3 tasks merged: {n} files byte-identical to the whole run");
}
