// Paper 2, Figs. 4-8: the fixed steering wheel (controller 0) after an initial lateral
// velocity: 5 m/s at 20 m/s (Figs. 4-7: latdev, yawan, latac, yawac) and 3 m/s at
// 5 m/s (Fig. 8). The paper: "after an instantaneous disturbance at zero initial time
// the vehicle lateral deviation ... increases incessantly with time", and so does the
// heading. The closed forms (scenarios/lib/lateral.rhai): the handling modes decay,
// the heading settles at eps_inf = a42 vy_0 / q0 and the deviation grows along the
// line slope t + offset, slope = V eps_inf, without bound.
import "lateral" as lat;

let car = lat::sedan();
let cases = [
    #{ name: "Figs. 4-7", V: lat::V_HIGH, vy: 5.0 },
    #{ name: "Fig. 8", V: lat::V_LOW, vy: 3.0 }
];
let runs = [];
let lines = [];
for k in cases {
    let c = lat::coefficients(car, k.V);
    check(`${k.name}: the handling modes are stable (Q(s) Hurwitz)`, lat::handling_stable(c),
          #{ q0: c.q0, q1: c.q1 });
    let sys = lat::vehicle(car, k.V, 0);
    sys.set("vy_0", k.vy);
    sys.stop_time = 10.0;
    let r = sys.run();
    let line = lat::initial_velocity(c, k.vy);

    // At t = 0 the state is [0, vy_0, 0, 0]: ydot = vy_0, yddot = a22 vy_0,
    // epsddot = a42 vy_0 (eq. 2.45). 1e-12 relative: rounding of the products.
    check_rel(`${k.name}: latvel(0) = vy_0`, r.at("latvel", 0.0), k.vy, 1e-12);
    check_rel(`${k.name}: latac(0) = a22 vy_0`, r.at("latac", 0.0), c.a22 * k.vy, 1e-12);
    check_rel(`${k.name}: yawac(0) = a42 vy_0`, r.at("yawac", 0.0), c.a42 * k.vy, 1e-12);

    // After 25 time constants of the slowest handling mode its part is e^-25 = 1.4e-11
    // of the start: from there the run lies on the closed-form line to 1e-9 m (the
    // FMU steps by the matrix exponential; what is left is that residue and rounding
    // of numbers of some 10-100 m).
    let settled = 25.0 / lat::handling_decay(c);
    let off = lat::worst_against(r, "latdev", settled, |t| line.slope * t + line.offset);
    check(`${k.name}: latdev follows slope t + offset after ${settled} s`, off <= 1e-9,
          #{ largest_difference_m: off, slope: line.slope, offset: line.offset });
    check_near(`${k.name}: yawan settles at a42 vy_0 / q0`, r.final("yawan"), line.eps, 1e-12);
    check_rel(`${k.name}: latvel settles at V eps_inf`, r.final("latvel"), k.V * line.eps, 1e-9);
    check_rel(`${k.name}: the closed forms agree: slope = V eps_inf`, line.slope, k.V * line.eps, 1e-12);
    // The paper's conclusion: no return. The lateral velocity never falls to zero
    // (latdev rises at every instant) and ends at slope > 0: the deviation grows
    // without bound, by slope metres every second.
    check(`${k.name}: latdev grows without bound`, r.min("latvel") > 0.0 && line.slope > 0.0,
          #{ least_latvel: r.min("latvel"), slope: line.slope, latdev_10s: r.final("latdev") });
    check_near(`${k.name}: latac dies out`, r.final("latac"), 0.0, 1e-9);
    check_near(`${k.name}: yawac dies out`, r.final("yawac"), 0.0, 1e-9);
    let tag = if k.V == lat::V_HIGH { "20" } else { "5" };
    report(`latdev_slope_V${tag}`, line.slope, "m/s");
    report(`yawan_final_V${tag}`, line.eps, "rad");
    report(`latdev_10s_V${tag}`, r.final("latdev"), "m");
    runs.push(r);
    lines.push(line);
}

for v in [["latdev", "m", "Fig. 4"], ["yawan", "rad", "Fig. 5"], ["latac", "m/s2", "Fig. 6"],
          ["yawac", "rad/s2", "Fig. 7"]] {
    let p = plot(`fixed_wheel_${v[0]}`,
                 `${v[2]} and Fig. 8: ${v[0]} with the steering wheel fixed after an initial lateral velocity`);
    p.axes("t [s]", `${v[0]} [${v[1]}]`);
    for i in 0..2 {
        p.line(`V = ${cases[i].V} m/s, vy_0 = ${cases[i].vy} m/s`, runs[i].times, runs[i].series(v[0]));
    }
    if v[0] == "latdev" {
        for i in 0..2 {
            let l = lines[i];
            let ts = linspace(1.0, 10.0, 10);
            p.points(`closed form slope t + offset (V = ${cases[i].V} m/s)`, ts,
                     ts.map(|t| l.slope * t + l.offset));
        }
    }
    p.save();
}
