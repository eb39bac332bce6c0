//! The overtaking driven as a whole manoeuvre (issue 14) through the `runner` binary. The
//! published case is `scenarios/overtaking/lane_change.rhai`: the paper's criterion says
//! safe, the manoeuvre aborts and returns safely. Two more cases run on its module
//! `scenarios/lib/manoeuvre.rhai`: a pass with a long gap, and an abort where the paper
//! agrees it must not pass. Each named figure is recomputed here from the runs' CSV files and
//! the closed-form kinematics of the constant-speed vehicles 2 and 3.

use std::path::Path;

use e2e::fixtures::Table;
use e2e::scenario::{run_files, run_scenario, Ran};
use e2e::workspace_root;

// Paper 1's published inputs (section 5), as scenarios/lib/overtaking.rhai states them.
const V_1O: f64 = 90.0 / 3.6;
const V_2: f64 = 80.0 / 3.6;
const V_3: f64 = 80.0 / 3.6;
const L: f64 = 4.0; // L_1 = L_2
const PHI: f64 = 0.75;
const F_0: f64 = 0.018;
const G: f64 = 9.81;
// The lane change of lib/manoeuvre.rhai's setup().
const W: f64 = 3.5;
const W_1: f64 = 1.7;
const T_LC: f64 = 3.0;
const T_D: f64 = 1.5;
const T_SAFE: f64 = 1.0;

/// The paper's safe following distance x_1o [m], also the return gap.
fn x_1o() -> f64 {
    (V_1O * V_1O - V_2 * V_2) / (2.0 * G * (PHI + F_0))
}

/// The front of vehicle 2 and of vehicle 3 at t [m] (closed forms).
fn s_2(t: f64) -> f64 {
    x_1o() + L + V_2 * t
}
fn s_3(x_3o: f64, t: f64) -> f64 {
    x_1o() + x_3o - V_3 * t
}

/// A run's CSV: its times and a column, linear between rows.
struct Run(Table);

impl Run {
    fn read(path: &Path) -> Run {
        Run(Table::read(path))
    }
    fn times(&self) -> Vec<f64> {
        self.0.column("time")
    }
    fn at(&self, name: &str, t: f64) -> f64 {
        let (ts, ys) = (self.times(), self.0.column(name));
        let i = ts.partition_point(|&x| x <= t).clamp(1, ts.len() - 1);
        let w = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
        ys[i - 1] + w * (ys[i] - ys[i - 1])
    }
    /// The first downward crossing of `level` by `name` after its largest value.
    fn falls_below_after_peak(&self, name: &str, level: f64) -> f64 {
        let (ts, ys) = (self.times(), self.0.column(name));
        let peak = (0..ys.len()).fold(0, |p, i| if ys[i] > ys[p] { i } else { p });
        let i = (peak + 1..ys.len())
            .find(|&i| ys[i] <= level)
            .expect("falls below the level");
        ts[i - 1] + (level - ys[i - 1]) / (ys[i] - ys[i - 1]) * (ts[i] - ts[i - 1])
    }
}

/// The check at t_d from the plain run: (predicted gap to vehicle 3 when vehicle 1 is
/// back in its lane, the gap required, the predicted time of that).
fn prediction(plain: &Run, x_3o: f64) -> (f64, f64, f64) {
    let (s, v, a) = (
        plain.at("car.s", T_D),
        plain.at("car.v", T_D),
        plain.at("car.a", T_D),
    );
    let to_gain = s_2(T_D) + L + x_1o() - s;
    let dv = v - V_2;
    let tau = (-dv + (dv * dv + 2.0 * a * to_gain).sqrt()) / a;
    let t_clear = T_D + tau + T_LC / std::f64::consts::PI * (-W_1 / W).acos();
    let dt = t_clear - T_D;
    let gap = s_3(x_3o, t_clear) - (s + v * dt + 0.5 * a * dt * dt);
    (gap, (v + a * dt + V_3) * T_SAFE, t_clear)
}

/// Checks the named figures of a case (x_3o [m]) against its CSV files
/// `<prefix>_run.csv`, `<prefix>_plain.csv`; returns (the manoeuvre's run, t_exit).
fn check_figures(ran: &Ran, prefix: &str, x_3o: f64) -> (Run, f64) {
    let run = Run::read(&ran.results.join(format!("{prefix}_run.csv")));
    let plain = Run::read(&ran.results.join(format!("{prefix}_plain.csv")));
    // Each figure below is the same quantity computed twice from the same rows (the
    // script's and this file's interpolation): they agree to rounding, 1e-9 m.
    let tol = 1e-9;
    // paper_margin = S_1(t_b) - S_b with t_b = (x_3o - L_2) / (v_2 + v_3).
    let t_b = (x_3o - L) / (V_2 + V_3);
    let margin = plain.at("car.s", t_b) - s_2(t_b);
    assert!(
        (ran.figure("paper_margin") - margin).abs() < tol,
        "{margin}"
    );
    assert!((ran.figure("t_b") - t_b).abs() < 1e-12);
    // The decision.
    let (gap, required, _) = prediction(&plain, x_3o);
    assert!((ran.figure("predicted_gap") - gap).abs() < tol, "{gap}");
    assert!((ran.figure("required_gap") - required).abs() < tol);
    let aborted = ran.figure("aborted");
    assert_eq!(aborted, if gap >= required { 0.0 } else { 1.0 });
    // Vehicle 1's body leaves the oncoming lane when y falls to (W - w_1)/2 after its
    // peak; the gap to vehicle 3 is least then (they close all the time).
    let t_exit = run.falls_below_after_peak("lat.latdev", (W - W_1) / 2.0);
    assert!((ran.figure("t_exit") - t_exit).abs() < 1e-9, "{t_exit}");
    let gap_3 = s_3(x_3o, t_exit) - run.at("car.s", t_exit);
    assert!(
        (ran.figure("min_gap_oncoming") - gap_3).abs() < tol,
        "{gap_3}"
    );
    // The gap to vehicle 2 over the return path's T_lc from t_return.
    let t_r = ran.figure("t_return");
    let gap_2 = |t: f64| {
        let s = run.at("car.s", t);
        if aborted == 0.0 {
            s - L - s_2(t)
        } else {
            s_2(t) - L - s
        }
    };
    let least = run
        .times()
        .into_iter()
        .filter(|&t| t > t_r && t < t_r + T_LC)
        .chain([t_r, t_r + T_LC])
        .map(gap_2)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (ran.figure("min_gap_cut_in") - least).abs() < tol,
        "{least}"
    );
    let lat = run
        .0
        .column("lat.latac")
        .iter()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    assert!((ran.figure("max_lateral_acceleration") - lat).abs() < 1e-12);
    // The limits: phi g for the tyres.
    assert!((ran.figure("tyre_limit") - PHI * G).abs() < 1e-12);
    assert!(lat < PHI * G);
    // The lateral model gives nothing back: vehicle 1's distance is the plain run's
    // until the abort (all along for a pass).
    let last = if aborted == 0.0 { f64::INFINITY } else { T_D };
    for (t, s) in run.times().iter().zip(run.0.column("car.s")) {
        if *t <= last {
            assert!((plain.at("car.s", *t) - s).abs() < 1e-9, "t = {t}");
        }
    }
    (run, t_exit)
}

/// A case on the scenario's module: lib/manoeuvre.rhai (with overtaking.rhai and
/// florida.rhai) beside a script that runs it with `changes` (a Rhai map).
fn run_case(changes: &str) -> Ran {
    let lib = workspace_root().join("scenarios/lib");
    let read = |name: &str| std::fs::read(lib.join(name)).expect("a scenario module");
    let script = format!(
        "import \"manoeuvre\" as lc;\n\
         let c = lc::setup({changes});\n\
         let m = lc::manoeuvre(c);\n\
         lc::report_figures(c, m);\n\
         lc::draw(\"case\", c, m);\n"
    );
    let (m, o, f) = (
        read("manoeuvre.rhai"),
        read("overtaking.rhai"),
        read("florida.rhai"),
    );
    run_files(
        &[
            ("case.rhai", script.as_bytes()),
            ("lib/manoeuvre.rhai", &m),
            ("lib/overtaking.rhai", &o),
            ("lib/florida.rhai", &f),
        ],
        &[],
    )
}

/// The published case (52 kW in 4th, x_3o = 150 m): the paper's criterion holds
/// (S_1(t_b) - S_b = +1.6 m). But the full manoeuvre needs vehicle 1's rear x_1o ahead of
/// vehicle 2 before it cuts in, about 5 s, and vehicle 3 is there after 3.3 s. So the check
/// at t_d aborts, and vehicle 1 gets back behind vehicle 2 before vehicle 3 arrives. The map:
/// every cell where they disagree is one the paper calls safe.
#[test]
fn the_published_case_aborts_where_the_paper_says_safe() {
    let (ran, _dir) = run_scenario("overtaking/lane_change");
    assert_eq!(ran.code(), Some(0), "{}", ran.text);
    assert_eq!(ran.verdict(), "pass");
    check_figures(&ran, "lane_change", 150.0);
    assert!(ran.figure("paper_margin") > 0.0, "the paper says safe");
    assert_eq!(ran.figure("aborted"), 1.0, "the manoeuvre aborts");
    assert!(
        ran.figure("min_gap_oncoming") > 0.0,
        "and returns before vehicle 3"
    );
    assert!(ran.figure("min_gap_cut_in") > 0.0, "behind vehicle 2");
    // The abort's swerve back is beyond comfort (3 m/s2), within the tyres' phi g.
    assert!(ran.figure("max_lateral_acceleration") > ran.figure("comfort_limit"));
    // The paper's least x_3o: its margin is zero there (bisected to 0.01 m in x_3o,
    // the margin changes by less than 0.01 m per m of x_3o).
    let x = ran.figure("x_3o_min_paper");
    let plain = Run::read(&ran.results.join("lane_change_plain.csv"));
    let t_b = (x - L) / (V_2 + V_3);
    assert!((plain.at("car.s", t_b) - s_2(t_b)).abs() < 1e-3);
    // The map: the disagreeing cells are exactly those the paper calls safe and the
    // manoeuvre does not pass, and there are some.
    let cells = Table::read(&ran.results.join("lane_change_map_cells.csv"));
    let (paper, passes, disagree) = (
        cells.column("paper_margin"),
        cells.column("passes"),
        cells.column("disagree"),
    );
    let mut n = 0;
    for i in 0..paper.len() {
        let d = (paper[i] >= 0.0) != (passes[i] == 1.0);
        assert_eq!(d, disagree[i] == 1.0, "cell {i}");
        assert!(
            !d || paper[i] >= 0.0,
            "cell {i}: the manoeuvre passes where the paper fails"
        );
        n += d as usize;
    }
    assert!(n > 0);
    assert_eq!(ran.figure("cells_disagree"), n as f64);
    assert_eq!(ran.figure("cells"), 77.0);
    for name in [
        "lane_change_map",
        "lane_change_top_view",
        "lane_change_y",
        "lane_change_delta",
        "lane_change_speed",
        "lane_change_gaps",
        "lane_change_lateral_acceleration",
        "lane_change_pass_top_view",
    ] {
        for ext in ["svg", "png"] {
            let p = ran.results.join(format!("{name}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }
}

/// A pass: with vehicle 3 500 m away the Florida goes on. It cuts in with its rear the
/// return gap x_1o ahead of vehicle 2, and is back in its lane 150 m before vehicle 3.
#[test]
fn a_pass_with_a_long_gap() {
    let ran = run_case("#{ x_3o: 500.0 }");
    assert_eq!(ran.code(), Some(0), "{}", ran.text);
    assert_eq!(ran.verdict(), "pass");
    let (_, t_exit) = check_figures(&ran, "case", 500.0);
    assert_eq!(ran.figure("aborted"), 0.0);
    // The cut-in starts when the rear of 1 is x_1o ahead of the front of 2. Vehicle 1 is faster
    // all along, so the least gap is x_1o. The start is located between 10 ms rows by
    // interpolating a smooth s(t), within a few 1e-5 m.
    assert!((ran.figure("min_gap_cut_in") - x_1o()).abs() < 1e-3);
    // The prediction at t_d (the acceleration then held, the reference path) against
    // the simulation: the car follows the path with a lag of some 0.1 s, at a closing
    // speed of about 50 m/s: within 0.2 s and 10 m.
    let plain = Run::read(&ran.results.join("case_plain.csv"));
    let (gap, _, t_clear) = prediction(&plain, 500.0);
    assert!((t_clear - t_exit).abs() < 0.2, "{t_clear} vs {t_exit}");
    assert!((gap - ran.figure("min_gap_oncoming")).abs() < 10.0);
    assert!(ran.figure("min_gap_oncoming") > 100.0);
    // A normal lane change stays within comfort.
    assert!(ran.figure("max_lateral_acceleration") < ran.figure("comfort_limit"));
}

/// An abort that returns safely where the paper agrees the pass fails: 35 kW,
/// x_3o = 150 m (S_1(t_b) - S_b < 0).
#[test]
fn an_abort_that_returns_safely() {
    let ran = run_case("#{ P_emax: 35e3, x_3o: 150.0 }");
    assert_eq!(ran.code(), Some(0), "{}", ran.text);
    assert_eq!(ran.verdict(), "pass");
    check_figures(&ran, "case", 150.0);
    assert!(ran.figure("paper_margin") < 0.0);
    assert_eq!(ran.figure("aborted"), 1.0);
    assert!(ran.figure("min_gap_oncoming") > 0.0);
    assert!(ran.figure("min_gap_cut_in") > 0.0);
    // Braked: at the end vehicle 1 is slower than vehicle 2 and behind it.
    let run = Run::read(&ran.results.join("case_run.csv"));
    let end = *run.times().last().unwrap();
    assert!(run.at("car.v", end) < V_2);
    assert!(run.at("car.s", end) < s_2(end) - L);
}
