// Paper 1, Fig. 19: the influence of the throttle opening on the overtaking. The
// Florida (52 kW) in 4th and 3rd gear on the published road, the throttle held at
// K_th from the start, K_th from 30 % to 100 %.
//
// Reports throttle_min [1]: the least opening with a safe overtaking in 4th gear (the
// paper: safe only above about 80 %), and throttle_min_gear3.
import "overtaking" as ot;
import "florida" as fl;

let road = ot::two_way(ot::florida_set());
let rows = sweep("fig19_throttle", grid(#{ gear: [3, 4], throttle: linspace(0.3, 1.0, 15) }), |p| {
    let run = fl::vehicle(road, p.gear, fl::florida_engine()).run(#{ "engine.throttle": p.throttle });
    #{ margin: ot::basic_margin(road, run.at("car.s", road.t_b)) }
});
table(rows, ["gear", "throttle", "margin"]);

let p = plot("fig19_throttle", "Fig. 19: overtaking margin against the throttle opening");
p.axes("throttle K_th [%]", "S_1(t_b) - S_b [m]");
let mins = #{};
for gear in [3, 4] {
    let in_gear = rows.filter(|r| r.gear == gear);
    let margins = column(in_gear, "margin");
    p.line(if gear == 3 { "3rd gear" } else { "4th gear" },
           column(in_gear, "throttle").map(|k| 100.0 * k), margins);
    check_increasing(`gear ${gear}: a wider throttle gives a larger margin`, margins);
    mins[`${gear}`] = crossing(column(in_gear, "throttle"), margins, 0.0);
}
p.hline("safe above", 0.0);
p.save();
report("throttle_min", mins["4"], "1");
report("throttle_min_gear3", mins["3"], "1");
check("4th gear needs a wider throttle than 3rd",
      mins["3"] != () && mins["4"] != () && mins["4"] > mins["3"],
      #{ throttle_min_gear3: mins["3"], throttle_min_gear4: mins["4"] });
