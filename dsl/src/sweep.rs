//! Sweeps: `grid(#{...})` and `linspace(...)` make the points, `sweep(name, points,
//! |p| ...)` calls the function at every point, in parallel on the run's thread pool
//! (each call builds and runs its own systems, so each has its own FMU instances).
//!
//! A sweep's points have stable identities: their index in the list, and an id that
//! is a hash of the point's values. Each point's outcome is appended, as soon as it is
//! known, to the run's journal of the sweep ([`crate::journal`]). It is kept in
//! memory too ([`crate::outcomes`]). A point that fails is recorded with its error,
//! and every other point still runs. From those outcomes, in point order, come the
//! rows the script gets back (by column, [`crate::rows`]: each point's values, with
//! what it returned), the sweep's CSV table and its part of `summary.json`.
//!
//! With `--shard`, `--resume` or in a merge, some points come from records already
//! there and others are left to other shards. The sweep's plan
//! ([`crate::plan::plan`]) says which points this run computes, wherever they run.
//!
//! Where the points run is the run's [`Isolation`]: in worker processes
//! ([`crate::worker`]; `runner run`'s default), where a point whose FMU crashes or
//! hangs fails alone, or in threads of this process (`--in-process`).
//!
//! Each point gets its own copy of the values the function captured (a closure's
//! variables are shared between its calls otherwise). So `count += 1` in a point
//! changes nothing outside it, and the rows do not depend on the order points ran in.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;
use rhai::{Array, Dynamic, Engine, FnPtr, Map, NativeCallContext};
use serde_json::Value;

use crate::call::{
    check_name, describe_type, fail, number, outside_points, to_json, Isolated, RhaiResultOf,
};
use crate::context::{Context, Early, Isolation};
use crate::errors::Describer;
use crate::journal::{Header, Writer};
use crate::records::{self, Outcome, PointRecord, PointsHash};
use crate::report::{FailedPoint, SweepSummary};
use crate::rows::{Cell, Rows, RowsBuilder};
use crate::table::{write_rows_csv, Columns};

/// `grid(#{a: [..], b: [..]})`: every combination, as rows; keys in sorted order,
/// the last key varying fastest. A value that is not an array is held constant.
fn grid(axes: Map) -> RhaiResultOf<Rows> {
    let axes: Vec<(String, Array)> = axes
        .into_iter()
        .map(|(k, v)| {
            let values = v.clone().try_cast::<Array>().unwrap_or_else(|| vec![v]);
            (k.to_string(), values)
        })
        .collect();
    if let Some((k, _)) = axes.iter().find(|(_, v)| v.is_empty()) {
        return Err(fail(format!("grid: the axis \"{k}\" has no values")));
    }
    let total = axes
        .iter()
        .try_fold(1_usize, |n, (_, v)| n.checked_mul(v.len()))
        .filter(|&n| n <= crate::limits::MAX_ARRAY)
        .ok_or_else(|| {
            let sizes: Vec<String> = axes
                .iter()
                .map(|(k, v)| format!("{k}: {}", v.len()))
                .collect();
            fail(format!(
                "grid: the axes ({}) make more than {} points",
                sizes.join(", "),
                crate::limits::MAX_ARRAY
            ))
        })?;
    crate::rows::check_size("grid", total, axes.len(), 0)?;
    let mut points = RowsBuilder::new("grid");
    for n in 0..total {
        let mut rest = n;
        for (k, values) in axes.iter().rev() {
            points.set(k, Cell::of(values[rest % values.len()].clone()));
            rest /= values.len();
        }
        points.end_row()?;
    }
    Ok(points.finish())
}

/// `linspace(a, b, n)`: n evenly spaced numbers from a to b.
fn linspace(a: f64, b: f64, n: i64) -> RhaiResultOf<Array> {
    if n < 2 {
        return Err(fail(format!("linspace needs at least 2 points, not {n}")));
    }
    if n as usize > crate::limits::MAX_ARRAY {
        return Err(fail(format!("linspace: {n} points are too many")));
    }
    let step = (b - a) / (n - 1) as f64;
    Ok((0..n)
        .map(|i| {
            // The last point exactly b, not a + (n-1)·step rounded.
            let v = if i == n - 1 { b } else { a + i as f64 * step };
            Dynamic::from_float(v)
        })
        .collect())
}

/// A progress bar on a terminal (stderr), hidden otherwise.
fn progress(ctx: &Context, name: &str, n: usize) -> indicatif::ProgressBar {
    if !(ctx.options.progress && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} points, {elapsed} (ETA {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(format!("sweep {name}"));
    bar
}

/// `f` with its own copy of every value it captured: a closure's captured variables
/// are shared between its calls, so a point that changes one would change it for the
/// points after it.
fn own_copy(f: &FnPtr) -> FnPtr {
    let mut f = f.clone();
    let copies: Vec<Dynamic> = f.iter_curry().map(deep_copy).collect();
    f.set_curry(copies);
    f
}

/// `value` with no shared part left (a shared value is replaced by a copy of it).
fn deep_copy(value: &Dynamic) -> Dynamic {
    let mut copy = value.flatten_clone();
    copy.deep_scan(|v| {
        if v.is_shared() {
            *v = v.flatten_clone();
        }
    });
    copy
}

/// Calls `f(point)` as a sweep point: isolated, its error described, its value one
/// that makes a row. The call runs in a copy of the caller's state
/// (`call_within_context` clones it), so the modules the script imported are there.
/// It has its own copy of what `f` captured, so nothing a point does reaches another.
fn call_point(
    ncc: &NativeCallContext,
    ctx: &Context,
    f: &FnPtr,
    point: &Dynamic,
) -> Result<Value, String> {
    let _isolated = Isolated::enter("a sweep function");
    let describe = |e: &rhai::EvalAltResult| {
        Describer {
            engine: ncc.engine(),
            main: &ctx.script,
            limits: crate::limits::Limits::new(ctx.options.max_operations),
        }
        .runtime(e)
    };
    let value: Dynamic = own_copy(f)
        .call_within_context(ncc, (point.clone(),))
        .map_err(|e| describe(&e))?;
    let value = crate::rows::to_json(&value).map_err(|e| describe(&e))?;
    check_fields(point, &value)?;
    Ok(value)
}

/// A point's returned map may not have a field that its row already has: a parameter
/// of the point, `ok` or `error`.
fn check_fields(point: &Dynamic, value: &Value) -> Result<(), String> {
    let Value::Object(fields) = value else {
        return Ok(());
    };
    let parameters = point.read_lock::<Map>();
    for k in fields.keys() {
        if k == "ok" || k == "error" {
            return Err(format!(
                "the function returned a field \"{k}\", which the sweep's rows use themselves (whether the point ran, and why not); rename it"
            ));
        }
        if parameters
            .as_ref()
            .is_some_and(|p| p.contains_key(k.as_str()))
        {
            return Err(format!(
                "the function returned a field \"{k}\", which is also a parameter of the point; rename it"
            ));
        }
    }
    Ok(())
}

/// Computes a point: what it returned or why it failed, and how long it took.
fn compute_point(ncc: &NativeCallContext, ctx: &Context, f: &FnPtr, point: &Dynamic) -> Outcome {
    let started = Instant::now();
    let outcome = call_point(ncc, ctx, f, point);
    Outcome::new(outcome, started.elapsed().as_secs_f64())
}

/// Point `index` of `points`, as the map the sweep's function gets.
fn point(points: &Rows, index: usize) -> Dynamic {
    points.row(index).into()
}

/// The JSON values of point `index` of `points` (checked to have them when the sweep
/// starts).
fn point_json(points: &Rows, index: usize) -> Value {
    to_json(&point(points, index)).unwrap_or(Value::Null)
}

/// The points of `sweep(name, points, f)` given as an array: each must be a map.
fn points_of(name: &str, points: &Array) -> RhaiResultOf<Rows> {
    if let Some((i, p)) = points.iter().enumerate().find(|(_, p)| !p.is_map()) {
        return Err(fail(format!(
            "sweep {name}: point {i} is {}; points are maps such as #{{ P_emax: 60e3 }} (see grid())",
            describe_type(p)
        )));
    }
    Rows::from_maps("sweep", points)
}

fn sweep(
    ncc: &NativeCallContext,
    ctx: &Context,
    name: &str,
    points: Rows,
    f: FnPtr,
) -> RhaiResultOf<Rows> {
    outside_points("sweep")?;
    check_name("sweep", name)?;
    ctx.claim("sweep", name)?;
    let csv = format!("{name}.csv");
    ctx.claim("file", &csv)?;
    // Worker processes and their supervisor compare the hashes of their points.
    let serving = ctx.serve.as_ref().is_some_and(|s| s.sweep == name);
    let supervising = ctx.serve.is_none() && matches!(ctx.options.isolation, Isolation::Workers(_));
    let mut points_hash = (serving || supervising).then(PointsHash::default);
    for i in 0..points.len() {
        let json = to_json(&point(&points, i))
            .map_err(|e| fail(format!("sweep {name}: point {i}: {e}")))?;
        if let Some(hash) = &mut points_hash {
            hash.push(&json);
        }
    }
    let points_hash = points_hash.map(PointsHash::finish).unwrap_or_default();
    let n = points.len();
    let records_dir = format!("sweeps/{name}");
    let dir = records::sweep_dir(ctx.results(), name);
    std::fs::create_dir_all(&dir).map_err(|e| {
        fail(format!(
            "{}: cannot create the sweep's folder: {e}",
            dir.display()
        ))
    })?;
    let hash = ctx.script_hash();
    let id = |index: usize| records::point_id(&point_json(&points, index));
    let clock = Instant::now();
    let mut unwritten = None;
    let table = match (&ctx.serve, &ctx.options.isolation) {
        (Some(serve), _) if serve.sweep == name => {
            crate::worker::serve(ctx, serve, &points_hash, n, |index| {
                compute_point(ncc, ctx, &f, &point(&points, index))
            })?;
            return Err(ctx.stop(Early::Served));
        }
        (Some(_), _) => {
            // A sweep before the worker's own: its supervisor finished it.
            let plan =
                crate::plan::plan(&dir, name, n, &id, &hash, true, None, false).map_err(fail)?;
            if let Some(index) = (0..n).find(|&i| !plan.table.has(i)) {
                return Err(fail(format!(
                    "sweep {name}: point {index} has no record of this script in {}: a worker reads the sweeps before its own from their records",
                    dir.display()
                )));
            }
            plan.table
        }
        (None, isolation) => {
            // Which points have a record already, which this run computes.
            let plan = crate::plan::plan_for(ctx, &dir, name, n, &id, &hash).map_err(fail)?;
            let (reused, fresh) = (plan.table.done(), plan.compute.len());
            let bar = progress(ctx, name, fresh);
            let journal = match fresh {
                0 => None,
                _ => Some(Writer::create(&dir, &Header::new(name, &hash, n)).map_err(fail)?),
            };
            let table = Mutex::new(plan.table);
            let finished = |index: usize, outcome: Outcome| {
                let record = PointRecord::new(index, point_json(&points, index), outcome);
                // A record that cannot be written is kept in memory; the sweep says so
                // when it ends.
                if let Some(journal) = &journal {
                    let _ = journal.append(&record);
                }
                let mut table = table.lock().unwrap_or_else(|e| e.into_inner());
                // Fails only past 2^32 fields in all, which the map limit keeps out
                // of reach.
                let _ = table.set(index, record.into_outcome());
                bar.inc(1);
            };
            match isolation {
                Isolation::Workers(runner) => {
                    let job = crate::worker::Job {
                        name,
                        points: n,
                        points_hash: &points_hash,
                        indices: &plan.compute,
                    };
                    crate::worker::run_pool(ctx, runner, &job, &finished)
                        .map_err(|e| fail(format!("sweep {name}: {e}")))?;
                }
                Isolation::InProcess => ctx.pool.install(|| {
                    plan.compute.par_iter().for_each(|&index| {
                        finished(index, compute_point(ncc, ctx, &f, &point(&points, index)))
                    })
                }),
            }
            bar.finish_and_clear();
            unwritten = journal.and_then(|j| j.finish().err());
            let table = table.into_inner().unwrap_or_else(|e| e.into_inner());
            crate::plan::complete(ctx, name, table, (reused, fresh), plan.ignored)?
        }
    };
    let seconds = clock.elapsed().as_secs_f64();
    let failed: Vec<FailedPoint> = table
        .failures()
        .map(|(index, error)| {
            let point = point_json(&points, index);
            FailedPoint {
                index,
                id: records::point_id(&point),
                point,
                error: error.to_string(),
            }
        })
        .collect();
    let rows = table.into_rows(&points)?;
    let path = ctx.sandbox.writable(&csv).map_err(fail)?;
    write_rows_csv(&path, &rows, &Columns::Auto)?;
    let mut report = ctx.report();
    report.sweeps.push(SweepSummary {
        name: name.to_string(),
        points: rows.len(),
        failed,
        seconds,
        records: records_dir,
        csv: csv.clone(),
    });
    report.files.push(csv.clone());
    drop(report);
    if let Some(e) = unwritten {
        return Err(fail(format!(
            "sweep {name}: its point records could not all be written ({e}): its rows are complete in {csv}, but --resume and runner merge cannot reuse them"
        )));
    }
    if let Some(e) = rows.size_error(&format!("sweep {name}")) {
        return Err(fail(format!("{e}: they are complete in {csv}")));
    }
    Ok(rows)
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    engine.register_fn("grid", grid).register_fn(
        "linspace",
        |a: Dynamic, b: Dynamic, n: i64| -> RhaiResultOf<Array> {
            linspace(
                number(&a, "the first value")?,
                number(&b, "the last value")?,
                n,
            )
        },
    );
    let c = ctx.clone();
    engine.register_fn(
        "sweep",
        move |ncc: NativeCallContext, name: &str, points: Rows, f: FnPtr| -> RhaiResultOf<Rows> {
            sweep(&ncc, &c, name, points, f)
        },
    );
    let c = ctx.clone();
    engine.register_fn(
        "sweep",
        move |ncc: NativeCallContext, name: &str, points: Array, f: FnPtr| -> RhaiResultOf<Rows> {
            sweep(&ncc, &c, name, points_of(name, &points)?, f)
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_vary_the_last_key_fastest() {
        let mut axes = Map::new();
        axes.insert(
            "b".into(),
            vec![Dynamic::from(1_i64), Dynamic::from(2_i64)].into(),
        );
        axes.insert(
            "a".into(),
            vec![
                Dynamic::from(10_i64),
                Dynamic::from(20_i64),
                Dynamic::from(30_i64),
            ]
            .into(),
        );
        axes.insert("c".into(), Dynamic::from(7_i64));
        let points = grid(axes).unwrap();
        let text: Vec<String> = (0..points.len())
            .map(|i| {
                let m = points.row(i);
                format!("{}{}{}", m["a"], m["b"], m["c"])
            })
            .collect();
        assert_eq!(text, ["1017", "1027", "2017", "2027", "3017", "3027"]);
    }

    #[test]
    fn linspace_ends_exactly() {
        let v: Vec<f64> = linspace(0.1, 0.7, 7)
            .unwrap()
            .into_iter()
            .map(|d| d.as_float().unwrap())
            .collect();
        assert_eq!(v.len(), 7);
        assert_eq!(v[0], 0.1);
        assert_eq!(v[6], 0.7);
        assert!((v[3] - 0.4).abs() < 1e-15);
        assert!(linspace(0.0, 1.0, 1).is_err());
    }
}
