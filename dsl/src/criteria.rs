//! The crash library's criteria on any series a script has: a run's column
//! (`r.series("a")` with `r.times`), a record read with `read_csv`, arrays it built.
//! They carry the names of the Crash FMU's outputs, so that a scenario can check
//! `HIC15 < limit` on a simulated pulse. Also the library's two routes from a
//! displacement record to speed and acceleration: paper 3's forward differences and
//! the SAE J211 CFC filter. Every number comes from the `crash` crate, the code behind
//! the FMU's outputs: this module only converts arrays and names the fields.

use rhai::{Array, Dynamic, Engine, Map};

use crate::call::{fail, number, RhaiResultOf};
use crash::criteria;

/// Standard gravity \[m/s²\], the Crash FMU's default `g` (3rd CGPM, 1901).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The numbers of a series, or an error naming the function, the series and the item.
fn series(function: &str, what: &str, values: &Array) -> RhaiResultOf<Vec<f64>> {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| number(v, &format!("{function}: {what}[{i}]")))
        .collect()
}

/// A refusal of the library, named after the script function.
fn refused(function: &str) -> impl Fn(crash::Error) -> Box<rhai::EvalAltResult> + '_ {
    move |e| fail(format!("{function}: {e}"))
}

fn map(fields: impl IntoIterator<Item = (&'static str, Dynamic)>) -> Map {
    fields.into_iter().map(|(k, v)| (k.into(), v)).collect()
}

fn floats(values: &[f64]) -> Dynamic {
    values
        .iter()
        .map(|&v| Dynamic::from_float(v))
        .collect::<Array>()
        .into()
}

/// `pulse_criteria(t, a, g)`: every acceleration criterion of a(t) \[m/s²\].
fn pulse_criteria(t: &Array, a: &Array, g: f64) -> RhaiResultOf<Map> {
    const F: &str = "pulse_criteria";
    let c = criteria::pulse(&series(F, "t", t)?, &series(F, "a", a)?, g).map_err(refused(F))?;
    let f = Dynamic::from_float;
    Ok(map([
        ("a_peak_g", f(c.a_peak_g)),
        ("t_peak", f(c.t_peak)),
        ("clip3ms_g", f(c.clip3ms_g)),
        ("GSI", f(c.gsi)),
        ("HIC15", f(c.hic15.value)),
        ("HIC15_t1", f(c.hic15.t1)),
        ("HIC15_t2", f(c.hic15.t2)),
        ("HIC36", f(c.hic36.value)),
        ("HIC36_t1", f(c.hic36.t1)),
        ("HIC36_t2", f(c.hic36.t2)),
        ("delta_v", f(c.delta_v)),
        ("one_sign", c.one_sign.into()),
    ]))
}

/// `deformation_criteria(t, x, v)`.
fn deformation_criteria(t: &Array, x: &Array, v: &Array) -> RhaiResultOf<Map> {
    const F: &str = "deformation_criteria";
    let c = criteria::deformation(
        &series(F, "t", t)?,
        &series(F, "x", x)?,
        &series(F, "v", v)?,
    )
    .map_err(refused(F))?;
    let f = Dynamic::from_float;
    Ok(map([
        ("x_max", f(c.x_max)),
        ("t_x_max", f(c.t_x_max)),
        ("x_perm", f(c.x_perm)),
        ("t_x_perm", f(c.t_x_perm)),
        ("restitution", f(c.restitution)),
    ]))
}

fn derivatives(d: &crash::pulse::Derivatives) -> Map {
    map([
        ("x", floats(&d.x)),
        ("v", floats(&d.v)),
        ("a", floats(&d.a)),
    ])
}

pub fn register(engine: &mut Engine) {
    engine
        .register_fn("pulse_criteria", |t: Array, a: Array| {
            pulse_criteria(&t, &a, STANDARD_GRAVITY)
        })
        .register_fn("pulse_criteria", |t: Array, a: Array, g: Dynamic| {
            pulse_criteria(&t, &a, number(&g, "pulse_criteria: g")?)
        })
        .register_fn("deformation_criteria", |t: Array, x: Array, v: Array| {
            deformation_criteria(&t, &x, &v)
        })
        .register_fn(
            "forward_differences",
            |t: Array, x: Array| -> RhaiResultOf<Map> {
                const F: &str = "forward_differences";
                let d =
                    crash::pulse::forward_differences(&series(F, "t", &t)?, &series(F, "x", &x)?)
                        .map_err(refused(F))?;
                Ok(derivatives(&d))
            },
        )
        .register_fn(
            "cfc_differences",
            |t: Array, x: Array, cfc: Dynamic| -> RhaiResultOf<Map> {
                const F: &str = "cfc_differences";
                let d = crash::pulse::filtered_differences(
                    &series(F, "t", &t)?,
                    &series(F, "x", &x)?,
                    number(&cfc, "cfc_differences: cfc")?,
                )
                .map_err(refused(F))?;
                Ok(derivatives(&d))
            },
        );
}
