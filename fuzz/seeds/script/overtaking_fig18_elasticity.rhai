// Paper 1, Fig. 18: the influence of the speed elasticity e_n = n_T / n_P on the
// overtaking. The Florida's 52 kW at 6000 rpm, full throttle, 3rd and 4th gear, on the
// published road; e_n from 0.1 to 0.75 (the empirical model's range, eq. 8).
//
// Reports the margin S_1(t_b) - S_b against e_n, and T_emax against e_n. The paper:
// a larger e_n lowers T_emax and worsens the manoeuvre.
import "overtaking" as ot;
import "florida" as fl;

let road = ot::two_way(ot::florida_set());
let e_ns = linspace(0.1, 0.75, 14);
let rows = sweep("fig18_elasticity", grid(#{ gear: [3, 4], e_n: e_ns }), |p| {
    let e = fl::florida_engine() + #{ e_n: p.e_n };
    let run = fl::vehicle(road, p.gear, e).run();
    #{ margin: ot::basic_margin(road, run.at("car.s", road.t_b)),
       T_emax: run.final("engine.T_emax"),
       T_emax_formula: fl::T_emax(e.P_emax, e.n_P, e.e_n) }
});
table(rows, ["gear", "e_n", "T_emax", "margin"]);

let p = plot("fig18_elasticity", "Fig. 18: overtaking margin against the speed elasticity e_n");
p.axes("e_n [1]", "S_1(t_b) - S_b [m]");
for gear in [3, 4] {
    let in_gear = rows.filter(|r| r.gear == gear);
    let margins = column(in_gear, "margin");
    p.line(if gear == 3 { "3rd gear" } else { "4th gear" }, column(in_gear, "e_n"), margins);
    let falling = true;
    for i in 1..margins.len() { if margins[i] >= margins[i - 1] { falling = false; } }
    check(`gear ${gear}: a larger e_n worsens the margin (paper, Fig. 18)`, falling,
          #{ at_e_n_0_1: margins[0], at_e_n_0_75: margins[margins.len() - 1] });
    report(`margin_gear${gear}_e_n_0.1`, margins[0], "m");
    report(`margin_gear${gear}_e_n_0.75`, margins[margins.len() - 1], "m");
}
p.hline("safe above", 0.0);
p.save();

// T_emax from the Engine FMU against the closed form T_P (3 - e_n) / 2 (MODELS.md
// section 1); 1e-9 relative: the same formula in two float orders.
let worst = 0.0;
let t_emax = [];
for r in rows.filter(|r| r.gear == 4) {
    worst = max(worst, abs(r.T_emax / r.T_emax_formula - 1.0));
    t_emax.push(r.T_emax);
}
check("T_emax is T_P (3 - e_n) / 2", worst <= 1e-9, #{ largest_relative_error: worst });
let falling = true;
for i in 1..t_emax.len() { if t_emax[i] >= t_emax[i - 1] { falling = false; } }
check("a larger e_n lowers T_emax (paper, Fig. 9 and 18)", falling,
      #{ T_emax_e_n_0_1: t_emax[0], T_emax_e_n_0_75: t_emax[t_emax.len() - 1] });
