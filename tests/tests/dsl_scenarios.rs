//! The paper's scenarios through the `runner` binary: verdicts, figures, plots, and
//! `runner test scenarios/` with its JUnit XML read by Python's XML parser. Figures are
//! checked against the paper where the model reproduces it. Where it does not, they are
//! checked against other numerical routes through the same model: cross-checks of grids and
//! interpolation, not independent sources.

use e2e::fixtures::{output_text, runner_cmd};
use e2e::scenario::{output_within, run_scenario, LIMIT};
use e2e::{run_python_file, workspace_root};

/// The least power in 4th and 3rd gear two ways: interpolated on the 40-point sweep
/// of fig17_power.rhai, and bisected to 50 W on the FMUs by boundary.rhai. They agree
/// to 0.3 kW: the sweep's points are 1.8 kW apart on a margin that is nearly linear in
/// power, the bisection ends within 50 W.
#[test]
fn fig17_thresholds_agree_with_the_boundary_search() {
    let (fig17, _a) = run_scenario("overtaking/fig17_power");
    assert_eq!(fig17.code(), Some(0), "{}", fig17.text);
    let (boundary, _b) = run_scenario("overtaking/boundary");
    assert_eq!(boundary.code(), Some(0), "{}", boundary.text);
    for gear in [3, 4] {
        let swept = fig17.figure(&format!("P_emax_min_gear{gear}"));
        let bisected = boundary.figure(&format!("P_emax_min_gear{gear}_x3o_150"));
        println!("P_emax_min_gear{gear}: sweep {swept:.0} W, bisection {bisected:.0} W");
        assert!(
            (swept - bisected).abs() < 300.0,
            "gear {gear}: {swept} vs {bisected}"
        );
    }
    // The paper's conclusion that survives: 4th gear needs more power than 3rd.
    assert!(fig17.figure("P_emax_min_gear4") > fig17.figure("P_emax_min_gear3"));
    // The output names the plot files, and they are an SVG and a 1000 x 650 PNG.
    let svg = fig17.results.join("fig17_power.svg");
    let png = fig17.results.join("fig17_power.png");
    for p in [&svg, &png] {
        assert!(
            fig17.text.contains(&p.display().to_string()),
            "{}",
            fig17.text
        );
    }
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        svg_text.contains("<svg") && svg_text.contains("3rd gear"),
        "{svg_text:.200}"
    );
    let png_bytes = std::fs::read(&png).unwrap();
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h) = (
        u32::from_be_bytes(png_bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(png_bytes[20..24].try_into().unwrap()),
    );
    assert_eq!((w, h), (1000, 650));
    // 80 sweep points, each with its record.
    let records = e2e::shards::records(&fig17.results, "fig17_power");
    assert_eq!(records.len(), 80);
}

/// The Engine's torque is K_th T_full(n), and T_full is proportional to P_emax (for
/// fixed n_P and e_n): a throttle K_th on the 52 kW engine is the same vehicle as full
/// throttle on a K_th x 52 kW one. So Fig. 19's least throttle times 52 kW is Fig. 17's
/// least power, through different sweeps (to 0.3 kW: the two interpolations).
#[test]
fn fig19_least_throttle_is_fig17_least_power_over_52_kw() {
    let (fig19, _a) = run_scenario("overtaking/fig19_throttle");
    assert_eq!(fig19.code(), Some(0), "{}", fig19.text);
    let (fig17, _b) = run_scenario("overtaking/fig17_power");
    for (throttle, power) in [
        ("throttle_min", "P_emax_min_gear4"),
        ("throttle_min_gear3", "P_emax_min_gear3"),
    ] {
        let k = fig19.figure(throttle);
        let p = fig17.figure(power);
        println!("{throttle} = {k:.4}: {:.0} W; {power} = {p:.0} W", k * 52e3);
        assert!((k * 52e3 - p).abs() < 300.0, "{k} x 52 kW vs {p}");
    }
    // The paper: safe only above about 80 % (the model: 4th gear, see
    // scenarios/README.md). The band is ±5 percentage points: the paper says "about",
    // and its Fig. 19 is drawn at 10 % steps of the throttle, so half a step is what a
    // reading of it can resolve.
    let k = fig19.figure("throttle_min");
    assert!((0.75..=0.85).contains(&k), "throttle_min = {k}");
}

#[test]
fn fig18_a_larger_e_n_worsens_the_margin() {
    let (fig18, _a) = run_scenario("overtaking/fig18_elasticity");
    assert_eq!(fig18.code(), Some(0), "{}", fig18.text);
    for gear in [3, 4] {
        let low = fig18.figure(&format!("margin_gear{gear}_e_n_0.1"));
        let high = fig18.figure(&format!("margin_gear{gear}_e_n_0.75"));
        assert!(high < low, "gear {gear}: {low} at e_n 0.1, {high} at 0.75");
    }
}

#[test]
fn the_diagram_reports_the_published_meeting_point() {
    let (d, _a) = run_scenario("overtaking/diagram");
    assert_eq!(d.code(), Some(0), "{}", d.text);
    // t_b = (150 - 4) / (160 / 3.6) = 3.285 s; S_b = x_1o + 4 + (80 / 3.6) t_b with
    // x_1o = (90^2 - 80^2) / (2 * 9.81 * 3.6^2 * 0.768) (paper 1, section 2).
    let x_1o = (90.0f64.powi(2) - 80.0f64.powi(2)) / (2.0 * 9.81 * 3.6 * 3.6 * 0.768);
    assert!((d.figure("t_b") - 3.285).abs() < 1e-12);
    assert!((d.figure("S_b") - (x_1o + 4.0 + 80.0 / 3.6 * 3.285)).abs() < 1e-9);
    assert!(d.results.join("diagram.png").is_file());
}

/// `runner test scenarios/`: every scenario passes, within its stored reference, and
/// the JUnit XML is well-formed and consistent (Python's xml.etree parses it; its
/// counts match its test cases).
#[test]
fn runner_test_scenarios_passes_with_well_formed_junit() {
    let tmp = tempfile::tempdir().unwrap();
    let junit = tmp.path().join("junit.xml");
    let mut cmd = runner_cmd();
    cmd.arg("test")
        .arg(workspace_root().join("scenarios"))
        .arg("--results")
        .arg(tmp.path().join("results"))
        .arg("--junit")
        .arg(&junit);
    // Every scenario in one process, one after another: some three minutes on two busy
    // cores. The limit only guards against a hang.
    let out = output_within(&mut cmd, 5 * LIMIT);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scenarios = walk(&workspace_root().join("scenarios"));
    assert!(scenarios >= 8, "{scenarios} scenarios");
    assert!(
        text.contains(&format!(
            "{scenarios} scenarios, {scenarios} passed, 0 failed"
        )),
        "{text}"
    );
    // Each scenario within its stored reference (scenarios/baseline), compared by
    // default.
    assert!(
        text.contains("baseline: compared with the references in"),
        "{text}"
    );
    let rows: Vec<&str> = text.lines().skip(1).take(scenarios).collect();
    assert!(
        rows.iter()
            .all(|r| r.split_whitespace().nth(5) == Some("pass")),
        "{text}"
    );
    let checked = run_python_file("junit_check.py", &[junit.to_str().unwrap()]);
    assert!(
        checked.contains(&format!("suites={scenarios} ")),
        "{checked}"
    );
    assert!(checked.contains(" failures=0 errors=0"), "{checked}");
    // Every check of every scenario is reported with the values it compared.
    let mut summaries = Vec::new();
    find_summaries(&tmp.path().join("results"), &mut summaries);
    assert_eq!(summaries.len(), scenarios, "{summaries:?}");
    for path in summaries {
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        for check in summary["checks"].as_array().unwrap() {
            let values = check["values"].as_object();
            assert!(
                values.is_some_and(|v| !v.is_empty()),
                "{}: check {} has no values",
                path.display(),
                check["name"]
            );
        }
    }
}

/// The summary.json files under `dir`.
fn find_summaries(dir: &std::path::Path, found: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            find_summaries(&path, found);
        } else if path.file_name().is_some_and(|n| n == "summary.json") {
            found.push(path);
        }
    }
}

/// The number of scenario scripts under `dir`, not counting `lib/` folders.
fn walk(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .map(|p| {
            if p.is_dir() {
                if p.file_name().unwrap() == "lib" {
                    0
                } else {
                    walk(&p)
                }
            } else {
                usize::from(p.extension().is_some_and(|x| x == "rhai"))
            }
        })
        .sum()
}

/// Writes `files` (path under the suite, text) into `<tmp>/suite` and runs `runner
/// test` on it with `args`, into `<tmp>/<name>` and `<tmp>/<name>.xml`: its exit
/// code, its stdout and the JUnit XML's path.
fn suite_in(
    tmp: &std::path::Path,
    files: &[(&str, &str)],
    name: &str,
    args: &[&str],
) -> (Option<i32>, String, std::path::PathBuf) {
    let dir = tmp.join("suite");
    for (file, text) in files {
        let p = dir.join(file);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let junit = tmp.join(format!("{name}.xml"));
    let mut cmd = runner_cmd();
    cmd.arg("test")
        .arg(&dir)
        .arg("--results")
        .arg(tmp.join(name))
        .arg("--junit")
        .arg(&junit)
        .args(args);
    let (out, stdout, _) = output_text(&mut cmd);
    (out.status.code(), stdout, junit)
}

/// A failing scenario makes `runner test` fail, and the JUnit XML says which check.
#[test]
fn a_failing_scenario_fails_the_suite() {
    let tmp = tempfile::tempdir().unwrap();
    let files = [
        ("good.rhai", "check(\"one\", 1 + 1 == 2);"),
        ("bad.rhai", "check(\"two <&> \\\"quoted\\\"\", 1 + 1 == 3);"),
        ("broken.rhai", "let x = ;"),
        ("lib/helper.rhai", "this is not a scenario"),
    ];
    let (code, stdout, junit) = suite_in(tmp.path(), &files, "r", &[]);
    assert_eq!(code, Some(2), "{stdout}");
    assert!(
        stdout.contains("3 scenarios, 1 passed, 2 failed"),
        "{stdout}"
    );
    let checked = run_python_file("junit_check.py", &[junit.to_str().unwrap()]);
    assert!(
        checked.contains("suites=3 ") && checked.contains(" failures=1 errors=1"),
        "{checked}"
    );
    assert!(
        checked.contains("failed: bad: check two <&> \"quoted\""),
        "{checked}"
    );
}

/// No vacuous verdicts: a scenario that checks nothing fails the suite, figures or
/// not ("nothing checked", also in the JUnit XML), and an order of one number is an
/// error, not a pass.
#[test]
fn a_scenario_that_checks_nothing_fails_the_suite() {
    let tmp = tempfile::tempdir().unwrap();
    let files = [
        ("good.rhai", "check(\"one\", 1 + 1 == 2);"),
        ("quiet.rhai", "report(\"x\", 1.0);"),
        ("single.rhai", "check_increasing(\"one value\", [1.0, ()]);"),
    ];
    let (code, stdout, junit) = suite_in(tmp.path(), &files, "r", &[]);
    assert_eq!(code, Some(2), "{stdout}");
    assert!(
        stdout.contains("3 scenarios, 1 passed, 2 failed"),
        "{stdout}"
    );
    let quiet = stdout.split("--- quiet").nth(1).unwrap_or_default();
    assert!(
        quiet.contains("nothing checked: the scenario has no check and no result compared"),
        "{stdout}"
    );
    let single = stdout.split("--- single").nth(1).unwrap_or_default();
    assert!(
        single.contains("an order needs at least two numbers to compare, and there is one number among the 2 values"),
        "{stdout}"
    );
    let checked = run_python_file("junit_check.py", &[junit.to_str().unwrap()]);
    assert!(
        checked.contains("failed: quiet: nothing checked"),
        "{checked}"
    );
}

/// `--jobs`: scenarios run at once give the table (less its times), the JUnit XML and
/// the exit code of scenarios run one after the other.
#[test]
fn scenarios_in_parallel_report_as_one_at_a_time() {
    let tmp = tempfile::tempdir().unwrap();
    let files = [
        ("a.rhai", "check(\"one\", 1 + 1 == 2);"),
        ("b/c.rhai", "check(\"two\", 1 + 1 == 3);"),
        (
            "b/d.rhai",
            "let s = 0; for i in 0..200000 { s += i; } check(\"sum\", s > 0);",
        ),
        ("e.rhai", "report(\"f\", 2.0); check(\"f\", true);"),
        ("f.rhai", "let x = ;"),
    ];
    let run = |jobs: &str| {
        let (code, stdout, junit) =
            suite_in(tmp.path(), &files, &format!("r{jobs}"), &["--jobs", jobs]);
        // The table without its time column, and without the results paths.
        let table: Vec<String> = stdout
            .lines()
            .filter(|l| !l.contains(tmp.path().to_str().unwrap()))
            .map(|l| {
                let mut w: Vec<&str> = l.split_whitespace().collect();
                if w.len() == 7 && w[6].parse::<f64>().is_ok() {
                    w.pop();
                }
                w.join(" ")
            })
            .collect();
        (code, table, std::fs::read(&junit).unwrap())
    };
    let one = run("1");
    let three = run("3");
    assert_eq!(one.0, Some(2));
    assert_eq!(one, three);
}
