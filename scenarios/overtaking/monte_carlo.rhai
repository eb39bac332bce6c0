// Monte Carlo over paper 1's overtaking: the Florida (Engine + Driveline, 4th gear,
// full throttle, florida.rhai) overtakes on the two-way road of the published
// experiment, with the speeds of vehicles 2 and 3, the gap to vehicle 3 and the
// engine's power drawn from the distributions below. Reports the probability that the
// paper's basic criterion S_1(t_b) >= S_b fails, with its exact (Clopper-Pearson) and
// Wilson 95 % intervals, and plots where the failures lie.
//
// Only the paper's criterion is sampled: the full manoeuvre of lane_change.rhai needs
// four runs per point with LateralDynamics in them, too slow per point for the suite.
import "overtaking" as ot;
import "florida" as fl;

// The sample: 200 independent points from seed 2010 (the papers' year). 200 keeps the
// scenario to a few seconds on one core; the intervals below say what it resolves.
const N = 200;
const SEED = 2010;
let kmh = |v| v / 3.6;
let points = sample(#{
    // Vehicle 2: centred on the published 80 km/h (MODELS.md section 3). Typical
    // value: sigma 8 km/h, free-flow speeds on two-lane rural roads spreading by about
    // a tenth of their mean; cut at 60 and 100 km/h, where vehicle 1 (10 km/h faster)
    // stays in 4th gear's speed range.
    v_2: truncated(normal(kmh.call(80.0), kmh.call(8.0)), kmh.call(60.0), kmh.call(100.0)),
    // Vehicle 3: the published 80 km/h, spread as vehicle 2 (typical value, as above).
    v_3: truncated(normal(kmh.call(80.0), kmh.call(8.0)), kmh.call(60.0), kmh.call(100.0)),
    // The gap to vehicle 3 [m]: the published 150 m and the paper's remedy "start with
    // x_3o > 150 m" inside. Typical value: 100-400 m, the sight distances of two-lane
    // rural roads, uniform since no distribution is published.
    x_3o: uniform(100.0, 400.0),
    // The engine [W]: typical value, the small cars of the Florida's class; the
    // Florida's 52-57 kW (fmu/driveline/src/florida.rs) and Fig. 17's 60 kW threshold
    // of a safe overtaking in 4th gear inside.
    P_emax: uniform(40e3, 70e3)
}, N, SEED);

// Vehicle 1 starts 10 km/h faster than vehicle 2, as in the published 90 against 80
// km/h; the rest is the published set (florida_set: L_1, L_2, phi, f_0), x_1o the
// paper's safe following distance.
fn road_of(p) {
    ot::two_way(ot::florida_set() + #{ v_2: p.v_2, v_3: p.v_3, x_3o: p.x_3o, v_1o: p.v_2 + 10.0 / 3.6 })
}

let rows = sweep("monte_carlo", points, |p| {
    let road = road_of(p);
    let sys = fl::vehicle(road, 4, fl::florida_engine() + #{ P_emax: p.P_emax });
    // Up to t_b only (on the step grid, one step past it): all the criterion reads.
    sys.stop_time = (road.t_b * 1000.0 + 1.0).ceiling() / 1000.0;
    sys.record(["car.s"]);
    let run = sys.run();
    let margin = ot::basic_margin(road, run.at("car.s", road.t_b));
    #{ t_b: road.t_b, margin: margin, paper_fails: margin < 0.0 }
});
check("every point ran", rows.all(|r| r.ok), #{ failed: rows.filter(|r| !r.ok).len() });

let p_fail = probability("p_paper_fails", column(rows, "paper_fails"));
check("the intervals hold the estimate",
      p_fail.clopper_pearson.low <= p_fail.p && p_fail.p <= p_fail.clopper_pearson.high
      && p_fail.wilson.low <= p_fail.p && p_fail.p <= p_fail.wilson.high, p_fail);

// Where the failures lie: against the gap and the power, and against the gap and the
// closing speed v_2 + v_3 (t_b = (x_3o - L_2) / (v_2 + v_3)).
let fails = rows.filter(|r| r.paper_fails);
let safe = rows.filter(|r| !r.paper_fails);
let a = plot("monte_carlo_power", "Paper 1's criterion over the sample: gap to vehicle 3 and engine power");
a.axes("x_3o [m]", "P_emax [kW]");
a.points("safe", column(safe, "x_3o"), column(safe, "P_emax").map(|x| x / 1e3));
a.points("fails", column(fails, "x_3o"), column(fails, "P_emax").map(|x| x / 1e3));
a.save();
let b = plot("monte_carlo_closing", "Paper 1's criterion over the sample: gap and closing speed");
b.axes("x_3o [m]", "v_2 + v_3 [km/h]");
let closing = |rs| rs.map(|r| (r.v_2 + r.v_3) * 3.6);
b.points("safe", column(safe, "x_3o"), closing.call(safe));
b.points("fails", column(fails, "x_3o"), closing.call(fails));
b.save();

// The physics behind the picture: a failure needs a short gap; the points that fail
// have t_b below those that pass, on average.
let mean = |xs| xs.reduce(|s, x| s + x, 0.0) / xs.len();
check("the failing points have the shorter times to t_b",
      fails.len() > 0 && safe.len() > 0 && mean.call(column(fails, "t_b")) < mean.call(column(safe, "t_b")),
      #{ fails: fails.len(), safe: safe.len() });
