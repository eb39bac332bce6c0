//! The barrier impact model against its closed forms and its energy balance; the
//! documented sets and their design for 30 g; the mass and engine-position effects of
//! paper 3, Figs. 6-9.

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{close, G};

use crash::barrier::{Impact, LoadingCurve, Spring};
use crash::sets::{self, Set};
use crash::{criteria, joint, record};
use std::path::Path;

/// The FMU's default RK4 step.
const H: f64 = 1e-4;

/// The step of a closed-form or energy check: the FMU's, or shorter where the fastest
/// frequency ω would make h ω above 0.02. RK4's errors, of order (h ω)⁴ and beyond, then stay
/// below 1e-9 of what they act on. The stiff pedal joints per unit mass unload at up to
/// 1000 rad/s.
fn step_for(impact: &Impact) -> f64 {
    H.min(0.02 / impact.fastest_frequency())
}
/// Long enough for every set to leave the barrier.
const DURATION: f64 = 0.3;

struct Outcome {
    pulse: criteria::PulseCriteria,
    deformation: criteria::DeformationCriteria,
}

fn outcome(impact: &Impact) -> Outcome {
    let run = impact.run(H, DURATION).unwrap();
    Outcome {
        pulse: criteria::pulse(&run.t, &run.a, G).unwrap(),
        deformation: criteria::deformation(&run.t, &run.x, &run.v).unwrap(),
    }
}

/// The undamped single-mass vehicle, the pedal joints (per unit mass, from Table 1's
/// arrival), and two curves that exercise every segment.
fn single_mass_cases() -> Vec<(String, Impact)> {
    let mut cases = vec![(
        sets::VEHICLE.name.to_string(),
        sets::VEHICLE.impact().unwrap(),
    )];
    let table1 = record::read(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/resources/table1.csv"
    )))
    .unwrap();
    let arrival = joint::arrival(&table1).unwrap();
    for j in joint::ALL {
        cases.push((j.name.to_string(), j.impact(&arrival).unwrap()));
    }
    // Stopped in the first segment; and beyond the last corner, on its extension.
    for (name, v0) in [("first segment", 2.0), ("beyond x3", 30.0)] {
        let curve = LoadingCurve::new([(0.1, 50e3), (0.3, 40e3), (0.5, 200e3)]).unwrap();
        let spring = Spring::new(curve, 4.0).unwrap();
        cases.push((
            name.to_string(),
            Impact::new(1000.0, v0, spring, 0.0, None).unwrap(),
        ));
    }
    cases
}

#[test]
fn the_single_mass_matches_the_closed_form() {
    for (name, impact) in single_mass_cases() {
        let cf = impact.closed_form().unwrap();
        let h = step_for(&impact);
        let run = impact.run(h, DURATION).unwrap();
        let last = run.states.last().unwrap();
        // Maximum and permanent deformation as the model locates them (the crest by Hermite
        // interpolation inside its step). RK4 with the steps split at the curve's corners is exact
        // to rounding here; 1e-9 allows for the accumulation over 3000 steps.
        close(last.x_max, cf.x_max, 1e-9, &format!("{name}: x_max"));
        close(
            impact.deformation(last),
            cf.x_perm,
            1e-9,
            &format!("{name}: x_perm"),
        );
        let d = criteria::deformation(&run.t, &run.x, &run.v).unwrap();
        close(
            d.x_perm,
            cf.x_perm,
            1e-9,
            &format!("{name}: x_perm criterion"),
        );
        // The rebound speed after the unloading quarter wave of ω_u = √(k_u/m): RK4's
        // error there is of order (h ω_u)⁴/120 (at most 5e-8 here).
        let w_u = (impact.front.k_unload / impact.mass).sqrt();
        close(
            d.restitution,
            cf.restitution,
            (h * w_u).powi(4) / 120.0 + 1e-12,
            &format!("{name}: restitution"),
        );
        // The sampled peak: the peak lies between samples at most h/2 away. At a crest the pulse
        // falls by (ω h/2)²/2, with ω that of the unloading side (the stiffer). At a corner of the
        // loading curve before the crest it falls linearly, by at most its steepest slope times
        // v0 h over the peak force.
        let p = criteria::pulse(&run.t, &run.a, G).unwrap();
        let curve = impact.front.loading;
        let at_corner = curve.max_force_up_to(cf.x_max) > curve.force(cf.x_max);
        let sampled = if at_corner {
            curve.max_slope() * impact.speed * h / (impact.mass * cf.a_peak)
        } else {
            (h * w_u).powi(2) / 8.0
        };
        close(
            p.a_peak_g * G,
            cf.a_peak,
            sampled,
            &format!("{name}: a_peak"),
        );
        println!(
            "{name}: x_max {:.4} m, x_perm {:.4} m, e {:.4}, a_peak {:.2} g (closed form)",
            cf.x_max,
            cf.x_perm,
            cf.restitution,
            cf.a_peak / G
        );
    }
}

#[test]
fn the_linear_spring_in_closed_form_by_hand() {
    // sets::VEHICLE: 1000 kg, k = m (30 g / v0)², unloading 100 times stiffer. So
    // x_max = v0 √(m/k), x_perm = x_max (1 - k/k_u), e = √(k/k_u),
    // a_peak = v0 √(k/m) = 30 g at t = (π/2) √(m/k); contact ends (π/2) √(m/k_u) later.
    let (m, r, v0): (f64, f64, f64) = (1000.0, 100.0, 13.42);
    let k = m * (30.0 * G / v0).powi(2);
    close(sets::VEHICLE.points[0].1, 0.2 * k, 1e-15, "F_load1");
    let cf = sets::VEHICLE.impact().unwrap().closed_form().unwrap();
    let x_max = v0 * (m / k).sqrt();
    close(cf.x_max, x_max, 1e-15, "x_max");
    close(cf.x_perm, x_max * (1.0 - 1.0 / r), 1e-15, "x_perm");
    close(cf.restitution, (1.0 / r).sqrt(), 1e-15, "restitution");
    close(cf.a_peak, v0 * (k / m).sqrt(), 1e-15, "a_peak");
    close(cf.a_peak, 30.0 * G, 1e-15, "a_peak, 30 g");
    let o = outcome(&sets::VEHICLE.impact().unwrap());
    let t_max = std::f64::consts::FRAC_PI_2 * (m / k).sqrt();
    assert!(
        (o.deformation.t_x_max - t_max).abs() <= H,
        "t_x_max {}",
        o.deformation.t_x_max
    );
    let t_sep = t_max + std::f64::consts::FRAC_PI_2 * (m / (r * k)).sqrt();
    assert!(
        (o.deformation.t_x_perm - t_sep).abs() <= H,
        "t_x_perm {}",
        o.deformation.t_x_perm
    );
    // Δv = -(1 + e) v0.
    close(
        o.pulse.delta_v,
        -(1.0 + cf.restitution) * v0,
        1e-6,
        "delta_v",
    );
    assert!(o.pulse.one_sign, "a barrier can only push");
}

#[test]
fn energy_is_conserved_up_to_what_the_structure_and_the_dampers_dissipate() {
    let mut cases = single_mass_cases();
    for s in [
        sets::vehicle_damped().unwrap(),
        sets::vehicle_front_engine().unwrap(),
        sets::vehicle_rear_engine().unwrap(),
    ] {
        cases.push((s.name.to_string(), s.impact().unwrap()));
    }
    for (name, impact) in cases {
        let e0 = impact.initial_energy();
        let run = impact.run(step_for(&impact), DURATION).unwrap();
        // kinetic + mount + work on the structures + dissipated = E0 at every step:
        // rounding and RK4; 1e-9.
        let worst = run
            .states
            .iter()
            .map(|s| (impact.energy(s).total() - e0).abs() / e0)
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: energy balance off by {worst:e}");
        // What is lost at the end: the plastic work (closed form for the single mass).
        let end = impact.energy(run.states.last().unwrap());
        if let Some(cf) = impact.closed_form() {
            close(
                end.structure,
                cf.absorbed,
                1e-9,
                &format!("{name}: absorbed"),
            );
        }
        println!(
            "{name}: of {e0:.0} J, kinetic {:.1} J, in the structures {:.1} J, dampers {:.1} J, mount {:.1} J",
            end.kinetic, end.structure, end.dissipated, end.mount
        );
    }
}

#[test]
fn the_damped_linear_spring_matches_its_closed_form() {
    // Loading x'' + 2ζω x' + ω² x = 0 from x = 0, x' = v0: the crest is where
    // tan(ω_d t) = √(1-ζ²)/ζ, at x_max = (v0/ω) exp(-ζ/√(1-ζ²) atan(√(1-ζ²)/ζ)).
    let set = sets::vehicle_damped().unwrap();
    let impact = set.impact().unwrap();
    let k = set.points[0].1 / set.points[0].0;
    let w = (k / set.mass).sqrt();
    let z = set.zeta;
    let s = (1.0 - z * z).sqrt();
    let x_max = set.speed / w * (-z / s * (s / z).atan()).exp();
    let run = impact.run(H, DURATION).unwrap();
    // RK4, no corner reached before the crest: (hω)⁴ ~ 3e-11.
    close(
        run.states.last().unwrap().x_max,
        x_max,
        1e-9,
        "damped x_max",
    );
    // The dashpot acts from the first instant: a(0) = -c v0/m = -2ζω v0.
    close(run.a[0], -2.0 * z * w * set.speed, 1e-12, "a(0)");
}

#[test]
fn two_masses_in_step_move_as_one() {
    // A front engine with no gap whose structure is as stiff per kilogram as the
    // body's: both decelerate alike, the mount never stretches, and the body's crush is
    // the single mass's, v0 √(m_b/k_b).
    let (mb, me, k, v0) = (800.0, 200.0, 400e3, 13.42);
    let set = Set {
        name: "in step",
        mass: mb,
        speed: v0,
        points: [(0.2, 0.2 * k), (0.4, 0.4 * k), (0.6, 0.6 * k)],
        unload_ratio: 5.0,
        zeta: 0.0,
        engine: Some(sets::EngineSet {
            mass: me,
            mount_omega: 60.0,
            mount_zeta: 0.2,
            front: Some((0.0, k * me / mb * 0.1, 0.1)),
        }),
    };
    let run = set.impact().unwrap().run(H, DURATION).unwrap();
    let last = run.states.last().unwrap();
    close(last.x_max, v0 * (mb / k).sqrt(), 1e-9, "x_max");
    let stretch = run
        .states
        .iter()
        .map(|s| (s.xe - s.x).abs())
        .fold(0.0, f64::max);
    assert!(stretch < 1e-12, "the mount stretched by {stretch} m");
}

#[test]
fn the_vehicle_sets_are_designed_for_30_g() {
    // Paper 3, Fig. 4: "deceleration value about 30 g". Each designed set's force factor is
    // bisected until the factor's bracket is 1e-12 wide. The sampled peak moves with the factor
    // at most as fast as the factor itself (a linear structure: as its square root). So it is
    // 30 g to 1e-12; 1e-10 allows for the rounding of the runs. sets::VEHICLE is the closed
    // form, whose crest lies between samples. Its sampled peak is low by at most
    // (ω_u h/2)²/2 (6e-5), with ω_u that of the unloading side, the steeper.
    let w = (sets::VEHICLE.unload_ratio * sets::VEHICLE.points[0].1
        / sets::VEHICLE.points[0].0
        / sets::VEHICLE.mass)
        .sqrt();
    let all = [
        (sets::VEHICLE, (w * H / 2.0).powi(2) / 2.0),
        (sets::vehicle_damped().unwrap(), 1e-10),
        (sets::vehicle_front_engine().unwrap(), 1e-10),
        (sets::vehicle_rear_engine().unwrap(), 1e-10),
    ];
    for (set, tolerance) in all {
        let o = outcome(&set.impact().unwrap());
        let (p, d) = (o.pulse, o.deformation);
        close(p.a_peak_g, 30.0, tolerance, set.name);
        println!(
            "{}: k1 {:.1} kN/m, peak {:.2} g at {:.1} ms, 3 ms clip {:.2} g, HIC15 {:.1}, HIC36 {:.1}, \
             GSI {:.1}, delta_v {:.2} m/s, x_max {:.3} m at {:.1} ms, x_perm {:.3} m, e {:.3}, one sign {}",
            set.name,
            set.points[0].1 / set.points[0].0 / 1e3,
            p.a_peak_g,
            p.t_peak * 1e3,
            p.clip3ms_g,
            p.hic15.value,
            p.hic36.value,
            p.gsi,
            p.delta_v,
            d.x_max,
            d.t_x_max * 1e3,
            d.x_perm,
            d.restitution,
            p.one_sign
        );
    }
    // The linear single mass by its closed form: the design rule finds k = m (30 g/v0)².
    // It meets 30 g on the samples, the closed form at the crest: since the peak goes
    // as √k, k comes out high by twice the sampled peak's deficit, at most
    // (ω_u h/2)² (1.2e-4).
    let designed = sets::VEHICLE.scaled(0.5).designed_for(30.0).unwrap();
    close(
        designed.points[0].1,
        sets::VEHICLE.points[0].1,
        (w * H / 2.0).powi(2),
        "designed k",
    );
    // A front engine whose own impact exceeds the target leaves nothing to design.
    let hard = sets::Set {
        engine: Some(sets::EngineSet {
            front: Some((0.0, 1e6, 0.1)),
            ..sets::FRONT_ENGINE
        }),
        ..sets::vehicle_front_engine().unwrap()
    };
    let e = hard.designed_for(30.0).unwrap_err();
    assert!(
        e.message()
            .contains("no stiffness of the body's structure gives 30 g"),
        "{e}"
    );
}

/// The outcome at another speed.
fn at_speed(set: &Set, speed: f64) -> Outcome {
    outcome(&Set { speed, ..*set }.impact().unwrap())
}

/// A car of paper 3, Figs. 8-9, as the two-mass model: total mass m, a fifth of it the
/// engine (the share of sets::FRONT_ENGINE), front or rear. Its body's structure is designed
/// for 30 g in the ECE R33 test at 13.42 m/s.
fn paper_car(m: f64, front: bool) -> Set {
    let template = if front {
        sets::vehicle_front_engine()
    } else {
        sets::vehicle_rear_engine()
    }
    .unwrap();
    let engine = template.engine.unwrap();
    Set {
        mass: 0.8 * m,
        engine: Some(sets::EngineSet {
            mass: 0.2 * m,
            // The engine's structure in front of it scales with its mass.
            front: engine.front.map(|(gap, f, x)| (gap, f * m / 1000.0, x)),
            ..engine
        }),
        ..template
    }
    .designed_for(30.0)
    .unwrap()
}

#[test]
fn designed_alike_the_front_engine_cars_crush_more() {
    // Paper 3, Figs. 8-9 (50 km/h): the front-engine cars deform most (640 kg above the
    // rear-engine 690 and 723 kg; 1250 and 1215 kg above the rear-engine 1252 kg). Designed for
    // the same 30 g, the model agrees. The front engine's late second load path forces a softer
    // body structure. A force that rises late absorbs less energy per metre of crush than a
    // linear one of the same end force. Could come out either way: the engine's own impact and
    // its mount dynamics change the pulse.
    let v = 50.0 / 3.6;
    let (front, rear) = (
        sets::vehicle_front_engine().unwrap(),
        sets::vehicle_rear_engine().unwrap(),
    );
    let (f, r) = (at_speed(&front, v), at_speed(&rear, v));
    println!(
        "designed for 30 g, at 50 km/h: front engine x_max {:.3} m ({:.1} kN/m), rear engine {:.3} m ({:.1} kN/m)",
        f.deformation.x_max,
        front.points[0].1 / front.points[0].0 / 1e3,
        r.deformation.x_max,
        rear.points[0].1 / rear.points[0].0 / 1e3
    );
    assert!(f.deformation.x_max > r.deformation.x_max);
    // The same for every engine contact from 50 to 500 kN/m and gap from 0.2 to 0.5 m.
    let rear_x = at_speed(&rear, v).deformation.x_max;
    for k in [50e3, 200e3, 500e3] {
        for gap in [0.2, 0.4, 0.5] {
            let car = Set {
                engine: Some(sets::EngineSet {
                    front: Some((gap, k * 0.1, 0.1)),
                    ..sets::FRONT_ENGINE
                }),
                ..front
            }
            .designed_for(30.0)
            .unwrap();
            let x = at_speed(&car, v).deformation.x_max;
            println!(
                "  contact {:.0} kN/m, gap {gap} m: front {x:.3} m, rear {rear_x:.3} m",
                k / 1e3
            );
            assert!(x > rear_x, "contact {k} N/m, gap {gap} m: {x} <= {rear_x}");
        }
    }
    // The paper's six cars: front above rear in each figure. Mass within a layout changes
    // nothing here. Body, engine, structures and mounts all scale with the car's mass, so the
    // accelerations do not (equal to 1e-9, the designs' bisection). So the model cannot order
    // 690 against 723 kg or 1250 against 1215 kg. They differ by what the paper does not give,
    // their structures.
    let crush = |m: f64, front: bool| at_speed(&paper_car(m, front), v).deformation.x_max;
    let fig8 = [crush(640.0, true), crush(690.0, false), crush(723.0, false)];
    let fig9 = [
        crush(1250.0, true),
        crush(1215.0, true),
        crush(1252.0, false),
    ];
    println!("designed alike, 50 km/h: Fig. 8 640 front / 690 rear / 723 rear kg: {fig8:.3?} m; Fig. 9 1250 front / 1215 front / 1252 rear kg: {fig9:.3?} m");
    assert!(fig8[0] > fig8[1] && fig8[0] > fig8[2]);
    assert!(fig9[0] > fig9[2] && fig9[1] > fig9[2]);
    close(fig8[1], fig8[2], 1e-9, "690 and 723 kg, rear engine");
    close(fig9[0], fig9[1], 1e-9, "1250 and 1215 kg, front engine");
}

#[test]
fn with_one_structure_a_front_engine_shortens_the_crush() {
    // The other comparison: the front-engine car's structure kept, its engine moved to
    // the rear. Then the front engine is an extra load path and the car crushes less
    // (and peaks higher): the opposite of the paper's ranking, which compares cars each
    // built for its layout.
    let front = sets::vehicle_front_engine().unwrap();
    let rear = Set {
        engine: Some(sets::EngineSet {
            front: None,
            ..front.engine.unwrap()
        }),
        ..front
    };
    let (f, r) = (
        outcome(&front.impact().unwrap()),
        outcome(&rear.impact().unwrap()),
    );
    println!(
        "one structure: front engine x_max {:.3} m, peak {:.2} g; the same car, rear engine: x_max {:.3} m, peak {:.2} g",
        f.deformation.x_max, f.pulse.a_peak_g, r.deformation.x_max, r.pulse.a_peak_g
    );
    assert!(f.deformation.x_max < r.deformation.x_max);
    assert!(f.pulse.a_peak_g > r.pulse.a_peak_g);
}

#[test]
fn with_one_structure_the_crush_grows_as_the_root_of_the_mass() {
    // Figs. 6-9's masses on sets::VEHICLE's structure at 50 km/h: x_max = v √(m/k), the closed
    // form (the crest located inside its step; RK4 exact to rounding here, as in the
    // single-mass test: 1e-9). This orders Fig. 9's 1250 above 1215 kg as the paper does. It
    // orders Fig. 8's rear-engine 723 above 690 kg, the opposite of the paper. With one
    // structure for all, mass alone cannot give the paper's order; its cars differ in
    // structure too.
    let v = 50.0 / 3.6;
    let k = sets::VEHICLE.points[0].1 / sets::VEHICLE.points[0].0;
    for m in [640.0, 690.0, 723.0, 1215.0, 1250.0, 1252.0] {
        let car = Set {
            mass: m,
            speed: v,
            ..sets::VEHICLE
        };
        let run = car.impact().unwrap().run(H, DURATION).unwrap();
        let x_max = run.states.last().unwrap().x_max;
        println!("{m} kg, one structure, 50 km/h: x_max {x_max:.3} m");
        close(x_max, v * (m / k).sqrt(), 1e-9, "x_max");
    }
}

#[test]
fn the_unloading_line_starts_at_a_crest_inside_a_step() {
    // A linear structure k under 1000 kg at 13.42 m/s, unloading 100 times stiffer. The
    // RK4 step is chosen so that the crest, at t_c = (π/2) √(m/k), falls in the middle
    // of a step. After the crest the spring must follow the unloading line; the mass
    // then leaves at e v0 with e = √(k/k_u) = 0.1 (closed form). Were the step not split
    // at the crest, the force would follow the loading curve until the step's end,
    // (k_u − k)(x_m − x) too high.
    let (m, k, ratio, v0): (f64, f64, f64, f64) = (1000.0, 480e3, 100.0, 13.42);
    let spring = Spring::new(LoadingCurve::linear(k).unwrap(), ratio).unwrap();
    let impact = Impact::new(m, v0, spring, 0.0, None).unwrap();
    let t_c = std::f64::consts::FRAC_PI_2 * (m / k).sqrt();
    let h = t_c / 700.5;
    let run = impact.run(h, 0.1).unwrap();
    let rebound = *run.v.last().unwrap();
    // RK4 damps a harmonic oscillation by (h ω)⁶/144 per step (its amplification factor
    // |R(i h ω)|), over the unloading quarter wave's (π/2)/(h ω_u) steps: (h ω_u)⁵ π/288
    // of the speed, 6e-11 at ω_u = √(k_u/m) = 219 rad/s; twice that. (Without the split
    // at the crest the rebound is 1.9e-9 off.)
    let hw = h * (ratio * k / m).sqrt();
    close(
        rebound,
        -v0 * (k / (ratio * k)).sqrt(),
        2.0 * hw.powi(5) * std::f64::consts::PI / 288.0,
        "rebound speed",
    );
    let last = run.states.last().unwrap();
    close(last.x_max, v0 * (m / k).sqrt(), 1e-9, "x_max");
}
