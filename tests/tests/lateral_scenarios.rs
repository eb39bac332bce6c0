//! Paper 2's scenarios (`scenarios/lateral/`) through the `runner` binary: each passes and
//! writes its plots. The figures they report agree with routes that share nothing with the
//! scripts' closed forms or the FMU's stepping. Those are the matrix exponential of the
//! crate's single-track matrix (nalgebra), the LQR cost from a Lyapunov equation, and the
//! crate's own critical-delay analysis.

use e2e::assert_rel;
use e2e::scenario::run_scenario;
use lateral::vehicle::Vehicle;
use nalgebra::{DMatrix, DVector};

/// Rajamani's sedan: the FMU's default, and the car scenarios/lib/lateral.rhai sets.
const SEDAN: Vehicle = Vehicle::RAJAMANI_SEDAN;

/// Figs. 4-8: the deviation's slope, the deviation at 10 s and the final heading
/// against x(t) = e^{At} x0 of the crate's matrix. nalgebra's scaling-and-squaring
/// Padé exponential is accurate to some 1e-13 relative; the slope is y(10) - y(9)
/// (the handling modes have decayed by e^-20 at 9 s, and y is linear from there).
#[test]
fn fixed_wheel_figures_are_the_matrix_exponential() {
    let (ran, _dir) = run_scenario("lateral/fixed_wheel");
    ran.assert_passed();
    for v in ["latdev", "yawan", "latac", "yawac"] {
        ran.assert_plot(&format!("fixed_wheel_{v}"));
    }
    for (speed, vy, tag) in [(20.0, 5.0, "20"), (5.0, 3.0, "5")] {
        let (a, _) = SEDAN.error_dynamics(speed);
        let x0 = DVector::from_column_slice(&[0.0, vy, 0.0, 0.0]);
        let at = |t: f64| (&a * t).exp() * &x0;
        let slope = at(10.0)[0] - at(9.0)[0];
        assert_rel(
            &format!("latdev_slope_V{tag}"),
            ran.figure(&format!("latdev_slope_V{tag}")),
            slope,
            1e-9,
        );
        assert_rel(
            &format!("latdev_10s_V{tag}"),
            ran.figure(&format!("latdev_10s_V{tag}")),
            at(10.0)[0],
            1e-9,
        );
        assert_rel(
            &format!("yawan_final_V{tag}"),
            ran.figure(&format!("yawan_final_V{tag}")),
            at(10.0)[2],
            1e-9,
        );
    }
}

/// Figs. 9-13: the sine and impulse cases pass, with their plots; the sine case's
/// deviation at 30 s against the exponential of the loop augmented with the sine's
/// oscillator (the steering-wheel angle A sin(w t) as two more states).
#[test]
fn sine_and_impulse_cases_pass_and_the_sine_agrees_with_the_augmented_exponential() {
    let (sine, _a) = run_scenario("lateral/sine_steering");
    sine.assert_passed();
    sine.assert_plot("fig9_sine_latdev");
    let (amp, f, i_s) = (0.1, 0.1, 16.0);
    let w = 2.0 * std::f64::consts::PI * f;
    let (a, b) = SEDAN.error_dynamics(5.0);
    // State [x; s; c] with s = A sin(w t), c = A cos(w t): s' = w c, c' = -w s.
    let mut m = DMatrix::<f64>::zeros(6, 6);
    m.view_mut((0, 0), (4, 4)).copy_from(&a);
    for i in 0..4 {
        m[(i, 4)] = b[i] / i_s;
    }
    m[(4, 5)] = w;
    m[(5, 4)] = -w;
    let z0 = DVector::from_column_slice(&[0.0, 3.0, 0.0, 0.0, 0.0, amp]);
    let y30 = ((&m * 30.0).exp() * &z0)[0];
    assert_rel("latdev_30s", sine.figure("latdev_30s"), y30, 1e-9);

    let (impulse, _b) = run_scenario("lateral/steering_impulse");
    impulse.assert_passed();
    for v in ["latdev", "yawan", "latac", "yawac"] {
        impulse.assert_plot(&format!("impulse_{v}"));
    }
}

/// Figs. 14-19: the optimal controller's cost the script integrated from the run (the
/// trapezoid rule on 0.01 s rows) against x0' X x0. X solves the closed loop's Lyapunov
/// equation (A - BK)' X + X (A - BK) + Q + K' R K = 0 for the gain the FMU reported. It is
/// solved here as a 16 x 16 linear system. The trapezoid rule's error is h^2/12 times the
/// integrand's curvature. That is some (0.01 s x 10 /s)^2 / 12 = 1e-3 relative at most,
/// where the controller acts fastest: 2e-3.
#[test]
fn lqr_cost_of_the_run_is_the_lyapunov_cost_of_its_gain() {
    let (ran, _dir) = run_scenario("lateral/lqr_offset");
    ran.assert_passed();
    for v in ["latdev", "latvel", "latac", "yawan", "yawvel", "yawac"] {
        ran.assert_plot(&format!("lqr_offset_{v}"));
    }
    let k: Vec<f64> = (1..=4).map(|i| ran.figure(&format!("K_{i}"))).collect();
    let (a, b) = SEDAN.error_dynamics(20.0);
    let (q, r) = ([1.0, 0.25, 25.0, 4.0], 100.0);
    let kr = nalgebra::RowDVector::from_row_slice(&k);
    let ac = &a - &b * &kr;
    let rhs = DMatrix::from_diagonal(&DVector::from_column_slice(&q)) + kr.transpose() * r * &kr;
    let n = 4;
    let mut big = DMatrix::<f64>::zeros(n * n, n * n);
    // vec(Ac' X + X Ac) with X column-major: (I (x) Ac' + Ac' (x) I) vec(X).
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                big[(j * n + i, j * n + l)] += ac[(l, i)];
                big[(j * n + i, l * n + i)] += ac[(l, j)];
            }
        }
    }
    let x = big
        .lu()
        .solve(&DVector::from_iterator(n * n, rhs.iter().map(|v| -v)))
        .expect("the closed loop is stable, so the Lyapunov equation has one solution");
    // x0 = e_1: the cost is X_11.
    assert_rel("J", ran.figure("J"), x[0], 2e-3);
}

/// Figs. 20-25 and the lane change pass with their plots; the lane change's step
/// settles as the 1 m offset does (the superposition the script checks), so their
/// settling times into 2 % are equal.
#[test]
fn lqr_velocity_and_lane_change_pass() {
    let (vel, _a) = run_scenario("lateral/lqr_velocity");
    vel.assert_passed();
    for v in ["latdev", "latvel", "latac", "yawan", "yawvel", "yawac"] {
        vel.assert_plot(&format!("lqr_velocity_{v}"));
    }
    let (lane, _b) = run_scenario("lateral/lane_change");
    lane.assert_passed();
    lane.assert_plot("lane_change_latdev");
    lane.assert_plot("lane_change_latac");
    let (offset, _c) = run_scenario("lateral/lqr_offset");
    assert!(
        (lane.figure("step_settling_time_2pc") - offset.figure("settling_time_2pc")).abs() < 1e-9,
        "{} vs {}",
        lane.figure("step_settling_time_2pc"),
        offset.figure("settling_time_2pc")
    );
}

/// The driver's critical delay: the script's two values against the crate's analysis of the
/// same loop (lateral::control).
/// - Its phase-margin delay against the script's frequency-response route, computed
///   independently in Rhai: to 1e-9, since both bisect the crossover to rounding.
/// - Its bisection on the closed-loop eigenvalues with a Padé model of the delay against
///   the script's bisection on runs of the true delay: to the script's 2 ms.
#[test]
fn critical_delay_by_runs_and_by_phase_margin_equal_the_crates() {
    let (ran, _dir) = run_scenario("lateral/driver_delay");
    ran.assert_passed();
    ran.assert_plot("driver_delay_latdev");
    ran.assert_plot("driver_delay_margin");
    let driver = lateral::control::Driver {
        tau: 0.2,
        t_n: 0.1,
        t_l: 1.5,
        t_i: 0.1,
        k_d: 0.1,
    };
    let lp = lateral::control::SteeringLoop::new(&SEDAN, 20.0, 16.0, None, Some(&driver));
    let phase_margin = lateral::control::phase_margin_delay(&lp).expect("a crossover");
    let eigen = lateral::control::critical_delay(&lp, 2.0, 1e-10)
        .unwrap()
        .expect("unstable below 2 s");
    assert_rel(
        "tau_critical_analytic",
        ran.figure("tau_critical_analytic"),
        phase_margin,
        1e-9,
    );
    let runs = ran.figure("tau_critical_runs");
    println!("tau_critical_runs {runs} s, crate (Pade eigenvalues) {eigen} s");
    assert!((runs - eigen).abs() <= 2e-3, "{runs} vs {eigen}");
}
