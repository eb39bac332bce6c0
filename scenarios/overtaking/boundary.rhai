// Boundary values of a safe overtaking (paper 1, section 5: "by varying these values,
// the boundary values can be established"), by bisection:
// - the least x_3o [m] for a safe overtaking, for engines of 35, 45, 52 and 60 kW in 3rd
//   and 4th gear (tolerance 0.05 m);
// - the least P_emax [W] for the published x_3o = 150 m, in 3rd and 4th gear
//   (tolerance 50 W; each evaluation a simulation).
// Vehicle 1's motion does not depend on x_3o, so one run per engine and gear serves
// every x_3o the search tries: only t_b and S_b move.
import "overtaking" as ot;
import "florida" as fl;

let set = ot::florida_set();
let road = ot::two_way(set);

// The least power for x_3o = 150 m.
let p_min = #{};
for gear in [3, 4] {
    let b = boundary(`P_emax_min_gear${gear}_x3o_150`, 20e3, 120e3, 50.0, |P| {
        let run = fl::vehicle(road, gear, fl::florida_engine() + #{ P_emax: P }).run();
        ot::basic_margin(road, run.at("car.s", road.t_b))
    });
    check(`gear ${gear}: the check holds above the least power`, b.holds_above,
          #{ holds_above: b.holds_above, low: b.low, high: b.high });
    report(`P_emax_min_gear${gear}_x3o_150`, b.value, "W");
    p_min[`${gear}`] = b.value;
}

// The least x_3o, for four engines. x_3o up to 400 m keeps t_b = (x_3o - 4) / 44.4
// within the 10 s run.
let x_min = #{};
for kw in [35, 45, 52, 60] {
    for gear in [3, 4] {
        let run = fl::vehicle(road, gear, fl::florida_engine() + #{ P_emax: kw * 1e3 }).run();
        let name = `x_3o_min_gear${gear}_${kw}kW`;
        let b = boundary(name, 20.0, 400.0, 0.05, |x| {
            let g = ot::two_way(set + #{ x_3o: x });
            ot::basic_margin(g, run.at("car.s", g.t_b))
        });
        report(name, b.value, "m");
        x_min[name] = b.value;
    }
}

// The two searches meet at the published point: with the least power for 150 m, the
// least x_3o is 150 m (to the tolerances: 50 W of power move the boundary by some
// 0.3 m here, plus the 0.05 m of the x_3o search).
for gear in [3, 4] {
    let run = fl::vehicle(road, gear, fl::florida_engine() + #{ P_emax: p_min[`${gear}`] }).run();
    let b = boundary(`x_3o_min_gear${gear}_at_P_emax_min`, 20.0, 400.0, 0.05, |x| {
        let g = ot::two_way(set + #{ x_3o: x });
        ot::basic_margin(g, run.at("car.s", g.t_b))
    });
    check_near(`gear ${gear}: x_3o_min at P_emax_min(150 m) is 150 m`, b.value, 150.0, 0.5);
}

// The paper: an engine too weak for the gear at x_3o = 150 m must start the
// overtaking with x_3o > 150 m; a stronger one may start with less.
for gear in [3, 4] {
    for kw in [35, 45, 52, 60] {
        let x = x_min[`x_3o_min_gear${gear}_${kw}kW`];
        let weak = kw * 1e3 < p_min[`${gear}`];
        check(`gear ${gear}, ${kw} kW: needs x_3o > 150 m exactly when below P_emax_min`,
              weak == (x > 150.0), #{ x_3o_min: x, below_P_emax_min: weak });
    }
}
for gear in [3, 4] {
    check_decreasing(`more power, shorter x_3o (gear ${gear}: 35, 45, 52, 60 kW)`,
                     [35, 45, 52, 60].map(|kw| x_min[`x_3o_min_gear${gear}_${kw}kW`]));
}
