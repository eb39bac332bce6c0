//! Boundary values: `boundary(name, low, high, tolerance, |x| ...)` bisects a
//! parameter until the check the function makes flips, to the stated tolerance (the
//! paper's "boundary values" of a safe manoeuvre); `crossing(xs, ys, level)` reads
//! the same kind of value off a sweep, by linear interpolation between its points.

use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, FnPtr, Map, NativeCallContext};

use crate::call::{describe_type, fail, number, outside_points, Isolated, RhaiResultOf};
use crate::context::Context;
use crate::report::BoundarySummary;

/// What the function said at `x`: a bool, or a number whose sign decides (≥ 0 holds).
fn holds(ncc: &NativeCallContext, f: &FnPtr, x: f64) -> RhaiResultOf<bool> {
    let _isolated = Isolated::enter("a boundary search");
    let value: Dynamic = f.call_within_context(ncc, (Dynamic::from_float(x),))?;
    if let Ok(b) = value.as_bool() {
        return Ok(b);
    }
    if let Ok(v) = number(&value, "") {
        if v.is_nan() {
            return Err(fail(format!("the boundary function returned NaN at {x}")));
        }
        return Ok(v >= 0.0);
    }
    Err(fail(format!(
        "the boundary function must return a bool (the check holds) or a number (a margin, >= 0 holds), not {}",
        describe_type(&value)
    )))
}

/// Bisection: the check must hold at one end and not at the other; then the interval
/// is halved until it is at most `tolerance` wide. For a check that flips once
/// between the ends, the boundary lies in the final interval.
fn search(
    ncc: &NativeCallContext,
    name: &str,
    low: f64,
    high: f64,
    tolerance: f64,
    f: &FnPtr,
) -> RhaiResultOf<BoundarySummary> {
    if !(low < high && low.is_finite() && high.is_finite()) {
        return Err(fail(format!(
            "boundary {name}: the interval [{low}, {high}] must have low < high"
        )));
    }
    if tolerance.is_nan() || tolerance <= 0.0 {
        return Err(fail(format!(
            "boundary {name}: the tolerance {tolerance} must be positive"
        )));
    }
    let mut evaluations = Vec::new();
    let mut eval = |x: f64| -> RhaiResultOf<bool> {
        let h = holds(ncc, f, x)?;
        evaluations.push((x, h));
        Ok(h)
    };
    let at_low = eval(low)?;
    let at_high = eval(high)?;
    if at_low == at_high {
        return Err(fail(format!(
            "boundary {name}: the check {} at both ends ({low} and {high}), so there is no boundary between them to find; widen the interval",
            if at_low { "holds" } else { "fails" }
        )));
    }
    let (mut lo, mut hi) = (low, high);
    while hi - lo > tolerance {
        let mid = lo + (hi - lo) / 2.0;
        if mid <= lo || mid >= hi {
            break; // the interval is as narrow as f64 makes it
        }
        if eval(mid)? == at_low {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let holds_above = at_high;
    Ok(BoundarySummary {
        name: name.to_string(),
        value: if holds_above { hi } else { lo },
        low: lo,
        high: hi,
        tolerance,
        holds_above,
        evaluations,
    })
}

/// The first x at which the piecewise-linear ys(x) reaches `level` from below:
/// interpolated between the two points around it. None if it never does, and none if
/// the first point is already at or above it: the crossing then lies before the
/// sweep, and its first x would be a bound reported as a value. Points without a
/// number (failed sweep points) are skipped.
pub fn crossing(xs: &[Option<f64>], ys: &[Option<f64>], level: f64) -> Option<f64> {
    let mut last: Option<(f64, f64)> = None;
    for (x, y) in xs.iter().zip(ys) {
        let (Some(x), Some(y)) = (*x, *y) else {
            continue;
        };
        if y >= level {
            let (x0, y0) = last?;
            return Some(x0 + (x - x0) * (level - y0) / (y - y0));
        }
        last = Some((x, y));
    }
    None
}

fn optional_numbers(list: &Array, what: &str) -> RhaiResultOf<Vec<Option<f64>>> {
    list.iter()
        .map(|v| {
            if v.is_unit() {
                Ok(None)
            } else {
                number(v, what).map(Some)
            }
        })
        .collect()
}

fn summary_map(b: &BoundarySummary) -> Map {
    let mut m = Map::new();
    m.insert("value".into(), b.value.into());
    m.insert("low".into(), b.low.into());
    m.insert("high".into(), b.high.into());
    m.insert("holds_above".into(), b.holds_above.into());
    m.insert("evaluations".into(), (b.evaluations.len() as i64).into());
    m
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    let c = ctx.clone();
    engine.register_fn(
        "boundary",
        move |ncc: NativeCallContext,
              name: &str,
              low: Dynamic,
              high: Dynamic,
              tolerance: Dynamic,
              f: FnPtr|
              -> RhaiResultOf<Map> {
            outside_points("boundary")?;
            c.claim("boundary search", name)?;
            let b = search(
                &ncc,
                name,
                number(&low, "the low end")?,
                number(&high, "the high end")?,
                number(&tolerance, "the tolerance")?,
                &f,
            )?;
            let map = summary_map(&b);
            c.report().boundaries.push(b);
            Ok(map)
        },
    );
    engine.register_fn(
        "crossing",
        |xs: Array, ys: Array, level: Dynamic| -> RhaiResultOf<Dynamic> {
            if xs.len() != ys.len() {
                return Err(fail(format!(
                    "crossing: {} xs and {} ys; give as many of each",
                    xs.len(),
                    ys.len()
                )));
            }
            let level = number(&level, "the level")?;
            let x = crossing(
                &optional_numbers(&xs, "an x")?,
                &optional_numbers(&ys, "a y")?,
                level,
            );
            Ok(x.map_or(Dynamic::UNIT, Dynamic::from_float))
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_interpolate() {
        let xs: Vec<Option<f64>> = [1.0, 2.0, 3.0, 4.0].map(Some).to_vec();
        let ys = [Some(-3.0), None, Some(-1.0), Some(1.0)];
        // Between (3, -1) and (4, 1); the failed point at 2 is skipped.
        assert_eq!(crossing(&xs, &ys, 0.0), Some(3.5));
        // Between (1, -3) and (3, -1).
        assert_eq!(crossing(&xs, &ys, -2.0), Some(2.0));
        // Already at the level at the first point: the edge of the sweep, not a
        // crossing.
        assert_eq!(crossing(&xs, &ys, -3.0), None);
        assert_eq!(crossing(&xs, &ys, 5.0), None);
    }
}
