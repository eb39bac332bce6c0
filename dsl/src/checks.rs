//! `check(...)` and its tolerance forms, `report(name, value)` and `regress(name,
//! options)`: what decides a scenario's verdict. Each check is recorded with the
//! values it compared; each returns whether it passed, so a script can go on
//! accordingly.

use std::sync::Arc;

use rhai::{Dynamic, Engine, Map};
use serde_json::Value;

use crate::call::{fail, number, outside_points, RhaiResultOf};
use crate::context::Context;
use crate::report::{Check, Figure, Tolerance};
use crate::rows::to_json;

fn record(
    ctx: &Context,
    name: &str,
    passed: bool,
    values: Vec<(&str, Value)>,
) -> RhaiResultOf<bool> {
    outside_points("check")?;
    let mut report = ctx.report();
    if report.checks.iter().any(|c| c.name == name) {
        return Err(fail(format!(
            "a check named \"{name}\" was already made; give each check its own name"
        )));
    }
    report.checks.push(Check {
        name: name.to_string(),
        passed,
        values: values
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    });
    Ok(passed)
}

/// Whether the numbers of `values` rise (`rising`) or fall strictly, skipping `()`
/// (failed sweep points); the index of the first value that breaks the order, and
/// the values as recorded (`()` as null).
fn monotone(values: &rhai::Array, rising: bool) -> RhaiResultOf<(bool, Option<usize>, Vec<Value>)> {
    let mut last: Option<f64> = None;
    let mut first_break = None;
    let mut recorded = Vec::with_capacity(values.len());
    for (i, v) in values.iter().enumerate() {
        if v.is_unit() {
            recorded.push(Value::Null);
            continue;
        }
        let x = number(v, "each value")?;
        recorded.push(num(x));
        if let Some(prev) = last {
            let ordered = if rising { x > prev } else { x < prev };
            if !ordered && first_break.is_none() {
                first_break = Some(i);
            }
        }
        last = Some(x);
    }
    let numbers = recorded.iter().filter(|v| !v.is_null()).count();
    if numbers < 2 {
        let of = if numbers == 1 {
            "one number"
        } else {
            "no number"
        };
        return Err(fail(format!(
            "an order needs at least two numbers to compare, and there is {of} among the {} values (the others are missing)",
            values.len()
        )));
    }
    Ok((first_break.is_none(), first_break, recorded))
}

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// `regress(name, #{ rel, abs, time, columns, skip })`: how a file or figure is
/// compared with its reference; every key is optional.
fn regress(ctx: &Context, name: &str, options: &Map) -> RhaiResultOf<()> {
    outside_points("regress")?;
    let mut t = Tolerance::default_for(name);
    for (key, value) in options {
        let positive = |what: &str| -> RhaiResultOf<f64> {
            let x = number(value, what)?;
            if x.is_finite() && x >= 0.0 {
                Ok(x)
            } else {
                Err(fail(format!(
                    "regress(\"{name}\"): {key} = {x} must be a number of at least 0"
                )))
            }
        };
        match key.as_str() {
            "rel" => t.rel = positive("rel")?,
            "abs" => t.abs = positive("abs")?,
            "time" => t.time = Some(positive("time")?),
            "skip" => {
                t.skip = value.as_bool().map_err(|_| {
                    fail(format!("regress(\"{name}\"): skip is true or false"))
                })?
            }
            "columns" => {
                let list = value.clone().try_cast::<rhai::Array>().ok_or_else(|| {
                    fail(format!("regress(\"{name}\"): columns is an array of names"))
                })?;
                t.columns = list.iter().map(|c| c.to_string()).collect();
            }
            other => {
                return Err(fail(format!(
                    "regress(\"{name}\"): no option \"{other}\"; the options are rel, abs, time, columns and skip"
                )))
            }
        }
    }
    let mut report = ctx.report();
    if report.regress.iter().any(|r| r.name == name) {
        return Err(fail(format!("regress(\"{name}\") was already called")));
    }
    report.regress.push(t);
    Ok(())
}

/// Records a figure (as `report` does): not inside sweep points, each name once.
pub fn push_figure(
    ctx: &Context,
    name: &str,
    value: Value,
    unit: Option<&str>,
) -> RhaiResultOf<()> {
    outside_points("report")?;
    let mut report = ctx.report();
    if report.figures.iter().any(|f| f.name == name) {
        return Err(fail(format!("the figure \"{name}\" was already reported")));
    }
    report.figures.push(Figure {
        name: name.to_string(),
        value,
        unit: unit.map(str::to_string),
    });
    Ok(())
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    let c = ctx.clone();
    engine.register_fn(
        "regress",
        move |name: &str, options: Map| -> RhaiResultOf<()> { regress(&c, name, &options) },
    );
    let c = ctx.clone();
    engine.register_fn(
        "check",
        move |name: &str, passed: bool| -> RhaiResultOf<bool> {
            record(&c, name, passed, Vec::new())
        },
    );
    let c = ctx.clone();
    engine.register_fn(
        "check",
        move |name: &str, passed: bool, values: Map| -> RhaiResultOf<bool> {
            let values = values
                .iter()
                .map(|(k, v)| Ok((k.as_str(), to_json(v)?)))
                .collect::<RhaiResultOf<Vec<_>>>()?;
            record(&c, name, passed, values)
        },
    );
    let c = ctx.clone();
    engine.register_fn(
        "check_near",
        move |name: &str,
              actual: Dynamic,
              expected: Dynamic,
              tolerance: Dynamic|
              -> RhaiResultOf<bool> {
            let a = number(&actual, "the actual value")?;
            let e = number(&expected, "the expected value")?;
            let tol = number(&tolerance, "the tolerance")?;
            if tol.is_nan() || tol < 0.0 {
                return Err(fail(format!("the tolerance {tol} must be at least 0")));
            }
            let diff = a - e;
            record(
                &c,
                name,
                diff.abs() <= tol,
                vec![
                    ("actual", num(a)),
                    ("expected", num(e)),
                    ("tolerance", num(tol)),
                    ("difference", num(diff)),
                ],
            )
        },
    );
    let c = ctx.clone();
    engine.register_fn(
        "check_rel",
        move |name: &str,
              actual: Dynamic,
              expected: Dynamic,
              relative: Dynamic|
              -> RhaiResultOf<bool> {
            let a = number(&actual, "the actual value")?;
            let e = number(&expected, "the expected value")?;
            let rel = number(&relative, "the relative tolerance")?;
            if rel.is_nan() || rel < 0.0 {
                return Err(fail(format!(
                    "the relative tolerance {rel} must be at least 0"
                )));
            }
            let error = if e == 0.0 {
                a.abs()
            } else {
                (a - e).abs() / e.abs()
            };
            record(
                &c,
                name,
                error <= rel,
                vec![
                    ("actual", num(a)),
                    ("expected", num(e)),
                    ("relative_tolerance", num(rel)),
                    ("relative_error", num(error)),
                ],
            )
        },
    );
    let c = ctx.clone();
    engine.register_fn(
        "check_between",
        move |name: &str, value: Dynamic, low: Dynamic, high: Dynamic| -> RhaiResultOf<bool> {
            let v = number(&value, "the value")?;
            let lo = number(&low, "the lower bound")?;
            let hi = number(&high, "the upper bound")?;
            record(
                &c,
                name,
                lo <= v && v <= hi,
                vec![("value", num(v)), ("low", num(lo)), ("high", num(hi))],
            )
        },
    );
    for (symbol, holds) in [
        ("check_ge", (|a, b| a >= b) as fn(f64, f64) -> bool),
        ("check_gt", |a, b| a > b),
        ("check_le", |a, b| a <= b),
        ("check_lt", |a, b| a < b),
    ] {
        let c = ctx.clone();
        engine.register_fn(
            symbol,
            move |name: &str, value: Dynamic, bound: Dynamic| -> RhaiResultOf<bool> {
                let v = number(&value, "the value")?;
                let b = number(&bound, "the bound")?;
                record(
                    &c,
                    name,
                    holds(v, b),
                    vec![("value", num(v)), ("bound", num(b))],
                )
            },
        );
    }
    for (symbol, rising) in [("check_increasing", true), ("check_decreasing", false)] {
        let c = ctx.clone();
        engine.register_fn(
            symbol,
            move |name: &str, values: rhai::Array| -> RhaiResultOf<bool> {
                let (passed, first_break, recorded) = monotone(&values, rising)?;
                let mut v = vec![("values", Value::Array(recorded))];
                if let Some(i) = first_break {
                    v.push(("first_break_at", Value::from(i)));
                }
                record(&c, name, passed, v)
            },
        );
    }

    let figure =
        |ctx: &Context, name: &str, value: &Dynamic, unit: Option<&str>| -> RhaiResultOf<()> {
            let value = if value.is_unit() {
                Value::Null
            } else {
                to_json(value)?
            };
            push_figure(ctx, name, value, unit)
        };
    let c = ctx.clone();
    engine.register_fn(
        "report",
        move |name: &str, value: Dynamic| -> RhaiResultOf<()> { figure(&c, name, &value, None) },
    );
    let c = ctx.clone();
    engine.register_fn(
        "report",
        move |name: &str, value: Dynamic, unit: &str| -> RhaiResultOf<()> {
            figure(&c, name, &value, Some(unit))
        },
    );
}
