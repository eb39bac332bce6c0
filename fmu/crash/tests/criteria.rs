//! The criteria against closed forms: a half-sine pulse and a constant pulse.

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{close, Noise, G};

use crash::criteria::{self, CLIP_DURATION, HIC15_WINDOW, HIC36_WINDOW};
use std::f64::consts::PI;

/// Γ(3/4) and Γ(5/4) (Abramowitz & Stegun, table 6.1; Γ(5/4) = Γ(1/4)/4).
const GAMMA_3_4: f64 = 1.225_416_702_465_177_6;
const GAMMA_5_4: f64 = 0.906_402_477_055_477;

/// a(t) = -A sin(πt/T) [m/s²] on [0, T], sampled every dt: a deceleration pulse.
fn half_sine(peak_g: f64, duration: f64, dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (duration / dt).round() as usize;
    let t: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
    let a = t
        .iter()
        .map(|&t| -peak_g * G * (PI * t / duration).sin())
        .collect();
    (t, a)
}

/// HIC of a half-sine of A [g] over T through windows up to w_max, in closed form. The best
/// window of width w is centred on the peak, the pulse being symmetric and unimodal. There
/// ∫|a| = (2AT/π) sin(πw/2T), so with u = πw/2T
/// HIC(u) = (2T/π) A^2.5 sin(u)^2.5 u^-1.5. It rises while tan u > 5u/3: to the root
/// u* = 1.0518..., or to the longest window if that comes first.
fn half_sine_hic(a: f64, t: f64, w_max: f64) -> (f64, f64) {
    // tan u - 5u/3 changes sign once on (0.5, 1.5): bisection, 200 halvings.
    let (mut lo, mut hi) = (0.5_f64, 1.5_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid.tan() > 5.0 * mid / 3.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let u = lo.min(PI * w_max / (2.0 * t));
    let w = 2.0 * t * u / PI;
    (w * (a * (2.0 * t / (PI * w)) * u.sin()).powf(2.5), w)
}

/// The tolerance of a criterion of the half-sine sampled every dt over T. The trapezoid
/// misses ∫ sin by (π dt/T)²/12: 8e-9 at T = 100 ms, 2e-7 at 20 ms, with dt = 1e-5 s. GSI
/// and HIC raise that integral to the power 2.5 and carry 2.5 times it. HIC's windows move on
/// the sample grid, which costs a second-order amount at an interior optimum (a
/// window-limited one is centred on the grid here). Four times the trapezoid's error covers
/// them all; the 3 ms clip happens to fall on samples and is exact.
fn sampled(dt: f64, duration: f64) -> f64 {
    4.0 * (PI * dt / duration).powi(2) / 12.0
}

#[test]
fn half_sine_pulse() {
    for (duration, peak_g) in [(0.100, 30.0), (0.020, 80.0)] {
        let dt = 1e-5;
        let (t, a) = half_sine(peak_g, duration, dt);
        let c = criteria::pulse(&t, &a, G).unwrap();
        let what = |s: &str| format!("{s} of a {peak_g} g, {} ms half-sine", duration * 1e3);
        close(c.a_peak_g, peak_g, 1e-12, &what("peak"));
        close(c.t_peak, duration / 2.0, 1e-12, &what("peak time"));
        // Δv = -2AT/π.
        let tol = sampled(dt, duration);
        close(
            c.delta_v,
            -2.0 * peak_g * G * duration / PI,
            tol,
            &what("delta_v"),
        );
        // GSI = A^2.5 (T/π) ∫₀^π sin^2.5 = A^2.5 (T/π) √π Γ(7/4)/Γ(9/4).
        let gamma_7_4 = 0.75 * GAMMA_3_4;
        let gamma_9_4 = 1.25 * GAMMA_5_4;
        let gsi = peak_g.powf(2.5) * duration / PI * PI.sqrt() * gamma_7_4 / gamma_9_4;
        close(c.gsi, gsi, tol, &what("GSI"));
        // The 3 ms clip: |a| ≥ A sin(πt/T) for 3 ms around the peak: A cos(π 3ms / 2T).
        let clip = peak_g * (PI * CLIP_DURATION / (2.0 * duration)).cos();
        close(c.clip3ms_g, clip, tol, &what("3 ms clip"));
        for (hic, w_max, name) in [
            (c.hic15, HIC15_WINDOW, "HIC15"),
            (c.hic36, HIC36_WINDOW, "HIC36"),
        ] {
            let (want, w) = half_sine_hic(peak_g, duration, w_max);
            let limited = w >= w_max * (1.0 - 1e-12);
            close(hic.value, want, tol, &what(name));
            // Centred on the peak, within the grid.
            assert!(
                (hic.t2 - hic.t1 - w).abs() <= dt,
                "{}: window {} s",
                what(name),
                hic.t2 - hic.t1
            );
            assert!(
                ((hic.t1 + hic.t2) / 2.0 - duration / 2.0).abs() <= dt,
                "{}: centre",
                what(name)
            );
            println!(
                "{name} of the {peak_g} g, {} ms half-sine: {:.4} (closed form {want:.4}, window {:.2} ms{})",
                duration * 1e3,
                hic.value,
                w * 1e3,
                if limited { ", the limit" } else { "" }
            );
        }
        assert!(c.one_sign);
    }
}

#[test]
fn constant_pulse() {
    // 40 g for 50 ms, then a 2 ms one: samples every 0.1 ms at exactly -40 g. Exact up
    // to rounding (1e-12).
    for duration in [0.050, 0.002] {
        let n = (duration / 1e-4_f64).round() as usize;
        let t: Vec<f64> = (0..=n).map(|i| i as f64 * 1e-4).collect();
        let a = vec![-40.0 * G; t.len()];
        let c = criteria::pulse(&t, &a, G).unwrap();
        let a25 = 40.0_f64.powf(2.5);
        close(c.a_peak_g, 40.0, 1e-12, "peak");
        assert_eq!(c.t_peak, 0.0, "the first sample that reaches the peak");
        close(c.delta_v, -40.0 * G * duration, 1e-12, "delta_v");
        close(c.gsi, a25 * duration, 1e-12, "GSI");
        // HIC = w A^2.5 grows with the window: the whole pulse or the longest window.
        close(
            c.hic15.value,
            a25 * duration.min(HIC15_WINDOW),
            1e-12,
            "HIC15",
        );
        close(
            c.hic36.value,
            a25 * duration.min(HIC36_WINDOW),
            1e-12,
            "HIC36",
        );
        // Reached for the whole pulse: the clip is A if that lasts 3 ms, else nothing
        // is reached for 3 ms.
        let clip = if duration >= CLIP_DURATION { 40.0 } else { 0.0 };
        assert_eq!(c.clip3ms_g, clip, "{} ms: clip", duration * 1e3);
    }
}

#[test]
fn the_clip_is_cumulative() {
    // Two spikes [ms, g]: 50 g held for 2 ms with 1 ms ramps, and 40 g held for 2 ms.
    // |a| ≥ 40 g for 2 + 2 * (10/50) = 2.4 ms in the first and 2 ms in the second. That is
    // 4.4 ms at 40 g, only 2.4 ms above it, so the cumulative 3 ms clip is 40 g. (The highest
    // level held for 3 ms in one piece would be 25 g, where the first spike alone lasts 3 ms.)
    let pts = [
        (0.0, 0.0),
        (1.0, 50.0),
        (3.0, 50.0),
        (4.0, 0.0),
        (10.0, 0.0),
        (11.0, 40.0),
        (13.0, 40.0),
        (14.0, 0.0),
    ];
    let t: Vec<f64> = pts.iter().map(|p| p.0 * 1e-3).collect();
    let a: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let clip = criteria::clip(&t, &a, CLIP_DURATION).unwrap();
    assert!((clip - 40.0).abs() < 1e-12, "clip {clip}");
    // Just the first spike: 3 ms of 50 - 50 (3 - 2)/2 = 25 g.
    let first = criteria::clip(&t[..4], &a[..4], CLIP_DURATION).unwrap();
    assert!((first - 25.0).abs() < 1e-12, "clip {first}");
}

#[test]
fn sign_changes_and_zero_crossings() {
    // 0 → +10 → -10 → 0 g over three segments of 1 ms; the middle one crosses zero at
    // 1.5 ms. Each segment holds 5 g·ms of |a|.
    let t = [0.0, 1e-3, 2e-3, 3e-3];
    let a = [0.0, 10.0, -10.0, 0.0];
    let c = criteria::pulse(&t, &a, 1.0).unwrap();
    assert!(!c.one_sign);
    assert!(c.delta_v.abs() < 1e-15);
    // Each segment (the middle as two halves of 0.5 ms) gives 1 ms * 10^2.5 / 3.5.
    close(
        c.gsi,
        3e-3 * 10f64.powf(2.5) / 3.5,
        1e-12,
        "GSI with a crossing",
    );
    // Windows on the grid: 1, 2 or 3 segments, w (5 g·ms per ms)^2.5 = w 5^2.5: the
    // whole 3 ms.
    let h = criteria::hic(&t, &a, 0.015).unwrap();
    close(h.value, 3e-3 * 5f64.powf(2.5), 1e-12, "HIC with a crossing");
    assert_eq!((h.t1, h.t2), (0.0, 3e-3));
}

#[test]
fn malformed_series_are_refused() {
    let e = criteria::pulse(&[0.0, 1.0], &[0.0], G).unwrap_err();
    assert_eq!(e.message(), "a has 1 samples and t has 2");
    let e = criteria::pulse(&[0.0, 0.0], &[0.0, 1.0], G).unwrap_err();
    assert_eq!(e.message(), "t[1] = 0 s does not come after t[0] = 0 s");
    let e = criteria::pulse(&[0.0, 1.0], &[f64::NAN, 1.0], G).unwrap_err();
    assert_eq!(e.message(), "a[0] = NaN is not finite");
    let e = criteria::pulse(&[], &[], G).unwrap_err();
    assert!(e.message().contains("at least 1"), "{e}");
    let e = criteria::pulse(&[0.0], &[1.0], 0.0).unwrap_err();
    assert!(e.message().contains("g = 0"), "{e}");
    let mut p = criteria::Pulse::new(G).unwrap();
    p.push(0.1, 1.0).unwrap();
    assert!(p
        .push(0.1, 1.0)
        .unwrap_err()
        .message()
        .contains("does not come after"));
}

#[test]
fn the_single_criteria_are_the_accumulators_values() {
    // peak, delta_v and gsi are one pass each; the same segment arithmetic in the same
    // order as the accumulator's, so equal to the last bit; and against the closed forms
    // of the half-sine (tolerance as in half_sine_pulse).
    let (duration, peak_g, dt) = (0.100, 30.0, 1e-5);
    let (t, a) = half_sine(peak_g, duration, dt);
    let all = criteria::pulse(&t, &a, G).unwrap();
    let a_g: Vec<f64> = a.iter().map(|a| a / G).collect();
    let (peak, t_peak) = criteria::peak(&t, &a).unwrap();
    // The sample at T/2 is -A g sin(π/2) = -A g exactly.
    assert_eq!(peak, peak_g * G);
    assert_eq!(t_peak, all.t_peak);
    close(t_peak, duration / 2.0, 1e-12, "peak time");
    let dv = criteria::delta_v(&t, &a).unwrap();
    assert_eq!(dv, all.delta_v);
    close(
        dv,
        -2.0 * peak_g * G * duration / PI,
        sampled(dt, duration),
        "delta_v",
    );
    let gsi = criteria::gsi(&t, &a_g).unwrap();
    assert_eq!(gsi, all.gsi);
    // The same pulse given in g through the accumulator with g = 1.
    assert_eq!(gsi, criteria::pulse(&t, &a_g, 1.0).unwrap().gsi);
    let e = criteria::peak(&[0.0, 1.0], &[1.0]).unwrap_err();
    assert_eq!(e.message(), "a has 1 samples and t has 2");
}

/// measure{t : |a(t)| ≥ c} of the piecewise-linear interpolant, segment by segment
/// (split at zero crossings), independently of the library.
fn measure_at_least(t: &[f64], a: &[f64], c: f64) -> f64 {
    let mut m = 0.0;
    for i in 1..t.len() {
        let (p, q, d) = (a[i - 1], a[i], t[i] - t[i - 1]);
        let pieces = if p * q < 0.0 {
            let s0 = d * p / (p - q);
            vec![(p.abs(), 0.0, s0), (0.0, q.abs(), d - s0)]
        } else {
            vec![(p.abs(), q.abs(), d)]
        };
        for (u, w, d) in pieces {
            let (lo, hi) = (u.min(w), u.max(w));
            m += if c <= lo {
                d
            } else if c > hi {
                0.0
            } else {
                d * (hi - c) / (hi - lo)
            };
        }
    }
    m
}

/// The cumulative 3 ms clip by bisection on the measure (it does not increase with c).
fn brute_force_clip(t: &[f64], a: &[f64]) -> f64 {
    let (mut lo, mut hi) = (0.0, a.iter().fold(0.0_f64, |m, v| m.max(v.abs())));
    if measure_at_least(t, a, hi) >= CLIP_DURATION {
        return hi;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if measure_at_least(t, a, mid) >= CLIP_DURATION {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn the_running_clip_equals_brute_force_on_noisy_pulses() {
    // Pulses that exercise every case of the level search: a 25 g half-sine of 60 ms with 8 g
    // of noise (zero crossings, pieces that cut the level). Also runs of equal samples (flat
    // pieces), exact zeros, and uneven sample intervals (50-150 µs). Checked after every 97th
    // sample and at the end against bisection on the measure.
    for seed in 1..=5u64 {
        let mut noise = Noise(0x2545_F491 ^ seed);
        let (mut t, mut a) = (vec![0.0], vec![0.0]);
        while *t.last().unwrap() < 0.08 {
            let tn = t.last().unwrap() + 1e-4 * (0.5 + noise.uniform());
            let base = 25.0 * (PI * tn / 0.060).sin().max(0.0);
            let u = noise.uniform();
            let an = if u < 0.1 {
                *a.last().unwrap()
            } else if u < 0.13 {
                0.0
            } else {
                base + 8.0 * noise.gauss()
            };
            t.push(tn);
            a.push(an);
        }
        let mut pulse = criteria::Pulse::new(1.0).unwrap();
        for i in 0..t.len() {
            pulse.push(t[i], a[i]).unwrap();
            if i % 97 == 0 || i + 1 == t.len() {
                let want = brute_force_clip(&t[..=i], &a[..=i]);
                let got = pulse.criteria().clip3ms_g;
                // The search accumulates the measure over some 800 pieces and divides
                // by its slope: rounding only; 1e-12, and
                // 1e-15 g absolute where the level is still 0.
                assert!(
                    (got - want).abs() <= 1e-12 * want + 1e-15,
                    "seed {seed}, sample {i}: clip {got}, brute force {want}"
                );
            }
        }
        assert_eq!(
            criteria::clip(&t, &a, CLIP_DURATION).unwrap(),
            pulse.criteria().clip3ms_g
        );
        println!(
            "seed {seed}: {} samples, 3 ms clip {:.6} g",
            t.len(),
            pulse.criteria().clip3ms_g
        );
    }
}
