// Paper 2, eq. 8: the quasi-linear driver (controller 1) closes the loop stably with a
// typical delay and loses stability beyond a critical one. That delay found by runs —
// the language's boundary search (bisection) on tau, each evaluation a simulation of
// the FMU, whose delay is a true transport delay — and compared with the analytic
// value: the phase-margin delay of the delay-free loop L(jw) worked out in
// scenarios/lib/lateral.rhai from the model's transfer function and eq. 8.
//
// The driver: T_N = 0.1 s, T_L = 1.5 s, T_I = 0.1 s, K_D = 0.1 rad/m (the FMU's
// documented typical set: McRuer & Krendel 1974's neuromuscular lag; crossover-model
// lead and gain), delay tau = 0.2 s typical (0.1-0.3 s, McRuer & Krendel).
import "lateral" as lat;

let car = lat::sedan();
let V = lat::V_HIGH;
let driver = #{ T_N: 0.1, T_L: 1.5, T_I: 0.1, K_D: 0.1 };
let c = lat::coefficients(car, V);
let analytic = lat::critical_delay(c, driver);
report("tau_critical_analytic", analytic.tau, "s");
report("crossover_frequency", analytic.omega, "rad/s");
report("phase_margin_deg", analytic.phase_margin * 180.0 / PI(), "deg");

let base = lat::vehicle(car + driver, V, 1);
base.set("y_0", 1.0);
base.stop_time = 80.0;

// A run's growth: the largest |latdev| over 60-80 s against that over 40-60 s. By
// 40 s every mode but the loop's slowest pair has died out (they decay at 1/s or
// faster: e^-40), so the ratio is exp(20 s x the pair's real part): below 1 exactly
// when the loop is stable. The margin -ln(ratio) >= 0 holds for a stable loop.
// (It copies the captured system before running it, as the sweep below copies the
// function: sweep points run in parallel, and a method call on a captured variable
// locks it against the others.)
let margin = |tau| {
    let sys = base;
    let r = sys.run(#{ tau: tau });
    let early = lat::peak_between(r, "latdev", 40.0, 60.0);
    let late = lat::peak_between(r, "latdev", 60.0, 80.0);
    -ln(late / early)
};

// The typical driver: stable, and the 1 m offset is gone (to 1e-3 m) within 20 s.
let typical = base.run(#{ tau: 0.2 });
check("tau = 0.2 s: the driver brings the car back to the path",
      lat::peak_between(typical, "latdev", 20.0, 80.0) < 1e-3,
      #{ largest_latdev_after_20s: lat::peak_between(typical, "latdev", 20.0, 80.0) });

// The search: stable at 0.2 s, unstable at 1.0 s; bisection to 1 ms.
let b = boundary("tau_critical", 0.2, 1.0, 1e-3, margin);
check("the loop is stable below the boundary, unstable above", !b.holds_above,
      #{ holds_above: b.holds_above, tau_critical: b.value });
report("tau_critical_runs", b.value, "s");
// The two agree within the search's 1 ms plus the FMU's delay line: it holds the
// perceived error linearly between samples 1 ms apart (h_max), a phase error of about
// w h_max^2 / 12 per radian at the crossover, far below 1 ms of delay. 2 ms in all.
check_near("critical delay by runs = phase-margin delay", b.value, analytic.tau, 2e-3);

// Just below and just above (5 % of tau_c): decaying and growing.
let below = base.run(#{ tau: 0.95 * analytic.tau });
let above = base.run(#{ tau: 1.05 * analytic.tau });
check_gt("5 % below tau_c the oscillation decays", margin.call(0.95 * analytic.tau), 0.0);
check_lt("5 % above tau_c it grows", margin.call(1.05 * analytic.tau), 0.0);

let p = plot("driver_delay_latdev", "Driver model (eq. 8) after a 1 m offset at 20 m/s: delays below and above the critical one");
p.axes("t [s]", "latdev [m]");
p.line("tau = 0.2 s", typical.times, typical.series("latdev"));
p.line(`tau = 0.95 tau_c = ${round(950.0 * analytic.tau) / 1000.0} s`, below.times, below.series("latdev"));
p.line(`tau = 1.05 tau_c = ${round(1050.0 * analytic.tau) / 1000.0} s`, above.times, above.series("latdev"));
p.save();

// The margin against tau, with both critical delays.
let taus = linspace(0.3, 0.9, 25);
let rows = sweep("driver_delay_margin", taus.map(|t| #{ tau: t }), |pt| {
    let f = margin;
    #{ margin: f.call(pt.tau) }
});
let q = plot("driver_delay_margin", "Growth of the driver loop over 20 s, -ln(peak 60-80 s / peak 40-60 s), against the delay");
q.axes("tau [s]", "margin [1] (>= 0: stable)");
q.line("runs", column(rows, "tau"), column(rows, "margin"));
q.hline("stability boundary", 0.0);
q.vline("tau_c, phase margin", analytic.tau);
q.vline("tau_c, bisection on runs", b.value);
q.save();
// The margin falls through zero between two of the sweep's points 25 ms apart; the
// interpolated crossing is within that of the bisection.
let swept = crossing(column(rows, "tau"), column(rows, "margin").map(|m| -m), 0.0);
check("the sweep's zero crossing agrees with the bisection (to the sweep's 25 ms spacing)",
      swept != () && abs(swept - b.value) < 0.025, #{ swept: swept, bisection: b.value });
