//! Sweep points and `runner test` scenarios in worker processes:
//! - a point whose FMU (the C fixture `Misbehave.fmu`) misbehaves fails alone with its
//!   reason. It returns Discard, Error or Fatal, hangs, calls `abort()` or writes through
//!   NULL; the reason is the status and the FMU's log, the timeout or the signal. Every
//!   other point finishes and is kept;
//! - `runner run` lists the failed points and exits 1;
//! - `--in-process` gives the same rows where nothing crashes;
//! - points do not share what their function captured;
//! - a scenario that crashes or hangs fails alone in `runner test`, whose JUnit XML is
//!   still written.

use std::path::Path;

use e2e::fixtures::{lag, misbehave_fmu, runner_cmd, Misbehave};
use e2e::scenario::{output_within, run_files, Ran, LIMIT};
use serde_json::Value;

/// A sweep over `classes` of misbehaviour, each at the third step of a 1 s run in
/// steps of 0.1 s with u = 1.
fn misbehaving_sweep(classes: &[Misbehave]) -> String {
    let list: Vec<String> = classes.iter().map(|c| (*c as i32).to_string()).collect();
    format!(
        r#"let rows = sweep("m", grid(#{{ how: [{}] }}), |p| {{
    let s = system();
    s.add("lag", "Misbehave.fmu");
    s.set("lag.misbehave", p.how);
    s.set("lag.misbehave_step", 3);
    s.set("lag.u", 1.0);
    s.stop_time = 1.0;
    s.step_size = 0.1;
    #{{ y: s.run().final("lag.y") }}
}});
report("failed", rows.filter(|r| !r.ok).len());
"#,
        list.join(", ")
    )
}

fn run_sweep(classes: &[Misbehave], args: &[&str]) -> Ran {
    let fmu = std::fs::read(misbehave_fmu()).unwrap();
    let script = misbehaving_sweep(classes);
    run_files(
        &[("script.rhai", script.as_bytes()), ("Misbehave.fmu", &fmu)],
        args,
    )
}

fn failed_points(ran: &Ran) -> Vec<(u64, String)> {
    ran.summary["sweeps"][0]["failed"]
        .as_array()
        .unwrap_or_else(|| panic!("no sweep in the summary: {}", ran.text))
        .iter()
        .map(|p| {
            (
                p["index"].as_u64().unwrap(),
                p["error"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn record(ran: &Ran, index: usize) -> Value {
    e2e::shards::records(&ran.results, "m")[&index].1.clone()
}

/// y(1) of the lag from y0 = 0 with u = k = 1, T = 1: 1 - e^-1. The FMU's exact
/// discretisation of a held input agrees with the closed form up to rounding in its
/// ten steps (~1e-16 each), hence 1e-12.
fn y_at_1() -> f64 {
    lag::closed_form(1.0, 1.0, lag::K, lag::T, lag::Y0)
}

#[test]
fn every_misbehaviour_fails_its_point_alone() {
    use Misbehave::*;
    let classes = [Nothing, Discard, Error, Fatal, Hang, Abort, Null, Nothing];
    let ran = run_sweep(&classes, &["--timeout", "2"]);
    assert_eq!(
        ran.code(),
        Some(1),
        "failed points fail the run: {}",
        ran.text
    );
    let failed = failed_points(&ran);
    let indices: Vec<u64> = failed.iter().map(|(i, _)| *i).collect();
    assert_eq!(indices, [1, 2, 3, 4, 5, 6], "{}", ran.text);
    let expect = [
        (
            1,
            "a fixed-step master cannot repeat the step",
            "so I return fmi2Discard",
        ),
        (2, "fmi2DoStep returned fmi2Error", "so I return fmi2Error"),
        (3, "fmi2DoStep returned fmi2Fatal", "so I return fmi2Fatal"),
        (
            4,
            "timed out after 2 s (--timeout); its worker process was killed",
            "so I loop forever",
        ),
        (
            5,
            "its worker process died: SIGABRT (signal 6)",
            "so I call abort()",
        ),
        (
            6,
            "its worker process died: SIGSEGV (signal 11)",
            "so I write through a NULL pointer",
        ),
    ];
    for ((index, error), (want, reason, log)) in failed.iter().zip(expect) {
        assert_eq!(*index, want);
        assert!(error.contains(reason), "point {index}: {error}");
        // The FMU's own log line says what it did: from the error of a status, or
        // from the last lines of the worker's stderr.
        assert!(error.contains(log), "point {index}: {error}");
    }
    // Every other point finished and is kept, also the one after the fmi2Fatal (a
    // fresh worker, a fresh FMU).
    for index in [0, 7] {
        let r = record(&ran, index);
        assert_eq!(r["ok"], true, "{r}");
        assert!(
            (r["result"]["y"].as_f64().unwrap() - y_at_1()).abs() < 1e-12,
            "{r}"
        );
    }
    for index in 1..7 {
        assert_eq!(record(&ran, index)["ok"], false);
    }
    assert_eq!(ran.figure("failed"), 6.0, "the rows the script got");
    let rows = csv::Reader::from_path(ran.results.join("m.csv"))
        .unwrap()
        .records()
        .count();
    assert_eq!(rows, classes.len());
    // runner run lists them.
    let stdout = String::from_utf8_lossy(&ran.output.stdout);
    assert!(
        stdout.contains("8 points") && stdout.contains("6 failed"),
        "{stdout}"
    );
    assert!(
        stdout.contains("point 5 {\"how\":5}: its worker process died: SIGABRT"),
        "{stdout}"
    );
    // One journal of the run, with a whole record of each point and nothing else.
    let names: Vec<String> = std::fs::read_dir(ran.results.join("sweeps/m"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["000001.journal"]);
    let mut found = 0;
    let read = dsl::journal::read(&ran.results.join("sweeps/m"), |_, _| found += 1).unwrap();
    assert_eq!((found, read.dropped), (classes.len(), 0));
}

/// Without crashes, worker processes and threads give the same rows, byte for byte.
#[test]
fn in_process_gives_the_same_rows() {
    use Misbehave::*;
    let classes = [Nothing, Discard, Error, Nothing];
    let workers = run_sweep(&classes, &[]);
    let threads = run_sweep(&classes, &["--in-process"]);
    assert_eq!(workers.code(), Some(1), "{}", workers.text);
    assert_eq!(threads.code(), Some(1), "{}", threads.text);
    let csv = |ran: &Ran| std::fs::read_to_string(ran.results.join("m.csv")).unwrap();
    // The error texts name the script's folder, which differs between the runs.
    let local = |ran: &Ran| {
        csv(ran).replace(
            &ran.dir.as_ref().unwrap().path().display().to_string(),
            "DIR",
        )
    };
    assert_eq!(local(&workers), local(&threads));
    assert_eq!(failed_points(&threads).len(), 2);
}

/// What a point's function captured is the point's own copy: `count += 1` in every
/// point leaves each point seeing 1 and the script's `count` 0, in both modes.
#[test]
fn points_do_not_share_captured_variables() {
    let script = br#"
let count = 0;
let seen = [];
let rows = sweep("s", grid(#{ n: [1, 2, 3, 4, 5, 6] }), |p| {
    count += 1;
    seen.push(p.n);
    #{ count: count, seen: seen.len() }
});
check("the script's count is untouched", count == 0 && seen.len() == 0, #{ count: count });
check("every point saw its own copy", rows.all(|r| r.count == 1 && r.seen == 1));
"#;
    for args in [&[][..], &["--in-process"][..]] {
        let ran = run_files(&[("script.rhai", script)], args);
        assert_eq!(ran.code(), Some(0), "{args:?}: {}", ran.text);
    }
}

/// A point whose value cannot make a row fails alone, when it returns it (finding 22).
#[test]
fn a_bad_return_value_fails_its_point_only() {
    let script = br#"
let rows = sweep("s", grid(#{ n: [1, 2, 3, 4] }), |p| {
    if p.n == 2 { return #{ n: 5 }; }
    if p.n == 3 { return #{ ok: 1 }; }
    if p.n == 4 { return system(); }
    #{ twice: p.n * 2 }
});
check("the first point is kept", rows[0].ok && rows[0].twice == 2);
"#;
    for args in [&[][..], &["--in-process"][..]] {
        let ran = run_files(&[("script.rhai", script)], args);
        assert_eq!(ran.code(), Some(1), "{args:?}: {}", ran.text);
        let failed = ran.summary["sweeps"][0]["failed"]
            .as_array()
            .unwrap()
            .clone();
        let errors: Vec<&str> = failed
            .iter()
            .map(|p| p["error"].as_str().unwrap())
            .collect();
        assert_eq!(errors.len(), 3, "{args:?}: {errors:?}");
        assert!(
            errors[0].contains("returned a field \"n\", which is also a parameter"),
            "{}",
            errors[0]
        );
        assert!(
            errors[1].contains("returned a field \"ok\""),
            "{}",
            errors[1]
        );
        assert!(errors[2].contains("cannot be recorded"), "{}", errors[2]);
        assert_eq!(ran.summary["checks"][0]["passed"], true, "{}", ran.text);
    }
}

fn write(dir: &Path, name: &str, text: &str) {
    let path = dir.join(name);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

/// A scenario that runs the lag misbehaving as `how` asks, at its third step.
fn scenario(how: Misbehave) -> String {
    format!(
        r#"let s = system();
s.add("lag", "Misbehave.fmu");
s.set("lag.misbehave", {});
s.set("lag.misbehave_step", 3);
s.set("lag.u", 1.0);
s.stop_time = 1.0;
s.step_size = 0.1;
check_near("y(1)", s.run().final("lag.y"), {}, 1e-12);
"#,
        how as i32,
        y_at_1()
    )
}

/// In `runner test`, a scenario that crashes or hangs fails alone with its reason, and the
/// others run. The table, the JUnit XML and its summary.json say so, and so does the merge of
/// the suite run in two shards. A scenario that is gone leaves no results behind at the next
/// run.
#[test]
fn a_crashing_or_hanging_scenario_fails_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let suite = tmp.path().join("suite");
    write(&suite, "a_good.rhai", &scenario(Misbehave::Nothing));
    write(&suite, "b_abort.rhai", &scenario(Misbehave::Abort));
    write(&suite, "c_hang.rhai", &scenario(Misbehave::Hang));
    write(&suite, "d_null.rhai", &scenario(Misbehave::Null));
    write(&suite, "e_good.rhai", &scenario(Misbehave::Nothing));
    std::fs::copy(misbehave_fmu(), suite.join("Misbehave.fmu")).unwrap();
    let results = tmp.path().join("results");
    let junit = tmp.path().join("junit.xml");
    // The suite into a results folder (and its JUnit XML), with more options.
    let test_into = |results: &Path, junit: &Path, extra: &[&str]| {
        let mut cmd = runner_cmd();
        cmd.arg("test")
            .arg(&suite)
            .arg("--results")
            .arg(results)
            .arg("--junit")
            .arg(junit)
            .args(["--timeout", "5"])
            .args(extra);
        output_within(&mut cmd, LIMIT)
    };
    let test = |extra: &[&str]| test_into(&results, &junit, extra);
    let out = test(&[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(2),
        "an error in a scenario: {stdout}"
    );
    let line = |name: &str| {
        stdout
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no line for {name}: {stdout}"))
            .to_string()
    };
    assert!(line("a_good").contains("PASS"), "{stdout}");
    assert!(line("e_good").contains("PASS"), "{stdout}");
    for name in ["b_abort", "c_hang", "d_null"] {
        assert!(line(name).contains("ERROR"), "{stdout}");
    }
    assert!(
        stdout.contains("the scenario's process died: SIGABRT (signal 6)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("the scenario's process died: SIGSEGV (signal 11)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("timed out after 5 s (--timeout); its process was killed"),
        "{stdout}"
    );
    assert!(
        stdout.contains("so I loop forever"),
        "the FMU's log: {stdout}"
    );
    assert!(
        stdout.contains("5 scenarios, 2 passed, 3 failed: ERROR"),
        "{stdout}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("tests=\"7\" failures=\"0\" errors=\"3\""),
        "{xml}"
    );
    assert!(
        xml.contains("SIGABRT (signal 6)") && xml.contains("timed out after 5 s"),
        "{xml}"
    );
    // The passing scenarios' own results, and the failing ones' reasons as their
    // summaries (what a merge of test shards reads).
    let summary = |name: &str| -> Value {
        let path = results.join(name).join("summary.json");
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    assert_eq!(summary("a_good")["verdict"], "pass");
    for (name, reason) in [
        ("b_abort", "SIGABRT (signal 6)"),
        ("c_hang", "timed out after 5 s"),
        ("d_null", "SIGSEGV (signal 11)"),
    ] {
        let s = summary(name);
        assert_eq!(s["verdict"], "error", "{s}");
        assert!(s["error"].as_str().unwrap().contains(reason), "{s}");
    }
    // In two shards (a, c, e and b, d), merged: the same JUnit XML, reasons and all.
    let shards: Vec<_> = (0..2).map(|k| tmp.path().join(format!("s{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let out = test_into(
            dir,
            &dir.with_extension("xml"),
            &["--shard", &format!("{k}/2")],
        );
        assert_eq!(out.status.code(), Some(2), "{out:?}");
    }
    let merged_junit = tmp.path().join("merged.xml");
    let mut cmd = runner_cmd();
    cmd.arg("merge")
        .args(&shards)
        .arg("--results")
        .arg(tmp.path().join("merged"))
        .arg("--junit")
        .arg(&merged_junit);
    let merged = output_within(&mut cmd, LIMIT);
    assert_eq!(merged.status.code(), Some(2), "{merged:?}");
    assert_eq!(std::fs::read_to_string(&merged_junit).unwrap(), xml);

    // Without the failing ones, the suite passes, and their folders are gone.
    for name in ["b_abort", "c_hang", "d_null"] {
        std::fs::remove_file(suite.join(format!("{name}.rhai"))).unwrap();
    }
    let out = test(&[]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let mut left: Vec<String> = std::fs::read_dir(&results)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    // manifest.json: what `runner merge` reads of a suite (the scenarios, the options).
    assert_eq!(
        left,
        [".runner-results", "a_good", "e_good", "manifest.json"]
    );
}

/// A sweep of 10 000 points returns its rows: Rhai counts the fields of all its maps
/// together against the map limit (10 000 rows of 3 fields once failed after every
/// point had run).
#[test]
fn ten_thousand_points_make_rows() {
    let script = br#"
let rows = sweep("s", grid(#{ n: linspace(0.0, 1.0, 10000) }), |p| #{ twice: 2.0 * p.n });
check("every row", rows.len() == 10000 && rows.all(|r| r.ok && r.twice == 2.0 * r.n));
"#;
    let ran = run_files(&[("script.rhai", script)], &["--in-process"]);
    assert_eq!(ran.code(), Some(0), "{}", ran.text);
}

/// A sweep's rows are held by column, outside Rhai's count of map fields: 300 000
/// points of 16 fields (4.8 million, more than the 4 194 304 an array of maps may
/// hold) make rows, which the script reads, and a CSV of all of them.
#[test]
fn rows_hold_more_fields_than_an_array_of_maps() {
    // f_k = k n, written out (a loop building the map would take the most time).
    let fields: Vec<String> = (0..14).map(|k| format!("f{k}: {k}.0 * p.n")).collect();
    let script = format!(
        r#"
let rows = sweep("s", grid(#{{ n: linspace(0.0, 1.0, 300000) }}), |p| #{{ {} }});
check("every row", rows.len() == 300000 && rows[-1].f13 == 13.0 && rows[-1].ok);
check("a column", column(rows, "f2")[150000] == 2.0 * rows[150000].n);
"#,
        fields.join(", ")
    );
    let ran = run_files(&[("script.rhai", script.as_bytes())], &["--in-process"]);
    ran.assert_passed();
    let text = std::fs::read_to_string(ran.results.join("s.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 300_001);
    assert_eq!(
        lines[0],
        "f0,f1,f10,f11,f12,f13,f2,f3,f4,f5,f6,f7,f8,f9,n,ok"
    );
    // The last point, n = 1: f_k = k.
    assert_eq!(lines[300_000], "0,1,10,11,12,13,2,3,4,5,6,7,8,9,1,true");
}
