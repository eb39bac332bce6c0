// Paper 2, Figs. 20-25: the optimal controller (LQR, controller 2) after an initial
// lateral velocity of 5 m/s at 20 m/s. The paper: "control process of the lateral
// deviation is more difficult task, while the rest time responses are symmetrical
// damped" (than after the 1 m offset of Figs. 14-19).
//
// Here "more difficult" is what the runs show against the 1 m case (same gain): the
// deviation first grows away from the path (it cannot be held at zero: the car is
// already moving sideways) before it is brought back, and the controller needs a
// larger wheel angle. The gain itself is checked in lqr_offset.rhai.
import "lateral" as lat;

let w = lat::bryson();
let car = lat::sedan() + w;
let V = lat::V_HIGH;
let r = lat::lqr_run(car, V, 0.0, 5.0);
let offset = lat::lqr_run(car, V, 1.0, 0.0);

check("P_converged", r.final("P_converged") == 1.0, #{ P_converged: r.final("P_converged") });
check_near("latvel starts at vy_0", r.at("latvel", 0.0), 5.0, 1e-12);
// Back on the path: the slowest closed-loop mode (some -2 1/s) leaves e^-20 of the
// disturbance after 10 s; 1e-6 is far above that.
check_near("latdev returns to the path", r.final("latdev"), 0.0, 1e-6);
check_near("latvel returns to zero", r.final("latvel"), 0.0, 1e-6);
check_near("heading returns to the path", r.final("yawan"), 0.0, 1e-6);

// The deviation's excursion: it rises from 0 to its peak, then returns.
let peak = r.max("latdev");
let t_peak = r.first(signal("latdev") >= peak);
check("latdev first moves away from the path, then returns", peak > 0.0 && t_peak > 0.0
      && r.final("latdev") < 1e-3 * peak, #{ peak_m: peak, t_peak_s: t_peak });
let settling = lat::settling_time(r, "latdev", 0.0, 0.02 * peak);
report("latdev_peak", peak, "m");
report("t_latdev_peak", t_peak, "s");
report("settling_time_2pc_of_peak", settling, "s");
report("overshoot_past_path", max(0.0, -r.min("latdev")) / peak);
report("delta_peak", r.min("delta"), "rad");
report("latac_peak", r.min("latac"), "m/s2");
check("more difficult than the 1 m offset: a larger wheel angle is needed",
      abs(r.min("delta")) > abs(offset.min("delta")),
      #{ delta_peak_5ms: r.min("delta"), delta_peak_1m: offset.min("delta") });
// The rest "symmetrical damped": the yaw rate and yaw acceleration swing to both
// sides of zero and die out.
for n in ["yawvel", "yawac"] {
    check(`${n} swings to both sides of zero and dies out`,
          lat::two_sidedness(r, n) > 0.05 && abs(r.final(n)) < 1e-6,
          #{ two_sidedness: lat::two_sidedness(r, n), final: r.final(n) });
}

let figs = [["latdev", "m", "Fig. 20"], ["latvel", "m/s", "Fig. 21"], ["latac", "m/s2", "Fig. 22"],
            ["yawan", "rad", "Fig. 23"], ["yawvel", "rad/s", "Fig. 24"], ["yawac", "rad/s2", "Fig. 25"]];
for v in figs {
    let p = plot(`lqr_velocity_${v[0]}`, `${v[2]}: ${v[0]}, optimal controller, lateral disturbance 5 m/s, 20 m/s`);
    p.axes("t [s]", `${v[0]} [${v[1]}]`);
    p.line("LQR after vy_0 = 5 m/s", r.times, r.series(v[0]));
    p.line("LQR after y_0 = 1 m (Figs. 14-19)", offset.times, offset.series(v[0]));
    p.hline("path", 0.0);
    p.save();
}
