// Paper 2, Figs. 10-13: an impulse on the steering at 20 m/s on a straight path,
// steering wheel otherwise fixed. The paper gives the impulse's shape but not its size;
// here a rectangular steering-wheel pulse of 0.1 rad for 0.1 s at t_0 = 0.5 s (typical
// value: a quick jab at the wheel, some 6 deg for a tenth of a second). The paper:
// the deviation "increases incessantly with time", the heading too.
//
// The closed form (scenarios/lib/lateral.rhai): the pulse's front-wheel angle has
// U(s) = (a/i_s) e^{-s t_0} (1 - e^{-s d}) / s, so U(0) = a d / i_s (its integral) and
// U'(0) = -(a/i_s)(t_0 d + d^2/2) (minus its first moment): once the handling modes
// have died out y = slope t + offset and eps = eps_inf.
import "lateral" as lat;

let car = lat::sedan();
let V = lat::V_HIGH;
let a = 0.1;      // steering-wheel angle of the pulse [rad]
let d = 0.1;      // its duration [s]
let t0 = 0.5;     // its start [s]
let c = lat::coefficients(car, V);

let sys = lat::vehicle(car, V, 0);
sys.set("impulse_angle", a);
sys.set("impulse_time", t0);
sys.set("impulse_duration", d);
sys.stop_time = 10.0;
let r = sys.run();

check("beta is the pulse: a on [t_0, t_0 + d), 0 elsewhere",
      r.at("beta", t0 - 0.01) == 0.0 && r.at("beta", t0 + 0.05) == a && r.at("beta", t0 + d + 0.01) == 0.0,
      #{ before: r.at("beta", t0 - 0.01), during: r.at("beta", t0 + 0.05), after: r.at("beta", t0 + d + 0.01), a: a });
check("nothing moves before the pulse", r.at("latdev", t0) == 0.0 && r.at("yawan", t0) == 0.0,
      #{ latdev: r.at("latdev", t0), yawan: r.at("yawan", t0) });

let line = lat::steering(c, a * d / car.i_s, -(a / car.i_s) * (t0 * d + d * d / 2.0));
// 25 time constants of the slowest handling mode after the pulse: its residue is
// e^-25 of what the pulse excited; 1e-9 m covers that and rounding.
let settled = t0 + d + 25.0 / lat::handling_decay(c);
let off = lat::worst_against(r, "latdev", settled, |t| line.slope * t + line.offset);
check("latdev follows slope t + offset after the pulse", off <= 1e-9,
      #{ largest_difference_m: off, slope: line.slope, offset: line.offset, from_s: settled });
check_near("yawan settles at the closed form's eps_inf", r.final("yawan"), line.eps, 1e-12);
check("latdev grows without bound (positive slope, never turning back after the pulse)",
      line.slope > 0.0 && r.min("latvel") >= 0.0,
      #{ slope: line.slope, least_latvel: r.min("latvel"), latdev_10s: r.final("latdev") });
check_near("latac dies out", r.final("latac"), 0.0, 1e-9);
check_near("yawac dies out", r.final("yawac"), 0.0, 1e-9);
report("latdev_slope", line.slope, "m/s");
report("yawan_final", line.eps, "rad");
report("latdev_10s", r.final("latdev"), "m");

let figs = [["latdev", "m", "Fig. 10"], ["yawan", "rad", "Fig. 11"], ["latac", "m/s2", "Fig. 12"],
            ["yawac", "rad/s2", "Fig. 13"]];
for v in figs {
    let p = plot(`impulse_${v[0]}`, `${v[2]}: ${v[0]} after a steering impulse (0.1 rad for 0.1 s) at 20 m/s`);
    p.axes("t [s]", `${v[0]} [${v[1]}]`);
    p.line("LateralDynamics FMU", r.times, r.series(v[0]));
    if v[0] == "latdev" {
        let ts = linspace(1.0, 10.0, 19);
        p.points("closed form slope t + offset", ts, ts.map(|t| line.slope * t + line.offset));
    }
    p.save();
}
