// The distance-time diagram of paper 1, Figs. 2-3 (two-way road): the fronts of the
// three vehicles against time, S_1 from the simulation (the Florida's 52 kW in 4th,
// full throttle from 90 km/h) and at constant speed, S_2, S_3, and the point b
// (t_b, S_b) where vehicles 2 and 3 meet; the strict criterion's passing time.
import "overtaking" as ot;
import "florida" as fl;

let road = ot::two_way(ot::florida_set() + #{ return_gap: 0.0 });
let sys = fl::vehicle(road, 4, fl::florida_engine());
sys.stop_time = 6.0;
let run = sys.run();

let ts = linspace(0.0, 6.0, 61);
let p = plot("diagram", "Distance-time diagram of the overtaking (paper 1, Figs. 2-3)");
p.axes("t [s]", "S [m]");
p.line("S_1 (accelerating)", run.times, run.series("car.s"));
p.line("S_1 at constant v_1o", ts, ts.map(|t| road.v_1o * t));
p.line("S_2 (front of vehicle 2)", ts, ts.map(|t| ot::S_2(road, t)));
p.line("S_3 (front of vehicle 3)", ts, ts.map(|t| ot::S_3(road, t)));
p.points("b (t_b, S_b)", [road.t_b], [road.S_b]);
p.vline("t_b", road.t_b);
p.save();

let s_1 = run.at("car.s", road.t_b);
report("t_b", road.t_b, "s");
report("S_b", road.S_b, "m");
report("S_1_tb", s_1, "m");
report("basic_margin", ot::basic_margin(road, s_1), "m");
report("strict_margin", ot::strict_margin(road, s_1), "m");
let t_pass = ot::pass_time(road, run, "car.s");
report("pass_time", t_pass, "s");

check_near("S_1 starts at 0", run.at("car.s", 0.0), 0.0, 1e-12);
check_near("vehicle 1 starts at v_1o", run.at("car.v", 0.0), road.v_1o, 1e-9);
check("vehicle 1 accelerates", run.at("car.v", road.t_b) > road.v_1o);
check("S_1 beats constant speed", s_1 > road.v_1o * road.t_b);
// The strict criterion in the run against its closed form at t_b: the rear of
// vehicle 1 passes the front of vehicle 2 before t_b exactly when the strict margin
// at t_b is positive (vehicle 1 is faster than vehicle 2 all along).
check("pass_time before t_b <=> strict margin >= 0",
      (t_pass != () && t_pass <= road.t_b) == ot::strict_safe(road, s_1),
      #{ pass_time: t_pass, strict_margin: ot::strict_margin(road, s_1) });
