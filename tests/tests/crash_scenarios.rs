//! Paper 3's scenarios (`scenarios/crash/`) through the `runner` binary: each passes and
//! writes its plots. The figures they report agree with routes that share nothing with the
//! scripts or the Crash FMU. One is the printed Table 1 differenced here. The other is the
//! mechanics of a mass on a linear spring, with the HIC found by brute force over windows.
//! That checks the scripts' closed form, which assumes the longest window is the best.

use e2e::assert_rel;
use e2e::scenario::run_scenario;

/// Standard gravity [m/s2] and the ECE R33 impact speed [m/s].
const G: f64 = 9.80665;
const V0: f64 = 13.42;

/// Paper 3, Table 1's displacement column [mm] at 8 ms.
const TABLE1_X_MM: [f64; 21] = [
    0.0, 2.5, 2.0, 14.1, 22.4, 29.3, 43.0, 62.5, 97.4, 109.1, 112.6, 109.7, 102.2, 95.6, 90.3,
    87.0, 84.9, 83.2, 79.4, 77.3, 75.8,
];

/// Table 1 played back with g = 10 (the paper's g column divides by 10). The peak is the
/// largest second forward difference (x_{i+2} - 2 x_{i+1} + x_i) / dt^2 of the printed
/// displacements, worked here from the column itself. At 56 ms that is
/// (109.1 - 2 97.4 + 62.5) mm / (8 ms)^2 = -362.5 m/s2. Equal to rounding (1e-9 relative):
/// both are the same three-point difference.
#[test]
fn table1_playback_peak_is_the_printed_records_second_difference() {
    let (ran, _dir) = run_scenario("crash/table1_playback");
    ran.assert_passed();
    for p in ["table1_x", "table1_v", "table1_a_g"] {
        ran.assert_plot(p);
    }
    let dt = 0.008;
    let (i, a) = (0..TABLE1_X_MM.len() - 2)
        .map(|i| {
            let x = |j: usize| TABLE1_X_MM[j] / 1000.0;
            (i, (x(i + 2) - 2.0 * x(i + 1) + x(i)) / (dt * dt))
        })
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .expect("a record");
    // The forward difference a_i belongs to the sample i where v_i = (x_{i+1} - x_i)/dt
    // starts: 56 ms for the snap-through.
    assert_eq!(i, 7, "the peak's sample");
    assert_rel("a_peak_g10", ran.figure("a_peak_g10"), a.abs() / 10.0, 1e-9);
}

/// A mass on a linear spring: A sin(w t) up to the crest t_c = pi/(2w), then
/// A cos(w_u (t - t_c)) for a quarter period of the unloading stiffness.
struct Pulse {
    a: f64,
    w: f64,
    w_u: f64,
}

impl Pulse {
    fn t_c(&self) -> f64 {
        std::f64::consts::FRAC_PI_2 / self.w
    }
    fn t_end(&self) -> f64 {
        self.t_c() + std::f64::consts::FRAC_PI_2 / self.w_u
    }
    /// The integral of the pulse [m/s] from 0 to t.
    fn area(&self, t: f64) -> f64 {
        if t <= 0.0 {
            0.0
        } else if t <= self.t_c() {
            self.a / self.w * (1.0 - (self.w * t).cos())
        } else {
            self.a / self.w
                + self.a / self.w_u * (self.w_u * (t.min(self.t_end()) - self.t_c())).sin()
        }
    }
    /// HIC over windows up to `max` [s], in g: brute force over window starts and ends
    /// on a 20 us grid (the optimum is flat in both, so the grid costs second order).
    fn hic(&self, max: f64) -> f64 {
        let h = 2e-5;
        let n = (self.t_end() / h).ceil() as usize + 1;
        let steps = (max / h).round() as usize;
        let mut best: f64 = 0.0;
        for i in 0..n {
            let t1 = i as f64 * h;
            for j in 1..=steps {
                let t2 = t1 + j as f64 * h;
                let d = t2 - t1;
                let mean = (self.area(t2) - self.area(t1)) / d / G;
                best = best.max(d * mean.powf(2.5));
            }
        }
        best
    }
}

/// The 1000 kg car of barrier_30g and hic_limit: k = m (30 g / v0)^2, unloading 100
/// times stiffer (scenarios/lib/crash.rhai's UNLOAD_RATIO).
fn vehicle() -> (f64, Pulse) {
    let m = 1000.0;
    let w = 30.0 * G / V0;
    let pulse = Pulse {
        a: V0 * w,
        w,
        w_u: 10.0 * w,
    };
    (m * w * w, pulse)
}

/// Fig. 4's sets: the linear vehicle's stiffness and deformation against the spring's
/// mechanics. The stiffness is arithmetic (1e-12); x_max = v0 / w from RK4 at 0.1 ms
/// and the 10 kHz sample of the crest, 1e-5 relative as the script states. Every set
/// designed for 30 g stays below the FMVSS 208 HIC15 limit.
#[test]
fn barrier_30g_sets_follow_the_spring_mechanics() {
    let (ran, _dir) = run_scenario("crash/barrier_30g");
    ran.assert_passed();
    ran.assert_plot("barrier_30g_pulses");
    ran.assert_plot("barrier_30g_deformation");
    let (k, pulse) = vehicle();
    assert_rel("k_vehicle", ran.figure("k_vehicle"), k, 1e-12);
    assert_rel(
        "x_max_vehicle",
        ran.figure("x_max_vehicle"),
        V0 / pulse.w,
        1e-5,
    );
    for set in ["vehicle", "damped", "front_engine", "rear_engine"] {
        let hic = ran.figure(&format!("HIC15_{set}"));
        assert!(hic > 0.0 && hic < 700.0, "HIC15_{set} = {hic}");
    }
}

/// HIC15 and HIC36 of the simulated pulse against the brute-force HIC of the spring's
/// pulse. The script's criteria read 10 kHz samples as a piecewise-linear pulse (low by
/// (w_u dt)^2 / 12 = 4e-5, to the power 2.5: 1e-4) and this grid is 20 us: 3e-4.
#[test]
fn hic_of_the_simulated_pulse_is_the_brute_force_hic_of_the_spring() {
    let (ran, _dir) = run_scenario("crash/hic_limit");
    ran.assert_passed();
    ran.assert_plot("hic_limit_pulse");
    let (_, pulse) = vehicle();
    assert_rel("HIC15", ran.figure("HIC15"), pulse.hic(0.015), 3e-4);
    assert_rel("HIC36", ran.figure("HIC36"), pulse.hic(0.036), 3e-4);
}

/// The remaining cases pass (each checks itself against the printed table or closed
/// forms) and write their plots.
#[test]
fn cfc_joint_and_mass_cases_pass_with_their_plots() {
    for (name, plots) in [
        ("crash/cfc_noisy_record", &["cfc_noisy_record"][..]),
        (
            "crash/joint_variants",
            &["joint_variants_records", "joint_variants_pulses"][..],
        ),
        ("crash/mass_engine", &["mass_engine_x_max"][..]),
    ] {
        let (ran, _dir) = run_scenario(name);
        ran.assert_passed();
        for p in plots {
            ran.assert_plot(p);
        }
    }
}
