// The safe envelope of the published overtaking as maps: every cell of a grid safe
// or not, with its margin S_1(t_b) - S_b [m], drawn as a heat map with the boundary
// (margin = 0) line.
// 1. P_emax x x_3o, the Florida in 4th gear: a run per power (vehicle 1's motion does
//    not depend on x_3o), every x_3o evaluated on it.
// 2. v_2 x v_3 (speeds of the overtaken and of the oncoming vehicle), the Florida's
//    52 kW in 4th gear from v_1o = 90 km/h: one run, x_1o following v_2.
import "overtaking" as ot;
import "florida" as fl;

let set = ot::florida_set();
let road = ot::two_way(set);

// 1. Power and distance.
let powers = linspace(30e3, 90e3, 13);
let x3os = linspace(100.0, 220.0, 13);
let rows = sweep("envelope_power", grid(#{ P_emax: powers }), |p| {
    let run = fl::vehicle(road, 4, fl::florida_engine() + #{ P_emax: p.P_emax }).run();
    #{ margins: x3os.map(|x| {
        let g = ot::two_way(set + #{ x_3o: x });
        ot::basic_margin(g, run.at("car.s", g.t_b))
    }) }
});
let z = [];
let cells = [];
for j in 0..x3os.len() {
    let row = [];
    for i in 0..powers.len() {
        let m = rows[i].margins[j];
        row.push(m);
        cells.push(#{ P_emax: powers[i], x_3o: x3os[j], margin: m, safe: m >= 0.0 });
    }
    z.push(row);
}
write_csv("envelope_power_cells.csv", cells, ["P_emax", "x_3o", "margin", "safe"]);
let h = plot("envelope_power", "Safe envelope, 4th gear: margin S_1(t_b) - S_b over P_emax and x_3o");
h.axes("P_emax [kW]", "x_3o [m]");
h.cells("margin", powers.map(|p| p / 1e3), x3os, z);
h.save();

let monotone = true;
for j in 0..x3os.len() {
    for i in 0..powers.len() {
        if i > 0 && z[j][i] <= z[j][i - 1] { monotone = false; }
        if j > 0 && z[j][i] <= z[j - 1][i] { monotone = false; }
    }
}
check("the margin grows with P_emax and with x_3o in every cell", monotone);
// Where the x_3o = 150 m row of cells crosses zero, against a bisection on P_emax at
// 150 m (50 W): the 5 kW cells interpolate a margin that is nearly linear in power
// (Fig. 17), so they agree to some 0.3 kW.
let at_150 = x3os.index_of(150.0);
let from_cells = crossing(powers, z[at_150], 0.0);
let b = boundary("P_emax_min_gear4", 20e3, 120e3, 50.0, |P| {
    let run = fl::vehicle(road, 4, fl::florida_engine() + #{ P_emax: P }).run();
    ot::basic_margin(road, run.at("car.s", road.t_b))
});
check_near("the map's boundary at x_3o = 150 m is the bisection's", from_cells, b.value, 300.0);
report("P_emax_min_gear4_map", from_cells, "W");

// 2. The speeds of vehicles 2 and 3.
let v2s = linspace(60.0, 90.0, 13);
let v3s = linspace(40.0, 120.0, 17);
let run = fl::vehicle(road, 4, fl::florida_engine()).run();
let z = [];
let cells = [];
for v3 in v3s {
    let row = [];
    for v2 in v2s {
        let g = ot::two_way(set + #{ v_2: ot::kmh(v2), v_3: ot::kmh(v3) });
        let m = ot::basic_margin(g, run.at("car.s", g.t_b));
        row.push(m);
        cells.push(#{ v_2: v2, v_3: v3, x_1o: g.x_1o, margin: m, safe: m >= 0.0 });
    }
    z.push(row);
}
write_csv("envelope_speeds_cells.csv", cells, ["v_2", "v_3", "x_1o", "margin", "safe"]);
let h = plot("envelope_speeds", "Safe envelope, 52 kW in 4th gear from 90 km/h: margin over v_2 and v_3");
h.axes("v_2 [km/h]", "v_3 [km/h]");
h.cells("margin", v2s, v3s, z);
h.save();
let falling = true;
for j in 1..v3s.len() {
    for i in 0..v2s.len() { if z[j][i] >= z[j - 1][i] { falling = false; } }
}
check("a faster oncoming vehicle 3 always shrinks the margin", falling);
let safe = cells.filter(|c| c.safe).len();
report("safe_cells_speeds", safe, "1");
report("cells_speeds", cells.len(), "1");
// The published point (80, 80 km/h) is in the map: its margin is the run's.
let published = cells.filter(|c| c.v_2 == 80.0 && c.v_3 == 80.0);
check_near("the map's published cell is the run's margin", published[0].margin,
           ot::basic_margin(road, run.at("car.s", road.t_b)), 1e-9);
