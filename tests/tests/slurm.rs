//! A real batch engine, no mock: the Fig. 17 sweep submitted to Slurm as a job array. It
//! runs `sbatch --array=0-2 --wait` with deploy/slurm/sweep.sbatch, the template users copy.
//! Its 3 parts are merged with `runner merge` and compared, file by file, with the sweep run
//! whole. Where Slurm's daemons are installed (Debian's slurm-wlm and munge), the test
//! starts a private single-node cluster of its own in a temporary folder, and stops it
//! afterwards. That is `deploy/slurm/local-cluster.sh start --dir`: its own configuration,
//! ports, spool and munge socket; no root needed. With only Slurm's client commands it uses
//! the cluster that answers. Without Slurm it does not run, and says so
//! ([`e2e::prerequisites`]).

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use e2e::fixtures::runner_exe;
use e2e::prerequisites::not_run;
use e2e::scenario::output_within;
use e2e::shards::{assert_same_results, fig17, merge, FIG17};
use e2e::workspace_root;

const TEST: &str = "slurm job array (tests/slurm.rs)";
const INSTALL: &str = "`sudo apt-get install slurm-wlm munge`, then `cargo xtask test` (the test starts a private single-node cluster)";

/// Slurm's daemons live in /usr/sbin, which an ordinary user's PATH may lack.
fn search_path() -> OsString {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let dirs = std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin"].map(PathBuf::from))
        .collect::<Vec<_>>();
    std::env::join_paths(dirs).unwrap()
}

fn installed(tool: &str) -> bool {
    std::env::split_paths(&search_path()).any(|d| d.join(tool).is_file())
}

/// Where the test's jobs go.
enum Cluster {
    /// Started by the test in its own folder; stopped when dropped.
    Private {
        dir: tempfile::TempDir,
        conf: PathBuf,
    },
    /// The cluster that answers here (`sinfo` with a node that takes jobs).
    Answering,
}

impl Cluster {
    /// A private cluster where Slurm's daemons are installed, else the cluster
    /// that answers; `None` (reported as not run) where there is neither.
    fn here() -> Option<Cluster> {
        if !installed("sbatch") {
            not_run(TEST, "no Slurm here, sbatch is not installed", INSTALL);
            return None;
        }
        if ["slurmctld", "slurmd", "munged"]
            .iter()
            .all(|t| installed(t))
        {
            return Some(Cluster::start_private());
        }
        let out = Command::new("sinfo").args(["-h", "-o", "%t"]).output();
        let states = out
            .as_ref()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default();
        let up = states
            .split_whitespace()
            .any(|s| s.starts_with("idle") || s.starts_with("mix") || s.starts_with("alloc"));
        if out.is_ok_and(|o| o.status.success()) && up {
            return Some(Cluster::Answering);
        }
        not_run(
            TEST,
            &format!(
                "Slurm's client commands are here, but neither its daemons (slurmctld, slurmd, munged) for a private cluster nor a cluster that answers (sinfo: {})",
                states.trim()
            ),
            INSTALL,
        );
        None
    }

    fn start_private() -> Cluster {
        let dir = tempfile::Builder::new().prefix("slurm-").tempdir().unwrap();
        let out = output_within(
            Command::new(workspace_root().join("deploy/slurm/local-cluster.sh"))
                .args(["start", "--dir"])
                .arg(dir.path())
                .env("PATH", search_path()),
            Duration::from_secs(120),
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let conf = stdout
            .lines()
            .find_map(|l| l.strip_prefix("SLURM_CONF="))
            .map(PathBuf::from);
        match conf {
            Some(conf) if out.status.success() => {
                println!("a private Slurm cluster in {}", dir.path().display());
                Cluster::Private { dir, conf }
            }
            _ => panic!(
                "Slurm's daemons are installed, but a private cluster did not start ({}):\n{stdout}\n{}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ),
        }
    }

    /// Points a Slurm command at this cluster.
    fn apply<'a>(&self, cmd: &'a mut Command) -> &'a mut Command {
        match self {
            Cluster::Private { conf, .. } => cmd.env("SLURM_CONF", conf),
            Cluster::Answering => cmd,
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if let Cluster::Private { dir, .. } = self {
            let stopped = Command::new(workspace_root().join("deploy/slurm/local-cluster.sh"))
                .args(["stop", "--dir"])
                .arg(dir.path())
                .env("PATH", search_path())
                .status();
            if !stopped.is_ok_and(|s| s.success()) {
                eprintln!(
                    "the private Slurm cluster in {} may still run: `deploy/slurm/local-cluster.sh stop --dir {}`",
                    dir.path().display(),
                    dir.path().display()
                );
            }
        }
    }
}

#[test]
fn fig17_as_a_slurm_job_array_merges_to_the_whole_run() {
    let Some(cluster) = Cluster::here() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let (code, text) = fig17(&whole, &[]);
    assert_eq!(code, Some(0), "{text}");
    let root = tmp.path().join("slurm");
    let mut sbatch = Command::new("sbatch");
    cluster
        .apply(&mut sbatch)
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
