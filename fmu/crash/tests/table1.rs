//! Paper 3, Table 1: the speeds and accelerations the paper derives from its
//! displacement column, reproduced from `resources/table1.csv` by the paper's forward
//! differences; the printed g column is shown to use g = 10 m/s², not 9.80665.

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::G;

use crash::{criteria, pulse, record};

/// The printed columns of Table 1: t [ms], x [mm], v [m/s], a [g].
const TABLE1: [(f64, f64, f64, f64); 21] = [
    (0.0, 0.0, 0.32, -4.9),
    (8.0, 2.5, -0.07, 19.9),
    (16.0, 2.0, 1.52, -6.0),
    (24.0, 14.1, 1.04, -2.3),
    (32.0, 22.4, 0.86, 10.7),
    (40.0, 29.3, 1.72, 9.1),
    (48.0, 43.0, 2.45, 24.0),
    (56.0, 62.5, 4.36, -36.4),
    (64.0, 97.4, 1.45, -12.6),
    (72.0, 109.1, 0.45, -10.1),
    (80.0, 112.6, -0.37, -7.1),
    (88.0, 109.7, -0.93, 1.3),
    (96.0, 102.2, -0.83, 2.1),
    (104.0, 95.6, -0.66, 3.1),
    (112.0, 90.3, -0.42, 2.0),
    (120.0, 87.0, -0.26, 0.6),
    (128.0, 84.9, -0.21, -3.5),
    (136.0, 83.2, -0.49, 2.9),
    (144.0, 79.4, -0.25, 0.7),
    (152.0, 77.3, -0.19, 0.8),
    (160.0, 75.8, -0.13, 5.0),
];

/// Rows whose printed speed follows from the displacement column: v_i needs x_{i+1},
/// so every row but the last (20 rows).
const SPEED_ROWS: usize = 20;
/// Rows whose printed acceleration follows from it: a_i needs v_{i+1} (19 rows).
const ACCEL_ROWS: usize = 19;

fn table1() -> record::Record {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/resources/table1.csv");
    record::read(std::path::Path::new(path)).unwrap()
}

#[test]
fn the_resource_is_the_printed_displacement_column() {
    let r = table1();
    assert_eq!(r.t.len(), 21);
    for (i, row) in TABLE1.iter().enumerate() {
        // The CSV holds the printed decimals converted to SI: equal up to the rounding of
        // the conversion (1e-15).
        assert!((r.t[i] - row.0 / 1000.0).abs() < 1e-15, "t row {}", i + 1);
        assert!((r.x[i] - row.1 / 1000.0).abs() < 1e-15, "x row {}", i + 1);
    }
}

#[test]
fn speeds_within_0_015_m_s_of_the_printed_ones() {
    let r = table1();
    let d = pulse::forward_differences(&r.t, &r.x).unwrap();
    let mut worst: f64 = 0.0;
    for (i, row) in TABLE1.iter().enumerate().take(SPEED_ROWS) {
        let err = (d.v[i] - row.2).abs();
        worst = worst.max(err);
        // The bound. Row 18 differs by exactly 0.015 in decimal ((79.4 - 83.2)/8
        // = -0.475 against the printed -0.49); binary rounding of the mm -> m conversion
        // adds some 4e-16, which the 1e-12 absorbs.
        assert!(
            err <= 0.015 + 1e-12,
            "row {}: v = {} m/s, printed {}",
            i + 1,
            d.v[i],
            row.2
        );
    }
    println!("Table 1 speeds: worst difference {worst:.4} m/s over rows 1-20");
}

#[test]
fn the_last_row_needs_samples_after_the_record() {
    // The printed v at 160 ms, -0.13 m/s, is a forward difference to a sample at 168 ms
    // that the table does not have: it implies x(168 ms) = 75.8 - 0.13 * 8 = 74.76 mm.
    // Our explicit end value is the backward difference, (75.8 - 77.3)/8 = -0.1875.
    let r = table1();
    let d = pulse::forward_differences(&r.t, &r.x).unwrap();
    assert!(
        (d.v[20] - (-0.1875)).abs() < 1e-12,
        "v at 160 ms: {}",
        d.v[20]
    );
    assert!((d.v[20] - TABLE1[20].2).abs() > 0.05);
    // The printed a at 152 ms, 0.8 g, is (v(160) - v(152))/8 ms with the printed
    // v(160) = -0.13 from beyond the record: (-0.13 + 0.19)/0.008/10 = 0.75 g.
    let a152 = (TABLE1[20].2 - TABLE1[19].2) / 0.008 / 10.0;
    assert!((a152 - 0.75).abs() < 1e-12 && (a152 - TABLE1[19].3).abs() <= 0.05 + 1e-12);
    // Ours holds the last second difference: a(152) = a(160) = a(144).
    assert_eq!(d.a[19], d.a[18]);
    assert_eq!(d.a[20], d.a[18]);
}

/// max |a/g - printed| over the rows that follow from the record.
fn worst_acceleration(g: f64) -> f64 {
    let r = table1();
    let d = pulse::forward_differences(&r.t, &r.x).unwrap();
    (0..ACCEL_ROWS)
        .map(|i| (d.a[i] / g - TABLE1[i].3).abs())
        .fold(0.0, f64::max)
}

/// The printed a_i derive from the printed (2-decimal) speeds, which differ from the exact
/// differences by up to 0.015 m/s (test above). So a_i = (v_{i+1} - v_i)/8 ms can differ by
/// up to (0.015 + 0.015)/0.008 = 3.75 m/s² = 0.375 g, plus 0.05 g for printing a to one
/// decimal.
const ACCEL_TOLERANCE_G: f64 = 0.375 + 0.05;

#[test]
fn accelerations_match_the_printed_g_column_with_g_10() {
    let worst10 = worst_acceleration(10.0);
    let worst_standard = worst_acceleration(G);
    println!(
        "Table 1 accelerations, rows 1-19: worst difference {worst10:.3} g with g = 10, \
         {worst_standard:.3} g with g = 9.80665 (tolerance {ACCEL_TOLERANCE_G} g)"
    );
    assert!(worst10 <= ACCEL_TOLERANCE_G, "g = 10: {worst10} g");
    // With standard gravity the printed column is out of the same bound: the paper
    // divided by 10.
    assert!(
        worst_standard > ACCEL_TOLERANCE_G,
        "g = 9.80665: {worst_standard} g"
    );
}

#[test]
fn the_g_the_printed_column_was_divided_by_is_10() {
    // Least squares: printed a [g] * g = (v_{i+1} - v_i)/dt from the printed speeds, the
    // numbers the paper divided. g = sum(A a)/sum(a²), standard error from the residuals.
    let (mut aa, mut ab) = (0.0, 0.0);
    let accel: Vec<(f64, f64)> = (0..20)
        .map(|i| ((TABLE1[i + 1].2 - TABLE1[i].2) / 0.008, TABLE1[i].3))
        .collect();
    for &(m, g_col) in &accel {
        aa += g_col * g_col;
        ab += m * g_col;
    }
    let g = ab / aa;
    let rss: f64 = accel.iter().map(|&(m, a)| (m - g * a).powi(2)).sum();
    let se = (rss / (accel.len() - 1) as f64 / aa).sqrt();
    println!("g fitted to Table 1's printed columns: {g:.4} +/- {se:.4} m/s2");
    // 10 lies within 2 standard errors, 9.80665 more than 10 away.
    assert!((g - 10.0).abs() < 2.0 * se, "g = {g} +/- {se}");
    assert!((g - G).abs() > 10.0 * se, "g = {g} +/- {se}");
}

#[test]
fn criteria_of_the_table1_pulse() {
    let r = table1();
    let d = pulse::forward_differences(&r.t, &r.x).unwrap();
    let p = criteria::pulse(&r.t, &d.a, G).unwrap();
    let def = criteria::deformation(&r.t, &d.x, &d.v).unwrap();
    println!("Table 1 pulse (forward differences, g = 9.80665): {p:#?}\n{def:#?}");
    // Independent hand value: the largest |a| is the second difference at 56 ms,
    // (109.1 - 2 * 97.4 + 62.5) mm / (8 ms)² = -0.0232 m / 64e-6 s² = -362.5 m/s².
    assert!((p.a_peak_g - 362.5 / G).abs() < 1e-9);
    assert_eq!(p.t_peak, 0.056);
    assert!(
        !p.one_sign,
        "the pulse changes sign: the paper's snap-through"
    );
    // Maximum 112.6 mm at 80 ms; the record ends at 75.8 mm, still moving.
    assert_eq!((def.x_max, def.t_x_max), (0.1126, 0.080));
    assert_eq!((def.x_perm, def.t_x_perm), (0.0758, 0.160));
    // Restitution: lowest speed after 80 ms, (102.2 - 109.7)/8 = -0.9375 m/s, over the
    // highest before, (97.4 - 62.5)/8 = 4.3625 m/s.
    assert!((def.restitution - 0.9375 / 4.3625).abs() < 1e-12);
}
