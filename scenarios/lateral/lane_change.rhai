// A 3.5 m lane change (one lane width: typical value, the 3.5 m lane of European
// highways) by the LQR (controller 2) at 20 m/s, commanded through the input y_ref:
// a step at t = 1 s, and a ramp from 1 to 4 s (typical value: a lane change takes some
// 3 s). The controller steers delta = -K (x - [y_ref, 0, 0, 0]).
//
// Independent checks: a lateral offset is an equilibrium of path-error coordinates
// (A's first column is zero), so the feedforward K_1 y_ref holds the car exactly on the
// new lane: latdev -> 3.5 m with no error left. And the model is linear and
// time-invariant, so the step's answer is 3.5 (1 - y_1(t - 1)), with y_1 the answer to
// a 1 m initial offset (Figs. 14-19) run separately: two routes to one number.
import "lateral" as lat;

let car = lat::sedan() + lat::bryson();
let V = lat::V_HIGH;
let lane = 3.5;
let t_s = 1.0;
let ramp_time = 3.0;

let base = lat::vehicle(car, V, 2);
base.stop_time = 14.0;
let step_sys = base;
step_sys.input("y_ref", [0.0, t_s, t_s, 14.0], [0.0, 0.0, lane, lane]);
let step = step_sys.run();
let ramp_sys = base;
ramp_sys.input("y_ref", [0.0, t_s, t_s + ramp_time, 14.0], [0.0, 0.0, lane, lane]);
let ramp = ramp_sys.run();
let offset = lat::lqr_run(car, V, 1.0, 0.0);

// Tracked: the slowest closed-loop mode (some -2 1/s) leaves e^-20 of the path error
// 10 s after the ramp ends; 1e-6 m is far above that.
check_near("step: latdev reaches the new lane", step.final("latdev"), lane, 1e-6);
check_near("ramp: latdev reaches the new lane", ramp.final("latdev"), lane, 1e-6);
check_near("step: heading straight again", step.final("yawan"), 0.0, 1e-6);
check_near("ramp: heading straight again", ramp.final("yawan"), 0.0, 1e-6);

// Superposition, at the rows of the step's run from t_s on (the offset run's rows are
// the same grid, shifted by 100 steps). 1e-9 m: both runs step exactly, so rounding of
// the matrix exponentials (1e-12 of 3.5 m per step over 1100 steps) is all that differs.
let shifted = |t| lane * (1.0 - offset.at("latdev", t - t_s));
let worst = lat::worst_between(step, "latdev", t_s, 11.0, shifted);
check("step response = 3.5 m x (1 - the 1 m offset response, 1 s later)", worst <= 1e-9,
      #{ largest_difference_m: worst });

// Reported: settling into 2 % of the lane (7 cm), overshoot past it, and the peak
// lateral acceleration (the ramp spreads the manoeuvre over 3 s and needs less).
for run in [["step", step], ["ramp", ramp]] {
    let r = run[1];
    report(`${run[0]}_settling_time_2pc`, lat::settling_time(r, "latdev", lane, 0.02 * lane) - t_s, "s");
    report(`${run[0]}_overshoot`, lat::overshoot(r, "latdev", 0.0, lane));
    report(`${run[0]}_latac_peak`, lat::peak(r, "latac"), "m/s2");
}
let peak_step = lat::peak(step, "latac");
let peak_ramp = lat::peak(ramp, "latac");
check("the ramp needs less lateral acceleration than the step", peak_ramp < peak_step,
      #{ step_m_s2: peak_step, ramp_m_s2: peak_ramp });
// How closely the ramp is followed: the largest |latdev - y_ref| of the run.
let y_ref = |t| if t <= t_s { 0.0 } else if t >= t_s + ramp_time { lane } else { lane * (t - t_s) / ramp_time };
report("ramp_largest_path_error", lat::worst_against(ramp, "latdev", 0.0, y_ref), "m");

let p = plot("lane_change_latdev", "3.5 m lane change by y_ref with the LQR at 20 m/s");
p.axes("t [s]", "latdev [m]");
p.line("step of y_ref at 1 s", step.times, step.series("latdev"));
p.line("ramp of y_ref over 1-4 s", ramp.times, ramp.series("latdev"));
let ts = linspace(t_s, 11.0, 41);
p.points("3.5 (1 - y_1(t - 1)), y_1 the 1 m offset run", ts, ts.map(shifted));
p.hline("new lane", lane);
p.save();
let q = plot("lane_change_latac", "3.5 m lane change: lateral acceleration");
q.axes("t [s]", "latac [m/s2]");
q.line("step of y_ref", step.times, step.series("latac"));
q.line("ramp of y_ref", ramp.times, ramp.series("latac"));
q.save();
