// Paper 2, Fig. 9: the steering wheel turned as a sine of 0.1 rad at 0.1 Hz, on top of
// an initial lateral velocity of 3 m/s, at 5 m/s ("at same condition" as Fig. 8). The
// paper shows the lateral deviation growing: no driver and no controller correct it.
//
// The closed form (scenarios/lib/lateral.rhai), by superposition once the handling
// modes have died out: the initial velocity's line, plus the sine's
//   y(t) -> slope_s t + offset_s + |H(jw)| (A/i_s) sin(w t + arg H(jw)),
// H = Y/delta the lateral transfer function, w = 2 pi f; the sine's
// U(s) = (A/i_s) w / (s^2 + w^2) has U(0) = A/(i_s w) and U'(0) = 0, so it adds the
// line slope_s t + offset_s with slope_s = G(0) A/(i_s w). The heading likewise, from
// E/delta.
import "lateral" as lat;

let car = lat::sedan();
let V = lat::V_LOW;
let vy = 3.0;
let A = 0.1;      // steering-wheel amplitude [rad] (paper 2, Fig. 9)
let f = 0.1;      // [Hz] (paper 2, Fig. 9)
let w = 2.0 * PI() * f;
let c = lat::coefficients(car, V);

let sys = lat::vehicle(car, V, 0);
sys.set("vy_0", vy);
sys.set("sine_amplitude", A);
sys.set("sine_frequency", f);
sys.stop_time = 30.0;
let r = sys.run();

// The applied steering-wheel angle is the sine itself (1e-12: rounding of sin).
check_near("beta(7.3 s) = A sin(2 pi f 7.3 s)", r.at("beta", 7.3), A * sin(w * 7.3), 1e-12);

let ic = lat::initial_velocity(c, vy);
let sine = lat::steering(c, A / (car.i_s * w), 0.0);
let x = lat::state_response(c, lat::cx(0.0, w));
let amp_y = lat::cabs(x[0]) * A / car.i_s;
let amp_e = lat::cabs(x[2]) * A / car.i_s;
let y_closed = |t| (ic.slope + sine.slope) * t + ic.offset + sine.offset
                   + amp_y * sin(w * t + lat::carg(x[0]));
let e_closed = |t| ic.eps + sine.eps + amp_e * sin(w * t + lat::carg(x[2]));

// From 25 time constants of the slowest handling mode on (its residue e^-25 of the
// start), the run lies on the closed form to 1e-9 m and 1e-11 rad (rounding of values
// of some metres and of sin(w t)).
let settled = 25.0 / lat::handling_decay(c);
let off_y = lat::worst_against(r, "latdev", settled, y_closed);
let off_e = lat::worst_against(r, "yawan", settled, e_closed);
check("latdev is the initial velocity's line plus the sine's response", off_y <= 1e-9,
      #{ largest_difference_m: off_y, from_s: settled });
check("yawan is the closed form too", off_e <= 1e-11, #{ largest_difference_rad: off_e });
// The paper's reading: the deviation grows without bound, here by slope metres per
// second on top of the oscillation.
let slope = ic.slope + sine.slope;
check("latdev grows without bound (the line's slope is positive and the deviation passes 1 m)",
      slope > 0.0 && r.final("latdev") > 1.0, #{ slope: slope, latdev_30s: r.final("latdev") });
report("latdev_slope", slope, "m/s");
report("latdev_sine_amplitude", amp_y, "m");
report("latdev_30s", r.final("latdev"), "m");

let p = plot("fig9_sine_latdev", "Fig. 9: lateral deviation, steering wheel 0.1 rad sine at 0.1 Hz, vy_0 = 3 m/s, V = 5 m/s");
p.axes("t [s]", "latdev [m]");
p.line("LateralDynamics FMU", r.times, r.series("latdev"));
let ts = linspace(1.0, 30.0, 59);
p.points("closed form", ts, ts.map(y_closed));
p.save();
