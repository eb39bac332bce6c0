//! The plan of a sweep at its start: which points have a record of this script
//! (resumed, or gathered by a merge) and which this run computes. Once its points are
//! computed: whether the sweep is complete or the run stops there.

use std::path::Path;

use crate::call::{fail, RhaiResultOf};
use crate::context::{Context, Early};
use crate::journal;
use crate::outcomes::Table;
use crate::shard::{Shard, Stop};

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
        })
        .map_err(|e| e.to_string())?;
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
/// stops here (a shard's part is done: [`Stop`]). A merge that has some records of the
/// sweep but not all is an error (a shard's results lack points); one that has none
/// stops for the next stage of shards.
pub fn complete(
    ctx: &Context,
    name: &str,
    table: Table,
    (reused, fresh): (usize, usize),
    ignored: Ignored,
) -> RhaiResultOf<Table> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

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
}
