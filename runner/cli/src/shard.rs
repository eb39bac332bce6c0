//! Which shard a `runner run` or `runner test` is: `--shard K/N`, else the index a batch
//! engine gives its array tasks. That is a Slurm job array (`SLURM_ARRAY_TASK_ID`,
//! `SLURM_ARRAY_TASK_COUNT`, less `SLURM_ARRAY_TASK_MIN`) or a Kubernetes Indexed Job
//! (`JOB_COMPLETION_INDEX`, with the count from `--shard-count`). The runner brings no
//! scheduler: it fits the engine that starts it.

use dsl::shard::{Assigned, Shard};

/// The shard options of `runner run` and `runner test`.
#[derive(clap::Args, Debug, Default)]
pub struct ShardArgs {
    /// Run part K of N, counting from 0: sweep point (or scenario file) i is in part i mod N.
    ///
    /// Scenario files count in sorted order. Without this option the part comes from a
    /// Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) or a Kubernetes
    /// Indexed Job (JOB_COMPLETION_INDEX with --shard-count). `runner merge` combines the
    /// parts' results folders.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The number of parts N of a Kubernetes Indexed Job (its completions).
    ///
    /// The part K is then JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "N", conflicts_with = "shard")]
    pub shard_count: Option<usize>,
    /// Reuse the sweep point records an earlier run of the script left; compute the rest.
    ///
    /// A record in the results folder is reused when its sweep, index, point and script
    /// hash match.
    #[arg(long)]
    pub resume: bool,
}

impl ShardArgs {
    /// The shard from the options and the process environment.
    pub fn assigned(&self) -> Result<Option<Assigned>, String> {
        detect(self.shard.as_deref(), self.shard_count, |k| {
            std::env::var(k).ok()
        })
    }
}

/// The shard from `--shard`, else from the environment (`var`), else none.
pub fn detect(
    flag: Option<&str>,
    count: Option<usize>,
    var: impl Fn(&str) -> Option<String>,
) -> Result<Option<Assigned>, String> {
    if let Some(text) = flag {
        return Ok(Some(Assigned {
            shard: Shard::parse(text).map_err(|e| e.to_string())?,
            source: format!("--shard {text}"),
        }));
    }
    let number = |key: &str| -> Result<Option<usize>, String> {
        match var(key) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| format!("{key}={v} is not a whole number")),
        }
    };
    if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let total = number("SLURM_ARRAY_TASK_COUNT")?.ok_or(
            "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not; give the part with --shard K/N",
        )?;
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        let offset = id.checked_sub(min).ok_or_else(|| {
            format!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}")
        })?;
        let index = offset / step;
        // An array such as --array=1,4,9 has no index i < count for every task.
        if offset % step != 0 || index >= total {
            return Err(format!(
                "the Slurm array task {id} (min {min}, step {step}, {total} tasks) is not one of the tasks 0..{total} of an evenly spaced array; submit --array=0-{} or give --shard K/N",
                total.saturating_sub(1)
            ));
        }
        if let Some(n) = count {
            if n != total {
                return Err(format!(
                    "--shard-count {n} differs from the Slurm array's SLURM_ARRAY_TASK_COUNT={total}"
                ));
            }
        }
        let mut source = format!("Slurm job array: SLURM_ARRAY_TASK_ID={id}");
        if min != 0 {
            source.push_str(&format!(" - SLURM_ARRAY_TASK_MIN={min}"));
        }
        if step != 1 {
            source.push_str(&format!(", SLURM_ARRAY_TASK_STEP={step}"));
        }
        source.push_str(&format!(", SLURM_ARRAY_TASK_COUNT={total}"));
        return Ok(Some(Assigned {
            shard: Shard::new(index, total).map_err(|e| e.to_string())?,
            source,
        }));
    }
    if let Some(index) = number("JOB_COMPLETION_INDEX")? {
        let n = count.ok_or(
            "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but the number of parts is not: pass --shard-count N (the Job's completions)",
        )?;
        let shard = Shard::new(index, n)
            .map_err(|e| format!("JOB_COMPLETION_INDEX={index} with --shard-count {n}: {e}"))?;
        return Ok(Some(Assigned {
            shard,
            source: format!(
                "Kubernetes Indexed Job: JOB_COMPLETION_INDEX={index}, --shard-count {n}"
            ),
        }));
    }
    if let Some(n) = count {
        return Err(format!(
            "--shard-count {n} is given but JOB_COMPLETION_INDEX is not set (it is for Kubernetes Indexed Jobs); give the part with --shard K/N"
        ));
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    fn shard(a: Option<Assigned>) -> (usize, usize, String) {
        let a = a.unwrap();
        (a.shard.index, a.shard.count, a.source)
    }

    #[test]
    fn the_flag_wins() {
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let (k, n, src) = shard(detect(Some("0/4"), None, env(&slurm)).unwrap());
        assert_eq!((k, n, src.as_str()), (0, 4, "--shard 0/4"));
        assert!(detect(Some("4/4"), None, env(&[])).is_err());
        assert_eq!(detect(None, None, env(&[])).unwrap(), None);
    }

    #[test]
    fn slurm_arrays() {
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let (k, n, src) = shard(detect(None, None, env(&vars)).unwrap());
        assert_eq!((k, n), (2, 3));
        assert!(
            src.contains("Slurm") && src.contains("SLURM_ARRAY_TASK_ID=2"),
            "{src}"
        );
        // --array=5-8: the task ids start at 5.
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        let (k, n, src) = shard(detect(None, None, env(&vars)).unwrap());
        assert_eq!((k, n), (2, 4));
        assert!(src.contains("SLURM_ARRAY_TASK_MIN=5"), "{src}");
        // --array=0-6:2 (ids 0, 2, 4, 6): task 4 is part 2 of 4.
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(shard(detect(None, None, env(&vars)).unwrap()).0, 2);
        // --array=1,4,9: not evenly spaced.
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let e = detect(None, None, env(&vars)).unwrap_err();
        assert!(e.contains("--shard K/N"), "{e}");
        let e = detect(None, None, env(&[("SLURM_ARRAY_TASK_ID", "1")])).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_COUNT"), "{e}");
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert!(detect(None, None, env(&vars))
            .unwrap_err()
            .contains("whole number"));
    }

    #[test]
    fn kubernetes_indexed_jobs() {
        let vars = [("JOB_COMPLETION_INDEX", "1")];
        let (k, n, src) = shard(detect(None, Some(5), env(&vars)).unwrap());
        assert_eq!((k, n), (1, 5));
        assert!(
            src.contains("Kubernetes") && src.contains("JOB_COMPLETION_INDEX=1"),
            "{src}"
        );
        let e = detect(None, None, env(&vars)).unwrap_err();
        assert!(e.contains("--shard-count"), "{e}");
        let e = detect(None, Some(1), env(&vars)).unwrap_err();
        assert!(e.contains("not below"), "{e}");
        let e = detect(None, Some(3), env(&[])).unwrap_err();
        assert!(e.contains("JOB_COMPLETION_INDEX is not set"), "{e}");
    }
}
