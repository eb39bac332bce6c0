//! The Zastava (Yugo) Florida 1.4 l: the one reviewed place for its parameter set.
//!
//! Paper 1 verifies its vehicle model on this car but prints none of its data. The
//! values below come from public sources where there are any (cited), and are
//! otherwise labelled "typical value" with the reason for the number. The Driveline
//! FMU's defaults are these constants: its variable table reads them. The system file
//! `scenarios/florida.json` carries the engine and driveline values, and a test checks it
//! against this module. `runner info target/fmu/Driveline.fmu` prints every value with
//! its source.
//!
//! Public figures used, each page read on 2026-12-15 in the stored copy of the project's
//! search corpus. The copies carry no revision ids, so none are given.
//! - de.wikipedia, "Zastava Yugo Florida", infobox: curb mass 910–950 kg, length
//!   3932 mm, width 1658 mm, height 1410 mm, wheelbase 2500 mm;
//! - fr.wikipedia, "Zastava Florida" (copy at legacy.frdic.com), infobox: 1372 cm³
//!   petrol engine, front-wheel drive (traction avant); the Florida uses the Fiat
//!   Tipo's 1.4 and 1.6 engines (the frwiki.wiki copies);
//! - espirituracer.com, "Coche del día: FIAT Tipo 1.4": the Tipo's 1372 cm³ engine gives
//!   72 CV (53 kW) at 6000 rpm and 11 mkg (108 N·m) at 2900 rpm. It has five gears, 5th
//!   at 33.2 km/h per 1000 rpm;
//! - italdesign.it, the Florida's page: C_d 0.279 for the design;
//! - the road tests of [`published`].
//!
//! Issue 6 collects 52–57 kW, 910–950 kg, C_d about 0.28–0.31, a 5-speed gearbox, and
//! about 14 s from 0 to 100 km/h and 150–160 km/h. No public source of the Florida's
//! gear ratios, final drive or shift speeds was found: those are typical values, and
//! their labels say how the numbers were chosen.

use fmu_export::Sourced;

const fn v(value: f64, source: &'static str) -> Sourced {
    Sourced::new(value, source)
}

/// Speed in km/h as m/s (the shift speeds are quoted in km/h).
const fn kmh(x: f64) -> f64 {
    x / 3.6
}

// ---- vehicle ----

pub const M: Sourced = v(
    1005.0,
    "curb mass 910-950 kg (de.wikipedia, Zastava Yugo Florida, read 2026-12-15): 930 kg, plus \
     a 75 kg driver (the EU mass in running order, Directive 92/21/EEC)",
);
pub const R_D: Sourced = v(
    0.272,
    "typical value: rolling radius of a 165/70 R13 tyre (unladen radius 0.281 m, rolling \
     radius about 0.97 of it), the size of 1.4 l compacts of the period",
);
pub const I_0: Sourced = v(
    3.765,
    "typical value: no public source of the Florida's final drive was found; within the \
     3.5-4.1 of 1.4 l front-drive compacts of the period, chosen with i_5 so that 5th \
     (i_5 i_0 = 3.56, 28.8 km/h per 1000 rpm with r_d) turns the engine near n_P at the \
     power-limited top speed; the Tipo 1.4 with the same engine has 33.2 km/h per 1000 rpm \
     in 5th (espirituracer.com), a longer, overdriven 5th",
);
const GEARS_SOURCE: &str = "typical value: no public source of the Florida's ratios was found; \
     a 5-speed transaxle of the period: 1st 3.909 as in Fiat's gearboxes (the Palio's 1st is \
     3.909, team-bhp.com forum), then 2.238 / 1.520 / 1.156 / 0.946, steps closing from 1.75 \
     to 1.22 (spread 4.1) as is usual for 5 speeds, 5th as explained for i_0";
pub const I_1: Sourced = v(3.909, GEARS_SOURCE);
pub const I_2: Sourced = v(2.238, GEARS_SOURCE);
pub const I_3: Sourced = v(1.520, GEARS_SOURCE);
pub const I_4: Sourced = v(1.156, GEARS_SOURCE);
pub const I_5: Sourced = v(0.946, GEARS_SOURCE);
pub const ETA: Sourced = v(
    0.90,
    "typical value: a front-drive transaxle (one gear mesh and the final drive, no propeller \
     shaft) passes 88-92 % of the power at full load",
);
pub const F_0: Sourced = v(0.018, "paper 1, section 5 (f_o = 0.018)");
pub const F_V: Sourced = v(
    0.0,
    "typical value: 0, the paper's constant f_o (section 5); Wong, Theory of Ground Vehicles \
     (eq. 1.12 of the 4th ed.), gives f_r = 0.01 (1 + V / 160 km/h) for passenger-car tyres \
     on hard roads at moderate speeds, a speed term of f_v = 0.01 at 160 km/h",
);
pub const C_D: Sourced = v(
    0.31,
    "public figures 0.28-0.31 (italdesign.it gives 0.279 for the design): the top of the range \
     for the production car with mirrors, open grille and cooling air",
);
pub const A: Sourced = v(
    1.99,
    "typical value: 0.85 x width 1.658 m x height 1.410 m (de.wikipedia), the usual ratio of \
     frontal area to width x height of hatchbacks (0.80-0.85)",
);
pub const RHO: Sourced = v(1.225, "ISO 2533 standard atmosphere at sea level");
pub const PHI: Sourced = v(0.75, "paper 1, section 5 (coefficient of adhesion 0.75)");
pub const PHI_S: Sourced = v(
    0.64,
    "typical value: 0.85 x phi; dry roads' sliding coefficients are 0.65 (asphalt) to 0.75 \
     (concrete) (Noon, Engineering Analysis of Vehicular Accidents, 1994, as quoted by \
     simplehelpnotes.blogspot.com, read 2026-12-15), 75-90 % of their usual 0.8-0.9 peaks",
);
pub const GRADE: Sourced = v(
    0.0,
    "typical value: a level road, as in the paper's experiments",
);
pub const V_0: Sourced = v(
    kmh(90.0),
    "paper 1, section 5 (v_1o = 90 km/h, the overtaking vehicle's initial speed)",
);
pub const SHIFT_LAW: Sourced = v(
    0.0,
    "typical value: 0, the driver's gear input, as in the paper's overtaking runs in 3rd and \
     4th gear; 1 is the Florida's own law (a) of Fig. 14",
);
pub const B_AT_N_T: Sourced = v(
    0.0,
    "typical value: false, law (b) working between T_emax and P_emax (up at n_P, down below \
     n_T); the paper's line b shifts 'with T_emax and P_emax', true is the shift at T_emax",
);
pub const J_E: Sourced = v(
    0.12,
    "typical value: crank, flywheel and clutch of a 1.4 l petrol engine, 0.10-0.15 kg.m2",
);
pub const J_W: Sourced = v(
    0.7,
    "typical value: one 13-inch steel wheel with a 165/70 R13 tyre, hub and brake, 0.6-0.9 kg.m2",
);
pub const WHEELBASE: Sourced = v(
    2.5,
    "de.wikipedia, Zastava Yugo Florida (Radstand 2500 mm), read 2026-12-15",
);
pub const H_CG: Sourced = v(
    0.55,
    "typical value: centre of gravity of a laden compact hatchback, 0.50-0.60 m above the road",
);
pub const AXLE_LOAD: Sourced = v(
    0.61,
    "typical value: front-engine front-drive compacts carry 60-63 % of their weight on the \
     front axle with a driver aboard",
);
pub const FRONT_DRIVE: Sourced = v(
    1.0,
    "fr.wikipedia, Zastava Florida (Transmission: traction avant), read 2026-12-15",
);
pub const T_CLUTCH: Sourced = v(
    160.0,
    "typical value: a car clutch holds 1.2-1.8 times the engine's maximum torque; about 1.5 x \
     the Florida engine's T_emax = 103.5 N.m",
);
pub const T_SHIFT: Sourced = v(
    0.4,
    "typical value: a brisk manual gear change interrupts the traction for 0.3-0.5 s",
);
const CVT_SOURCE: &str = "typical value: the span of the Florida's step gearbox (i_5 to i_1), so \
     that the CVT laws (c) and (d) of paper Fig. 14 start and end with the same ratios as (a)";
pub const I_CVT_MIN: Sourced = v(0.946, CVT_SOURCE);
pub const I_CVT_MAX: Sourced = v(3.909, CVT_SOURCE);
const SHIFT_SPEED_SOURCE: &str = "derived from 6250 rpm (typical value: no public source of the \
     Florida's shift speeds was found; the paper's line a shifts at the maximum speed in each \
     gear as the maker recommends, taken as the vehicle speed at which the set's ratios turn \
     the engine at 6250 rpm, between n_P = 6000 rpm and the governor's 6400-6500 rpm, rounded \
     down to 0.5 km/h)";
pub const V_12: Sourced = v(kmh(43.5), SHIFT_SPEED_SOURCE);
pub const V_23: Sourced = v(kmh(76.0), SHIFT_SPEED_SOURCE);
pub const V_34: Sourced = v(kmh(112.0), SHIFT_SPEED_SOURCE);
pub const V_45: Sourced = v(kmh(147.0), SHIFT_SPEED_SOURCE);
pub const N_E0: Sourced = v(
    800.0,
    "typical value: idle speed of a warm petrol engine (as the Engine FMU's n_idle)",
);
pub const N_E_MAX: Sourced = v(
    6500.0,
    "typical value: the engine's governor cut-off, as engine::N_MAX (500 rpm above n_P)",
);

/// The Florida's engine, as start values of the Engine FMU (`scenarios/florida.json`).
pub mod engine {
    use super::{v, Sourced};

    pub const P_EMAX: Sourced = v(
        52e3,
        "public figures 52-57 kW for the Florida 1.4 (issue 6); its engine, the Fiat Tipo's \
         1372 cc, gives 72 CV = 53 kW in the Tipo 1.4 (espirituracer.com, read 2026-12-15): \
         the low end of the range",
    );
    pub const N_P: Sourced = v(
        6000.0,
        "the Tipo 1.4's 1372 cc engine has its 72 CV at 6000 rpm (espirituracer.com, \
         'Coche del dia: FIAT Tipo 1.4', read 2026-12-15)",
    );
    pub const E_N: Sourced = v(
        0.5,
        "typical value: 0.5, rounding the Tipo 1.4's 2900 rpm of maximum torque over 6000 rpm \
         of maximum power (0.48, espirituracer.com); with P_emax and n_P it gives n_T = 3000 rpm \
         and T_emax = 103.5 N.m (the Tipo's 11 mkg = 108 N.m)",
    );
    pub const N_IDLE: Sourced = v(800.0, "typical value: as the Engine FMU's default");
    pub const N_MAX: Sourced = v(6500.0, "typical value: as the Engine FMU's default");
    pub const N_DROOP: Sourced = v(100.0, "typical value: as the Engine FMU's default");
}

/// Published performance of the Florida 1.4 that the tests compare the model with.
///
/// Issue 6 collects "about 14 s" from 0 to 100 km/h and "about 150-160 km/h". Road-test
/// figures of the UK Yugo Sana 1.4, the Florida with the Tipo's 1372 cc engine:
/// - 0-60 mph in 13.2 s and 97 mph (156 km/h), BBC Top Gear's test as quoted by PetrolBlog
///   ("Old Gold Top Gear: Yugo Sana", 15 March 2012);
/// - 93 mph (150 km/h), dodgycars.co.uk ("Yugo Sana").
///
/// Both pages read on 2026-12-15 in the project's stored copies.
pub mod published {
    /// 0-100 km/h in about 14 s (issue 6).
    pub const ZERO_TO_100: f64 = 14.0;
    /// 0-60 mph (96.56 km/h) in 13.2 s (Top Gear, via PetrolBlog).
    pub const ZERO_TO_60MPH: f64 = 13.2;
    /// Top speed about 150-160 km/h (issue 6; 93 and 97 mph in the two road tests).
    pub const TOP_SPEED_KMH: (f64, f64) = (150.0, 160.0);
}
