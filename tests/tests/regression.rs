//! The regression suite against its stored references (`scenarios/baseline`): a
//! changed model fails exactly the scenarios that run it, naming the files and
//! columns that moved, and `--bless` accepts the change.
//!
//! The model change is the Driveline's efficiency 0.90 → 0.89 in `florida.rs`,
//! built as a variant FMU. Which scenarios run the Driveline is found independently
//! of the comparison, with another variant that refuses to be initialised: the
//! scenarios that then stop with an error (reading its defaults still works).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use e2e::fixtures::{output_text, runner_cmd};
use e2e::variants::{copy_tree, variant_fmu};
use e2e::which;
use e2e::{packed_fmus, workspace_root};

/// The Driveline with the efficiency eta 0.89 instead of florida.rs's 0.90.
fn eta_089() -> PathBuf {
    variant_fmu(
        "driveline",
        "Driveline",
        &[(
            "florida.rs",
            "pub const ETA: Sourced = v(\n    0.90,",
            "pub const ETA: Sourced = v(\n    0.89,",
        )],
    )
}

/// The FMU folder of a suite run: our packed FMUs, less `Driveline`, plus `extra`.
fn fmu_dir(root: &Path, extra: Option<&Path>) -> PathBuf {
    let dir = root.join("fmus");
    std::fs::create_dir_all(&dir).unwrap();
    for fmu in packed_fmus() {
        if fmu.file_stem().unwrap() != "Driveline" {
            std::fs::copy(&fmu, dir.join(fmu.file_name().unwrap())).unwrap();
        }
    }
    if let Some(extra) = extra {
        std::fs::copy(extra, dir.join(extra.file_name().unwrap())).unwrap();
    }
    dir
}

/// `runner test scenarios` with the FMUs of `fmus` and `args`: its exit code, its
/// output, and each scenario's (verdict, baseline) from the table.
fn suite(
    fmus: &Path,
    results: &Path,
    args: &[&str],
) -> (Option<i32>, String, BTreeMap<String, (String, String)>) {
    let mut cmd = runner_cmd();
    cmd.arg("test")
        .arg(workspace_root().join("scenarios"))
        .arg("--results")
        .arg(results)
        .args(args)
        .env("RUNNER_FMU_PATH", fmus);
    let (out, stdout, stderr) = output_text(&mut cmd);
    let mut table = BTreeMap::new();
    for line in stdout.lines().skip(1) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        if cells.is_empty() {
            break;
        }
        table.insert(
            cells[0].to_string(),
            (cells[1].to_string(), cells[5].to_string()),
        );
    }
    (out.status.code(), format!("{stdout}\n{stderr}"), table)
}

#[test]
fn a_changed_driveline_fails_exactly_the_scenarios_that_run_it_until_blessed() {
    let tmp = tempfile::tempdir().unwrap();
    // Which scenarios run the Driveline: with one that cannot be initialised they
    // stop with an error.
    let refusing = variant_fmu(
        "driveline",
        "Driveline",
        &[(
            "lib.rs",
            "    fn new(v: &Values, _: &Env) -> Result<Self, ModelError> {\n",
            "    fn new(v: &Values, _: &Env) -> Result<Self, ModelError> {\n        if v[ETA] > 0.0 {\n            return Err(\"this variant is not to be run\".into());\n        }\n",
        )],
    );
    let without = fmu_dir(&tmp.path().join("refusing"), Some(&refusing));
    let (_, text, table) = suite(&without, &tmp.path().join("r0"), &["--no-baseline"]);
    let runs_it: BTreeSet<String> = table
        .iter()
        .filter(|(_, (verdict, _))| verdict == "ERROR")
        .map(|(name, _)| name.clone())
        .collect();
    assert!(
        runs_it.contains("overtaking/fig17_power") && !runs_it.contains("overtaking/geometry"),
        "{text}"
    );
    assert!(runs_it.len() < table.len(), "{text}");

    // The same model with eta = 0.89.
    let variant = eta_089();
    let fmus = fmu_dir(&tmp.path().join("variant"), Some(&variant));
    let (code, text, table) = suite(&fmus, &tmp.path().join("r1"), &[]);
    assert_eq!(code, Some(1), "{text}");
    let changed: BTreeSet<String> = table
        .iter()
        .filter(|(_, (_, baseline))| baseline == "changed")
        .map(|(name, _)| name.clone())
        .collect();
    assert_eq!(changed, runs_it, "{text}");
    for (name, (verdict, baseline)) in &table {
        if !runs_it.contains(name) {
            assert_eq!(
                (verdict.as_str(), baseline.as_str()),
                ("PASS", "pass"),
                "{name}: {text}"
            );
        }
    }
    // Named by file and column: Fig. 17's margin moved, in its sweep table.
    let fig17 = text
        .split("--- overtaking/fig17_power")
        .nth(1)
        .unwrap_or_default();
    assert!(
        fig17.contains("numbers outside their tolerance")
            && fig17.contains("fig17_power.csv: margin at row"),
        "{fig17}"
    );
    println!(
        "eta 0.90 -> 0.89: {} of {} scenarios changed: {changed:?}",
        changed.len(),
        table.len()
    );

    // --bless into a copy of the references accepts it: the same run then passes.
    let base = tmp.path().join("baseline");
    copy_tree(&workspace_root().join("scenarios/baseline"), &base);
    let base_arg = base.to_str().unwrap();
    let (code, text, table) = suite(
        &fmus,
        &tmp.path().join("r2"),
        &["--bless", "--baseline", base_arg],
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(table.values().all(|(_, b)| b == "blessed"), "{text}");
    let (code, text, table) = suite(&fmus, &tmp.path().join("r3"), &["--baseline", base_arg]);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        table.values().all(|(v, b)| v == "PASS" && b == "pass"),
        "{text}"
    );
    // Only the references of the scenarios that run the Driveline differ.
    for name in table.keys() {
        let same = same_tree(
            &workspace_root().join("scenarios/baseline").join(name),
            &base.join(name),
        );
        assert_eq!(!same, runs_it.contains(name), "{name}");
    }
}

fn same_tree(a: &Path, b: &Path) -> bool {
    let list = |d: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![d.to_path_buf()];
        while let Some(dir) = stack.pop() {
            for e in std::fs::read_dir(&dir).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.push((
                        p.strip_prefix(d).unwrap().to_path_buf(),
                        std::fs::read(&p).unwrap(),
                    ));
                }
            }
        }
        out.sort();
        out
    };
    list(a) == list(b)
}

/// The HTML page of `--report` in a real browser (headless Chromium): it loads, its
/// table shows every scenario with its verdict, and each series that moved has its
/// plot. The page and a screenshot stay in target/test-output/regression/.
#[test]
fn the_report_page_shows_every_scenario_in_a_browser() {
    let Some(chromium) = ["chromium", "chromium-browser"]
        .iter()
        .find_map(|c| which(c))
    else {
        e2e::prerequisites::not_run(
            "the HTML report in a browser (tests/regression.rs)",
            "no Chromium here",
            "`sudo apt-get install chromium`, then `cargo xtask test`",
        );
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let variant = eta_089();
    let fmus = fmu_dir(tmp.path(), Some(&variant));
    let out = e2e::target_dir().join("test-output").join("regression");
    std::fs::create_dir_all(&out).unwrap();
    let page = out.join("report.html");
    let (code, text, table) = suite(
        &fmus,
        &tmp.path().join("r"),
        &["--report", page.to_str().unwrap()],
    );
    assert_eq!(code, Some(1), "{text}");
    let browse = |args: &[&str]| {
        let mut cmd = std::process::Command::new(&chromium);
        cmd.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
        ])
        .arg(format!(
            "--user-data-dir={}",
            tmp.path().join("profile").display()
        ))
        .args(args)
        .arg(format!("file://{}", page.display()));
        // Its output goes to files: the page's DOM is larger than a pipe holds.
        let (stdout, stderr) = (tmp.path().join("stdout"), tmp.path().join("stderr"));
        cmd.stdout(std::fs::File::create(&stdout).unwrap())
            .stderr(std::fs::File::create(&stderr).unwrap());
        let mut child = cmd.spawn().unwrap();
        let start = std::time::Instant::now();
        while child.try_wait().unwrap().is_none() {
            assert!(
                start.elapsed().as_secs() < 120,
                "{cmd:?} did not end within 120 s"
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let _ = child.kill();
        (
            std::fs::read_to_string(stdout).unwrap(),
            std::fs::read_to_string(stderr).unwrap(),
        )
    };
    // The DOM as the browser built it.
    let (dom, _) = browse(&["--dump-dom"]);
    assert!(
        dom.contains("<table>") && dom.contains("runner test"),
        "{dom:.500}"
    );
    // Each scenario's row, as the browser parsed it, with its verdict and baseline.
    let rows: Vec<&str> = dom.split("<tr").skip(1).collect();
    for (name, (verdict, baseline)) in &table {
        let row = rows
            .iter()
            .find(|r| r.contains(&format!(">{name}</")))
            .unwrap_or_else(|| panic!("{name} has no row in the page"));
        assert!(
            row.contains(&format!("<td>{verdict}</td>"))
                && row.contains(&format!("<td>{baseline}</td>")),
            "{name}: {row}"
        );
    }
    // The moved series have their plots (up to four a scenario), each with its
    // caption: the lane change's runs moved (the eta variant changes the speed).
    let plots = dom.matches("rows outside the tube</figcaption>").count();
    assert!(plots >= 1, "no plot in the page");
    assert_eq!(
        dom.matches("<svg").count(),
        plots,
        "a plot without its caption"
    );
    assert!(
        dom.contains("lane_change_run.csv"),
        "the lane change's run has no plot"
    );
    // A screenshot for a person to look at.
    let png = out.join("report.png");
    let _ = std::fs::remove_file(&png);
    let shot = browse(&[
        &format!("--screenshot={}", png.display()),
        "--window-size=1280,2400",
    ]);
    let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("no screenshot ({e}): {}", shot.1));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h) = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!((w, h), (1280, 2400));
    println!(
        "the report page ({} bytes, {plots} plots) in Chromium: screenshot {}",
        std::fs::metadata(&page).unwrap().len(),
        png.display()
    );
}
