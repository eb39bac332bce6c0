//! Probabilities from counts: the exact (Clopper–Pearson) and the Wilson score
//! interval of k events in n trials, and `probability(name, events)`, which reports a
//! sweep's pass/fail column as an estimate with both intervals.

use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, Map};
use serde_json::Value;
use statrs::function::beta::inv_beta_reg;

use crate::call::{describe_type, fail, number, RhaiResultOf};
use crate::context::Context;
use crate::sampling::phi_inv;

/// The confidence level when none is given.
pub const DEFAULT_LEVEL: f64 = 0.95;

fn check_counts(what: &str, k: i64, n: i64, level: f64) -> Result<(), String> {
    if n < 1 {
        return Err(format!("{what}: n must be at least 1, not {n}"));
    }
    if k < 0 || k > n {
        return Err(format!("{what}: k = {k} must lie in 0..={n} (n)"));
    }
    if !(level > 0.0 && level < 1.0) {
        return Err(format!(
            "{what}: the confidence level must lie strictly between 0 and 1, not {level}"
        ));
    }
    Ok(())
}

/// The Clopper–Pearson interval of k in n at `level`: the quantiles α/2 of
/// Beta(k, n − k + 1) and 1 − α/2 of Beta(k + 1, n − k); 0 and 1 at the ends.
pub fn clopper_pearson(k: i64, n: i64, level: f64) -> Result<(f64, f64), String> {
    check_counts("clopper_pearson", k, n, level)?;
    let alpha = 1.0 - level;
    let (kf, nf) = (k as f64, n as f64);
    let low = if k == 0 {
        0.0
    } else {
        inv_beta_reg(kf, nf - kf + 1.0, alpha / 2.0)
    };
    let high = if k == n {
        1.0
    } else {
        inv_beta_reg(kf + 1.0, nf - kf, 1.0 - alpha / 2.0)
    };
    Ok((low, high))
}

/// The Wilson score interval of k in n at `level`.
pub fn wilson(k: i64, n: i64, level: f64) -> Result<(f64, f64), String> {
    check_counts("wilson", k, n, level)?;
    let z = phi_inv(1.0 - (1.0 - level) / 2.0);
    let (p, nf) = (k as f64 / n as f64, n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = z / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    Ok(((centre - half).max(0.0), (centre + half).min(1.0)))
}

fn interval(low: f64, high: f64) -> Map {
    let mut m = Map::new();
    m.insert("low".into(), low.into());
    m.insert("high".into(), high.into());
    m
}

fn level_of(options: &Map, what: &str) -> RhaiResultOf<f64> {
    for k in options.keys() {
        if k.as_str() != "level" {
            return Err(fail(format!(
                "{what}: unknown option \"{k}\"; it takes: level"
            )));
        }
    }
    match options.get("level") {
        Some(v) => number(v, &format!("{what}: level")),
        None => Ok(DEFAULT_LEVEL),
    }
}

/// The count of `true` in an array of bools.
fn count(what: &str, events: &Array) -> RhaiResultOf<(i64, i64)> {
    let mut k = 0;
    for (i, e) in events.iter().enumerate() {
        match e.as_bool() {
            Ok(true) => k += 1,
            Ok(false) => {}
            Err(_) if e.is_unit() => {
                return Err(fail(format!(
                    "{what}: item {i} is () (a failed sweep point?): leaving it out would bias the estimate; fix the point or decide what it counts as"
                )))
            }
            Err(_) => {
                return Err(fail(format!(
                    "{what}: item {i} is {}; the events are bools (true: the event happened)",
                    describe_type(e)
                )))
            }
        }
    }
    Ok((k, events.len() as i64))
}

/// `probability(name, events, level)`: the estimate and both intervals, reported as
/// the figures `name`, `name_cp_low`, `name_cp_high`, `name_wilson_low`,
/// `name_wilson_high`, `name_k`, `name_n`.
fn probability(ctx: &Context, name: &str, events: &Array, options: &Map) -> RhaiResultOf<Map> {
    const F: &str = "probability";
    let level = level_of(options, F)?;
    let (k, n) = count(F, events)?;
    let (cp_low, cp_high) = clopper_pearson(k, n, level).map_err(fail)?;
    let (w_low, w_high) = wilson(k, n, level).map_err(fail)?;
    let p = k as f64 / n as f64;
    let figures = [
        (name.to_string(), Value::from(p)),
        (format!("{name}_cp_low"), Value::from(cp_low)),
        (format!("{name}_cp_high"), Value::from(cp_high)),
        (format!("{name}_wilson_low"), Value::from(w_low)),
        (format!("{name}_wilson_high"), Value::from(w_high)),
        (format!("{name}_k"), Value::from(k)),
        (format!("{name}_n"), Value::from(n)),
    ];
    for (figure, value) in figures {
        crate::checks::push_figure(ctx, &figure, value, Some("1"))?;
    }
    let mut m = Map::new();
    m.insert("p".into(), p.into());
    m.insert("k".into(), k.into());
    m.insert("n".into(), n.into());
    m.insert("level".into(), level.into());
    m.insert("clopper_pearson".into(), interval(cp_low, cp_high).into());
    m.insert("wilson".into(), interval(w_low, w_high).into());
    Ok(m)
}

/// Registers `clopper_pearson`, `wilson` and `probability`.
pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    type Interval = fn(i64, i64, f64) -> Result<(f64, f64), String>;
    for (symbol, f) in [
        ("clopper_pearson", clopper_pearson as Interval),
        ("wilson", wilson as Interval),
    ] {
        engine.register_fn(symbol, move |k: i64, n: i64| -> RhaiResultOf<Map> {
            let (low, high) = f(k, n, DEFAULT_LEVEL).map_err(fail)?;
            Ok(interval(low, high))
        });
        engine.register_fn(
            symbol,
            move |k: i64, n: i64, level: Dynamic| -> RhaiResultOf<Map> {
                let level = number(&level, &format!("{symbol}: level"))?;
                let (low, high) = f(k, n, level).map_err(fail)?;
                Ok(interval(low, high))
            },
        );
    }
    let c = ctx.clone();
    engine.register_fn("probability", move |name: &str, events: Array| {
        probability(&c, name, &events, &Map::new())
    });
    let c = ctx.clone();
    engine.register_fn(
        "probability",
        move |name: &str, events: Array, options: Map| probability(&c, name, &events, &options),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_ends_are_closed_forms() {
        // 0 of n: the upper bound solves (1 - p)^n = alpha/2; n of n: p^n = alpha/2.
        let n = 30;
        let (lo, hi) = clopper_pearson(0, n, 0.95).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025f64.powf(1.0 / 30.0))).abs() < 1e-12);
        let (lo, hi) = clopper_pearson(n, n, 0.95).unwrap();
        assert_eq!(hi, 1.0);
        assert!((lo - 0.025f64.powf(1.0 / 30.0)).abs() < 1e-12);
    }

    #[test]
    fn bad_counts_are_named() {
        assert!(clopper_pearson(3, 2, 0.95).unwrap_err().contains("k = 3"));
        assert!(wilson(0, 0, 0.95).unwrap_err().contains("n must be"));
        assert!(wilson(1, 2, 1.0).unwrap_err().contains("confidence level"));
    }
}
