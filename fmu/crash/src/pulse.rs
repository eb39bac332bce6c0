//! Speed and acceleration from a displacement record: the paper's forward differences,
//! and the SAE J211-1 / ISO 6487 route (CFC channel-class filter, zero phase, then
//! central differences).
//!
//! # The paper's forward differences (paper 3, Table 1)
//!
//! `v_i = (x_{i+1} − x_i)/(t_{i+1} − t_i)`, then `a_i` likewise from v, both assigned to
//! t_i as the paper's table does. They need samples after t_i, so at the end of the
//! record they are explicitly replaced by the last ones that exist (backward
//! differences): `v_{N−1} = v_{N−2}` and `a_{N−2} = a_{N−1} = a_{N−3}`. The paper's own
//! last rows (v at 160 ms, a at 152 and 160 ms) cannot be derived from its displacement
//! column at all: they need samples after 160 ms (see the Table 1 tests).
//!
//! # SAE J211-1 (MAR95) Appendix C / ISO 6487 Annex A: the CFC filter
//!
//! A 2-pole Butterworth low-pass, designed by the bilinear transform with prewarping,
//! run forward and then backward over the data: a 4-pole filter with no phase shift.
//! For channel frequency class CFC and sample interval T:
//!
//! ```text
//! ωd = 2π · CFC · 2.0775        ωa = sin(ωd T/2) / cos(ωd T/2)
//! a0 = ωa² / (1 + √2 ωa + ωa²)  a1 = 2 a0   a2 = a0
//! b1 = −2 (ωa² − 1) / (1 + √2 ωa + ωa²)
//! b2 = (−1 + √2 ωa − ωa²) / (1 + √2 ωa + ωa²)
//! y_t = a0 x_t + a1 x_{t−1} + a2 x_{t−2} + b1 y_{t−1} + b2 y_{t−2}
//! ```
//!
//! Each pass is −3 dB at the design frequency 2.0775 CFC. The pair of passes squares the gain,
//! so the phaseless filter is −3 dB where one pass is −1.5 dB. That is at
//! (√2 − 1)^¼ · 2.0775 CFC = 1.6667 CFC, J211's F_N: 100, 300, 1000 and 1650 Hz for CFC 60,
//! 180, 600 and 1000 (the last is J211's rounding of 1667 Hz).
//!
//! The ends, explicitly: each end is padded by point (odd) reflection, 2x₀ − x_k, over 10 ms
//! of samples. SAE J211/1 recommends mirror padding of at least 10 ms of samples, as Altair's
//! J211/1 MAR95 filter `saefilt95` documents. The odd reflection keeps the value and the
//! slope continuous, which matters for a displacement. Each pass starts in its steady state
//! for its first sample, as if the signal had stood there forever. This is what
//! `scipy.signal.filtfilt(b, a, x, padtype="odd", padlen=n)` does, which the test suite uses
//! as the independent reference. The reflection needs a record that lasts the padding: the
//! J211 route ([`filtered_differences`]) refuses one shorter than 10 ms.
//!
//! The record must be sampled uniformly and at least 10 CFC (6 F_N). FlexPro's
//! implementation of ISO 6487 / J211 requires more than 6 times the −3 dB frequency. The
//! design formula itself breaks down at 4.155 CFC, where ωd reaches the Nyquist rate.
//!
//! J211-1 defines four channel frequency classes, [`J211_CLASSES`]: 60, 180, 600 and
//! 1000. Any other CFC runs the same design formula outside them, an extrapolation that
//! no J211 corridor covers. So a record needs at least 600 Hz for the lowest class:
//! paper 3's Table 1, sampled at 125 Hz (8 ms), allows at most CFC 12.5, no class.

use crate::Error;

/// Speed and acceleration of a displacement record, sample by sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Derivatives {
    /// The displacement the differences were taken of (the filtered one on the CFC route).
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
}

/// The paper's forward differences, with the end of the record handled as the module
/// documentation says. Needs at least 3 samples.
pub fn forward_differences(t: &[f64], x: &[f64]) -> Result<Derivatives, Error> {
    crate::criteria::check_series(t, &[("x", x)], 3)?;
    let n = t.len();
    let slope = |y: &[f64], i: usize| (y[i + 1] - y[i]) / (t[i + 1] - t[i]);
    let mut v: Vec<f64> = (0..n - 1).map(|i| slope(x, i)).collect();
    v.push(v[n - 2]);
    let mut a: Vec<f64> = (0..n - 2).map(|i| slope(&v, i)).collect();
    a.push(a[n - 3]);
    a.push(a[n - 3]);
    Ok(Derivatives {
        x: x.to_vec(),
        v,
        a,
    })
}

/// Central differences of a uniformly sampled x: second order inside; at the first and
/// last sample the one-sided three-point formulas (second order for v, first order for
/// a). Needs at least 3 samples.
pub fn central_differences(x: &[f64], dt: f64) -> Derivatives {
    let n = x.len();
    let mut v = vec![0.0; n];
    let mut a = vec![0.0; n];
    for i in 1..n - 1 {
        v[i] = (x[i + 1] - x[i - 1]) / (2.0 * dt);
        a[i] = (x[i + 1] - 2.0 * x[i] + x[i - 1]) / (dt * dt);
    }
    v[0] = (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * dt);
    v[n - 1] = (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * dt);
    a[0] = a[1];
    a[n - 1] = a[n - 2];
    Derivatives {
        x: x.to_vec(),
        v,
        a,
    }
}

/// The factor from the channel frequency class to the design frequency of one pass
/// (SAE J211-1 MAR95, Appendix C; ISO 6487 uses 25/12 = 2.0833 instead).
pub const DESIGN_FACTOR: f64 = 2.0775;

/// The lowest sample rate accepted, as a multiple of the CFC.
pub const MIN_RATE_PER_CFC: f64 = 10.0;

/// The channel frequency classes of SAE J211-1 (MAR95) and ISO 6487.
pub const J211_CLASSES: [f64; 4] = [60.0, 180.0, 600.0, 1000.0];

/// The padding at each end \[s\] (SAE J211/1's recommended minimum).
pub const PADDING: f64 = 0.010;

/// Relative jitter of the sample interval that the filter accepts: 0.1 % moves its
/// frequencies by 0.1 %, far inside J211's ±0.5 dB pass-band corridor.
pub const MAX_JITTER: f64 = 1e-3;

/// One CFC filter, designed for a sample interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cfc {
    pub cfc: f64,
    pub dt: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
    pub b1: f64,
    pub b2: f64,
}

impl Cfc {
    /// The J211-1 coefficients for class `cfc` \[Hz\] at sample interval `dt` \[s\].
    pub fn new(cfc: f64, dt: f64) -> Result<Cfc, Error> {
        if !(cfc.is_finite() && cfc > 0.0 && dt.is_finite() && dt > 0.0) {
            return Err(Error::new(format!(
                "CFC {cfc} at a sample interval of {dt} s: both must be positive"
            )));
        }
        let rate = 1.0 / dt;
        if rate < MIN_RATE_PER_CFC * cfc {
            let classes = J211_CLASSES
                .iter()
                .filter(|&&c| c * MIN_RATE_PER_CFC <= rate)
                .map(|c| c.to_string())
                .collect::<Vec<_>>();
            let allowed = if classes.is_empty() {
                format!(
                    "no J211 class: those need at least {} Hz, and at {rate} Hz the highest \
                     CFC is {}, an extrapolation of J211's formula",
                    J211_CLASSES[0] * MIN_RATE_PER_CFC,
                    rate / MIN_RATE_PER_CFC
                )
            } else {
                format!("the J211 classes {}", classes.join(", "))
            };
            return Err(Error::new(format!(
                "CFC {cfc} needs a sample rate of at least {} Hz; the record has {rate} Hz \
                 (sample interval {dt} s), which allows {allowed}",
                MIN_RATE_PER_CFC * cfc
            )));
        }
        let wd = 2.0 * std::f64::consts::PI * cfc * DESIGN_FACTOR;
        let wa = (wd * dt / 2.0).sin() / (wd * dt / 2.0).cos();
        let s2 = std::f64::consts::SQRT_2;
        let den = 1.0 + s2 * wa + wa * wa;
        let a0 = wa * wa / den;
        Ok(Cfc {
            cfc,
            dt,
            a0,
            a1: 2.0 * a0,
            a2: a0,
            b1: -2.0 * (wa * wa - 1.0) / den,
            b2: (-1.0 + s2 * wa - wa * wa) / den,
        })
    }

    /// The padding at each end: 10 ms of samples, at most all but the first sample (a
    /// series shorter than that gets less than J211's 10 ms: [`filtered_differences`]
    /// refuses it).
    pub fn padding(&self, n: usize) -> usize {
        self.full_padding().clamp(1, n.saturating_sub(1).max(1))
    }

    /// 10 ms of samples.
    fn full_padding(&self) -> usize {
        (PADDING / self.dt).ceil() as usize
    }

    /// One pass of the 2-pole filter over `x`, in place, started in its steady state
    /// for `x[0]`.
    fn pass(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else { return };
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for s in x.iter_mut() {
            let x0 = *s;
            let y0 = self.a0 * x0 + self.a1 * x1 + self.a2 * x2 + self.b1 * y1 + self.b2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            *s = y0;
        }
    }

    /// The phaseless 4-pole filter: pad, forward pass, backward pass, unpad.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        if n < 2 {
            return x.to_vec();
        }
        let pad = self.padding(n);
        let mut ext: Vec<f64> = (1..=pad).rev().map(|k| 2.0 * x[0] - x[k]).collect();
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
        self.pass(&mut ext);
        ext.reverse();
        self.pass(&mut ext);
        ext.reverse();
        ext[pad..pad + n].to_vec()
    }
}

/// The sample interval of a uniformly sampled series, or why it is not one.
pub fn uniform_interval(t: &[f64]) -> Result<f64, Error> {
    crate::criteria::check_series(t, &[], 2)?;
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if let Some(i) = (1..t.len()).find(|&i| ((t[i] - t[i - 1]) - dt).abs() > MAX_JITTER * dt) {
        return Err(Error::new(format!(
            "the CFC filter needs a uniform sample interval: t[{i}] - t[{}] = {} s differs from \
             the mean interval {dt} s by more than {} %",
            i - 1,
            t[i] - t[i - 1],
            MAX_JITTER * 100.0
        )));
    }
    Ok(dt)
}

/// The J211 route: CFC-filter the displacement, then central differences. The record
/// must last at least the 10 ms that each end is padded with.
pub fn filtered_differences(t: &[f64], x: &[f64], cfc: f64) -> Result<Derivatives, Error> {
    crate::criteria::check_series(t, &[("x", x)], 3)?;
    let dt = uniform_interval(t)?;
    let filter = Cfc::new(cfc, dt)?;
    let pad = filter.full_padding();
    if x.len() <= pad {
        return Err(Error::new(format!(
            "the record lasts {} s ({} samples); the CFC filter pads each end with {PADDING} s \
             ({pad} samples at {dt} s) of its mirror image (SAE J211/1's minimum), which \
             needs a record of at least {} samples",
            t[t.len() - 1] - t[0],
            x.len(),
            pad + 1
        )));
    }
    Ok(central_differences(&filter.filter(x), dt))
}
