//! Seeded sampling: distributions (`uniform`, `normal`, `lognormal`, `truncated`) and
//! the designs that draw points from them (`sample`: independent draws; `latin_hypercube`;
//! `sobol`), as the rows of points a sweep takes ([`Rows`]).
//!
//! Every design makes a point in the unit cube and maps each coordinate through its
//! distribution's inverse CDF. So a truncated distribution needs no rejection loop,
//! and every design works with every distribution.
//!
//! A point is a function of the seed and its index alone. Its uniforms come from
//! ChaCha8 keyed by the seed, on the stream numbered by the point's index. A worker,
//! a thread or a shard thus makes the same bits whatever else it makes. The Latin
//! hypercube's permutations (one per dimension) come from the same key on streams
//! counted down from the top, which no point index reaches.

use rand::distr::Open01;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rhai::{Dynamic, Engine, Map};
use sobol::params::JoeKuoD6;
use sobol::Sobol;
use statrs::function::erf::erfc_inv;

use crate::call::{describe_type, fail, number, RhaiResultOf};
use crate::rows::{Cell, Rows, RowsBuilder};

/// A truncation must keep at least this much of its distribution's probability. The
/// inverse CDF works from F(lo) + u (F(hi) − F(lo)); with less mass, the rounding of
/// F near 0 or 1 would be a visible part of the difference.
pub const MIN_TRUNCATED_MASS: f64 = 1e-6;

/// The most dimensions a Sobol design takes (the direction numbers of Joe and Kuo's
/// `new-joe-kuo-6.21201` that the `sobol` crate ships as its standard set go further;
/// a sweep's maps stop well before).
pub const MAX_SOBOL_DIMENSIONS: usize = 1000;

/// A distribution of one parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum Dist {
    /// Uniform on [a, b].
    Uniform { a: f64, b: f64 },
    /// Normal with mean `mu` and standard deviation `sigma`.
    Normal { mu: f64, sigma: f64 },
    /// exp(N(mu, sigma²)): `mu` and `sigma` are the log's.
    LogNormal { mu: f64, sigma: f64 },
    /// `inner` restricted to [lo, hi].
    Truncated { inner: Box<Dist>, lo: f64, hi: f64 },
}

/// The standard normal CDF. libm's erfc (musl's, to an ulp or so) rather than
/// statrs's, which is off by some 1e-11 near erfc(-0.7).
fn phi(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// The standard normal quantile, for 0 < p < 1.
pub fn phi_inv(p: f64) -> f64 {
    -std::f64::consts::SQRT_2 * erfc_inv(2.0 * p)
}

impl Dist {
    /// The uniform distribution on [a, b]; a < b, both finite.
    pub fn uniform(a: f64, b: f64) -> Result<Dist, String> {
        if !(a.is_finite() && b.is_finite()) {
            return Err(format!("uniform({a}, {b}): the bounds must be finite"));
        }
        if a >= b {
            return Err(format!(
                "uniform({a}, {b}): the lower bound must be below the upper one"
            ));
        }
        Ok(Dist::Uniform { a, b })
    }

    /// The normal distribution; sigma > 0, both finite.
    pub fn normal(mu: f64, sigma: f64) -> Result<Dist, String> {
        Self::check_mu_sigma("normal", mu, sigma)?;
        Ok(Dist::Normal { mu, sigma })
    }

    /// The log-normal distribution of exp(N(mu, sigma²)); sigma > 0, both finite.
    pub fn lognormal(mu: f64, sigma: f64) -> Result<Dist, String> {
        Self::check_mu_sigma("lognormal", mu, sigma)?;
        Ok(Dist::LogNormal { mu, sigma })
    }

    fn check_mu_sigma(what: &str, mu: f64, sigma: f64) -> Result<(), String> {
        if !(mu.is_finite() && sigma.is_finite()) {
            return Err(format!(
                "{what}({mu}, {sigma}): mu and sigma must be finite"
            ));
        }
        if sigma <= 0.0 {
            return Err(format!(
                "{what}({mu}, {sigma}): sigma must be positive, not {sigma}"
            ));
        }
        Ok(())
    }

    /// `inner` restricted to [lo, hi]: lo < hi, and the interval must hold at least
    /// [`MIN_TRUNCATED_MASS`] of `inner`'s probability.
    pub fn truncated(inner: Dist, lo: f64, hi: f64) -> Result<Dist, String> {
        let what = format!("truncated({}, {lo}, {hi})", inner.describe());
        if lo.is_nan() || hi.is_nan() {
            return Err(format!("{what}: the bounds must be numbers"));
        }
        if lo >= hi {
            return Err(format!(
                "{what}: the lower bound must be below the upper one"
            ));
        }
        let mass = inner.cdf(hi) - inner.cdf(lo);
        if mass.is_nan() || mass < MIN_TRUNCATED_MASS {
            return Err(format!(
                "{what}: the interval holds {mass:e} of the distribution's probability, less than the {MIN_TRUNCATED_MASS:e} the inverse CDF resolves"
            ));
        }
        Ok(Dist::Truncated {
            inner: Box::new(inner),
            lo,
            hi,
        })
    }

    /// The CDF at x.
    pub fn cdf(&self, x: f64) -> f64 {
        match self {
            Dist::Uniform { a, b } => ((x - a) / (b - a)).clamp(0.0, 1.0),
            Dist::Normal { mu, sigma } => phi((x - mu) / sigma),
            Dist::LogNormal { mu, sigma } => {
                if x <= 0.0 {
                    0.0
                } else {
                    phi((x.ln() - mu) / sigma)
                }
            }
            Dist::Truncated { inner, lo, hi } => {
                let (f_lo, f_hi) = (inner.cdf(*lo), inner.cdf(*hi));
                ((inner.cdf(x.clamp(*lo, *hi)) - f_lo) / (f_hi - f_lo)).clamp(0.0, 1.0)
            }
        }
    }

    /// The quantile of u, 0 < u < 1.
    pub fn quantile(&self, u: f64) -> f64 {
        match self {
            Dist::Uniform { a, b } => a + u * (b - a),
            Dist::Normal { mu, sigma } => mu + sigma * phi_inv(u),
            Dist::LogNormal { mu, sigma } => (mu + sigma * phi_inv(u)).exp(),
            Dist::Truncated { inner, lo, hi } => {
                let (f_lo, f_hi) = (inner.cdf(*lo), inner.cdf(*hi));
                // The clamp keeps the rounding of the inverse inside the bounds.
                inner.quantile(f_lo + u * (f_hi - f_lo)).clamp(*lo, *hi)
            }
        }
    }

    /// How a script writes it.
    pub fn describe(&self) -> String {
        match self {
            Dist::Uniform { a, b } => format!("uniform({a}, {b})"),
            Dist::Normal { mu, sigma } => format!("normal({mu}, {sigma})"),
            Dist::LogNormal { mu, sigma } => format!("lognormal({mu}, {sigma})"),
            Dist::Truncated { inner, lo, hi } => {
                format!("truncated({}, {lo}, {hi})", inner.describe())
            }
        }
    }
}

/// How the unit-cube points are made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// Independent uniforms per point.
    Random,
    /// A Latin hypercube: each of n strata of each dimension holds one point.
    LatinHypercube,
    /// Sobol's sequence (Joe–Kuo direction numbers) with a random digital shift.
    Sobol,
}

/// The uniform stream of point `index`: ChaCha8 keyed by the seed, stream `index`.
fn point_rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// The permutation of 0..n of Latin-hypercube dimension `d`, from the seed alone.
fn lhs_permutation(seed: u64, d: usize, n: usize) -> Vec<u32> {
    let mut rng = point_rng(seed, u64::MAX - d as u64);
    let mut strata: Vec<u32> = (0..n as u32).collect();
    strata.shuffle(&mut rng);
    strata
}

/// Unscrambled Sobol points 0..n in `dims` dimensions, as 32-bit integers (a
/// coordinate is the integer / 2^32): the first is the origin.
pub fn sobol_integers(dims: usize, n: usize) -> Result<Vec<Vec<u32>>, String> {
    if dims == 0 || dims > MAX_SOBOL_DIMENSIONS {
        return Err(format!(
            "sobol: {dims} dimensions; it takes 1 to {MAX_SOBOL_DIMENSIONS}"
        ));
    }
    if n as u64 > u64::from(u32::MAX) {
        return Err(format!("sobol: {n} points are more than 2^32 - 1"));
    }
    let params = JoeKuoD6::standard();
    Ok(Sobol::<u32>::new(dims, &params).take(n).collect())
}

/// The unit-cube points of a design: `n` points of `dims` coordinates, each in (0, 1).
/// Point i depends on the seed, i and (for the Latin hypercube's permutations and
/// Sobol's sequence) n, never on which other points are made.
pub fn unit_points(
    design: Design,
    dims: usize,
    n: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>, String> {
    let draws = |index: usize| -> Vec<f64> {
        let mut rng = point_rng(seed, index as u64);
        (0..dims).map(|_| rng.sample(Open01)).collect()
    };
    match design {
        Design::Random => Ok((0..n).map(draws).collect()),
        Design::LatinHypercube => {
            let perms: Vec<Vec<u32>> = (0..dims).map(|d| lhs_permutation(seed, d, n)).collect();
            Ok((0..n)
                .map(|i| {
                    draws(i)
                        .into_iter()
                        .zip(&perms)
                        .map(|(u, perm)| (f64::from(perm[i]) + u) / n as f64)
                        .collect()
                })
                .collect())
        }
        Design::Sobol => {
            // The digital shift: one random 32-bit word per dimension, XORed into
            // every point (it keeps the sequence's nets), from a stream no point uses.
            let mut rng = point_rng(seed, u64::MAX - MAX_SOBOL_DIMENSIONS as u64 - 1);
            let shift: Vec<u32> = (0..dims).map(|_| rng.random()).collect();
            Ok(sobol_integers(dims, n)?
                .into_iter()
                .map(|p| {
                    p.iter()
                        .zip(&shift)
                        // The middle of the point's 2^-32 cell: never 0 or 1.
                        .map(|(v, s)| (f64::from(v ^ s) + 0.5) / 4_294_967_296.0)
                        .collect()
                })
                .collect())
        }
    }
}

/// The points of a design over a map of parameters: the distributions vary (in the
/// map's key order, the dimensions), every other value is held.
fn design_points(what: &str, design: Design, params: Map, n: i64, seed: i64) -> RhaiResultOf<Rows> {
    if n < 1 {
        return Err(fail(format!("{what}: n must be at least 1, not {n}")));
    }
    if seed < 0 {
        return Err(fail(format!(
            "{what}: the seed must be a non-negative integer, not {seed}"
        )));
    }
    let n = n as usize;
    if n > crate::limits::MAX_ARRAY {
        return Err(fail(format!(
            "{what}: {n} points are more than a script holds ({} points)",
            crate::limits::MAX_ARRAY
        )));
    }
    crate::rows::check_size(what, n, params.len(), 0)?;
    let mut varied: Vec<(String, Dist)> = Vec::new();
    let mut held = Map::new();
    for (k, v) in params {
        match v.clone().try_cast::<Dist>() {
            Some(d) => varied.push((k.to_string(), d)),
            None if v.is_array() || v.is_map() => {
                return Err(fail(format!(
                    "{what}: \"{k}\" is {}; give a distribution (uniform, normal, lognormal, truncated) or a value to hold",
                    describe_type(&v)
                )))
            }
            None => {
                held.insert(k, v);
            }
        }
    }
    if varied.is_empty() {
        return Err(fail(format!(
            "{what}: no parameter has a distribution (uniform, normal, lognormal, truncated)"
        )));
    }
    let units = unit_points(design, varied.len(), n, seed as u64).map_err(fail)?;
    let mut points = RowsBuilder::new(what);
    for u in units {
        for (k, v) in &held {
            points.set(k, Cell::of(v.clone()));
        }
        for ((k, d), u) in varied.iter().zip(u) {
            points.set(k, Cell::Float(d.quantile(u)));
        }
        points.end_row()?;
    }
    Ok(points.finish())
}

fn num(v: &Dynamic, function: &str, what: &str) -> RhaiResultOf<f64> {
    number(v, &format!("{function}: {what}"))
}

/// Registers the distributions and the designs.
pub fn register(engine: &mut Engine) {
    engine
        .register_type_with_name::<Dist>("Distribution")
        .register_fn("to_string", |d: &mut Dist| d.describe())
        .register_fn("to_debug", |d: &mut Dist| d.describe())
        .register_fn("uniform", |a: Dynamic, b: Dynamic| -> RhaiResultOf<Dist> {
            Dist::uniform(num(&a, "uniform", "a")?, num(&b, "uniform", "b")?).map_err(fail)
        })
        .register_fn(
            "normal",
            |mu: Dynamic, sigma: Dynamic| -> RhaiResultOf<Dist> {
                Dist::normal(num(&mu, "normal", "mu")?, num(&sigma, "normal", "sigma")?)
                    .map_err(fail)
            },
        )
        .register_fn(
            "lognormal",
            |mu: Dynamic, sigma: Dynamic| -> RhaiResultOf<Dist> {
                Dist::lognormal(
                    num(&mu, "lognormal", "mu")?,
                    num(&sigma, "lognormal", "sigma")?,
                )
                .map_err(fail)
            },
        )
        .register_fn(
            "truncated",
            |d: Dist, lo: Dynamic, hi: Dynamic| -> RhaiResultOf<Dist> {
                Dist::truncated(
                    d,
                    num(&lo, "truncated", "lo")?,
                    num(&hi, "truncated", "hi")?,
                )
                .map_err(fail)
            },
        )
        .register_fn("quantile", |d: Dist, u: Dynamic| -> RhaiResultOf<f64> {
            let u = num(&u, "quantile", "u")?;
            if !(u > 0.0 && u < 1.0) {
                return Err(fail(format!(
                    "quantile({}, {u}): u must lie strictly between 0 and 1",
                    d.describe()
                )));
            }
            Ok(d.quantile(u))
        })
        .register_fn("cdf", |d: Dist, x: Dynamic| -> RhaiResultOf<f64> {
            Ok(d.cdf(num(&x, "cdf", "x")?))
        })
        .register_fn("sample", |params: Map, n: i64, seed: i64| {
            design_points("sample", Design::Random, params, n, seed)
        })
        .register_fn("latin_hypercube", |params: Map, n: i64, seed: i64| {
            design_points("latin_hypercube", Design::LatinHypercube, params, n, seed)
        })
        .register_fn("sobol", |params: Map, n: i64, seed: i64| {
            design_points("sobol", Design::Sobol, params, n, seed)
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobol_starts_as_published() {
        // The first points of the 2-D Sobol sequence (dimension 1: van der Corput in
        // base 2; dimension 2: direction numbers m = 1, 3 of Joe and Kuo), as tabulated
        // e.g. by Bratley and Fox (1988): (0,0), (.5,.5), (.75,.25), (.25,.75),
        // (.375,.375), (.875,.875), (.625,.125), (.125,.625).
        let expected = [
            [0.0, 0.0],
            [0.5, 0.5],
            [0.75, 0.25],
            [0.25, 0.75],
            [0.375, 0.375],
            [0.875, 0.875],
            [0.625, 0.125],
            [0.125, 0.625],
        ];
        let got = sobol_integers(2, 8).unwrap();
        for (p, e) in got.iter().zip(expected) {
            let p: Vec<f64> = p.iter().map(|&v| f64::from(v) / 4_294_967_296.0).collect();
            assert_eq!(p, e);
        }
    }

    #[test]
    fn the_normal_cdf_and_quantile_meet_tabulated_values() {
        // Phi(1) and Phi(-2), to the digits of Abramowitz and Stegun's Table 26.1
        // (and scipy.stats.norm.cdf): a few ulps.
        assert!((phi(1.0) - 0.841_344_746_068_542_9).abs() < 1e-15);
        assert!((phi(-2.0) - 0.022_750_131_948_179_2).abs() < 1e-16);
        assert!((phi_inv(0.975) - 1.959_963_984_540_054).abs() < 1e-14);
    }

    #[test]
    fn latin_hypercube_hits_each_stratum_once() {
        let n = 97;
        let u = unit_points(Design::LatinHypercube, 3, n, 7).unwrap();
        for d in 0..3 {
            let mut hits = vec![0; n];
            for p in &u {
                hits[(p[d] * n as f64).floor() as usize] += 1;
            }
            assert!(hits.iter().all(|&h| h == 1), "dimension {d}: {hits:?}");
        }
    }

    #[test]
    fn a_point_depends_on_its_index_alone() {
        let all = unit_points(Design::Random, 2, 50, 42).unwrap();
        let few = unit_points(Design::Random, 2, 10, 42).unwrap();
        assert_eq!(&all[..10], &few[..]);
        assert_ne!(all, unit_points(Design::Random, 2, 50, 43).unwrap());
    }

    #[test]
    fn bad_parameters_are_named() {
        assert!(Dist::normal(0.0, 0.0)
            .unwrap_err()
            .contains("sigma must be positive"));
        assert!(Dist::uniform(2.0, 1.0).unwrap_err().contains("lower bound"));
        let n = Dist::normal(0.0, 1.0).unwrap();
        assert!(Dist::truncated(n.clone(), 1.0, 1.0)
            .unwrap_err()
            .contains("lower bound"));
        assert!(Dist::truncated(n, 9.0, 10.0)
            .unwrap_err()
            .contains("probability"));
    }
}
