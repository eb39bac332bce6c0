//! Sweeps: `grid(#{...})` and `linspace(...)` make the points, `sweep(name, points,
//! |p| ...)` calls the function at every point, in parallel on the run's thread pool
//! (each call builds and runs its own systems, so each has its own FMU instances).
//!
//! A sweep's points have stable identities: their index in the list, and an id that
//! is a hash of the point's values. Each point's outcome is written, as soon as it is
//! known, to its own record `sweeps/<name>/<index>.json` in the results folder (through
//! a temporary file and a rename, so a record is whole or absent); a point that fails
//! is recorded with its error and every other point still runs. The rows the script
//! gets back, the sweep's CSV table and its part of `summary.json` are all built from
//! those records, in point order. With `--shard`, `--resume` or in a merge, some
//! points come from records already there (see [`crate::shard`]).

use std::io::IsTerminal;
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use rhai::{Array, Dynamic, Engine, FnPtr, Map, NativeCallContext};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::checks::to_json;
use crate::context::{describe_type, fail, number, outside_points, Context, Isolated, Rr};
use crate::errors::Describer;
use crate::report::{write_atomic, FailedPoint, SweepSummary};
use crate::table::{write_rows_csv, Columns};

/// The record of one sweep point, as written to `sweeps/<name>/<index>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    pub sweep: String,
    pub index: usize,
    /// A hash of the point's values (its JSON text): the same point has the same id
    /// in every run.
    pub id: String,
    pub point: Value,
    pub ok: bool,
    /// What the function returned (ok points).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub result: Option<Value>,
    /// Why the point failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Wall time of the point (records are the one place timings are kept besides
    /// `timing.json`: `summary.json` and the CSV files are the same on every run).
    pub seconds: f64,
    /// The hash of the script and its modules that made the record: `--resume` and
    /// `runner merge` reuse only records of the same script.
    #[serde(default)]
    pub script_hash: String,
}

/// The id of a point: the first 12 hex digits of the SHA-256 of its JSON text (map
/// keys sorted, so equal points have equal text).
pub fn point_id(point: &Value) -> String {
    let text = serde_json::to_string(point).unwrap_or_default();
    Sha256::digest(text.as_bytes())[..6]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A sweep's or file's name: letters, digits, `_`, `-` and `.`, so it makes a file
/// name everywhere.
pub fn check_name(what: &str, name: &str) -> Rr<()> {
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(fail(format!(
            "the {what} name \"{name}\" must be letters, digits, '_', '-' and '.' (it names files)"
        )))
    }
}

/// `grid(#{a: [..], b: [..]})`: every combination, as maps; keys in sorted order,
/// the last key varying fastest. A value that is not an array is held constant.
fn grid(axes: Map) -> Rr<Array> {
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
    let total: usize = axes.iter().map(|(_, v)| v.len()).product();
    if total > crate::engine::MAX_ARRAY {
        return Err(fail(format!("grid: {total} points are too many")));
    }
    let mut points = Array::with_capacity(total);
    for n in 0..total {
        let mut rest = n;
        let mut point = Map::new();
        for (k, values) in axes.iter().rev() {
            point.insert(k.as_str().into(), values[rest % values.len()].clone());
            rest /= values.len();
        }
        points.push(point.into());
    }
    Ok(points)
}

/// `linspace(a, b, n)`: n evenly spaced numbers from a to b.
fn linspace(a: f64, b: f64, n: i64) -> Rr<Array> {
    if n < 2 {
        return Err(fail(format!("linspace needs at least 2 points, not {n}")));
    }
    if n as usize > crate::engine::MAX_ARRAY {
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

/// Calls `f(point)` as a sweep point: isolated, its error described. The call runs in
/// a copy of the caller's state (`call_within_context` clones it), so the modules the
/// script imported are there, and nothing a point does reaches another.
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
            limits: crate::engine::limits(ctx),
        }
        .runtime(e)
    };
    let value: Dynamic = f
        .call_within_context(ncc, (point.clone(),))
        .map_err(|e| describe(&e))?;
    to_json(&value).map_err(|e| describe(&e))
}

/// The row of a point: its values, then what the function returned (the fields of a
/// map, else `value`), then `ok` (and `error`).
fn row_of(record: &PointRecord) -> Rr<Dynamic> {
    let mut row = Map::new();
    if let Value::Object(point) = &record.point {
        for (k, v) in point {
            row.insert(k.as_str().into(), to_dynamic(v)?);
        }
    }
    match &record.result {
        Some(Value::Object(fields)) => {
            for (k, v) in fields {
                if row.contains_key(k.as_str()) {
                    return Err(fail(format!(
                        "sweep {}: the function returned a field \"{k}\", which is also a parameter of the point; rename it",
                        record.sweep
                    )));
                }
                row.insert(k.as_str().into(), to_dynamic(v)?);
            }
        }
        Some(v) => {
            row.insert("value".into(), to_dynamic(v)?);
        }
        None => {}
    }
    row.insert("ok".into(), record.ok.into());
    if let Some(e) = &record.error {
        row.insert("error".into(), e.clone().into());
    }
    Ok(row.into())
}

fn to_dynamic(v: &Value) -> Rr<Dynamic> {
    rhai::serde::to_dynamic(v)
}

fn sweep(ncc: &NativeCallContext, ctx: &Context, name: &str, points: Array, f: FnPtr) -> Rr<Array> {
    outside_points("sweep")?;
    check_name("sweep", name)?;
    ctx.claim("sweep", name)?;
    let csv = format!("{name}.csv");
    ctx.claim("file", &csv)?;
    for (i, p) in points.iter().enumerate() {
        if !p.is_map() {
            return Err(fail(format!(
                "sweep {name}: point {i} is {}; points are maps such as #{{ P_emax: 60e3 }} (see grid())",
                describe_type(p)
            )));
        }
    }
    let records_dir = format!("sweeps/{name}");
    let dir = ctx
        .sandbox
        .writable(&format!("{records_dir}/.keep"))
        .map_err(fail)?;
    let dir = dir.parent().map(|d| d.to_path_buf()).unwrap_or(dir);
    let points_json = points.iter().map(to_json).collect::<Rr<Vec<Value>>>()?;
    let hash = ctx.script_hash().map_err(fail)?;
    // Which points have a record already, which this run computes (crate::shard).
    let plan = crate::shard::plan_for(ctx, &dir, name, &points_json, &hash);
    let bar = progress(ctx, name, plan.compute.len());
    let clock = Instant::now();
    let computed: Vec<Result<PointRecord, String>> = ctx.pool.install(|| {
        plan.compute
            .par_iter()
            .map(|&index| {
                let started = Instant::now();
                let point_json = &points_json[index];
                let outcome = call_point(ncc, ctx, &f, &points[index]);
                let record = PointRecord {
                    sweep: name.to_string(),
                    index,
                    id: point_id(point_json),
                    point: point_json.clone(),
                    ok: outcome.is_ok(),
                    error: outcome.as_ref().err().cloned(),
                    result: outcome.ok(),
                    seconds: started.elapsed().as_secs_f64(),
                    script_hash: hash.clone(),
                };
                let text = serde_json::to_vec_pretty(&record).map_err(|e| e.to_string())?;
                let path = dir.join(format!("{index}.json"));
                write_atomic(&path, &text).map_err(|e| {
                    format!("{}: cannot write the point's record: {e}", path.display())
                })?;
                bar.inc(1);
                Ok(record)
            })
            .collect()
    });
    bar.finish_and_clear();
    let seconds = clock.elapsed().as_secs_f64();
    let records = crate::shard::complete(ctx, name, plan, computed)?;
    let rows = records.iter().map(row_of).collect::<Rr<Array>>()?;
    let path = ctx.sandbox.writable(&csv).map_err(fail)?;
    write_rows_csv(&path, &rows, &Columns::Auto)?;
    let failed = records
        .iter()
        .filter(|r| !r.ok)
        .map(|r| FailedPoint {
            index: r.index,
            id: r.id.clone(),
            point: r.point.clone(),
            error: r.error.clone().unwrap_or_default(),
        })
        .collect();
    let mut report = ctx.report();
    report.sweeps.push(SweepSummary {
        name: name.to_string(),
        points: records.len(),
        failed,
        seconds,
        records: records_dir,
        csv: csv.clone(),
    });
    report.files.push(csv);
    Ok(rows)
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    engine
        .register_fn("grid", grid)
        .register_fn("linspace", |a: Dynamic, b: Dynamic, n: i64| -> Rr<Array> {
            linspace(
                number(&a, "the first value")?,
                number(&b, "the last value")?,
                n,
            )
        })
        .register_fn("column", |rows: Array, key: &str| -> Rr<Array> {
            rows.iter()
                .enumerate()
                .map(|(i, r)| {
                    let Some(map) = r.read_lock::<Map>() else {
                        return Err(fail(format!(
                            "column: row {i} is {}, not a map",
                            describe_type(r)
                        )));
                    };
                    match map.get(key) {
                        Some(v) => Ok(v.clone()),
                        // A failed sweep point keeps its place, without a value.
                        None if map.get("ok").and_then(|o| o.as_bool().ok()) == Some(false) => {
                            Ok(Dynamic::UNIT)
                        }
                        None => {
                            let keys: Vec<&str> = map.keys().map(|k| k.as_str()).collect();
                            let hint = runner::suggest::nearest(key, keys.iter().copied())
                                .map(|s| format!("; did you mean \"{s}\"?"))
                                .unwrap_or_default();
                            Err(fail(format!(
                                "column: row {i} has no field \"{key}\"{hint} (it has: {})",
                                keys.join(", ")
                            )))
                        }
                    }
                })
                .collect()
        });
    let c = ctx.clone();
    engine.register_fn(
        "sweep",
        move |ncc: NativeCallContext, name: &str, points: Array, f: FnPtr| -> Rr<Array> {
            sweep(&ncc, &c, name, points, f)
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
        let text: Vec<String> = points
            .iter()
            .map(|p| {
                let m = p.read_lock::<Map>().unwrap();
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

    #[test]
    fn ids_depend_on_values_only() {
        let a = serde_json::json!({"x": 1.0, "gear": 3});
        let b = serde_json::json!({"gear": 3, "x": 1.0});
        assert_eq!(point_id(&a), point_id(&b));
        assert_ne!(
            point_id(&a),
            point_id(&serde_json::json!({"x": 2.0, "gear": 3}))
        );
        assert_eq!(point_id(&a).len(), 12);
    }
}
