//! What every model that integrates inside `fmi2DoStep` needs: how many substeps make a
//! communication step, and the classical Runge–Kutta step.

use crate::ModelError;

/// The most substeps one communication step may take: seconds of computing for any model
/// here. More is a misconfiguration (a long communication step with a tiny internal step),
/// refused with a message rather than left to look like a hang.
pub const MAX_SUBSTEPS: usize = 10_000_000;

/// The number of equal substeps of at most `h_max` that make a step of `h`.
///
/// A step that a master computed with rounding (for example 1e-4 + 4e-17 for a grid of
/// 1e-4) takes the substeps the exact step takes: a ratio within 1e-9 (relative) of a
/// whole number is that number. More than [`MAX_SUBSTEPS`] is an error naming both
/// step sizes.
///
/// Inlined into the models' steps, which call it at every communication step; the
/// errors are built out of line.
#[inline]
pub fn substeps(h: f64, h_max: f64) -> Result<usize, ModelError> {
    // The usual case first, one substep: 0 < h, h - h_max <= 0.99e-9 h_max and
    // h_max < inf (every comparison is false for a NaN) make both finite and
    // positive. The ratio is then below the 1 + 1e-9 that the general case takes
    // as one substep, with a margin for the rounding of the product. A master's
    // rounded step, a hair above h_max, takes this path too.
    if h > 0.0 && h - h_max <= 0.99e-9 * h_max && h_max < f64::INFINITY {
        return Ok(1);
    }
    if !(h.is_finite() && h > 0.0 && h_max.is_finite() && h_max > 0.0) {
        return Err(not_a_step(h, h_max));
    }
    let ratio = h / h_max;
    if ratio > MAX_SUBSTEPS as f64 * (1.0 + 1e-9) {
        return Err(too_many(h, h_max, ratio));
    }
    // ceil(ratio), but a ratio at most 1e-9 (relative) above a whole number is that
    // number. By truncation and a comparison rather than f64::ceil, which is a libm
    // call on baseline x86-64 and shows in the per-step cost of a 1 ms step.
    let whole = ratio as usize;
    let n = if ratio - whole as f64 <= 1e-9 * ratio {
        whole
    } else {
        whole + 1
    };
    Ok(n.max(1))
}

#[cold]
#[inline(never)]
fn not_a_step(h: f64, h_max: f64) -> ModelError {
    format!("substeps of a step h = {h} s with h_max = {h_max} s").into()
}

#[cold]
#[inline(never)]
fn too_many(h: f64, h_max: f64, ratio: f64) -> ModelError {
    let n = ratio.ceil();
    format!(
        "a step of {h} s would take {n:e} substeps of h_max = {h_max} s, more than {MAX_SUBSTEPS:e}: \
         take shorter communication steps or a larger h_max"
    )
    .into()
}

/// A state an explicit integrator can advance: `x + a·d`.
pub trait OdeState: Copy {
    fn axpy(self, a: f64, d: Self) -> Self;
}

impl OdeState for f64 {
    fn axpy(self, a: f64, d: f64) -> f64 {
        self + a * d
    }
}

impl<const N: usize> OdeState for [f64; N] {
    fn axpy(self, a: f64, d: [f64; N]) -> [f64; N] {
        std::array::from_fn(|i| self[i] + a * d[i])
    }
}

/// One classical fourth-order Runge–Kutta step of `dx/dt = f(t, x)` from `(t, x)` over
/// `h`.
pub fn rk4_step<S: OdeState>(f: impl Fn(f64, S) -> S, t: f64, x: S, h: f64) -> S {
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, x.axpy(h / 2.0, k1));
    let k3 = f(t + h / 2.0, x.axpy(h / 2.0, k2));
    let k4 = f(t + h, x.axpy(h, k3));
    // x + h/6 (k1 + 2 k2 + 2 k3 + k4), as four updates so that any state type works.
    x.axpy(h / 6.0, k1)
        .axpy(h / 3.0, k2)
        .axpy(h / 3.0, k3)
        .axpy(h / 6.0, k4)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every step within 4 000 representable values of the boundaries of one
    /// substep (h_max, and h_max (1 + 1e-9) where rounding ends), for several h_max:
    /// the count the documented rule gives, by floor and ceil of the ratio.
    #[test]
    fn one_substep_ends_where_the_rule_says() {
        let rule = |h: f64, h_max: f64| {
            let ratio = h / h_max;
            let below = ratio.floor();
            if ratio - below <= 1e-9 * ratio {
                (below as usize).max(1)
            } else {
                below as usize + 1
            }
        };
        let step = |x: f64, k: i64| f64::from_bits((x.to_bits() as i64 + k) as u64);
        for h_max in [1e-3, 1e-4, 0.1, 3e-6, 0.0123] {
            for edge in [h_max, h_max * (1.0 + 1e-9)] {
                for k in -4000..4000 {
                    let h = step(edge, k);
                    assert_eq!(
                        substeps(h, h_max).unwrap(),
                        rule(h, h_max),
                        "h = {h:e}, h_max = {h_max:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn substeps_round_up_but_not_for_rounding() {
        assert_eq!(substeps(0.01, 1e-3).unwrap(), 10);
        assert_eq!(
            substeps(1e-4 + 4e-17, 1e-4).unwrap(),
            1,
            "a master's rounding"
        );
        assert_eq!(substeps(1.0000001e-3, 1e-3).unwrap(), 2, "a real excess");
        // Either side of the 1e-9 that counts as rounding.
        assert_eq!(substeps(1e-3 * (1.0 + 0.5e-9), 1e-3).unwrap(), 1);
        assert_eq!(substeps(0.001000000001, 1e-3).unwrap(), 2);
        assert_eq!(substeps(1e-3 * (1.0 + 2e-9), 1e-3).unwrap(), 2);
        assert_eq!(substeps(0.01 * (1.0 + 0.5e-9), 1e-3).unwrap(), 10);
        assert!(
            substeps(f64::INFINITY, f64::MAX).is_err(),
            "no overflow to one substep"
        );
        assert_eq!(substeps(1e-4, 1e-3).unwrap(), 1, "shorter than h_max");
        assert_eq!(substeps(1e-3, 1e-3).unwrap(), 1, "h_max itself");
        assert_eq!(substeps(0.025, 0.01).unwrap(), 3);
        let e = substeps(1e4, 1e-6).unwrap_err().to_string();
        assert!(
            e.contains("1e10 substeps") && e.contains("h_max = 0.000001 s"),
            "{e}"
        );
        assert!(substeps(0.0, 1e-3).is_err() && substeps(1.0, f64::NAN).is_err());
        // Neither the one-substep case nor the general one takes these.
        for (h, h_max) in [
            (-1e-3, 1e-3),
            (f64::NAN, 1e-3),
            (1e-3, f64::INFINITY),
            (f64::INFINITY, f64::INFINITY),
            (1e-3, -1.0),
        ] {
            assert!(substeps(h, h_max).is_err(), "h = {h}, h_max = {h_max}");
        }
        assert_eq!(substeps(1e3, 1e-4).unwrap(), 10_000_000, "the limit itself");
    }

    #[test]
    fn rk4_is_fourth_order_on_the_exponential() {
        // dx/dt = -x from 1: the error of one step is h^5/120 + O(h^6). That is the Taylor
        // remainder of exp(-h) against RK4's degree-4 polynomial. So halving h divides
        // it by 32 to within a few per cent.
        let err = |h: f64| (rk4_step(|_, x: f64| -x, 0.0, 1.0, h) - (-h).exp()).abs();
        let (e1, e2) = (err(0.1), err(0.05));
        assert!(
            (e1 / (0.1f64.powi(5) / 120.0) - 1.0).abs() < 0.1,
            "e1 = {e1}"
        );
        assert!((e1 / e2 / 32.0 - 1.0).abs() < 0.05, "ratio {}", e1 / e2);
    }

    #[test]
    fn rk4_integrates_a_cubic_in_time_exactly() {
        // dx/dt = t^3 (no x): RK4 is Simpson's rule, exact for cubics.
        let x = rk4_step(|t, _: [f64; 2]| [t * t * t, 1.0], 1.0, [0.0, 0.0], 0.5);
        assert!((x[0] - (1.5f64.powi(4) - 1.0) / 4.0).abs() < 1e-15);
        // The weights 1/6 + 1/3 + 1/3 + 1/6 sum to 1 up to one rounding.
        assert!((x[1] - 0.5).abs() <= f64::EPSILON);
    }
}
