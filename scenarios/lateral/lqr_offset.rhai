// Paper 2, Figs. 14-19: the optimal controller (LQR, controller 2) after an initial
// lateral displacement of 1 m at 20 m/s. The paper: "this displacement as lateral
// deviation from desired path is corrected and vehicle is returned back to its
// straight-line steady cruise condition"; latdev "is a well damped process, with
// relatively shorter settling time", latvel and yawan show "sharper peaks,
// unsymmetrical in relation to zero levels", latac, yawac and yawvel are damped
// processes on both sides of zero.
//
// The gain against two closed forms of the LQR (not against the FMU's own solver):
// K_1 = sqrt(Q_1/R) (the (1,1) entry of the Riccati equation, since A's first column
// is zero), and Kalman's return-difference identity at several frequencies; and
// optimality by runs: gains designed for other weights cost more under these.
import "lateral" as lat;

let w = lat::bryson();
let car = lat::sedan() + w;
let V = lat::V_HIGH;
let c = lat::coefficients(car, V);
let r = lat::lqr_run(car, V, 1.0, 0.0);
let K = lat::gain(r);

check("P_converged", r.final("P_converged") == 1.0, #{ P_converged: r.final("P_converged") });
for i in 0..4 { report(`K_${i + 1}`, K[i]); }
// 1e-12: rounding of the Newton-Kleinman polish on gains of order 1.
check_near("K_1 = sqrt(Q_1 / R)", K[0], sqrt(w.Q_1 / w.R), 1e-12);
// The identity's two sides agree to rounding for the exact gain; 1e-9 relative allows
// the solver's residual (the FMU's gain equals SciPy's to 1e-9, tests/lateral_scipy.rs).
for omega in [0.1, 0.3, 1.0, 3.0, 10.0, 30.0] {
    let rd = lat::return_difference(c, K, w, omega);
    check_rel(`return-difference identity at ${omega} rad/s`, rd.lhs, rd.rhs, 1e-9);
}

// Back on the path: the slowest closed-loop mode (some -2 1/s) leaves e^-20 of the
// metre after 10 s; 1e-6 m is far above that and far below anything visible.
check_near("latdev returns to the path", r.final("latdev"), 0.0, 1e-6);
check_near("heading returns to the path", r.final("yawan"), 0.0, 1e-6);
// "Well damped": no overshoot at all (the deviation never crosses the path).
let overshoot = lat::overshoot(r, "latdev", 1.0, 0.0);
check("latdev is well damped: no overshoot", overshoot == 0.0, #{ overshoot: overshoot });
// Settling into 2 % of the disturbance, and the peaks (reported: the paper gives no
// numbers).
let settling = lat::settling_time(r, "latdev", 0.0, 0.02);
report("settling_time_2pc", settling, "s");
report("overshoot", overshoot);
report("latvel_peak", r.min("latvel"), "m/s");
report("yawan_peak", r.min("yawan"), "rad");
report("delta_peak", r.min("delta"), "rad");

// The paper's shapes: latvel and yawan keep one sign (the car moves back and turns
// back without swinging past), the accelerations and the yaw rate swing to both sides.
let one_sided = ["latvel", "yawan"].map(|n| lat::two_sidedness(r, n));
let two_sided = ["latac", "yawvel", "yawac"].map(|n| lat::two_sidedness(r, n));
check("latvel and yawan are one-sided, latac, yawvel and yawac swing both ways",
      one_sided.all(|x| x == 0.0) && two_sided.all(|x| x > 0.05),
      #{ latvel: one_sided[0], yawan: one_sided[1], latac: two_sided[0], yawvel: two_sided[1],
         yawac: two_sided[2] });

// Optimality by runs: the cost under Bryson's weights of the gain designed for them is
// below that of gains designed for other weights (R four times larger or smaller, Q_1
// four times larger). The trapezoid rule on 0.01 s rows integrates the cost to some
// 1e-4 relative; the differences are percent.
let J = lat::lqr_cost(r, w);
report("J", J);
for other in [["4 R", #{ R: w.R * 4.0 }], ["R/4", #{ R: w.R / 4.0 }], ["4 Q_1", #{ Q_1: w.Q_1 * 4.0 }]] {
    let cost = lat::lqr_cost(lat::lqr_run(car + other[1], V, 1.0, 0.0), w);
    check(`the optimal gain costs less than the one designed for ${other[0]}`, J < cost,
          #{ J_optimal: J, J_other: cost });
}

let figs = [["latdev", "m", "Fig. 14"], ["latvel", "m/s", "Fig. 15"], ["latac", "m/s2", "Fig. 16"],
            ["yawan", "rad", "Fig. 17"], ["yawvel", "rad/s", "Fig. 18"], ["yawac", "rad/s2", "Fig. 19"]];
for v in figs {
    let p = plot(`lqr_offset_${v[0]}`, `${v[2]}: ${v[0]}, optimal controller, lateral disturbance 1 m, 20 m/s`);
    p.axes("t [s]", `${v[0]} [${v[1]}]`);
    p.line("LateralDynamics FMU, LQR", r.times, r.series(v[0]));
    p.hline("path", 0.0);
    p.save();
}
