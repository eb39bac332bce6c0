// Paper 1, Fig. 17: the influence of the maximum engine power on the overtaking, in
// 3rd and 4th gear, on the published two-way road (x_3o = 150 m, 90 km/h past 80,
// oncoming 80 km/h). For each gear and P_emax: the Florida (Engine + Driveline, full
// throttle from v_1o) for 10 s at 1 ms; S_1(t_b) against S_b.
//
// Reports P_emax_min_gear3 and P_emax_min_gear4 [W]: the least power with a safe
// overtaking, where the margin S_1(t_b) - S_b crosses zero (interpolated between the
// sweep's points, 1.8 kW apart). The paper finds 4th gear safe only above about
// 60 kW; scenarios/README.md compares and says why the numbers differ.
import "overtaking" as ot;
import "florida" as fl;

let road = ot::two_way(ot::florida_set());
let powers = linspace(30e3, 100e3, 40);
let rows = sweep("fig17_power", grid(#{ gear: [3, 4], P_emax: powers }), |p| {
    let e = fl::florida_engine() + #{ P_emax: p.P_emax };
    let run = fl::vehicle(road, p.gear, e).run();
    let s_1 = run.at("car.s", road.t_b);
    #{ S_1_tb: s_1, margin: ot::basic_margin(road, s_1), v_tb: run.at("car.v", road.t_b) }
});

let p = plot("fig17_power", "Fig. 17: distance of vehicle 1 at t_b against maximum engine power");
p.axes("P_emax [kW]", "S_1(t_b) [m]");
let mins = #{};
for gear in [3, 4] {
    let in_gear = rows.filter(|r| r.gear == gear);
    let kw = column(in_gear, "P_emax").map(|x| x / 1e3);
    let margins = column(in_gear, "margin");
    p.line(if gear == 3 { "3rd gear" } else { "4th gear" }, kw, column(in_gear, "S_1_tb"));
    let p_min = crossing(column(in_gear, "P_emax"), margins, 0.0);
    mins[`${gear}`] = p_min;
    report(`P_emax_min_gear${gear}`, p_min, "W");
    let rising = true;
    for i in 1..margins.len() { if margins[i] < margins[i - 1] { rising = false; } }
    check(`gear ${gear}: the margin grows with P_emax (paper: more power, more acceleration)`, rising);
}
p.hline("S_b (vehicles 2 and 3 meet)", road.S_b);
p.save();
table(rows, ["gear", "P_emax", "S_1_tb", "margin", "v_tb"]);

check("4th gear needs more power than 3rd (paper: weaker engines must overtake in 3rd)",
      mins["3"] != () && mins["4"] != () && mins["4"] > mins["3"],
      #{ P_emax_min_gear3: mins["3"], P_emax_min_gear4: mins["4"] });
