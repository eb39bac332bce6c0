// Which parameters move the thresholds of Figs. 17 and 19, and by how much: the least
// P_emax for a safe overtaking on the published road (x_3o = 150 m), in 3rd and 4th
// gear, by bisection (to 100 W), for the Florida set and for one change at a time.
// The paper prints no vehicle data, so these are the levers between its 60 kW and
// ours (scenarios/README.md).
import "overtaking" as ot;
import "florida" as fl;

let set = ot::florida_set();
let road = ot::two_way(set);

// The Florida set's values that the cases change: the Driveline's defaults and the
// Florida engine (lib/florida.rhai).
fn car(name) { fmu_default("Driveline", name) }
let florida = fl::florida_engine();
let heavier = (1.2 * car("m")).round();

// (name, road, extra start values); each changes one thing of the Florida set.
let cases = [
    ["Florida set", road, #{}],
    [`mass +20 % (${heavier} kg)`, road, #{ "car.m": heavier }],
    ["final drive i_0 -10 %", road, #{ "car.i_0": 0.9 * car("i_0") }],
    [`efficiency eta 0.80 (from ${car("eta")})`, road, #{ "car.eta": 0.80 }],
    ["drag C_d A +30 %", road, #{ "car.C_d": 1.3 * car("C_d") }],
    [`rolling resistance f_0 doubled (${2.0 * set.f_0})`, ot::two_way(set + #{ f_0: 2.0 * set.f_0 }), #{}],
    ["rotating inertias doubled (J_e, J_w)", road,
     #{ "car.J_e": 2.0 * car("J_e"), "car.J_w": 2.0 * car("J_w") }],
    ["x_1o = 10 m (the paper's value for equal speeds)", ot::two_way(set + #{ x_1o: 10.0 }), #{}],
    [`e_n = 0.6 (from ${florida.e_n})`, road, #{ "engine.e_n": 0.6 }],
    [`n_P = 5500 rpm (from ${florida.n_P})`, road, #{ "engine.n_P": 5500.0 }],
    ["pedal from cruise (K_th 0.28, rate 5 /s)", road, #{ "engine.throttle": 0.28 }],
    ["together: mass +20 %, eta 0.80, x_1o = 10 m", ot::two_way(set + #{ x_1o: 10.0 }),
     #{ "car.m": heavier, "car.eta": 0.80 }],
];

let rows = [];
for c in cases {
    let name = c[0];
    let g = c[1];
    let extra = c[2];
    let row = #{ change: name };
    for gear in [3, 4] {
        let b = boundary(`${name}, gear ${gear}`, 10e3, 150e3, 100.0, |P| {
            let sys = fl::vehicle(g, gear, fl::florida_engine() + #{ P_emax: P });
            if "engine.throttle" in extra { sys.at(0.0, set("engine.throttle", 1.0)); }
            let run = sys.run(extra);
            ot::basic_margin(g, run.at("car.s", g.t_b))
        });
        row[`P_emax_min_gear${gear}`] = b.value;
    }
    rows.push(row);
}
let base = rows[0];
for i in 0..rows.len() {
    rows[i].delta_gear4 = rows[i].P_emax_min_gear4 - base.P_emax_min_gear4;
    rows[i].delta_gear3 = rows[i].P_emax_min_gear3 - base.P_emax_min_gear3;
}
table(rows, ["change", "P_emax_min_gear3", "delta_gear3", "P_emax_min_gear4", "delta_gear4"]);
write_csv("sensitivity.csv", rows, ["change", "P_emax_min_gear3", "delta_gear3", "P_emax_min_gear4", "delta_gear4"]);
report("P_emax_min_gear4", base.P_emax_min_gear4, "W");
report("P_emax_min_gear4_mass_plus_20", rows[1].P_emax_min_gear4, "W");
report("P_emax_min_gear4_together", rows[rows.len() - 1].P_emax_min_gear4, "W");
// Physics that must hold whatever the vehicle: more mass, less efficiency, more drag,
// more rolling resistance, more rotating inertia, a longer x_1o: each needs more power.
for i in [1, 3, 4, 5, 6, 7] {
    check(`${rows[i].change}: needs more power in 4th gear`, rows[i].delta_gear4 > 0.0,
          #{ delta: rows[i].delta_gear4 });
}
