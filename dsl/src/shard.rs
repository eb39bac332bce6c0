//! Sweeps beyond one machine: a run can be one shard of N (`runner run --shard K/N`,
//! or the index of a Slurm or Kubernetes array job), it can resume the point records
//! an earlier run left, and a merge reruns the script over the records of every
//! shard. All three meet in one question, asked at each sweep: which points already
//! have a record that this script would have written, and which does this run compute?
//!
//! - Point index i of every sweep belongs to shard i mod N (a stable partition; shard
//!   sizes differ by at most one point).
//! - A record is reused when its sweep name, index, point id and script hash match
//!   (the script hash covers the script's text and every module it imported).
//! - A sweep is complete when every point has such a record; a complete sweep returns
//!   all its rows and the script goes on. At the first incomplete sweep a shard stops
//!   the script after computing its part (a [`Stop`]); `runner merge` runs the rest.
//! - Each results folder has a `manifest.json` ([`Manifest`]) that merge checks.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::context::{fail, Context, Early, Options, Rr};
use crate::journal;
use crate::report::write_atomic;
use crate::report::Report;
use crate::rows::Table;
use crate::scenario::Outcome;
use crate::suite::{BaselineUse, Suite};

/// Shard `index` of `count` (0 <= index < count).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// `K/N`, K counting from 0.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = |why: &str| {
            format!("--shard {text}: {why}; it is K/N with 0 <= K < N (K counts from 0), such as 0/3, 1/3, 2/3")
        };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        Shard::new(k, n).map_err(|e| bad(&e))
    }

    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 {
            return Err("the shard count N must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "the shard index {index} is not below the count {count}"
            ));
        }
        Ok(Shard { index, count })
    }

    /// Item `i` of a sorted list (a sweep point, a scenario file) is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Where a run's shard came from, for its output and manifest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Assigned {
    pub shard: Shard,
    /// `--shard 1/3`, or the environment variables read.
    pub source: String,
}

/// The hash of a script: its text and each module it imported (by path relative to
/// the script's or the library folder, and text), so that a record made by another
/// version of either is not reused. 16 hex digits of SHA-256.
pub fn script_hash(script_text: &[u8], modules: &BTreeMap<String, String>) -> String {
    let mut h = Sha256::new();
    h.update(b"runner script v1\0");
    h.update((script_text.len() as u64).to_le_bytes());
    h.update(script_text);
    for (path, digest) in modules {
        h.update(path.as_bytes());
        h.update(b"\0");
        h.update(digest.as_bytes());
        h.update(b"\0");
    }
    hex(&h.finalize()[..8])
}

/// SHA-256 of `bytes` in hex: how a module's text enters [`script_hash`].
pub fn digest(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A run stopped at an incomplete sweep (a shard's part done).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stop {
    pub sweep: String,
    /// Points with a record.
    pub points: usize,
    /// Points in the sweep.
    pub of: usize,
}

/// What a sweep does at its start: the records it reuses, the points it computes.
#[derive(Debug)]
pub struct Plan {
    /// The outcomes of the points with a record of this script (resumed, or gathered
    /// by a merge); the points computed join them.
    pub table: Table,
    /// The indices this run computes: its own and without a record.
    pub compute: Vec<usize>,
    /// What the sweep's journals held besides: records of another script, sweep or
    /// point, and torn lines.
    pub ignored: Ignored,
}

/// The records a sweep's plan did not take.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Ignored {
    /// Records of another script, sweep or point.
    pub stale: usize,
    /// Lines of a journal that are not whole (torn by a kill) or fail their checksum.
    pub torn: usize,
}

/// The plan of sweep `name` over `count` points, whose ids `id` gives, with its
/// journals in `dir`. `reuse`: read the journals (--resume, merge); `shard`: the
/// points to compute (all without one); `compute`: false in a merge, which computes
/// nothing. A record is this script's record of the point when its journal's sweep
/// and script hash and its point id match; any other is stale, and where two records
/// of one point are this script's the later wins.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    dir: &Path,
    name: &str,
    count: usize,
    id: &dyn Fn(usize) -> String,
    hash: &str,
    reuse: bool,
    shard: Option<&Shard>,
    compute: bool,
) -> Result<Plan, String> {
    let mut table = Table::new(count);
    let mut ignored = Ignored::default();
    if reuse {
        let mut failed = None;
        let found = journal::read(dir, |header, record| {
            let ours = header.sweep == name
                && header.script_hash == hash
                && record.index < count
                && id(record.index) == record.id;
            if !ours {
                ignored.stale += 1;
            } else if let Err(e) = table.set(record.index, record.into_outcome()) {
                failed.get_or_insert(e);
            }
        })?;
        if let Some(e) = failed {
            return Err(e);
        }
        ignored.torn = found.dropped;
    }
    let owns = |i: usize| compute && shard.is_none_or(|s| s.owns(i));
    // A run that computes retries the failures of its own points (a timeout on a
    // loaded node, a worker killed with its job): a merge takes them as they are.
    for i in 0..count {
        if owns(i) && table.failed_at(i) {
            table.clear(i);
        }
    }
    let compute = (0..count).filter(|&i| owns(i) && !table.has(i)).collect();
    Ok(Plan {
        table,
        compute,
        ignored,
    })
}

/// [`plan`] with the options of `ctx`'s run.
pub fn plan_for(
    ctx: &Context,
    dir: &Path,
    name: &str,
    count: usize,
    id: &dyn Fn(usize) -> String,
    hash: &str,
) -> Result<Plan, String> {
    let o = &ctx.options;
    plan(
        dir,
        name,
        count,
        id,
        hash,
        o.resume || o.merge,
        o.shard.as_ref().map(|a| &a.shard),
        !o.merge,
    )
}

/// The outcomes of a sweep once the points computed (`fresh` of them) have joined the
/// `reused` ones of its plan: all of them when the sweep is complete. Else the run
/// stops here (a shard's part is done: [`Stop`]); a merge that has some records of the
/// sweep but not all is an error (a shard's results lack points), one that has none
/// stops for the next stage of shards.
pub fn complete(
    ctx: &Context,
    name: &str,
    table: Table,
    (reused, fresh): (usize, usize),
    ignored: Ignored,
) -> Rr<Table> {
    let total = table.len();
    let have = table.done();
    let Ignored { stale, torn } = ignored;
    if ctx.options.echo && (reused > 0 || stale > 0 || torn > 0 || have < total) {
        let mut also = String::new();
        if stale > 0 {
            also.push_str(&format!(
                ", {stale} records of another script or point ignored"
            ));
        }
        if torn > 0 {
            also.push_str(&format!(", {torn} torn or damaged journal lines dropped"));
        }
        eprintln!(
            "sweep {name}: {reused} of {total} points from earlier records, {fresh} computed{also}"
        );
    }
    if have == total {
        return Ok(table);
    }
    // A merge that has no record of a sweep the shards computed (this one or one
    // before the sweep they stopped at): the script, or a module it imports, changed
    // since they ran.
    let next_stage = ctx
        .options
        .shards_stopped_at
        .as_deref()
        .is_some_and(|at| at != name && ctx.claimed("sweep", at));
    if ctx.options.merge && have == 0 && !next_stage {
        return Err(fail(format!(
            "merge: sweep {name}: none of the shards' records of its {total} points was made by this script as it is now{}: the script, or a module it imports, has changed since the shards ran; run the shards again",
            if stale > 0 {
                format!(" ({stale} are another version's)")
            } else {
                String::new()
            }
        )));
    }
    if ctx.options.merge && have > 0 {
        let missing: Vec<String> = (0..total)
            .filter(|&i| !table.has(i))
            .take(10)
            .map(|i| i.to_string())
            .collect();
        return Err(fail(format!(
            "merge: sweep {name}: the shards' results have records of {have} of {total} points; missing (or made by another script): point {}{}",
            missing.join(", "),
            if total - have > missing.len() { ", ..." } else { "" }
        )));
    }
    // Not catchable by the script's try/catch: the rest of the script needs the sweep.
    Err(ctx.stop(Early::Shard(Stop {
        sweep: name.to_string(),
        points: have,
        of: total,
    })))
}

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
    /// [`script_hash`] (`run`).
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

/// The scenario files of a `runner test` shard (file i of the sorted list is shard
/// i mod N's), and the options each runs with: whole, not sharded again.
pub fn files_of(scripts: Vec<PathBuf>, options: &Options) -> (Vec<PathBuf>, Options) {
    let mut each = options.clone();
    each.shard = None;
    let scripts = match &options.shard {
        None => scripts,
        Some(a) => scripts
            .into_iter()
            .enumerate()
            .filter(|(i, _)| a.shard.owns(*i))
            .map(|(_, p)| p)
            .collect(),
    };
    (scripts, each)
}

/// Writes the manifest of a `runner test` results root.
pub fn test_manifest(
    suite: &Suite,
    results: &Path,
    options: &Options,
    baseline: &BaselineUse,
) -> Result<(), String> {
    std::fs::create_dir_all(results).map_err(|e| format!("{}: {e}", results.display()))?;
    Manifest {
        kind: "test".into(),
        script: suite.dir.clone(),
        script_hash: String::new(),
        shard: options.shard.as_ref().map(|a| a.shard.clone()),
        shard_source: options.shard.as_ref().map(|a| a.source.clone()),
        options: result_options(options),
        stopped: None,
        scenarios: suite.scenarios.iter().map(|(n, _)| n.clone()).collect(),
        baseline: Some(baseline.clone()),
    }
    .write(results)
}

/// `dest` as a hard link to `src` (results are written once, by rename, and never
/// changed), or a copy where the two are on different file systems.
fn link_or_copy(src: &Path, dest: &Path) -> Result<(), String> {
    if std::fs::hard_link(src, dest).is_err() {
        std::fs::copy(src, dest).map_err(|e| format!("{}: {e}", dest.display()))?;
    }
    Ok(())
}

/// Copies the folder `from` into `to` (hard links where it can: results are written
/// once, by rename, and never changed).
fn copy_tree(from: &Path, to: &Path) -> Result<(), String> {
    let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    std::fs::create_dir_all(to).map_err(|e| io(to, e))?;
    for entry in std::fs::read_dir(from).map_err(|e| io(from, e))? {
        let entry = entry.map_err(|e| io(from, e))?;
        let (src, dest) = (entry.path(), to.join(entry.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dest)?;
        } else {
            link_or_copy(&src, &dest)?;
        }
    }
    Ok(())
}

/// Merges the results roots of `runner test` shards (checked by [`check_shards`])
/// into `out`: the union of their scenarios, as the suite one machine would have run.
pub fn merge_tests(shards: &[(PathBuf, Manifest)], out: &Path) -> Result<Suite, String> {
    let first = &shards[0].1;
    // Each scenario in one shard, and, where the suite's folder is here, every
    // scenario of it in some shard: shards of another version of the folder (a file
    // added or removed between them) would drop a scenario or count it twice.
    let mut names: Vec<&String> = shards.iter().flat_map(|(_, m)| &m.scenarios).collect();
    // The order of `runner test`: the files sorted by path.
    let file = |name: &str| PathBuf::from(format!("{name}.rhai"));
    names.sort_by_key(|n| file(n));
    if let Some(twice) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!(
            "the scenario {} is in two shards' results: the shards ran different versions of {}",
            twice[0],
            first.script.display()
        ));
    }
    if first.script.is_dir() {
        let suite: Vec<String> = crate::suite::discover(&first.script)?
            .iter()
            .map(|s| crate::suite::scenario_name(&first.script, s))
            .collect();
        let missing: Vec<&String> = suite.iter().filter(|n| !names.contains(n)).collect();
        let extra: Vec<&&String> = names.iter().filter(|n| !suite.contains(n)).collect();
        if !missing.is_empty() || !extra.is_empty() {
            return Err(format!(
                "the shards' scenarios are not those of {} now (in no shard: {missing:?}; not in the folder: {extra:?}); run the shards again",
                first.script.display()
            ));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        let s = Shard::parse("1/3").unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert_eq!(s.to_string(), "1/3");
        let mine: Vec<usize> = (0..10).filter(|&i| s.owns(i)).collect();
        assert_eq!(mine, [1, 4, 7]);
        // Every index in exactly one shard; sizes differ by at most one.
        let sizes: Vec<usize> = (0..3)
            .map(|k| {
                (0..80)
                    .filter(|&i| Shard { index: k, count: 3 }.owns(i))
                    .count()
            })
            .collect();
        assert_eq!(sizes, [27, 27, 26]);
        for bad in ["3/3", "1", "-1/3", "a/3", "0/0", "1/x"] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(
                e.contains("K/N") && e.contains("counts from 0"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn hashes_cover_script_and_modules() {
        let mut m = BTreeMap::new();
        let a = script_hash(b"let x = 1;", &m);
        assert_eq!(a, script_hash(b"let x = 1;", &m));
        assert_ne!(a, script_hash(b"let x = 2;", &m));
        m.insert("lib/ot.rhai".to_string(), digest(b"fn f() { 1 }"));
        let b = script_hash(b"let x = 1;", &m);
        assert_ne!(a, b);
        m.insert("lib/ot.rhai".to_string(), digest(b"fn f() { 2 }"));
        assert_ne!(b, script_hash(b"let x = 1;", &m));
        assert_eq!(a.len(), 16);
    }

    #[test]
    fn plans_reuse_only_matching_records() {
        use crate::journal::{Header, Writer};
        use crate::records::{point_id, Outcome, PointRecord};
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let points: Vec<Value> = (0..6).map(|i| serde_json::json!({ "x": i })).collect();
        let id = |i: usize| point_id(&points[i]);
        let record = |index: usize, point: &Value, ok: bool| {
            let outcome = if ok {
                Ok(serde_json::json!(index))
            } else {
                Err("timed out".to_string())
            };
            PointRecord::new(index, point.clone(), Outcome::new(outcome, 0.5))
        };
        let journal = |sweep: &str, hash: &str, records: &[PointRecord]| {
            let w = Writer::create(dir, &Header::new(sweep, hash, 6)).unwrap();
            for r in records {
                w.append(r).unwrap();
            }
            w.finish().unwrap();
        };
        journal(
            "s",
            "h",
            &[record(0, &points[0], true), record(2, &points[3], true)], // another point's values
        );
        journal("s", "other script", &[record(1, &points[1], true)]);
        journal("t", "h", &[record(3, &points[3], true)]); // another sweep's
                                                           // A line torn by a kill at the end of a journal.
        let torn = dir.join("000001.journal");
        let mut text = std::fs::read(&torn).unwrap();
        text.extend_from_slice(b"{\"index\":4,\"id\":\"ab");
        std::fs::write(&torn, text).unwrap();
        let p = plan(dir, "s", 6, &id, "h", true, None, true).unwrap();
        assert!(p.table.has(0));
        assert_eq!(p.table.done(), 1);
        assert_eq!(p.compute, [1, 2, 3, 4, 5]);
        assert_eq!(p.ignored, Ignored { stale: 3, torn: 1 });
        // Shard 1/2 computes its odd indices only; a merge computes nothing.
        let s = Shard { index: 1, count: 2 };
        let p = plan(dir, "s", 6, &id, "h", true, Some(&s), true).unwrap();
        assert_eq!(p.compute, [1, 3, 5]);
        assert!(plan(dir, "s", 6, &id, "h", true, None, false)
            .unwrap()
            .compute
            .is_empty());
        // Without --resume nothing is read.
        let p = plan(dir, "s", 6, &id, "h", false, None, true).unwrap();
        assert_eq!(p.compute, [0, 1, 2, 3, 4, 5]);
        assert_eq!(p.ignored, Ignored::default());
        // A failed point is retried by the run that owns it, kept by the others and
        // by a merge; a later record of a point replaces an earlier one.
        journal(
            "s",
            "h",
            &[record(5, &points[5], false), record(4, &points[4], false)],
        );
        journal("s", "h", &[record(4, &points[4], true)]);
        let p = plan(dir, "s", 6, &id, "h", true, None, true).unwrap();
        assert_eq!(p.compute, [1, 2, 3, 5]);
        assert_eq!(
            p.ignored.stale, 3,
            "a failed record of this script is not stale"
        );
        let p = plan(dir, "s", 6, &id, "h", true, Some(&s), true).unwrap();
        assert_eq!(p.compute, [1, 3, 5], "shard 1/2 owns point 5");
        let even = Shard { index: 0, count: 2 };
        let p = plan(dir, "s", 6, &id, "h", true, Some(&even), true).unwrap();
        assert_eq!(p.compute, [2]);
        assert!(p.table.failed_at(5));
        assert!(p.table.has(4) && !p.table.failed_at(4));
        let p = plan(dir, "s", 6, &id, "h", true, None, false).unwrap();
        assert!(p.table.failed_at(5));
    }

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
