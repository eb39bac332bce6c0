//! `manifest.json`: what made a results folder, which shard it is and with which
//! options, checked by `runner merge` before it joins the shards.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::baseline::BaselineUse;
use crate::context::Options;
use crate::errors::FileError;
use crate::report::write_atomic;
use crate::shard::{Shard, ShardError, Stop};

/// The manifest file of a results folder.
pub const MANIFEST: &str = "manifest.json";

/// What `runner merge` needs to know about a results folder: what made it, which
/// shard it is, with which options, and whether it stopped at an incomplete sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// "run" (`runner run`) or "test" (`runner test`).
    pub kind: String,
    /// The script (`run`) or scenario folder (`test`), as it was named.
    pub script: PathBuf,
    /// [`crate::hash::script_hash`] (`run`).
    #[serde(default)]
    pub script_hash: String,
    pub shard: Option<Shard>,
    /// Where the shard came from.
    #[serde(default)]
    pub shard_source: Option<String>,
    /// The options that change results (the operation limit).
    pub options: Value,
    /// `run`: the sweep it stopped at.
    #[serde(default)]
    pub stopped: Option<Stop>,
    /// `test`: the scenarios it ran (their names).
    #[serde(default)]
    pub scenarios: Vec<String>,
    /// `test`: what it did with reference results (none: a shard of before they were).
    #[serde(default)]
    pub baseline: Option<BaselineUse>,
}

impl Manifest {
    pub fn read(dir: &Path) -> Result<Manifest, MergeError> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read(&path).map_err(|error| MergeError::NoManifest {
            dir: dir.to_path_buf(),
            error,
        })?;
        Ok(serde_json::from_slice(&text).map_err(FileError::json("not a manifest", &path))?)
    }

    pub fn write(&self, dir: &Path) -> Result<(), FileError> {
        let path = dir.join(MANIFEST);
        let text = serde_json::to_vec_pretty(self).map_err(FileError::unwritable(&path))?;
        write_atomic(&path, &text).map_err(FileError::io("write", &path))
    }
}

/// Why results folders cannot be merged as the shards of one run.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("runner merge: name the shards' results folders")]
    NoFolders,
    #[error("{}: cannot read it ({error}); is {} a results folder of `runner run` or `runner test`?", dir.join(MANIFEST).display(), dir.display())]
    NoManifest { dir: PathBuf, error: std::io::Error },
    #[error(transparent)]
    File(#[from] FileError),
    /// A manifest edited to a shard that cannot be.
    #[error("{}: {error}", manifest.display())]
    BadShard {
        manifest: PathBuf,
        error: ShardError,
    },
    /// Two manifests that disagree on `what`: `a` and `b` as they show it.
    #[error("{} and {} are not shards of one run: their {what} differ ({a} and {b})", first.display(), other.display())]
    Differ {
        first: PathBuf,
        other: PathBuf,
        what: &'static str,
        a: String,
        b: String,
    },
    #[error("shard {shard} is given twice: {} and {}", first.display(), second.display())]
    Twice {
        shard: Shard,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("the merge needs every shard of {count}; missing: {}", missing.join(", "))]
    Missing { count: usize, missing: Vec<String> },
}

/// The options of a run that change its results, as the manifest holds them.
pub fn result_options(options: &Options) -> Value {
    serde_json::json!({ "max_operations": options.max_operations })
}

/// The manifests of `dirs`, checked to be the shards 0..N-1 of one run (each once,
/// the same kind, script, hash, options and baseline); in shard order.
pub fn check_shards(dirs: &[PathBuf]) -> Result<Vec<(PathBuf, Manifest)>, MergeError> {
    if dirs.is_empty() {
        return Err(MergeError::NoFolders);
    }
    let mut all = Vec::new();
    for d in dirs {
        let m = Manifest::read(d)?;
        if let Some(s) = &m.shard {
            Shard::new(s.index, s.count).map_err(|error| MergeError::BadShard {
                manifest: d.join(MANIFEST),
                error,
            })?;
        }
        all.push((d.clone(), m));
    }
    let (first_dir, first) = (&all[0].0, &all[0].1);
    let count = first.shard.as_ref().map_or(1, |s| s.count);
    let mut seen: Vec<Option<PathBuf>> = vec![None; count];
    for (dir, m) in &all {
        let differ =
            |what: &'static str, a: &dyn fmt::Debug, b: &dyn fmt::Debug| MergeError::Differ {
                first: first_dir.clone(),
                other: dir.clone(),
                what,
                a: format!("{a:?}"),
                b: format!("{b:?}"),
            };
        if m.kind != first.kind {
            return Err(differ("kinds", &first.kind, &m.kind));
        }
        if m.script != first.script {
            return Err(differ("scripts", &first.script, &m.script));
        }
        if m.script_hash != first.script_hash {
            return Err(differ(
                "script hashes (the script or a module changed between them)",
                &first.script_hash,
                &m.script_hash,
            ));
        }
        if m.options != first.options {
            return Err(differ("options", &first.options, &m.options));
        }
        if m.baseline != first.baseline {
            return Err(differ("baselines", &first.baseline, &m.baseline));
        }
        let shard = m.shard.clone().unwrap_or(Shard { index: 0, count: 1 });
        if shard.count != count {
            return Err(differ("shard counts", &count, &shard.count));
        }
        if let Some(other) = &seen[shard.index] {
            return Err(MergeError::Twice {
                shard,
                first: other.clone(),
                second: dir.clone(),
            });
        }
        seen[shard.index] = Some(dir.clone());
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_none())
        .map(|(i, _)| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing { count, missing });
    }
    all.sort_by_key(|(_, m)| m.shard.as_ref().map_or(0, |s| s.index));
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(shard: Option<Shard>) -> Manifest {
        Manifest {
            kind: "run".into(),
            script: "a.rhai".into(),
            script_hash: "h".into(),
            shard,
            shard_source: None,
            options: serde_json::json!({ "max_operations": 1 }),
            stopped: None,
            scenarios: vec![],
            baseline: None,
        }
    }

    #[test]
    fn merges_need_every_shard_once() {
        let tmp = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> = (0..4).map(|i| tmp.path().join(format!("s{i}"))).collect();
        for (i, d) in dirs.iter().enumerate() {
            std::fs::create_dir_all(d).unwrap();
            manifest(Some(Shard::new(i % 3, 3).unwrap()))
                .write(d)
                .unwrap();
        }
        let ok = check_shards(&[dirs[2].clone(), dirs[0].clone(), dirs[1].clone()]).unwrap();
        assert_eq!(ok[0].0, dirs[0], "sorted by shard");
        let e = check_shards(&dirs[..2]).unwrap_err().to_string();
        assert!(e.contains("missing: 2/3"), "{e}");
        let e = check_shards(&dirs).unwrap_err().to_string();
        assert!(e.contains("shard 0/3 is given twice"), "{e}");
        let mut m = manifest(Some(Shard::new(2, 3).unwrap()));
        m.script_hash = "changed".into();
        m.write(&dirs[2]).unwrap();
        let e = check_shards(&dirs[..3]).unwrap_err().to_string();
        assert!(e.contains("script hashes"), "{e}");
        let e = check_shards(&[tmp.path().to_path_buf()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("manifest.json") && e.contains("results folder"),
            "{e}"
        );
        // A manifest edited by hand to an impossible shard is refused, not a panic.
        for (index, count) in [(3, 3), (0, 0)] {
            manifest(Some(Shard { index, count }))
                .write(&dirs[3])
                .unwrap();
            let e = check_shards(&dirs[3..]).unwrap_err().to_string();
            assert!(e.contains("manifest.json: the shard"), "{e}");
        }
    }
}
