//! The SAE J211-1 / ISO 6487 CFC filter: its coefficients against the bilinear
//! transform of the analog Butterworth, its response against J211's −3 dB frequencies
//! and corridor, and the filtered route on a noisy record.

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{Noise, G};

use crash::pulse::{self, Cfc};
use std::f64::consts::{PI, SQRT_2};

/// J211-1's classes and their nominal −3 dB frequencies F_N [Hz] (SAE J211-1 MAR95,
/// table of channel frequency classes; also ISO 6487).
const CLASSES: [(f64, f64); 4] = [
    (60.0, 100.0),
    (180.0, 300.0),
    (600.0, 1000.0),
    (1000.0, 1650.0),
];

/// The usual crash-test acquisition rate.
const RATE: f64 = 10_000.0;

/// The 2-pole analog Butterworth Ω²/(s² + √2 Ω s + Ω²) through the bilinear transform
/// s = K (z − 1)/(z + 1), K = 2/T. Ω is prewarped so that the digital corner is the design
/// frequency fd: Ω = K tan(π fd T). Multiplying out by (z + 1)² gives numerator
/// Ω² (z + 1)². The denominator is K² (z − 1)² + √2 Ω K (z² − 1) + Ω² (z + 1)². Both are
/// formed here as polynomial arithmetic in z⁻¹, independent of the library's closed
/// formulas. Returns (b, a) with a[0] = 1.
fn bilinear_butterworth(fd: f64, dt: f64) -> ([f64; 3], [f64; 3]) {
    let k = 2.0 / dt;
    let w = k * (PI * fd * dt).tan();
    let (plus, minus, both) = ([1.0, 2.0, 1.0], [1.0, -2.0, 1.0], [1.0, 0.0, -1.0]);
    let den: Vec<f64> = (0..3)
        .map(|i| k * k * minus[i] + SQRT_2 * w * k * both[i] + w * w * plus[i])
        .collect();
    let b = [0, 1, 2].map(|i| w * w * plus[i] / den[0]);
    let a = [0, 1, 2].map(|i| den[i] / den[0]);
    (b, a)
}

/// |H(e^{jωT})| of one pass, H(z) = (a0 + a1 z⁻¹ + a2 z⁻²)/(1 − b1 z⁻¹ − b2 z⁻²).
fn gain(c: &Cfc, f: f64) -> f64 {
    let w = 2.0 * PI * f * c.dt;
    // |p0 + p1 e^{-jω} + p2 e^{-2jω}|².
    let norm2 = |p: [f64; 3]| {
        let re = p[0] + p[1] * w.cos() + p[2] * (2.0 * w).cos();
        let im = -p[1] * w.sin() - p[2] * (2.0 * w).sin();
        re * re + im * im
    };
    (norm2([c.a0, c.a1, c.a2]) / norm2([1.0, -c.b1, -c.b2])).sqrt()
}

/// The phaseless filter's response in dB: two passes, |H|².
fn response_db(c: &Cfc, f: f64) -> f64 {
    20.0 * (gain(c, f) * gain(c, f)).log10()
}

/// Where the phaseless filter is −3 dB (|H|² = 1/√2), by bisection below Nyquist.
fn minus_3db(c: &Cfc) -> f64 {
    let target = 20.0 * (0.5f64.sqrt()).log10();
    let (mut lo, mut hi) = (0.0, 0.5 / c.dt);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if response_db(c, mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn coefficients_are_the_prewarped_bilinear_butterworth() {
    for rate in [RATE, 20_000.0, 50_000.0] {
        for (cfc, _) in CLASSES {
            let c = Cfc::new(cfc, 1.0 / rate).unwrap();
            let (b, a) = bilinear_butterworth(2.0775 * cfc, 1.0 / rate);
            // J211 writes y = a0 x + a1 x' + a2 x'' + b1 y' + b2 y'': b1 = -a[1], b2 = -a[2].
            let ours = [c.a0, c.a1, c.a2, c.b1, c.b2];
            let theirs = [b[0], b[1], b[2], -a[1], -a[2]];
            for (o, t) in ours.iter().zip(theirs) {
                // Two routes through the same algebra: rounding only.
                assert!(
                    (o - t).abs() <= 1e-12 * t.abs().max(1e-3),
                    "CFC {cfc} at {rate} Hz: {ours:?} vs {theirs:?}"
                );
            }
            // Unit gain at DC: a0 + a1 + a2 + b1 + b2 = 1.
            assert!((ours.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // One pass is -3 dB at the design frequency (the prewarped corner).
            let g = gain(&c, 2.0775 * cfc);
            assert!(
                (g - 0.5f64.sqrt()).abs() < 1e-12,
                "CFC {cfc}: |H(fd)| = {g}"
            );
        }
    }
}

#[test]
fn minus_3db_frequencies_are_j211s() {
    for (cfc, f_n) in CLASSES {
        // Where the sample rate is far above (1 MHz) the bilinear warping vanishes. The phaseless
        // filter's -3 dB is then (√2 - 1)^(1/4) 2.0775 CFC = 1.66667 CFC, J211's F_N. J211 prints
        // it as 1650 Hz for CFC 1000 (1667): within 1.1 %.
        let analog = minus_3db(&Cfc::new(cfc, 1e-6).unwrap());
        let exact = (SQRT_2 - 1.0).powf(0.25) * 2.0775 * cfc;
        assert!(
            (analog - exact).abs() < 1e-4 * exact,
            "CFC {cfc}: {analog} vs {exact}"
        );
        assert!(
            (analog - f_n).abs() <= 0.011 * f_n,
            "CFC {cfc}: -3 dB at {analog} Hz, J211 F_N = {f_n} Hz"
        );
        // At 10 kHz the bilinear transform moves it to atan(0.80225 tan(π fd T))/(π T).
        let c = Cfc::new(cfc, 1.0 / RATE).unwrap();
        let warped =
            ((SQRT_2 - 1.0).powf(0.25) * (PI * 2.0775 * cfc / RATE).tan()).atan() * RATE / PI;
        let digital = minus_3db(&c);
        assert!(
            (digital - warped).abs() < 1e-6 * warped,
            "CFC {cfc}: {digital} vs {warped}"
        );
        println!(
            "CFC {cfc:>4}: a0 = {:.6e}, b1 = {:.9}, b2 = {:.9} at 10 kHz; -3 dB at {digital:.1} Hz \
             (analog limit {analog:.1} Hz, J211 F_N {f_n} Hz)",
            c.a0, c.b1, c.b2
        );
    }
}

#[test]
fn the_response_lies_in_j211s_corridor_at_10_khz() {
    // SAE J211-1 Figure 1 / ISO 6487 Figure 1: within ±0.5 dB up to F_H = CFC,
    // +0.5/-1 dB at F_H, +0.5/-4 dB at F_N.
    for (cfc, f_n) in CLASSES {
        let c = Cfc::new(cfc, 1.0 / RATE).unwrap();
        for i in 0..=100 {
            let f = cfc * i as f64 / 100.0;
            let db = response_db(&c, f);
            assert!(
                (-0.5..=0.5).contains(&db) || (f == cfc && (-1.0..=0.5).contains(&db)),
                "CFC {cfc}: {db} dB at {f} Hz"
            );
        }
        let at_fn = response_db(&c, f_n);
        assert!(
            (-4.0..=0.5).contains(&at_fn),
            "CFC {cfc}: {at_fn} dB at F_N"
        );
    }
}

#[test]
fn too_low_a_sample_rate_is_refused() {
    let e = Cfc::new(60.0, 1.0 / 599.0).unwrap_err();
    assert!(
        e.message()
            .contains("CFC 60 needs a sample rate of at least 600 Hz"),
        "{e}"
    );
    assert!(Cfc::new(60.0, 1.0 / 600.0).is_ok());
    let e = Cfc::new(180.0, 1e-3).unwrap_err();
    assert!(
        e.message().ends_with("which allows the J211 classes 60"),
        "{e}"
    );
    let e = pulse::uniform_interval(&[0.0, 1e-4, 2.1e-4]).unwrap_err();
    assert!(e.message().contains("uniform sample interval"), "{e}");
}

#[test]
fn constants_pass_unchanged() {
    let c = Cfc::new(60.0, 1e-4).unwrap();
    let y = c.filter(&[0.25; 500]);
    assert!(
        y.iter().all(|&v| (v - 0.25).abs() < 1e-14),
        "a constant moved"
    );
}

#[test]
fn the_filtered_route_recovers_the_peak_of_a_noisy_record() {
    // A 30 g, 90 ms half-sine deceleration that brings v0 = 2AT/π to rest. The displacement is
    // recorded at 10 kHz from 50 ms before to 60 ms after. It carries 50 µm of white
    // measurement noise, the resolution of a good string potentiometer or film analysis. Raw second
    // differences amplify it by √6/dt² (12 000 m/s² rms). CFC 60 leaves about 0.5 g rms (noise
    // variance through (2πf)⁴ |H|⁴ up to ~125 Hz).
    let (a_peak, dur, dt, sigma) = (30.0 * G, 0.090, 1e-4, 50e-6);
    let w = PI / dur;
    let v0 = 2.0 * a_peak / w;
    let x_true = |t: f64| {
        if t < 0.0 {
            v0 * t
        } else {
            let s = t.min(dur);
            v0 * s - a_peak / w * (s - (w * s).sin() / w)
        }
    };
    let t: Vec<f64> = (-500..=1500).map(|i| i as f64 * dt).collect();
    let mut worst_filtered: f64 = 0.0;
    let mut best_raw = f64::INFINITY;
    for seed in 1..=20u64 {
        let mut noise = Noise(0x9E37_79B9_7F4A_7C15 ^ seed);
        let x: Vec<f64> = t
            .iter()
            .map(|&t| x_true(t) + sigma * noise.gauss())
            .collect();
        let peak = |a: &[f64]| a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let filtered = pulse::filtered_differences(&t, &x, 60.0).unwrap();
        let raw = pulse::central_differences(&x, dt);
        let err_f = (peak(&filtered.a) - a_peak).abs() / a_peak;
        let err_r = (peak(&raw.a) - a_peak).abs() / a_peak;
        worst_filtered = worst_filtered.max(err_f);
        best_raw = best_raw.min(err_r);
        assert!(
            err_f < 0.05,
            "seed {seed}: filtered peak off by {:.2} %",
            err_f * 100.0
        );
        assert!(
            err_r > 0.05,
            "seed {seed}: raw peak off by only {:.2} %",
            err_r * 100.0
        );
    }
    println!(
        "noisy half-sine, 20 records: CFC 60 peak within {:.2} % (worst), raw double differences \
         off by at least {:.0} %",
        worst_filtered * 100.0,
        best_raw * 100.0
    );
}

#[test]
fn a_record_shorter_than_the_padding_is_refused() {
    // 10 ms of padding at 10 kHz is 100 samples: a record of 100 samples (9.9 ms) is
    // refused, one of 101 is filtered.
    let series = |n: usize| -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
        let x = t.iter().map(|t| t * t).collect();
        (t, x)
    };
    let (t, x) = series(100);
    let e = pulse::filtered_differences(&t, &x, 60.0).unwrap_err();
    assert!(
        e.message()
            .contains("pads each end with 0.01 s (100 samples at 0.0001 s)")
            && e.message()
                .contains("needs a record of at least 101 samples"),
        "{e}"
    );
    let (t, x) = series(101);
    assert!(pulse::filtered_differences(&t, &x, 60.0).is_ok());
}
