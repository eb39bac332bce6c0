// Monte Carlo over paper 1's overtaking: the Florida (Engine + Driveline, 4th gear,
// full throttle, florida.rhai) overtakes on the two-way road of the published
// experiment, with the speeds of vehicles 2 and 3, the gap to vehicle 3 and the
// engine's power drawn from the distributions below. Reports, with exact
// (Clopper-Pearson) and Wilson 95 % intervals, the probability that the paper's basic
// criterion S_1(t_b) >= S_b fails, and that the whole manoeuvre of lane_change.rhai
// (lib/manoeuvre.rhai: pull out, decide at t_d, pass or abort) fails: does not pass;
// of that, ends in contact with vehicle 3 or 2; and meets vehicle 3. Plots where the
// failures of each lie.
import "overtaking" as ot;
import "florida" as fl;
import "manoeuvre" as lc;

// The sample: 200 independent points from seed 2010 (the papers' year). 200 keeps the
// scenario to some seconds on two cores (each point drives the manoeuvre: up to three
// runs of 15 s with LateralDynamics); the intervals below say what it resolves, and
// scenarios/README.md has a larger run.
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
fn drawn(p) { #{ v_2: p.v_2, v_3: p.v_3, x_3o: p.x_3o, v_1o: p.v_2 + 10.0 / 3.6 } }
fn road_of(p) { ot::two_way(ot::florida_set() + drawn(p)) }

let rows = sweep("monte_carlo", points, |p| {
    let road = road_of(p);
    let sys = fl::vehicle(road, 4, fl::florida_engine() + #{ P_emax: p.P_emax });
    // Up to t_b only (on the step grid, one step past it): all the criterion reads.
    sys.stop_time = (road.t_b * 1000.0 + 1.0).ceiling() / 1000.0;
    sys.record(["car.s"]);
    let run = sys.run();
    let margin = ot::basic_margin(road, run.at("car.s", road.t_b));
    // The whole manoeuvre on the same road and vehicle (lane_change.rhai's settings).
    let m = lc::manoeuvre(lc::setup(drawn(p) + #{ P_emax: p.P_emax }));
    let below = |gap| gap != () && gap < 0.0;
    let meets_oncoming = below.call(m.min_gap_oncoming);
    #{ t_b: road.t_b, margin: margin, paper_fails: margin < 0.0,
       manoeuvre_fails: !lc::passes(m), aborted: m.aborted == 1,
       meets_oncoming: meets_oncoming, contact: meets_oncoming || below.call(m.min_gap_cut_in),
       min_gap_oncoming: m.min_gap_oncoming, min_gap_cut_in: m.min_gap_cut_in,
       max_lateral_acceleration: m.max_lateral_acceleration }
});
check("every point ran", rows.all(|r| r.ok), #{ failed: rows.filter(|r| !r.ok).len() });

// Contact: vehicle 1 meets vehicle 3 in the oncoming lane, or closes on vehicle 2
// while it steers back (lane_change.rhai's checks: a gap below zero).
for pair in [["p_paper_fails", "paper_fails"], ["p_manoeuvre_fails", "manoeuvre_fails"],
             ["p_manoeuvre_contact", "contact"], ["p_manoeuvre_meets_oncoming", "meets_oncoming"]] {
    let e = probability(pair[0], column(rows, pair[1]));
    check(`the intervals of ${pair[0]} hold the estimate`,
          e.clopper_pearson.low <= e.p && e.p <= e.clopper_pearson.high
          && e.wilson.low <= e.p && e.p <= e.wilson.high, e);
}
// Passing asks more than the paper's criterion: vehicle 1 past vehicle 2 by its length
// and the return gap, back in its lane before vehicle 3. Where S_1(t_b) < S_b it is
// still beside vehicle 2 when vehicle 3 gets there, so it cannot pass.
check("the manoeuvre never passes where the paper's criterion fails",
      rows.all(|r| !r.paper_fails || r.manoeuvre_fails),
      #{ passes_where_paper_fails: rows.filter(|r| r.paper_fails && !r.manoeuvre_fails).len() });
report("paper_safe_manoeuvre_fails", rows.filter(|r| !r.paper_fails && r.manoeuvre_fails).len(), "1");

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

// Where the manoeuvre fails, against the gap and the power and against the gap and
// the closing speed: it passes; it meets vehicle 3; it goes on but is not back in its
// lane within the run; it closes on vehicle 2 steering back; it aborts and gets back
// safely.
let outcomes = [
    ["passes", rows.filter(|r| !r.manoeuvre_fails)],
    ["fails: meets vehicle 3", rows.filter(|r| r.meets_oncoming)],
    ["fails: goes on, not back within the run", rows.filter(|r| r.manoeuvre_fails && !r.aborted && !r.contact)],
    ["fails: closes on vehicle 2 steering back", rows.filter(|r| r.contact && !r.meets_oncoming)],
    ["fails: aborts, back safely", rows.filter(|r| r.aborted && !r.contact)],
];
let c = plot("monte_carlo_manoeuvre", "The whole manoeuvre over the sample: gap to vehicle 3 and engine power");
c.axes("x_3o [m]", "P_emax [kW]");
let d = plot("monte_carlo_manoeuvre_closing", "The whole manoeuvre over the sample: gap and closing speed");
d.axes("x_3o [m]", "v_2 + v_3 [km/h]");
for o in outcomes {
    let label = `${o[0]} (${o[1].len()})`;
    c.points(label, column(o[1], "x_3o"), column(o[1], "P_emax").map(|x| x / 1e3));
    d.points(label, column(o[1], "x_3o"), closing.call(o[1]));
}
c.save();
d.save();

// The physics behind the picture: a failure needs a short gap; the points that fail
// have t_b below those that pass, on average.
let mean = |xs| xs.reduce(|s, x| s + x, 0.0) / xs.len();
check("the failing points have the shorter times to t_b",
      fails.len() > 0 && safe.len() > 0 && mean.call(column(fails, "t_b")) < mean.call(column(safe, "t_b")),
      #{ fails: fails.len(), safe: safe.len() });
