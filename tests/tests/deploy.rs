//! The templates under deploy/ that users copy. The Kubernetes Indexed Job is well-formed
//! YAML with what an Indexed Job of shards needs (checked by PyYAML in
//! tests/python/indexed_job_check.py; no cluster needed). It runs the command of the Slurm
//! batch script, which tests/tests/slurm.rs runs on a real cluster.

use e2e::{run_python_file, workspace_root};

#[test]
fn the_indexed_job_runs_shards_of_the_sweep() {
    let job = workspace_root().join("deploy/kubernetes/indexed-job.yaml");
    let out = run_python_file("indexed_job_check.py", &[job.to_str().unwrap()]);
    assert!(
        out.contains("completions=10 parallelism=10 script=scenarios/overtaking/fig17_power.rhai"),
        "{out}"
    );
    // The same `runner run` as the Slurm template: --resume, one results folder a part.
    let sbatch =
        std::fs::read_to_string(workspace_root().join("deploy/slurm/sweep.sbatch")).unwrap();
    for word in ["run \"$script\"", "--resume", "--results \"$root/shard-"] {
        assert!(sbatch.contains(word), "sweep.sbatch lacks {word}");
    }
}
