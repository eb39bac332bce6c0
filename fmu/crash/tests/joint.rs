//! The pedal-joint variants of paper 3, section 2, by the paper's method (modified
//! displacement records of Table 1), against hand-computed closed forms, and compared
//! by the criteria: at 10 kHz and on the paper's 8 ms grid.

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{close, G};

use crash::joint::{self, Comparison, Variant};
use crash::record;
use std::f64::consts::{FRAC_PI_2, SQRT_2};

fn table1() -> record::Record {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/resources/table1.csv");
    record::read(std::path::Path::new(path)).unwrap()
}

/// Table 1's arrival by hand: the forward-difference speed is highest from row 8 (56 ms,
/// 62.5 mm: (97.4 - 62.5)/8 = 4.36 m/s). The central difference there is
/// (97.4 - 43.0) mm / 16 ms = 3.4 m/s. The record's largest deformation after it is 112.6 mm
/// and its last 75.8 mm.
const T_A: f64 = 0.056;
const X_A: f64 = 0.0625;
const V_A: f64 = 3.4;
const STROKE: f64 = 0.1126 - 0.0625;
const SET: f64 = 0.0758 - 0.0625;

fn variants() -> Vec<(Variant, Comparison)> {
    let r = table1();
    joint::ALL
        .iter()
        .map(|j| {
            let v = joint::variant(&r, j).unwrap();
            let c = joint::compare(&v, G).unwrap();
            (v, c)
        })
        .collect()
}

#[test]
fn the_arrival_is_table1s_by_hand() {
    let a = joint::arrival(&table1()).unwrap();
    assert_eq!((a.index, a.t, a.x), (7, T_A, X_A));
    // Decimal millimetres converted to metres: rounding only.
    close(a.v, V_A, 1e-14, "arrival speed");
    close(a.stroke, STROKE, 1e-14, "stroke");
    close(a.set, SET, 1e-13, "set");
}

#[test]
fn the_variants_keep_the_record_up_to_the_arrival() {
    let r = table1();
    for (v, _) in variants() {
        assert_eq!(v.record.t, r.t);
        assert_eq!(v.record.x[..=7], r.x[..=7], "{}", v.name);
        assert_ne!(v.record.x[8], r.x[8], "{}", v.name);
    }
}

#[test]
fn the_joints_match_their_closed_forms_by_hand() {
    // Per unit mass, from (x_a, v_a), each joint stops within its stroke. The levels and
    // sets by hand from the curves' trapezoid areas (shape fractions of the stroke s and
    // of the level λ, see the joint module):
    let s = STROKE;
    let e = V_A * V_A / 2.0;
    // Linear: area λ s/2 = e, λ = v²/s; a = (v/s)² δ, a sine of ω = v/s: crest after
    // (π/2)/ω at the peak v ω; unloading s/(s - set) times stiffer leaves the set.
    // Stiffer: ω √2, crest after (π/2)/(√2 ω) at δ = s/√2, peak √2 v ω; the same ratio
    // leaves (s/√2)(1 - (s - set)/s).
    let w = V_A / s;
    // Relaxing (0, 0) (0.1 s, λ) (0.5 s, λ/2) (s, 0.75 λ): area λ s (0.05 + 0.3 + 0.3125)
    // = 0.6625 λ s; unloading at its steepest slope λ/(0.1 s) from 0.75 λ leaves
    // s - 0.075 s. Peak λ at 0.1 s.
    let l_relax = e / (0.6625 * s);
    // Fragile (0, 0) (0.05 s, λ) (0.1 s, 0.6 λ) (s, 1.2 λ):
    // area λ s (0.025 + 0.04 + 0.81) = 0.875 λ s. Unloading 20 times its steepest slope
    // λ/(0.05 s) from 1.2 λ leaves s - 1.2 s/400. Peak 1.2 λ at the crest.
    let l_frag = e / (0.875 * s);
    // The sampled peak (10 kHz, h = 0.1 ms) lies below the true one. At a crest, where the pulse
    // turns down along the unloading line's ω_u, it is lower by (ω_u h/2)²/2 at most. For the
    // linear joints ω_u = ω √1.36 (2e-7); for the fragile joint ω_u = √(400 λ/s) = 1030 rad/s
    // (1.3e-3). At the relaxing curve's corner, between its rising slope 10 λ/s and falling
    // 1.25 λ/s, it is lower by 1.11 h v_a/s at most (7.5e-3).
    let h = 1e-4;
    let crest = |w_u: f64| (w_u * h / 2.0).powi(2) / 2.0;
    let hand = [
        (
            s,
            s - (s - SET),
            V_A * w,
            FRAC_PI_2 / w,
            crest(w * (s / (s - SET)).sqrt()),
        ),
        (
            s / SQRT_2,
            s / SQRT_2 * SET / s,
            SQRT_2 * V_A * w,
            FRAC_PI_2 / (SQRT_2 * w),
            crest(SQRT_2 * w * (s / (s - SET)).sqrt()),
        ),
        (s, s - 0.075 * s, l_relax, f64::NAN, 1.11 * h * V_A / s),
        (
            s,
            s - 1.2 * s / 400.0,
            1.2 * l_frag,
            f64::NAN,
            crest((400.0 * l_frag / s).sqrt()),
        ),
    ];
    for ((v, c), (x_max, set, peak, t_crest, sampled)) in variants().iter().zip(hand) {
        let last = v.run.states.last().unwrap();
        // The crest located inside its step, RK4 split at the corners: rounding (1e-9,
        // as for the barrier's closed forms).
        close(last.x_max, x_max, 1e-9, &format!("{}: x_max", v.name));
        close(
            *v.run.x.last().unwrap(),
            set,
            1e-9,
            &format!("{}: set", v.name),
        );
        close(
            *v.record.x.last().unwrap(),
            X_A + set,
            1e-9,
            &format!("{}: the record's end", v.name),
        );
        let got = c.joint.a_peak_g * G;
        assert!(
            got <= peak * (1.0 + 1e-12) && got >= peak * (1.0 - sampled),
            "{}: sampled peak {got}, closed form {peak} (at most {sampled:e} below)",
            v.name
        );
        if t_crest.is_finite() {
            // Linear: the peak is at the crest, a sample within h/2 of it.
            assert!(
                (c.joint.t_peak - t_crest).abs() <= 0.5e-4 + 1e-12,
                "{}: peak at {} s, crest {t_crest} s",
                v.name,
                c.joint.t_peak
            );
        }
    }
}

#[test]
fn the_fitted_initial_joint_predicts_the_records_crest() {
    // Fitted to the arrival, the stroke and the last deformation only, the linear joint reaches
    // its crest (π/2) s/v_a = 23.1 ms after the arrival. That is at 79.1 ms, against the
    // record's 112.6 mm at 80 ms. Its samples at 64 and 72 ms, 88.4 and 106.8 mm, lie 9.0 and
    // 2.3 mm below the record's. The measured joint stops harder at first: its peak is 37 g at
    // 56 ms, against the fit's 23.5 g at the crest.
    let (v, c) = &variants()[0];
    let crest = T_A + FRAC_PI_2 * STROKE / V_A;
    println!(
        "fitted initial joint: crest at {:.1} ms (record: 80 ms); x at 64, 72, 80 ms: \
         {:.1}, {:.1}, {:.1} mm (record 97.4, 109.1, 112.6)",
        crest * 1e3,
        v.record.x[8] * 1e3,
        v.record.x[9] * 1e3,
        v.record.x[10] * 1e3
    );
    // The crest within one record interval (8 ms) of the record's: a prediction.
    assert!((crest - 0.080).abs() < 0.008, "crest at {crest} s");
    assert_eq!(c.record_deformation.t_x_max, 0.080);
}

fn line(name: &str, c: &Comparison) -> String {
    format!(
        "{name}: 10 kHz peak {:.2} g at {:.1} ms, 3 ms clip {:.2} g, HIC15 {:.2}, HIC36 {:.2}, \
         GSI {:.2} | 8 ms record peak {:.2} g at {:.0} ms, one sign {}, x_max {:.1} mm, \
         x_perm {:.1} mm",
        c.joint.a_peak_g,
        (T_A + c.joint.t_peak) * 1e3,
        c.joint.clip3ms_g,
        c.joint.hic15.value,
        c.joint.hic36.value,
        c.joint.gsi,
        c.record.a_peak_g,
        c.record.t_peak * 1e3,
        c.record.one_sign,
        c.record_deformation.x_max * 1e3,
        c.record_deformation.x_perm * 1e3
    )
}

#[test]
fn resolved_the_fragile_joint_peaks_lowest_and_latest() {
    // Paper 3, section 2.3: the congealed (fragile) joint is the most convenient "both from the
    // aspect of acceleration level and from the aspect of the moment when the maximum is
    // reached". What is an input and what a finding here:
    // - every joint stops the same arrival; the relaxing and fragile joints within the same
    //   stroke, so at the same mean deceleration v²/2s;
    // - then the lowest peak is the flattest curve's, a consequence of the constraint
    //   (peak/mean 1.37 fragile, 1.51 relaxing, 2 linear);
    // - the fragile peak's lateness follows from its curve rising to the end of its stroke
    //   (an input: its shape);
    // - the stiffer joint is worse than the initial one on both counts (closed form: √2
    //   times the peak, 1/√2 times the time). By HIC15, GSI and the 3 ms clip, though, the
    //   relaxing joint scores below the fragile one. Its peak is short, while the fragile
    //   one's near-constant deceleration lasts. The paper's two aspects, level and moment,
    //   do not weigh that finding.
    let all = variants();
    let measured = joint::joint_phase(&table1(), 7, G).unwrap().0;
    println!(
        "measured (Table 1 from 56 ms, 8 ms): peak {:.2} g at {:.0} ms, one sign {}",
        measured.a_peak_g,
        measured.t_peak * 1e3,
        measured.one_sign
    );
    for (v, c) in &all {
        println!("{}", line(v.name, c));
    }
    let (initial, stiffer, relaxing, fragile) = (all[0].1, all[1].1, all[2].1, all[3].1);
    for (name, other) in [
        ("initial", initial),
        ("stiffer", stiffer),
        ("relaxing", relaxing),
    ] {
        assert!(
            fragile.joint.a_peak_g < other.joint.a_peak_g,
            "fragile peak not below the {name}'s"
        );
        assert!(
            fragile.joint.t_peak > other.joint.t_peak,
            "fragile peak not after the {name}'s"
        );
    }
    assert!(relaxing.joint.hic15.value < fragile.joint.hic15.value);
    assert!(relaxing.joint.gsi < fragile.joint.gsi);
    assert!(relaxing.joint.clip3ms_g < fragile.joint.clip3ms_g);
    for other in [initial, stiffer] {
        assert!(fragile.joint.hic15.value < other.joint.hic15.value);
        assert!(fragile.joint.gsi < other.joint.gsi);
    }
    assert!(
        stiffer.joint.a_peak_g > initial.joint.a_peak_g
            && stiffer.joint.t_peak < initial.joint.t_peak
    );
    // Every variant is gentler than the measured joint's 37 g (the measured joint is
    // itself initially stiff: its peak comes at the arrival).
    assert!(all
        .iter()
        .all(|(_, c)| c.joint.a_peak_g < measured.a_peak_g));
}

#[test]
fn on_the_papers_8_ms_grid_the_relaxing_joint_looks_lower() {
    // The same records read as the paper reads Table 1: forward differences on 8 ms. The
    // relaxing joint's peak lasts about a millisecond after the arrival and falls between
    // samples. So on this grid its peak (12.9 g) comes out below the fragile joint's (14.5 g):
    // the paper's own grid cannot resolve the order the 10 kHz pulse shows. Only the fragile
    // joint keeps one sign here, since it does not spring back. The records of the others
    // return and stop at their set. Their second differences show that as an acceleration of
    // the other sign, as the measured record's +1.3 to +3.1 g after 88 ms. Paper 3's design
    // criterion thus prefers the fragile joint too. (At 10 kHz no joint can change sign: a
    // joint only pushes.)
    let all = variants();
    let (initial, stiffer, relaxing, fragile) = (all[0].1, all[1].1, all[2].1, all[3].1);
    assert!(relaxing.record.a_peak_g < fragile.record.a_peak_g);
    assert!(fragile.record.a_peak_g < initial.record.a_peak_g);
    assert!(initial.record.a_peak_g < stiffer.record.a_peak_g);
    assert!(fragile.record.one_sign);
    assert!(!initial.record.one_sign && !stiffer.record.one_sign && !relaxing.record.one_sign);
    assert!(all.iter().all(|(_, c)| c.joint.one_sign));
}
