// The overtaking of paper 1 driven as a whole manoeuvre (issue 14; the scenario is
// overtaking/lane_change.rhai, this module has another name so that the scenario
// does not import itself from its own folder): vehicle 1 is the
// Engine + Driveline of florida.rhai with LateralDynamics steering it (the LQR
// following a lane-change path, its forward speed V_x_in the Driveline's v); vehicles
// 2 and 3 keep their speeds (overtaking.rhai's closed forms).
//
// Where everything is. x along the road from the front of vehicle 1 at t = 0 (as in
// overtaking.rhai), y to the left from the centre of vehicle 1's lane; the oncoming
// lane is centred at y = W. Vehicle 1: front at s(t) (the Driveline's s), rear at
// s - L_1, centre line y(t) (latdev). Vehicle 2 in lane 1: rear at x_1o + v_2 t, front
// at S_2(t) = x_1o + L_2 + v_2 t. Vehicle 3 in the oncoming lane, coming towards
// vehicle 1: front at S_3(t) = x_1o + x_3o - v_3 t, rear at S_3 + L_3. Vehicle 1's body
// is in the oncoming lane while y > (W - w_1) / 2 (its left side past the centre line).
//
// The manoeuvre.
// 1. Pull out at t = 0: the path y_ref rises from 0 to W along a half cosine in T_lc
//    (a ramp whose lateral acceleration starts and ends at zero).
// 2. At the decision time t_d, a predicted check: vehicle 1's acceleration then, held
//    (s = s_d + v_d tau + a_d tau^2 / 2), gives the moment its rear is return_gap
//    ahead of the front of vehicle 2 (the cut-in), and the reference path of the
//    return then gives the moment its body leaves the oncoming lane (T_lc/pi acos(-w_1/W)
//    later). Go on if vehicle 3 is then still (v_1 + v_3) t_safe away, else abort.
// 3. Go on: full throttle; cut back in (y_ref back to 0 in T_lc) when the rear of
//    vehicle 1 is return_gap ahead of the front of vehicle 2.
// 4. Abort: throttle shut and the brake at `brake` from t_d; back to the lane (y_ref
//    from where it is to 0 in T_lc) as soon as the front of vehicle 1 is abort_gap
//    behind the rear of vehicle 2; the brake is released when vehicle 1 is back at
//    the following distance x_1o behind vehicle 2 (then it coasts in gear).
//
// Why several runs. The events of a lane change start ramps of y_ref, and a ramp is an
// input table (events set constant values). LateralDynamics takes the speed from the
// Driveline and gives nothing back (the Driveline has no cornering resistance), so
// the longitudinal motion, and with it every longitudinal event, is the same in a run
// with the lateral ramps as in one without: a first run finds the events' times, the
// next runs the ramps at them. `manoeuvre` checks that the longitudinal motion of the
// runs it combines agrees.
import "overtaking" as ot;
import "florida" as fl;

// The plain run lasts 15 s (t_b of the largest x_3o of the map, 600 m, is 13.4 s);
// the others end 2 s after their way back is over. All at 1 ms steps as
// florida.rhai, recorded every 10 ms (linear interpolation of s between rows is then
// within a dt^2/8 = 4e-5 m at 3 m/s2).
const STOP = 15.0;
const AFTER = 2.0;
const OUTPUT = 0.01;
// Samples of the reference path's half-cosine [s]: linear interpolation between them
// is within W/2 (pi/T_lc)^2 dt^2/8 = 1e-4 m of the curve for W = 3.5 m, T_lc = 3 s.
const PATH_DT = 0.02;

// The manoeuvre's parameters: overtaking::florida_set() (paper 1's published inputs)
// with the engine, the gear and the lane change. Every field can be overridden by
// `changes` (a map).
fn setup(changes) {
    let c = ot::florida_set() + fl::florida_engine() + #{
        // 4th gear, as the paper's Fig. 17.
        gear: 4,
        // Lane width [m] (issue 14).
        W: 3.5,
        // Width of vehicle 1 [m]: typical value, a small family car of the Florida's
        // class is about 1.7 m wide.
        w_1: 1.7,
        // Length of vehicle 3 [m]: typical value, as L_1 = L_2 = 4 m of the paper.
        L_3: 4.0,
        // Duration of each lane change [s]: typical value, the half-cosine path then
        // asks pi^2 W / (2 T_lc^2) = 1.9 m/s2 at most, within the comfort limit below.
        T_lc: 3.0,
        // Decision time [s]: typical value, the middle of the pull-out, when vehicle
        // 1's centre reaches the centre line: the last moment the driver can give up
        // before he is in the oncoming lane with his whole car.
        t_d: 1.5,
        // Safety time at the end of the pass [s]: typical value, the prediction must
        // leave vehicle 3 at least 1 s of closing speed away when vehicle 1 is back
        // in its lane (the prediction holds vehicle 1's acceleration, which falls with
        // speed, and the reference path, which the car follows with a lag).
        t_safe: 1.0,
        // Brake pedal of an abort [1]: typical value, a hard stop short of locking the
        // wheels, 0.6 of the adhesion limit (0.6 phi g = 4.4 m/s2).
        brake: 0.6,
        // Gap behind vehicle 2 from which an aborting vehicle 1 steers back [m]:
        // typical value, 2 m, half a car length: it is then clear of vehicle 2.
        abort_gap: 2.0,
        // Comfort limit of the lateral acceleration [m/s2]: typical value, passengers
        // rate 4 m/s2 too fast and 3 m/s2 about right (test-track study, Optimal
        // Lateral Acceleration for Different Levels of Automated Driving, PsyArXiv,
        // doi 10.31234/osf.io/kcw2d).
        comfort: 3.0,
    };
    c += changes;
    // Return gap [m]: the paper's own safe following distance x_1o: vehicle 1 leaves
    // vehicle 2 the gap it kept behind it (unless given).
    let g = ot::two_way(c);
    if !("return_gap" in c) { c.return_gap = g.x_1o; }
    // The tyre limit of the lateral acceleration: the road's adhesion, phi g [m/s2].
    c.tyre = c.phi * ot::gravity();
    c
}

// The half-cosine from y_0 (at t_0) to y_1 (T later), and its rate.
fn ramp(t_0, y_0, y_1, T, t) {
    if t <= t_0 { y_0 } else if t >= t_0 + T { y_1 } else {
        y_0 + (y_1 - y_0) / 2.0 * (1.0 - cos(PI() * (t - t_0) / T))
    }
}

fn ramp_rate(t_0, y_0, y_1, T, t) {
    if t <= t_0 || t >= t_0 + T { 0.0 } else {
        (y_1 - y_0) / 2.0 * PI() / T * sin(PI() * (t - t_0) / T)
    }
}

// The end of a run with the way back from t_r (() for none) [s]: on the output grid.
fn stop_time(c, t_r) {
    if t_r == () { global::STOP } else {
        ((t_r + c.T_lc + global::AFTER) / global::OUTPUT).ceiling() * global::OUTPUT
    }
}

// The reference path: the pull-out from 0, and from t_r (() for none) the way back to
// the lane from where the pull-out then was. Returns #{ times, y, rate } for the
// inputs y_ref and y_ref_rate (a time is repeated at t_r, where the rate jumps).
fn path(c, t_r) {
    let t_stop = stop_time(c, t_r);
    let end = if t_r == () { t_stop } else { t_r };
    let times = linspace(0.0, end, max(2, (end / global::PATH_DT).ceiling().to_int() + 1));
    let y = times.map(|t| ramp(0.0, 0.0, c.W, c.T_lc, t));
    let rate = times.map(|t| ramp_rate(0.0, 0.0, c.W, c.T_lc, t));
    if t_r != () {
        let y_r = ramp(0.0, 0.0, c.W, c.T_lc, t_r);
        for t in linspace(t_r, t_stop, ((t_stop - t_r) / global::PATH_DT).ceiling().to_int() + 1) {
            times.push(t);
            y.push(ramp(t_r, y_r, 0.0, c.T_lc, t));
            rate.push(ramp_rate(t_r, y_r, 0.0, c.T_lc, t));
        }
    }
    #{ times: times, y: y, rate: rate }
}

// Vehicle 1 on the road `g` (overtaking::two_way(c)): florida.rhai's vehicle with
// LateralDynamics (the LQR, its speed from the Driveline) following `path(c, t_r)`;
// with `abort`, the throttle shut and the brake on from t_d until vehicle 1 is back
// at x_1o behind vehicle 2.
fn vehicle_1(c, g, t_r, abort) {
    let t_stop = stop_time(c, t_r);
    let sys = fl::vehicle(g, c.gear, c);
    sys.add("lat", "LateralDynamics");
    sys.set("lat.use_V_x_in", true);
    sys.set("lat.controller", 2);
    sys.set("lat.y_0", 0.0);
    sys.set("lat.vy_0", 0.0);
    sys.connect("car.v", "lat.V_x_in");
    let p = path(c, t_r);
    sys.input("lat.y_ref", p.times, p.y);
    sys.input("lat.y_ref_rate", p.times, p.rate);
    if abort {
        sys.at("abort", c.t_d, [set("engine.throttle", 0.0), set("car.brake", c.brake)]);
        // Back at the following distance: the front of 1 at the rear of 2 minus x_1o.
        sys.when("brake released", signal("car.s") - g.v_2 * time() <= 0.0 & time() >= c.t_d,
                 set("car.brake", 0.0));
    }
    sys.stop_time = t_stop;
    sys.output_interval = global::OUTPUT;
    sys.record(["car.s", "car.v", "car.a", "engine.throttle", "car.brake", "lat.latdev",
                "lat.y_ref", "lat.latac", "lat.yawac", "lat.delta", "lat.K_1", "lat.m",
                "lat.I_z", "lat.l_f", "lat.l_r"]);
    sys
}

// The runs of a manoeuvre that do not depend on x_3o: `plain` (pull-out only, full
// throttle: the paper's vehicle) and t_cut_in (when its rear is return_gap ahead of
// the front of vehicle 2: overtaking::pass_time with the return gap).
fn plain_runs(c) {
    let g = ot::two_way(c);
    let plain = vehicle_1(c, g, (), false).run();
    #{ plain: plain, t_cut_in: ot::pass_time(g + #{ return_gap: c.return_gap }, plain, "car.s") }
}

// `r` (from plain_runs) with the runs `which` asks for (an array of "pass", "abort"):
// `pass` (plain, cutting in at t_cut_in), `abort` (braking from t_d, back in the lane
// from t_return; `braking` is the same run without the way back).
fn more_runs(c, r, which) {
    let g = ot::two_way(c);
    if which.contains("pass") {
        r.pass = if r.t_cut_in == () { r.plain } else { vehicle_1(c, g, r.t_cut_in, false).run() };
        r.pass_lateral = lateral(r.pass);
    }
    if which.contains("abort") {
        // Steer back once the front of 1 is abort_gap behind the rear of 2.
        let back = signal("car.s") - g.v_2 * time() <= g.x_1o - c.abort_gap & time() >= c.t_d;
        let sys = vehicle_1(c, g, (), true);
        sys.when("behind vehicle 2", back, stop());
        let braking = sys.run();
        r.t_return = braking.first(back);
        r.abort = if r.t_return == () { braking } else { vehicle_1(c, g, r.t_return, true).run() };
        r.braking = braking;
        r.abort_lateral = lateral(r.abort);
    }
    r
}

// What a run's lateral motion gives, whatever x_3o: the time of the largest y,
// the largest |latac| [m/s2], and the speed the lane changes cost [m/s], an estimate
// the Driveline does not feel: the front tyres' lateral force F_yf (from the
// single-track balance m a_y = F_yf + F_yr, I_z epsdotdot = l_f F_yf - l_r F_yr)
// tilted by delta pulls back with F_yf sin(delta); its integral over the run over the
// mass.
fn lateral(run) {
    let times = run.times;
    let ys = run.series("lat.latdev");
    let i_peak = 0;
    for i in 0..ys.len() { if ys[i] > ys[i_peak] { i_peak = i; } }
    let lever = run.final("lat.I_z") / run.final("lat.m");
    let L = run.final("lat.l_f") + run.final("lat.l_r");
    let l_r = run.final("lat.l_r");
    let ay = run.series("lat.latac");
    let yaw = run.series("lat.yawac");
    let delta = run.series("lat.delta");
    let lost = 0.0;
    let f_prev = (l_r * ay[0] + lever * yaw[0]) / L * sin(delta[0]);
    for i in 1..times.len() {
        let f = (l_r * ay[i] + lever * yaw[i]) / L * sin(delta[i]);
        lost += 0.5 * (f_prev + f) * (times[i] - times[i - 1]);
        f_prev = f;
    }
    #{ t_peak: times[i_peak], max_lat: max(run.max("lat.latac"), -run.min("lat.latac")),
       lost: lost }
}

// The check at the decision time: #{ t_cut_in, t_clear, gap, required, go } (the
// predicted cut-in and clearing times [s], the predicted gap to vehicle 3 then [m],
// the gap required [m], whether to go on).
fn predict(c, g, plain) {
    let t_d = c.t_d;
    let s = plain.at("car.s", t_d);
    let v = plain.at("car.v", t_d);
    let a = plain.at("car.a", t_d);
    // Distance vehicle 1 still has to gain on vehicle 2: 0.5 a tau^2 + (v - v_2) tau = D.
    let D = ot::S_2(g, t_d) + c.L_1 + c.return_gap - s;
    let dv = v - g.v_2;
    let tau = if D <= 0.0 { 0.0 } else if a == 0.0 {
        if dv > 0.0 { D / dv } else { () }
    } else {
        let disc = dv * dv + 2.0 * a * D;
        if disc < 0.0 { () } else {
            let root = (-dv + sqrt(disc)) / a;
            if root > 0.0 { root } else { () }
        }
    };
    if tau == () {
        return #{ t_cut_in: (), t_clear: (), gap: (), required: (), go_on: false };
    }
    // From the cut-in, the return path takes vehicle 1's left side back over the
    // centre line when W/2 (1 + cos(pi tau/T_lc)) = (W - w_1)/2.
    let tau_out = c.T_lc / PI() * acos(-c.w_1 / c.W);
    let t_clear = t_d + tau + tau_out;
    let T = t_clear - t_d;
    let s_clear = s + v * T + 0.5 * a * T * T;
    let v_clear = v + a * T;
    let gap = ot::S_3(g, t_clear) - s_clear;
    let required = (v_clear + g.v_3) * c.t_safe;
    #{ t_cut_in: t_d + tau, t_clear: t_clear, gap: gap, required: required, go_on: gap >= required }
}

// Rows of `run` in [t_0, t_1] as #{ t, s } (with t_0 and t_1 themselves, interpolated).
private fn window(run, t_0, t_1) {
    let rows = [#{ t: t_0, s: run.at("car.s", t_0) }];
    let times = run.times;
    let s = run.series("car.s");
    for i in 0..times.len() {
        if times[i] > t_0 && times[i] < t_1 { rows.push(#{ t: times[i], s: s[i] }); }
    }
    rows.push(#{ t: t_1, s: run.at("car.s", t_1) });
    rows
}

// The manoeuvre for the case `c` on its runs `r` (from runs()): the decision, the run
// it leads to, and the figures:
//   min_gap_oncoming          least S_3 - s while vehicle 1's body is in the oncoming
//                             lane [m]; the two close all the time, so it is the gap
//                             when vehicle 1 leaves that lane (or at the run's end if
//                             it never does); < 0: vehicle 1 met vehicle 3 there
//   min_gap_cut_in            least gap to vehicle 2 while vehicle 1 returns to its
//                             lane (over the T_lc of the return path): rear of 1 to
//                             front of 2 after a pass, rear of 2 to front of 1 after
//                             an abort [m]
//   max_lateral_acceleration  largest |latac| over the run [m/s2]
//   aborted                   1 if the check at t_d said abort, else 0
//   paper_margin              paper 1's criterion on the plain run (the paper's
//                             vehicle accelerates throughout): S_1(t_b) - S_b [m]
// and t_b, t_return (the start of the way back), t_in and t_exit (the body in the
// oncoming lane), completed (the pass or the return finished within the run),
// speed_lost_to_steering (see lateral()), the prediction, `run` and `plain`.
fn judge(c, r) {
    let g = ot::two_way(c);
    let p = predict(c, g, r.plain);
    let run = if p.go_on { r.pass } else { r.abort };
    let t_return = if p.go_on { r.t_cut_in } else { r.t_return };
    let lat = if p.go_on { r.pass_lateral } else { r.abort_lateral };
    let thr = (c.W - c.w_1) / 2.0;
    // The body is in the oncoming lane from t_in until t_exit: the first time after
    // the largest y that y is back at the threshold.
    let t_in = run.first(signal("lat.latdev") >= thr);
    let t_exit = run.first(signal("lat.latdev") <= thr & time() >= lat.t_peak);
    let completed = t_return != () && t_exit != () && t_exit < run.end_time;
    let t_gap = if t_exit == () { run.end_time } else { t_exit };
    let min_gap_oncoming = if t_in == () { () } else { ot::S_3(g, t_gap) - run.at("car.s", t_gap) };
    let min_gap_cut_in = ();
    if t_return != () {
        let t_1 = min(t_return + c.T_lc, run.end_time);
        for row in window(run, t_return, t_1) {
            let gap = if p.go_on { row.s - c.L_1 - ot::S_2(g, row.t) } else { ot::S_2(g, row.t) - g.L_2 - row.s };
            if min_gap_cut_in == () || gap < min_gap_cut_in { min_gap_cut_in = gap; }
        }
    }
    #{
        min_gap_oncoming: min_gap_oncoming,
        min_gap_cut_in: min_gap_cut_in,
        max_lateral_acceleration: lat.max_lat,
        aborted: if p.go_on { 0 } else { 1 },
        paper_margin: ot::basic_margin(g, r.plain.at("car.s", g.t_b)),
        t_b: g.t_b, S_b: g.S_b, t_return: t_return, t_in: t_in, t_exit: t_exit,
        completed: completed, speed_lost_to_steering: lat.lost, prediction: p,
        run: run, plain: r.plain, road: g,
    }
}

// The manoeuvre for the case `c`, its runs made.
fn manoeuvre(c) {
    let r = plain_runs(c);
    let p = predict(c, ot::two_way(c), r.plain);
    judge(c, more_runs(c, r, if p.go_on { ["pass"] } else { ["abort"] }))
}

// Safe by the full manoeuvre: it went on, finished the pass within the run, and never
// met vehicle 3 in its lane.
fn passes(m) { m.aborted == 0 && m.completed && m.min_gap_oncoming >= 0.0 }

// Reports the figures of a manoeuvre by their names, and the checks every manoeuvre
// must meet.
fn report_figures(c, m) {
    report("min_gap_oncoming", m.min_gap_oncoming, "m");
    report("min_gap_cut_in", m.min_gap_cut_in, "m");
    report("max_lateral_acceleration", m.max_lateral_acceleration, "m/s2");
    report("aborted", m.aborted, "1");
    report("paper_margin", m.paper_margin, "m");
    report("comfort_limit", c.comfort, "m/s2");
    report("tyre_limit", c.tyre, "m/s2");
    report("t_b", m.t_b, "s");
    report("t_return", m.t_return, "s");
    report("t_exit", m.t_exit, "s");
    report("predicted_gap", m.prediction.gap, "m");
    report("required_gap", m.prediction.required, "m");
    report("speed_lost_to_steering", m.speed_lost_to_steering, "m/s");
    check("vehicle 1 is back in its lane within the run", m.completed,
          #{ t_return: m.t_return, t_exit: m.t_exit });
    check_between("no contact with vehicle 3 in the oncoming lane (min_gap_oncoming >= 0)",
                  m.min_gap_oncoming, 0.0, 1e9);
    check_between("no contact with vehicle 2 while returning (min_gap_cut_in >= 0)",
                  m.min_gap_cut_in, 0.0, 1e9);
    check_between("max_lateral_acceleration within the tyre limit phi g",
                  m.max_lateral_acceleration, 0.0, c.tyre);
    // The comfort limit is a figure, not a check: an abort is an emergency and may
    // exceed it (the published case does, see scenarios/README.md).
}

// Writes the manoeuvre's run and the plain run as `<prefix>_run.csv` and
// `<prefix>_plain.csv`, and draws it: the top view (`<prefix>_top_view`: the paths of
// the centres of the three vehicles and their positions at a few instants), y(t)
// with y_ref (`<prefix>_y`), delta(t) (`<prefix>_delta`), the lateral acceleration with
// its limits (`<prefix>_lateral_acceleration`), the speeds (`<prefix>_speed`) and the
// gaps (`<prefix>_gaps`), until vehicle 1 is 2 s past its return (or the run's end).
fn draw(prefix, c, m) {
    let plain = m.plain;
    m.run.write_csv(`${prefix}_run.csv`);
    plain.write_csv(`${prefix}_plain.csv`);
    let g = m.road;
    let run = m.run;
    let t_end = if m.t_exit == () { run.end_time } else { min(run.end_time, m.t_exit + 2.0) };
    let n = (t_end / 0.05).ceiling().to_int() + 1;
    let ts = linspace(0.0, t_end, n);
    let x_1 = |t| run.at("car.s", t) - c.L_1 / 2.0;
    let x_2 = |t| ot::S_2(g, t) - c.L_2 / 2.0;
    let x_3 = |t| ot::S_3(g, t) + c.L_3 / 2.0;
    let what = if m.aborted == 1 { "aborted" } else { "passed" };
    let title = `${c.P_emax / 1e3} kW in gear ${c.gear}, x_3o = ${c.x_3o} m: ${what}`;

    let p = plot(`${prefix}_top_view`, `Top view (centres of the vehicles), ${title}`);
    p.axes("x [m]", "y [m]");
    p.line("vehicle 1", ts.map(x_1), ts.map(|t| run.at("lat.latdev", t)));
    p.line("vehicle 2", ts.map(x_2), ts.map(|t| 0.0));
    p.line("vehicle 3", ts.map(x_3), ts.map(|t| c.W));
    let instants = [0.0, c.t_d];
    for t in [m.t_return, m.t_exit] {
        if t != () && t <= t_end && t > instants[instants.len() - 1] + 0.05 { instants.push(t); }
    }
    for t in instants {
        p.points(`t = ${(t * 100.0).round() / 100.0} s`, [x_1.call(t), x_2.call(t), x_3.call(t)],
                 [run.at("lat.latdev", t), 0.0, c.W]);
    }
    p.hline("centre line", c.W / 2.0);
    p.hline("right road edge", -c.W / 2.0);
    p.hline("left road edge", 1.5 * c.W);
    p.save();

    let p = plot(`${prefix}_y`, `Lateral position of vehicle 1, ${title}`);
    p.axes("t [s]", "y [m]");
    p.line("y (latdev)", run.times, run.series("lat.latdev"));
    p.line("y_ref", run.times, run.series("lat.y_ref"));
    p.hline("in the oncoming lane above", (c.W - c.w_1) / 2.0);
    p.vline("t_d", c.t_d);
    p.save();

    let p = plot(`${prefix}_delta`, `Front-wheel angle of vehicle 1, ${title}`);
    p.axes("t [s]", "delta [deg]");
    p.line("delta", run.times, run.series("lat.delta").map(|d| d * 180.0 / PI()));
    p.vline("t_d", c.t_d);
    p.save();

    let p = plot(`${prefix}_lateral_acceleration`, `Lateral acceleration of vehicle 1, ${title}`);
    p.axes("t [s]", "latac [m/s2]");
    p.line("latac", run.times, run.series("lat.latac"));
    p.hline("comfort limit", c.comfort);
    p.hline("-comfort limit", -c.comfort);
    p.hline("tyre limit phi g", c.tyre);
    p.hline("-tyre limit", -c.tyre);
    p.save();

    let p = plot(`${prefix}_speed`, `Speeds, ${title}`);
    p.axes("t [s]", "v [km/h]");
    p.line("vehicle 1", run.times, run.series("car.v").map(|v| v * 3.6));
    p.line("vehicle 1 without the abort", plain.times, plain.series("car.v").map(|v| v * 3.6));
    p.hline("vehicles 2 and 3", g.v_2 * 3.6);
    p.vline("t_d", c.t_d);
    p.save();

    let p = plot(`${prefix}_gaps`, `Gaps, ${title}`);
    p.axes("t [s]", "gap [m]");
    p.line("to vehicle 3: S_3 - s", ts, ts.map(|t| ot::S_3(g, t) - run.at("car.s", t)));
    p.line("ahead of vehicle 2: (s - L_1) - S_2", ts, ts.map(|t| run.at("car.s", t) - c.L_1 - ot::S_2(g, t)));
    p.line("behind vehicle 2: (S_2 - L_2) - s", ts, ts.map(|t| ot::S_2(g, t) - c.L_2 - run.at("car.s", t)));
    p.hline("0", 0.0);
    p.vline("t_d", c.t_d);
    if m.t_return != () { p.vline("start of the return", m.t_return); }
    if m.t_exit != () { p.vline("out of the oncoming lane", m.t_exit); }
    p.save();
}
