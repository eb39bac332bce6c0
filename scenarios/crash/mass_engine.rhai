// Paper 3, Figs. 6-9: mass and engine position against the deformation at 50 km/h
// (Fig. 8: 640 kg front engine deforms most, 690 kg rear less, 723 kg rear least;
// Fig. 9: 1250 kg front most, 1215 kg front less, 1252 kg rear least).
//
// The Crash FMU's barrier model two ways:
// - one structure for every mass: the 1000 kg vehicle's linear 480.6 kN/m, masses
//   600-1300 kg: x_max = v sqrt(m/k) and the peak v sqrt(k/m) in closed form, so a
//   heavier car on the same structure always deforms more;
// - cars designed alike: each layout's structure made for 30 g at 13.42 m/s (the
//   ECE R33 test every car is built to pass), as barrier_30g.rhai does, for a 1000 kg car
//   of 800 kg body and 200 kg engine, front or rear. A car of mass M of that layout is
//   the same car scaled by M/1000 (masses, stiffnesses and forces; the mounts are given
//   by frequency and damping ratio): the same accelerations and deformations, exactly.
// What the paper's figures order, and whether the model does, is in scenarios/README.md.
import "crash" as cr;

let v = cr::V_50;
let k = cr::stiffness_for(1000.0, cr::V_ECE, 30.0);
let paper = [#{ m: 640.0, front: true, fig: "Fig. 8, curve 1" }, #{ m: 690.0, front: false, fig: "Fig. 8, curve 2" },
             #{ m: 723.0, front: false, fig: "Fig. 8, curve 3" }, #{ m: 1250.0, front: true, fig: "Fig. 9, curve 1" },
             #{ m: 1215.0, front: true, fig: "Fig. 9, curve 2" }, #{ m: 1252.0, front: false, fig: "Fig. 9, curve 3" }];

// One structure, a sweep of masses.
let masses = linspace(600.0, 1300.0, 15);
let rows = sweep("one_structure", masses.map(|m| #{ m: m }), |p| {
    let r = cr::barrier(p.m, v, k, 0.0, 0.3).run();
    #{ x_max: r.final("x_max"), a_peak_g: r.final("a_peak_g") }
});
// RK4 at 0.1 ms and the crest's sample: 1e-5 of x_max. The peak is sampled at 0.1 ms
// next to the steep unloading, 10 w: (10 w dt)^2 / 2 = 4e-4 for the lightest car.
let worst_x = 0.0;
let worst_a = 0.0;
for row in rows {
    worst_x = max(worst_x, abs(row.x_max / (v * sqrt(row.m / k)) - 1.0));
    worst_a = max(worst_a, abs(row.a_peak_g / (v * sqrt(k / row.m) / cr::G) - 1.0));
}
check("one structure: x_max = v sqrt(m/k) for every mass (1e-5)", worst_x <= 1e-5, #{ worst_relative: worst_x });
check("one structure: peak = v sqrt(k/m) (5e-4)", worst_a <= 5e-4, #{ worst_relative: worst_a });

// Designed alike: the 1000 kg cars of each layout, by bisection to 100 N/m.
let design = #{};
for front in [true, false] {
    let name = if front { "front" } else { "rear" };
    let b = cr::design_two_mass(front, cr::V_ECE, 30.0);
    design[name] = b.value;
    report(`k_${name}_engine`, b.value, "N/m");
}
// A car of mass M of a layout: the 1000 kg design scaled by M/1000.
let scaled = |M, front| {
    let s = M / 1000.0;
    let name = if front { "front" } else { "rear" };
    let sys = cr::two_mass(0.8 * M, 0.2 * M, front, v, s * design[name], 0.3);
    sys.set("F_engine", s * cr::F_ENGINE);
    sys.run().final("x_max")
};
let x_front = scaled.call(1000.0, true);
let x_rear = scaled.call(1000.0, false);
report("x_max_front_engine_50kmh", x_front, "m");
report("x_max_rear_engine_50kmh", x_rear, "m");
check("designed alike, the front-engine car deforms more than the rear-engine car (paper: Figs. 8 and 9, curve 1 highest)",
      x_front > x_rear, #{ front_m: x_front, rear_m: x_rear });

let table_rows = [];
for car in paper {
    let x_design = scaled.call(car.m, car.front);
    let x_one = cr::barrier(car.m, v, k, 0.0, 0.3).run().final("x_max");
    // Scaling leaves the equations unchanged; what differs is rounding: 1e-9.
    check_rel(`${car.fig}: ${car.m} kg designed alike deforms as the 1000 kg car of its layout`,
              x_design, if car.front { x_front } else { x_rear }, 1e-9);
    table_rows.push(#{ figure: car.fig, m: car.m, engine: if car.front { "front" } else { "rear" },
                       x_max_designed: x_design, x_max_one_structure: x_one });
}
table(table_rows, ["figure", "m", "engine", "x_max_designed", "x_max_one_structure"]);
write_csv("paper_vehicles.csv", table_rows, ["figure", "m", "engine", "x_max_designed", "x_max_one_structure"]);
// Fig. 9's front pair (1250 above 1215 kg) is what one structure gives; Fig. 8's rear
// pair (723 below 690 kg) is the opposite of it: the two figures cannot both follow
// from mass on one structure. Reported, not checked: the paper's cars differ in more
// than mass.
report("one_structure_x_1250_over_1215", table_rows[3].x_max_one_structure / table_rows[4].x_max_one_structure);
report("one_structure_x_723_over_690", table_rows[2].x_max_one_structure / table_rows[1].x_max_one_structure);

let p = plot("mass_engine_x_max", "Paper 3, Figs. 8-9: maximum deformation at 50 km/h against mass");
p.axes("m [kg]", "x_max [m]");
p.points("one structure (480.6 kN/m), FMU", column(rows, "m"), column(rows, "x_max"));
let ms = linspace(600.0, 1300.0, 71);
p.line("one structure, v sqrt(m/k)", ms, ms.map(|m| v * sqrt(m / k)));
p.line("front engine, designed for 30 g", [600.0, 1300.0], [x_front, x_front]);
p.line("rear engine, designed for 30 g", [600.0, 1300.0], [x_rear, x_rear]);
p.points("the paper's cars, designed alike", column(table_rows, "m"), column(table_rows, "x_max_designed"));
p.save();
