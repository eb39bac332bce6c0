// Paper 3, section 2: the pedal joint's variants — "stiffer than the initial one",
// "initially stiff with big relaxation" (Fig. 11, elastic material) and "congealed"
// (Fig. 12, fragile material) — by the paper's method: "by deformation displacing
// variation x ... numerically compared accelerations". The paper: the congealed joint
// "is the most convenient both from the aspect of acceleration level and from the
// aspect of the moment, when the maximum is reached" (the lowest and latest peak).
//
// As the crash library's joint module does it (fmu/crash/src/joint.rs), but from the
// FMUs and the script: Table 1 is played back by the Crash FMU; the record is kept up
// to the arrival (the sample from which its forward-difference speed is highest), where
// the point moves at v_a (central difference); from there each joint stops it, a
// loading curve per unit mass (deceleration against deformation, as the paper's
// Figs. 11-12 plot it) run by the Crash FMU's barrier model with 1 kg at v_a. The
// shapes are the library's (the paper gives no numbers: typical values, documented
// there); every joint but the stiffer one stops the arrival within the record's
// stroke s: its level follows from the energy v_a^2/2 over s.
import "crash" as cr;

// Table 1 through the FMU (mode 0, the packed record, 8 ms steps).
let sys = system();
sys.add("crash", "Crash");
sys.set("mode", 0);
sys.set("record_file", "");
sys.start_time = 0.0;
sys.stop_time = 0.16;
sys.step_size = 0.008;
let table = sys.run();
let t = table.times;
let x = table.series("x");
let n = t.len();

// The arrival.
let v = forward_differences(t, x).v;
let ia = 0;
for i in 0..n - 1 { if v[i] > v[ia] { ia = i; } }
let t_a = t[ia];
let v_a = (x[ia + 1] - x[ia - 1]) / (t[ia + 1] - t[ia - 1]);
let x_peak = 0.0;
for i in ia..n { x_peak = max(x_peak, x[i]); }
let s = x_peak - x[ia];
let set = x[n - 1] - x[ia];
check_near("the arrival is at 56 ms (Table 1: 4.36 m/s from there)", t_a, 0.056, 1e-12);
report("t_arrival", t_a, "s");
report("v_arrival", v_a, "m/s");
report("stroke", s, "m");

// The joints: shape points (fraction of the stroke, fraction of the level), stiffness
// factor, unloading ratio (the initial joint unloads to the record's last deformation:
// s / (s - set) on a linear curve).
let joints = [
    #{ name: "initial", shape: [[1.0 / 3.0, 1.0 / 3.0], [2.0 / 3.0, 2.0 / 3.0], [1.0, 1.0]], stiffness: 1.0, unload: s / (s - set) },
    #{ name: "stiffer", shape: [[1.0 / 3.0, 1.0 / 3.0], [2.0 / 3.0, 2.0 / 3.0], [1.0, 1.0]], stiffness: 2.0, unload: s / (s - set) },
    #{ name: "relaxing", shape: [[0.1, 1.0], [0.5, 0.5], [1.0, 0.75]], stiffness: 1.0, unload: 1.0 },
    #{ name: "congealed", shape: [[0.05, 1.0], [0.1, 0.6], [1.0, 1.2]], stiffness: 1.0, unload: 20.0 }
];
let duration = t[n - 1] - t_a;
let results = #{};
let rows = [];
for j in joints {
    // The area under the unit shape up to the stroke (trapezoids from the origin).
    let area = 0.0;
    let prev = [0.0, 0.0];
    for p in j.shape {
        area += 0.5 * (p[0] - prev[0]) * s * (p[1] + prev[1]);
        prev = p;
    }
    let level = 0.5 * v_a * v_a / area;
    let sys = system();
    sys.add("joint", "Crash");
    sys.set("mode", 1);
    sys.set("m", 1.0);
    sys.set("v0", v_a);
    for i in 0..3 {
        sys.set(`x_load${i + 1}`, j.shape[i][0] * s);
        sys.set(`F_load${i + 1}`, j.shape[i][1] * level * j.stiffness);
    }
    sys.set("unload_ratio", j.unload);
    sys.set("zeta", 0.0);
    sys.set("m_engine", 0.0);
    sys.set("h_max", 1e-4);
    sys.set("g", cr::G);
    sys.start_time = 0.0;
    sys.stop_time = duration;
    sys.step_size = 1e-4;
    let r = sys.run();
    // The curve's largest value (the peak, if the stroke reaches it).
    let top = 0.0;
    for p in j.shape { top = max(top, p[1]); }
    results[j.name] = #{ run: r, level: level, top: top * level * j.stiffness };
    rows.push(#{ joint: j.name, a_peak_g: r.final("a_peak_g"), t_peak: t_a + r.final("t_peak"),
                 x_max: r.final("x_max"), HIC15: r.final("HIC15"), GSI: r.final("GSI") });
}

// Closed forms. The linear joints: k = (v_a/s)^2 per kg, so w = v_a/s, the peak
// v_a w at the crest (pi/2)/w; twice as stiff: w sqrt(2), x_max s/sqrt(2). The others
// stop within the stroke by construction (energy v_a^2/2 over s) and peak at the top of
// their curve; the relaxing one reaches its top (0.1 s) on its first, linear segment at
// t = asin(0.1 s w_1 / v_a)/w_1, w_1^2 = level / (0.1 s).
// Tolerances: the peak is sampled at 10 kHz; next to a smooth crest that misses by
// (w_u dt)^2/2 (w_u the unloading frequency: 1e-4 for the linear joints), at a corner
// of the curve (the relaxing joint's top) by the deceleration's rate times up to one
// sample, first order: 1e-3; 2e-3 relative. x_max: RK4 at 0.1 ms and the crest's
// sample, 1e-4. The times within one sample.
let w = v_a / s;
let expect = #{
    initial: #{ peak: v_a * w, t: t_a + PI() / 2.0 / w, x_max: s },
    stiffer: #{ peak: v_a * w * sqrt(2.0), t: t_a + PI() / 2.0 / (w * sqrt(2.0)), x_max: s / sqrt(2.0) },
    relaxing: #{ peak: results.relaxing.level, x_max: s },
    congealed: #{ peak: results.congealed.top, x_max: s }
};
let w1 = sqrt(results.relaxing.level / (0.1 * s));
expect.relaxing.t = t_a + asin(0.1 * s * w1 / v_a) / w1;
for row in rows {
    let e = expect[row.joint];
    check_rel(`${row.joint}: peak = the closed form`, row.a_peak_g, e.peak / cr::G, 2e-3);
    check_rel(`${row.joint}: x_max = the closed form`, row.x_max, e.x_max, 1e-4);
    if "t" in e {
        check_near(`${row.joint}: time of the peak = the closed form`, row.t_peak, e.t, 1e-4);
    }
    report(`a_peak_g_${row.joint}`, row.a_peak_g, "g");
    report(`t_peak_${row.joint}`, row.t_peak, "s");
}
// The initial joint, fitted to the arrival and the stroke, predicts the record's crest:
// Table 1 has its largest deformation at 80 ms, one 8 ms sample.
check_near("the initial joint's crest falls on Table 1's (80 ms, within its 8 ms sampling)",
           expect.initial.t, 0.080, 0.008);

// The paper's ranking: the congealed joint gives the lowest and the latest peak.
let congealed = rows.filter(|r| r.joint == "congealed")[0];
let others = rows.filter(|r| r.joint != "congealed");
check("the congealed (fragile) joint gives the lowest peak", others.all(|r| r.a_peak_g > congealed.a_peak_g),
      #{ congealed_g: congealed.a_peak_g });
check("the congealed (fragile) joint gives the latest peak", others.all(|r| r.t_peak < congealed.t_peak),
      #{ congealed_s: congealed.t_peak });
check("the measured joint peaks higher than every variant (Table 1: 36.96 g)",
      rows.all(|r| r.a_peak_g < table.final("a_peak_g")), #{ measured_g: table.final("a_peak_g") });

// The paper's method to the end: the modified records on Table 1's 8 ms instants,
// differentiated as the measured one (forward differences), their criteria from the
// arrival on. Reported: 8 ms samples cannot resolve the short peaks.
let p_rec = plot("joint_variants_records", "Paper 3, section 2: Table 1 and its joint variants (modified displacement records)");
p_rec.axes("t [ms]", "x [mm]");
p_rec.points("Table 1", t.map(|s| s * 1000.0), x.map(|v| v * 1000.0));
for k in 0..rows.len() {
    let name = rows[k].joint;
    let r = results[name].run;
    let xs = [];
    for i in 0..n { xs.push(if i <= ia { x[i] } else { x[ia] + r.at("x", t[i] - t_a) }); }
    let d = forward_differences(t, xs);
    let c = pulse_criteria(t.extract(ia), d.a.extract(ia));
    rows[k].record_a_peak_g = c.a_peak_g;
    rows[k].record_one_sign = c.one_sign;
    report(`record_a_peak_g_${name}`, c.a_peak_g, "g");
    p_rec.line(name, t.map(|s| s * 1000.0), xs.map(|v| v * 1000.0));
}
p_rec.save();
table(rows, ["joint", "a_peak_g", "t_peak", "x_max", "HIC15", "GSI", "record_a_peak_g", "record_one_sign"]);
write_csv("joint_variants.csv", rows, ["joint", "a_peak_g", "t_peak", "x_max", "HIC15", "GSI", "record_a_peak_g", "record_one_sign"]);

let p = plot("joint_variants_pulses", "Paper 3, Figs. 10-12: deceleration at the pedal joint, the variants from the arrival (56 ms)");
p.axes("t [ms]", "a [g]");
p.points("Table 1 (measured joint)", t.map(|s| s * 1000.0), table.series("a_g"));
for row in rows {
    let r = results[row.joint].run;
    p.line(row.joint, r.times.map(|s| (s + t_a) * 1000.0), r.series("a_g"));
}
p.save();
