// The issue's "HIC15 < limit on a simulated pulse": the crash library's criteria,
// called from the script (pulse_criteria, deformation_criteria) on the series of a run
// of the Crash FMU: the 1000 kg vehicle of barrier_30g.rhai at 13.42 m/s. Against
// three references: the FMU's own outputs (the same library fed sample by sample while
// it runs: equal to rounding), the closed forms of the pulse (an undamped mass on a
// linear spring: a quarter sine up, a quarter sine of the stiffer unloading down,
// scenarios/lib/crash.rhai), and the closed forms of a half-sine pulse.
import "crash" as cr;

let v0 = cr::V_ECE;
let m = 1000.0;
let k = cr::stiffness_for(m, v0, 30.0);
let closed = cr::linear_impact(m, v0, k, cr::UNLOAD_RATIO);
let r = cr::barrier(m, v0, k, 0.0, 0.2).run();

let c = pulse_criteria(r.times, r.series("a"), cr::G);
let d = deformation_criteria(r.times, r.series("x"), r.series("v"));
check("HIC15 of the simulated pulse is below the FMVSS 208 limit", c.HIC15 < cr::HIC15_LIMIT,
      #{ HIC15: c.HIC15, limit: cr::HIC15_LIMIT });
report("HIC15", c.HIC15);
report("HIC36", c.HIC36);
report("GSI", c.GSI);
report("clip3ms_g", c.clip3ms_g, "g");

// The script's criteria are the FMU's: the run's rows are the FMU's 10 kHz criteria
// samples (one 0.1 ms communication step each), so both fed the library the same
// series. 1e-12 relative: rounding only.
for name in ["a_peak_g", "t_peak", "clip3ms_g", "GSI", "HIC15", "HIC36", "delta_v"] {
    check_rel(`pulse_criteria(...).${name} = the FMU's ${name} output`, c[name], r.final(name), 1e-12);
}
for name in ["x_max", "t_x_max", "x_perm", "t_x_perm", "restitution"] {
    check_rel(`deformation_criteria(...).${name} = the FMU's ${name} output`, d[name], r.final(name), 1e-12);
}

// Against the closed forms. The criteria read the 10 kHz samples as a piecewise-linear
// pulse; its integrals are low by at most (w_u dt)^2 / 12 = 4e-5 (where the unloading
// is steepest), raised to the power 2.5 by GSI and HIC (1e-4), and the HIC windows
// start and end on samples (the optimum is flat there: second order). 2e-4 relative.
// The premise of the HIC closed form: the longest window is the best one, which holds
// when its ends stand above 0.6 times its mean (checked with the values compared).
for W in [0.015, 0.036] {
    let h = cr::hic_window(closed, W);
    check_gt(`the longest ${W} s window is the best one (premise of the HIC closed form): its end height above 0.6 times its mean`,
             h.end_height, 0.6 * h.mean);
}
for name in ["GSI", "HIC15", "HIC36", "clip3ms_g"] {
    check_rel(`${name} = the closed form`, c[name], closed[name], 2e-4);
}
let w15 = cr::hic_window(closed, 0.015);
check_near("the HIC15 window starts where the closed form's does (within a sample)", c.HIC15_t1, w15.t1, 1e-4);
check_rel("delta_v = -(1 + e) v0", c.delta_v, closed.delta_v, 1e-5);
check_rel("x_max = v0 / w", d.x_max, closed.x_max, 1e-5);
check_rel("restitution = sqrt(1/100)", d.restitution, closed.restitution, 1e-5);
check("one sign", c.one_sign, #{ one_sign: c.one_sign });

// A half-sine pulse a = -A sin(pi t / T), A = 30 g, T = 80 ms, sampled every 0.1 ms,
// against its closed forms: delta_v = -2 A T / pi; GSI = A^2.5 T (2/pi) I with I the
// integral of sin^2.5 over a quarter period; the 3 ms clip A cos(pi 3 ms / (2 T)) (|a|
// is above it on 3 ms around the crest); HIC over a window W <= 0.67 T (the best length
// when unconstrained), centred on the crest: W^-1.5 (2 A T/pi sin(pi W/(2 T)))^2.5.
// The samples' linear interpolant integrates low by (pi dt / T)^2 / 12 = 1.3e-6, to
// the power 2.5 in GSI and HIC (3.2e-6): 1e-5 relative.
let A = 30.0;
let T = 0.08;
let ts = linspace(0.0, T, 801);
let half = pulse_criteria(ts, ts.map(|t| -A * cr::G * sin(PI() * t / T)), cr::G);
let hic = |W| W ** -1.5 * (2.0 * A * T / PI() * sin(PI() * W / (2.0 * T))) ** 2.5;
check_rel("half-sine: delta_v", half.delta_v, -2.0 * A * cr::G * T / PI(), 1e-5);
check_rel("half-sine: GSI", half.GSI, A ** 2.5 * T * 2.0 / PI() * cr::sine_power_integral(2.5), 1e-5);
check_rel("half-sine: 3 ms clip", half.clip3ms_g, A * cos(PI() * 0.003 / (2.0 * T)), 1e-5);
check_rel("half-sine: HIC15", half.HIC15, hic.call(0.015), 1e-5);
check_rel("half-sine: HIC36", half.HIC36, hic.call(0.036), 1e-5);
check_near("half-sine: peak 30 g at T/2", half.a_peak_g, A, 1e-9);

let p = plot("hic_limit_pulse", "The simulated pulse (1000 kg at 13.42 m/s) and its HIC15 and HIC36 windows");
p.axes("t [s]", "|a| [g]");
p.line("|a_g| of the run", r.times, r.series("a_g").map(|a| abs(a)));
let tc = linspace(0.0, 0.08, 161);
p.points("closed form", tc, tc.map(|t| cr::linear_pulse(closed, t)));
p.vline("HIC15 t1", c.HIC15_t1);
p.vline("HIC15 t2", c.HIC15_t2);
p.vline("HIC36 t1", c.HIC36_t1);
p.vline("HIC36 t2", c.HIC36_t2);
p.save();
