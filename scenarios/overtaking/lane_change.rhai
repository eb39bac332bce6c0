// The overtaking of paper 1 driven as a whole manoeuvre (issue 14): pull out, pass,
// cut back in, or abort (lib/lane_change.rhai says how), on the Florida set with the
// paper's published inputs (52 kW in 4th gear, x_3o = 150 m, 90/80/80 km/h). Reports
// the figures of the published case, draws it and a pass with a longer gap, and maps
// the paper's criterion against the full manoeuvre over P_emax and x_3o.
import "overtaking" as ot;
import "manoeuvre" as lc;

// 1. The published case.
let c = lc::setup(#{});
let r = lc::more_runs(c, lc::plain_runs(c), ["pass", "abort"]);
let m = lc::judge(c, r);
lc::report_figures(c, m);
lc::draw("lane_change", c, m);
// The runs it combines have the same longitudinal motion up to t_d (the lateral model
// gives nothing back to the Driveline): to the rounding of the FMUs' arithmetic.
check_near("the manoeuvre's run follows the plain run up to t_d",
           m.run.at("car.s", c.t_d), r.plain.at("car.s", c.t_d), 1e-9);
check_near("with the lane changes or without, the same longitudinal motion (pass run)",
           r.pass.final("car.s"), r.plain.at("car.s", r.pass.end_time), 1e-9);
check_near("with the way back or without, the same longitudinal motion (abort run)",
           r.abort.at("car.s", r.braking.end_time), r.braking.final("car.s"), 1e-9);
// Both distances are linear in x_3o (vehicle 1's runs do not depend on it, vehicle 3's
// front moves with it one for one), so the least x_3o the full manoeuvre goes on with,
// and the least one from which its abort gets back safely, follow from this case.
let x_3o_min_manoeuvre = c.x_3o + m.prediction.required - m.prediction.gap;
report("x_3o_min_manoeuvre", x_3o_min_manoeuvre, "m");
if m.aborted == 1 { report("x_3o_min_abort_safe", c.x_3o - m.min_gap_oncoming, "m"); }
// The paper's least x_3o for the same vehicle: where S_1(t_b) - S_b crosses zero.
let b = boundary("x_3o_min_paper", 100.0, 300.0, 0.01, |x| {
    let g = ot::two_way(c + #{ x_3o: x });
    ot::basic_margin(g, r.plain.at("car.s", g.t_b))
});
report("x_3o_min_paper", b.value, "m");

// 2. A pass: the published vehicle with vehicle 3 500 m away.
let c_pass = lc::setup(#{ x_3o: 500.0 });
let r_pass = lc::plain_runs(c_pass);
let m_pass = lc::judge(c_pass, lc::more_runs(c_pass, r_pass, ["pass"]));
check("with x_3o = 500 m the manoeuvre passes", lc::passes(m_pass),
      #{ aborted: m_pass.aborted, min_gap_oncoming: m_pass.min_gap_oncoming });
report("min_gap_oncoming_pass_500", m_pass.min_gap_oncoming, "m");
report("max_lateral_acceleration_pass_500", m_pass.max_lateral_acceleration, "m/s2");
lc::draw("lane_change_pass", c_pass, m_pass);

// 3. The map: the paper's criterion (cells: margin S_1(t_b) - S_b) and the full
// manoeuvre (points) over P_emax x x_3o. A sweep point per power: its runs serve
// every x_3o.
// (The distances come from a function, not a captured variable: sweep points run in
// parallel and must not share one.)
fn map_x3os() { linspace(100.0, 600.0, 11) }
let powers = linspace(30e3, 90e3, 7);
let x3os = map_x3os();
let rows = sweep("lane_change_map", grid(#{ P_emax: powers }), |p| {
    let c = lc::setup(#{ P_emax: p.P_emax });
    let r = lc::more_runs(c, lc::plain_runs(c), ["pass", "abort"]);
    let cells = map_x3os().map(|x| {
        let m = lc::judge(lc::setup(#{ P_emax: p.P_emax, x_3o: x }), r);
        #{ paper_margin: m.paper_margin, aborted: m.aborted, min_gap_oncoming: m.min_gap_oncoming,
           passes: lc::passes(m), decision_margin: m.prediction.gap - m.prediction.required }
    });
    #{ cells: cells }
});
let z = [];
let cells = [];
for j in 0..x3os.len() {
    let row = [];
    for i in 0..powers.len() {
        let cell = rows[i].cells[j] + #{ P_emax: powers[i], x_3o: x3os[j] };
        cell.paper_safe = cell.paper_margin >= 0.0;
        cell.disagree = cell.paper_safe != cell.passes;
        cell.collision = cell.min_gap_oncoming < 0.0;
        row.push(cell.paper_margin);
        cells.push(cell);
    }
    z.push(row);
}
write_csv("lane_change_map_cells.csv", cells,
          ["P_emax", "x_3o", "paper_margin", "paper_safe", "aborted", "min_gap_oncoming",
           "passes", "collision", "disagree", "decision_margin"]);
let kw = |cs| cs.map(|c| c.P_emax / 1e3);
let xs = |cs| cs.map(|c| c.x_3o);
let h = plot("lane_change_map", "Paper 1's criterion (cells) against the full manoeuvre (points), 4th gear");
h.axes("P_emax [kW]", "x_3o [m]");
h.cells("paper margin S_1(t_b) - S_b", powers.map(|p| p / 1e3), x3os, z);
let passing = cells.filter(|c| c.passes);
let aborting = cells.filter(|c| c.aborted == 1 && !c.collision);
let colliding = cells.filter(|c| c.collision);
let disagreeing = cells.filter(|c| c.disagree);
h.points("manoeuvre passes", kw.call(passing), xs.call(passing));
h.points("manoeuvre meets vehicle 3", kw.call(colliding), xs.call(colliding));
h.points("manoeuvre aborts, returns safely", kw.call(aborting), xs.call(aborting));
h.line("manoeuvre's boundary (the check at t_d)", powers.map(|p| p / 1e3),
       rows.map(|r| crossing(x3os, r.cells.map(|c| c.decision_margin), 0.0)));
// Drawn last, over the others: every cell where the two judgements differ.
h.points("disagree: paper safe, manoeuvre does not pass", kw.call(disagreeing), xs.call(disagreeing));
h.save();
check("every map point ran", rows.all(|r| r.ok), #{ points: rows.len(), failed: rows.filter(|r| !r.ok).len() });
check("the full manoeuvre never passes where the paper's criterion fails",
      cells.all(|c| c.paper_safe || !c.passes),
      #{ cells: cells.len(), passes_where_paper_fails: cells.filter(|c| !c.paper_safe && c.passes).len() });
report("cells", cells.len(), "1");
report("cells_paper_safe", cells.filter(|c| c.paper_safe).len(), "1");
report("cells_manoeuvre_passes", passing.len(), "1");
report("cells_disagree", disagreeing.len(), "1");
report("cells_collision", colliding.len(), "1");
