//! `manifest.json`: what made a results folder, which shard it is and with which
//! options, checked by `runner merge` before it joins the shards.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::baseline::BaselineUse;
use crate::context::Options;
use crate::report::write_atomic;
use crate::shard::{Shard, Stop};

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
    pub fn read(dir: &Path) -> Result<Manifest, String> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read(&path).map_err(|e| {
            format!(
                "{}: cannot read it ({e}); is {} a results folder of `runner run` or `runner test`?",
                path.display(),
                dir.display()
            )
        })?;
        serde_json::from_slice(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn write(&self, dir: &Path) -> Result<(), String> {
        let path = dir.join(MANIFEST);
        let text = serde_json::to_vec_pretty(self).map_err(|e| e.to_string())?;
        write_atomic(&path, &text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The options of a run that change its results, as the manifest holds them.
pub fn result_options(options: &Options) -> Value {
    serde_json::json!({ "max_operations": options.max_operations })
}

/// The manifests of `dirs`, checked to be the shards 0..N-1 of one run (each once,
/// the same kind, script, hash, options and baseline); in shard order.
pub fn check_shards(dirs: &[PathBuf]) -> Result<Vec<(PathBuf, Manifest)>, String> {
    if dirs.is_empty() {
        return Err("runner merge: name the shards' results folders".into());
    }
    let mut all = Vec::new();
    for d in dirs {
        let m = Manifest::read(d)?;
        if let Some(s) = &m.shard {
            Shard::new(s.index, s.count)
                .map_err(|e| format!("{}: {e}", d.join(MANIFEST).display()))?;
        }
        all.push((d.clone(), m));
    }
    let (first_dir, first) = (&all[0].0, &all[0].1);
    let count = first.shard.as_ref().map_or(1, |s| s.count);
    let mut seen: Vec<Option<PathBuf>> = vec![None; count];
    for (dir, m) in &all {
        let differ = |what: &str, a: &dyn fmt::Debug, b: &dyn fmt::Debug| {
            format!(
                "{} and {} are not shards of one run: their {what} differ ({a:?} and {b:?})",
                first_dir.display(),
                dir.display()
            )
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
            return Err(format!(
                "shard {shard} is given twice: {} and {}",
                other.display(),
                dir.display()
            ));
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
        return Err(format!(
            "the merge needs every shard of {count}; missing: {}",
            missing.join(", ")
        ));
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
        let e = check_shards(&dirs[..2]).unwrap_err();
        assert!(e.contains("missing: 2/3"), "{e}");
        let e = check_shards(&dirs).unwrap_err();
        assert!(e.contains("shard 0/3 is given twice"), "{e}");
        let mut m = manifest(Some(Shard::new(2, 3).unwrap()));
        m.script_hash = "changed".into();
        m.write(&dirs[2]).unwrap();
        let e = check_shards(&dirs[..3]).unwrap_err();
        assert!(e.contains("script hashes"), "{e}");
        let e = check_shards(&[tmp.path().to_path_buf()]).unwrap_err();
        assert!(
            e.contains("manifest.json") && e.contains("results folder"),
            "{e}"
        );
        // A manifest edited by hand to an impossible shard is refused, not a panic.
        for (index, count) in [(3, 3), (0, 0)] {
            manifest(Some(Shard { index, count }))
                .write(&dirs[3])
                .unwrap();
            let e = check_shards(&dirs[3..]).unwrap_err();
            assert!(e.contains("manifest.json: the shard"), "{e}");
        }
    }
}
