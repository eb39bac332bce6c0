// Paper 3, Fig. 4: a frontal impact into a fixed barrier at 13.42 m/s (ECE R33) with a
// deceleration of "about 30 g ... a satisfactory result" ("mostly do not exceed 40 g"
// for medium class cars). The Crash FMU's barrier model (mode 1) for the documented
// vehicle sets, each designed for 30 g: the structure's stiffness chosen so that the
// pulse peaks at 30 g.
//
// - vehicle: 1000 kg on a linear structure, k = m (30 g / v0)^2 (typical value: a
//   mid-class car, paper 3 section 1.2), against the closed form of a mass on a linear
//   spring (scenarios/lib/crash.rhai);
// - damped: the same with a dashpot of damping ratio 0.1 (typical value: a lightly
//   damped structure), designed by the language's boundary search on FMU runs and, as
//   the independent route, on the closed form of the Kelvin model;
// - front and rear engine: an 800 kg body with the 200 kg engine block, designed by
//   the boundary search (no closed form: the engine's contact and mounts).
// Each: HIC15 below the FMVSS 208 limit, and the pulses plotted.
import "crash" as cr;

let v0 = cr::V_ECE;
let target = 30.0;
let rows = [];
let runs = #{};

// The vehicle: closed forms.
let k = cr::stiffness_for(1000.0, v0, target);
let closed = cr::linear_impact(1000.0, v0, k, cr::UNLOAD_RATIO);
let r = cr::barrier(1000.0, v0, k, 0.0, 0.2).run();
runs.vehicle = r;
// The peak is sampled every 0.1 ms around the crest, where the falling side drops as
// cos(w_u dt): at most (w_u 1e-4)^2 / 2 = 2.4e-4 below A. 3e-4 relative.
check_rel("vehicle: peak 30 g (A = v0 sqrt(k/m))", r.final("a_peak_g"), closed.A_g, 3e-4);
check_near("vehicle: the peak at the crest, pi/(2 w) (within one 0.1 ms sample)", r.final("t_peak"), closed.t_c, 1e-4);
// RK4 at 0.1 ms (phase error (h w)^4/120 per radian) and the sample of the crest
// ((w 1e-4)^2/2 = 2.4e-6 relative): 1e-5.
check_rel("vehicle: x_max = v0 / w", r.final("x_max"), closed.x_max, 1e-5);
check_rel("vehicle: x_perm = x_max (1 - 1/100)", r.final("x_perm"), closed.x_perm, 1e-5);
check_rel("vehicle: restitution = sqrt(1/100)", r.final("restitution"), closed.restitution, 1e-5);
check_rel("vehicle: delta_v = -(1 + e) v0", r.final("delta_v"), closed.delta_v, 1e-5);
check("vehicle: the deceleration keeps one sign (paper 3's design criterion)", r.final("one_sign") == 1.0,
      #{ one_sign: r.final("one_sign"), a_max_g: r.max("a_g"), a_min_g: r.min("a_g") });
rows.push(#{ set: "vehicle", k: k, a_peak_g: r.final("a_peak_g"), t_peak: r.final("t_peak"),
             x_max: r.final("x_max"), HIC15: r.final("HIC15") });

// The damped vehicle: the stiffness for 30 g two ways. Bisection to 100 N/m (2e-4 of
// the stiffness) on each; the FMU's peak is sampled at 0.1 ms (below the true peak by
// some (w dt)^2/2 = 3e-6, which moves k by twice that) and the closed form's search
// ends at 1e-13 s. They agree to 1e-3.
let damped_peak = |k| cr::barrier(1000.0, v0, k, 0.1, 0.2).run().final("a_peak_g") - target;
let b_fmu = boundary("k_damped_runs", 1e5, 3e6, 100.0, damped_peak);
let b_closed = boundary("k_damped_closed_form", 1e5, 3e6, 100.0,
                        |k| cr::kelvin_peak(1000.0, v0, k, 0.1).peak / cr::G - target);
check_rel("damped: the stiffness for 30 g by runs = by the Kelvin closed form", b_fmu.value, b_closed.value, 1e-3);
let k_d = b_fmu.value;
let r = cr::barrier(1000.0, v0, k_d, 0.1, 0.2).run();
runs.damped = r;
let kelvin = cr::kelvin_peak(1000.0, v0, k_d, 0.1);
check_near("damped: the peak's time = the Kelvin model's (within one 0.1 ms sample)", r.final("t_peak"), kelvin.t_peak, 1e-4);
rows.push(#{ set: "damped", k: k_d, a_peak_g: r.final("a_peak_g"), t_peak: r.final("t_peak"),
             x_max: r.final("x_max"), HIC15: r.final("HIC15") });

// Two masses: the body's stiffness for 30 g by bisection on runs.
for front in [true, false] {
    let name = if front { "front_engine" } else { "rear_engine" };
    let b = cr::design_two_mass(front, v0, target);
    let r = cr::car_1000(front, v0, b.value).run();
    runs[name] = r;
    // The boundary's bracket of 100 N/m leaves k within 50 N/m of the root, at most
    // 1.7e-4 of k, so the peak (a ~ sqrt(k)) within 0.9e-4: 1e-4. The bisection runs on
    // the sampled peak itself, so the 0.1 ms sampling does not add to it.
    check_rel(`${name}: designed for 30 g`, r.final("a_peak_g"), target, 1e-4);
    rows.push(#{ set: name, k: b.value, a_peak_g: r.final("a_peak_g"), t_peak: r.final("t_peak"),
                 x_max: r.final("x_max"), HIC15: r.final("HIC15") });
}

for row in rows {
    check(`${row.set}: HIC15 below the FMVSS 208 limit of 700`, row.HIC15 < cr::HIC15_LIMIT,
          #{ HIC15: row.HIC15 });
    report(`k_${row.set}`, row.k, "N/m");
    report(`x_max_${row.set}`, row.x_max, "m");
    report(`HIC15_${row.set}`, row.HIC15);
}
table(rows, ["set", "k", "a_peak_g", "t_peak", "x_max", "HIC15"]);
write_csv("barrier_30g.csv", rows, ["set", "k", "a_peak_g", "t_peak", "x_max", "HIC15"]);

let p = plot("barrier_30g_pulses", "Fig. 4: deceleration at 13.42 m/s into a fixed barrier, sets designed for 30 g");
p.axes("t [s]", "a [g]");
for name in ["vehicle", "damped", "front_engine", "rear_engine"] {
    p.line(name, runs[name].times, runs[name].series("a_g"));
}
let ts = linspace(0.0, 0.08, 41);
p.points("vehicle, closed form", ts, ts.map(|t| -cr::linear_pulse(closed, t)));
p.hline("-30 g", -30.0);
p.save();
let q = plot("barrier_30g_deformation", "Deformation of the front structure at 13.42 m/s");
q.axes("t [s]", "x [m]");
for name in ["vehicle", "damped", "front_engine", "rear_engine"] {
    q.line(name, runs[name].times, runs[name].series("x"));
}
q.save();
