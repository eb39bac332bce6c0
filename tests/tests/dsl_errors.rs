//! Every class of script error through the `runner` binary: each is reported as
//! `file:line:col: message` (with a suggestion where one is obvious), ends the run
//! with exit code 2 (an error) or 1 (a failed point), and never hangs.

use e2e::fixtures::lag_fmu;
use e2e::scenario::{run_files, run_text, Ran};

/// The run stopped with an error whose message starts with `place` and contains
/// every one of `parts`.
fn assert_error(ran: &Ran, place: &str, parts: &[&str]) {
    assert_eq!(ran.code(), Some(2), "{}", ran.text);
    assert_eq!(ran.verdict(), "error", "{}", ran.text);
    let e = local(ran, &ran.error());
    assert!(e.starts_with(place), "expected {place}: {e}");
    for p in parts {
        assert!(e.contains(p), "expected {p:?} in: {e}");
    }
    assert!(
        local(ran, &ran.text).contains(&format!("error: {place}")),
        "{}",
        ran.text
    );
}

/// `text` with the script's folder left out of its paths (the runner names the
/// script as it was given: here, an absolute path into a temporary folder).
fn local(ran: &Ran, text: &str) -> String {
    let dir = ran
        .results
        .parent()
        .expect("the results are in the script's folder");
    text.replace(&format!("{}/", dir.display()), "")
}

#[test]
fn a_misspelt_variable_gets_the_nearest_name() {
    let ran = run_text("let speed = 3.0;\nlet x = sped * 2.0;\n");
    assert_error(
        &ran,
        "script.rhai:2:9:",
        &["unknown variable \"sped\"", "did you mean \"speed\"?"],
    );
}

#[test]
fn a_misspelt_fmu_variable_gets_the_nearest_name() {
    // Reported where the typo is (set on line 3), not where the system runs.
    let ran = run_text("let s = system();\ns.add(\"e\", \"Engine\");\ns.set(\"throtle\", 0.5);\nlet r = s.run();\n");
    assert_error(
        &ran,
        "script.rhai:3:3:",
        &["no variable \"throtle\"", "did you mean \"throttle\"?"],
    );
    // The same for connect, record, at and when (each on line 3).
    for call in [
        "s.connect(\"e.torque\", \"e.thrott\");",
        "s.record([\"n\", \"torqe\"]);",
        "s.at(1.0, set(\"throtle\", 0.2));",
        "s.when(signal(\"nn\") >= 3000.0, stop());",
    ] {
        let ran = run_text(&format!(
            "let s = system();\ns.add(\"e\", \"Engine\");\n{call}\nlet r = s.run();\n"
        ));
        assert_error(
            &ran,
            "script.rhai:3:3:",
            &["has no variable", "did you mean"],
        );
    }
    // And in a result query: the recorded names.
    let ran = run_text("let s = system();\ns.add(\"e\", \"Engine\");\nlet r = s.run();\nlet v = r.final(\"torqe\");\n");
    assert_error(
        &ran,
        "script.rhai:4:11:",
        &["recorded no variable \"torqe\"", "did you mean \"torque\"?"],
    );
}

#[test]
fn a_misspelt_function_or_fmu_gets_the_nearest_name() {
    let ran = run_text("let a = linspce(0.0, 1.0, 3);\n");
    assert_error(
        &ran,
        "script.rhai:1:9:",
        &["unknown function linspce", "did you mean \"linspace\"?"],
    );
    let ran = run_text("let s = system();\ns.add(\"e\", \"Engin\");\n");
    assert_error(
        &ran,
        "script.rhai:2:3:",
        &["no FMU named \"Engin\"", "did you mean \"Engine\"?"],
    );
}

#[test]
fn a_wrong_type_names_what_the_function_takes() {
    let ran = run_text("let s = system();\ns.add(\"e\", 3);\n");
    assert_error(
        &ran,
        "script.rhai:2:3:",
        &[
            "add cannot take the arguments (System, string, i64)",
            "it takes: add(System, string, string)",
        ],
    );
    let ran = run_text("check_near(\"x\", \"one\", 1.0, 0.1);\n");
    assert_error(
        &ran,
        "script.rhai:1:1:",
        &["the actual value must be a number, not the string \"one\""],
    );
}

#[test]
fn a_syntax_error_names_its_place() {
    let ran = run_text("let x = 1;\nlet y = (x + ;\n");
    assert_error(&ran, "script.rhai:2:", &[]);
}

#[test]
fn an_endless_loop_ends_with_an_error() {
    // 10^6 operations: Rhai takes some tens of milliseconds for them.
    let ran = run_files(
        &[("script.rhai", b"let i = 0;\nloop { i += 1; }\n")],
        &["--max-operations", "1000000"],
    );
    assert_error(
        &ran,
        "script.rhai:2:",
        &[
            "did not finish within 1000000 operations",
            "--max-operations",
        ],
    );
    // With the default limit too (50 million operations: seconds, not a hang).
    let ran = run_text("while true { }\n");
    assert_error(
        &ran,
        "script.rhai:1:",
        &["did not finish within 50000000 operations"],
    );
    // Endless recursion hits the call depth.
    let ran = run_text("fn f(x) { f(x + 1) }\nf(0);\n");
    assert_error(&ran, "script.rhai:", &["nested deeper than 64 levels"]);
    // An endless loop inside a sweep point fails that point, not the run.
    let ran = run_files(
        &[("script.rhai", b"let rows = sweep(\"s\", grid(#{ n: [1, 2] }), |p| { if p.n == 2 { loop {} } p.n });\ncheck(\"first point\", rows[0].ok && rows[0].value == 1);\n")],
        &["--max-operations", "1000000"],
    );
    assert_eq!(ran.code(), Some(1), "{}", ran.text);
    let failed = &ran.summary["sweeps"][0]["failed"];
    assert_eq!(failed.as_array().unwrap().len(), 1, "{}", ran.text);
    assert!(
        failed[0]["error"]
            .as_str()
            .unwrap()
            .contains("did not finish"),
        "{}",
        ran.text
    );
}

#[test]
fn files_outside_the_allowed_folders_are_refused() {
    let secret = tempfile::Builder::new().suffix(".fmu").tempfile().unwrap();
    std::fs::write(secret.path(), "time,u\n0,1\n").unwrap();
    let outside = secret.path().display().to_string();
    // A real module outside the allowed folders (a missing file would be "no module").
    let module = tempfile::Builder::new().suffix(".rhai").tempfile().unwrap();
    std::fs::write(module.path(), "fn f() { 1 }\n").unwrap();
    let module = module.path().display().to_string();
    let cases = [
        format!("let rows = read_csv(\"{outside}\");"),
        "let rows = read_csv(\"../../../../../../etc/passwd\");".to_string(),
        format!("let s = system();\ns.add(\"e\", \"Engine\");\ns.input_csv(\"{outside}\");"),
        format!("let s = system();\ns.add(\"e\", \"{outside}\");"),
        "write_csv(\"../escape.csv\", [#{ a: 1 }]);".to_string(),
        "write_csv(\"/tmp/escape.csv\", [#{ a: 1 }]);".to_string(),
        format!("import \"{module}\" as p;"),
    ];
    for case in &cases {
        let ran = run_text(case);
        assert_eq!(ran.code(), Some(2), "{case}: {}", ran.text);
        let e = local(&ran, &ran.error());
        assert!(e.starts_with("script.rhai:"), "{case}: {e}");
        assert!(e.contains("refused"), "{case}: {e}");
    }
    // A link in the script's folder to a file outside is refused too.
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(secret.path(), dir.path().join("link.csv")).unwrap();
    std::fs::write(
        dir.path().join("script.rhai"),
        "let rows = read_csv(\"link.csv\");\n",
    )
    .unwrap();
    let ran = e2e::scenario::run_script(
        &dir.path().join("script.rhai"),
        &dir.path().join("results"),
        &[],
    );
    assert_eq!(ran.code(), Some(2), "{}", ran.text);
    assert!(ran.error().contains("refused"), "{}", ran.error());
    // Inside the folder, reading works.
    let ran = run_files(
        &[
            (
                "script.rhai",
                b"let rows = read_csv(\"data.csv\");\ncheck(\"read\", rows[0].u == 1.0);\n",
            ),
            ("data.csv", b"time,u\n0,1\n"),
        ],
        &[],
    );
    assert_eq!(ran.code(), Some(0), "{}", ran.text);
}

/// An FMU that fails in the middle of a sweep, and in the middle of its run. Lag returns
/// fmi2Error from fmi2DoStep for an input above 1e6; the input steps from 1 to the point's u
/// at t = 0.5. That point fails with the FMU's message. Every other point finishes and is
/// kept — in its record, in the rows, in the CSV.
#[test]
fn an_fmu_failing_mid_sweep_keeps_the_finished_points() {
    let lag = std::fs::read(lag_fmu()).unwrap();
    let script = br#"
let s = system();
s.add("lag", "Lag.fmu");
s.stop_time = 1.0;
s.step_size = 0.1;
let rows = sweep("lag", grid(#{ u: [1.0, 2.0, 2e6, 3.0] }), |p| {
    let with_step = s;
    with_step.input("u", [0.0, 0.45, 0.5, 1.0], [1.0, 1.0, p.u, p.u]);
    #{ y: with_step.run().final("y") }
});
// T = k = 1, y0 = 0, exact steps of a held input: y(0.5) = 1 - exp(-0.5), then
// y(1) = u + (y(0.5) - u) exp(-0.5).
for r in rows.filter(|r| r.ok) {
    let y_half = 1.0 - exp(-0.5);
    check_rel(`y at u = ${r.u}`, r.y, r.u + (y_half - r.u) * exp(-0.5), 1e-12);
}
"#;
    let ran = run_files(&[("script.rhai", script), ("Lag.fmu", &lag)], &[]);
    assert_eq!(
        ran.code(),
        Some(1),
        "a failed point fails the run: {}",
        ran.text
    );
    let sweep = &ran.summary["sweeps"][0];
    assert_eq!(sweep["points"], 4);
    let failed = sweep["failed"].as_array().unwrap();
    assert_eq!(failed.len(), 1, "{}", ran.text);
    assert_eq!(failed[0]["index"], 2);
    let error = local(&ran, failed[0]["error"].as_str().unwrap());
    assert!(
        error.starts_with("script.rhai:9:21: the run failed at t=0.5"),
        "{error}"
    );
    assert!(
        error.contains("fmi2DoStep returned fmi2Error") && error.contains("above 1e+06"),
        "{error}"
    );
    assert_eq!(
        ran.summary["checks"].as_array().unwrap().len(),
        3,
        "{}",
        ran.text
    );
    assert!(ran.summary["checks"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["passed"] == true));
    let records = e2e::shards::records(&ran.results, "lag");
    assert_eq!(records.len(), 4);
    for index in 0..4 {
        let record = &records[&index].1;
        assert_eq!(record["ok"], index != 2, "{record}");
        assert_eq!(record["index"], index);
        assert_eq!(record["id"].as_str().unwrap().len(), 12);
    }
    let rows: Vec<csv::StringRecord> = csv::Reader::from_path(ran.results.join("lag.csv"))
        .unwrap()
        .records()
        .map(Result::unwrap)
        .collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(&rows[2][2], "false", "ok of the failed point");
    assert!(rows[2][3].contains("fmi2DoStep"), "its error");
    assert!(ran.text.contains("1 failed"), "{}", ran.text);
}

#[test]
fn side_effects_inside_sweep_points_are_refused() {
    let ran = run_text(
        "let rows = sweep(\"s\", grid(#{ n: [1] }), |p| { check(\"inside\", true); p.n });\n",
    );
    assert_eq!(ran.code(), Some(1), "{}", ran.text);
    let e = ran.summary["sweeps"][0]["failed"][0]["error"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        e.contains("check() cannot be called inside a sweep function"),
        "{e}"
    );
}

#[test]
fn errors_in_modules_name_the_module_file() {
    let ran = run_files(
        &[
            (
                "case/script.rhai",
                b"import \"geo\" as g;\nlet x = g::f(1.0);\n",
            ),
            ("lib/geo.rhai", b"fn f(x) {\n    x + undefined_thing\n}\n"),
            // The project's root: the library search stops there.
            (".git", b""),
        ],
        &[],
    );
    assert_eq!(ran.code(), Some(2), "{}", ran.text);
    let e = local(&ran, &ran.error());
    assert!(
        e.contains("lib/geo.rhai:2:9: unknown variable \"undefined_thing\""),
        "{e}"
    );
    assert!(
        e.contains("script.rhai:1:8: in the module imported here"),
        "{e}"
    );
}

/// A module that imports itself, directly or through another, is an error naming the
/// chain (not a stack overflow that loses every result).
#[test]
fn import_cycles_are_refused() {
    let ran = run_files(
        &[
            ("script.rhai", b"import \"a\" as a;\n"),
            ("a.rhai", b"import \"a\" as me;\nfn f() { 1 }\n"),
        ],
        &[],
    );
    assert_eq!(ran.code(), Some(2), "{}", ran.text);
    let e = local(&ran, &ran.error());
    assert!(
        e.contains("import cycle: script.rhai → a.rhai → a.rhai"),
        "{e}"
    );
    let ran = run_files(
        &[
            ("script.rhai", b"import \"a\" as a;\n"),
            ("a.rhai", b"import \"b\" as b;\n"),
            ("b.rhai", b"import \"a\" as a;\n"),
        ],
        &[],
    );
    assert_eq!(ran.code(), Some(2), "{}", ran.text);
    let e = local(&ran, &ran.error());
    assert!(
        e.contains("import cycle: script.rhai → a.rhai → b.rhai → a.rhai"),
        "{e}"
    );
}

/// A condition grown in a loop is refused where it grows, in a sweep point too, without
/// overflowing the stack. The operation limit does not count the work native code does
/// on it.
#[test]
fn conditions_grown_without_bound_are_refused() {
    let ran = run_text("let e = signal(\"n\");\nfor i in 0..15000 { e = -e; }\n");
    assert_error(&ran, "script.rhai:2:", &["more than 32 levels deep"]);
    let ran = run_text("let e = signal(\"n\");\nfor i in 0..20000 { e = e + 1; }\n");
    assert_error(&ran, "script.rhai:2:", &["more than 32 levels deep"]);
    let ran =
        run_text("let c = signal(\"n\") > 1;\nfor i in 0..100 { c = c & (signal(\"n\") > i); }\n");
    assert_error(&ran, "script.rhai:2:", &["more than 16 comparisons"]);
    let ran = run_text("let rows = sweep(\"s\", grid(#{ k: [1, 2] }), |p| { let e = signal(\"n\"); for i in 0..15000 { e = -e; } p.k });\n");
    assert_eq!(ran.code(), Some(1), "{}", ran.text);
    let failed = ran.summary["sweeps"][0]["failed"].as_array().unwrap();
    assert_eq!(failed.len(), 2, "{}", ran.text);
    assert!(failed[0]["error"].as_str().unwrap().contains("levels deep"));
}

/// A run that would keep more numbers than a run may is refused before it starts,
/// naming the run and the limit.
#[test]
fn runs_too_large_for_memory_are_refused() {
    let ran = run_text("let s = system();\ns.add(\"e\", \"Engine\");\ns.stop_time = 1e9;\ns.step_size = 1e-3;\nlet r = s.run();\n");
    assert_error(
        &ran,
        "script.rhai:5:11:",
        &[
            "the run of e (Engine.fmu) would record",
            "more than the 33554432 numbers",
        ],
    );
}

/// Plots whose axes cannot be drawn are refused rather than hanging the plot.
#[test]
fn plots_with_axes_that_cannot_be_drawn_are_refused() {
    let ran = run_text("let p = plot(\"h\", \"wide\");\np.hline(\"h\", 1e308);\np.hline(\"g\", -1e308);\np.save();\n");
    assert_error(
        &ran,
        "script.rhai:4:3:",
        &["plot h: the y axis would go from -1e308 to 1e308"],
    );
    let ran = run_text("let p = plot(\"c\", \"wide\");\np.cells(\"c\", [0.0, 1e308], [0.0, 1.0], [[1.0, 1.0], [1.0, 1.0]]);\np.save();\n");
    assert_error(
        &ran,
        "script.rhai:3:3:",
        &["plot c: the x axis would go from"],
    );
}

#[test]
fn names_are_claimed_once() {
    let ran = run_text("check(\"a\", true);\ncheck(\"a\", true);\n");
    assert_eq!(ran.code(), Some(2), "{}", ran.text);
    let e = local(&ran, &ran.error());
    assert!(
        e.starts_with("script.rhai:2:1:") && e.contains("already made"),
        "{e}"
    );
}

#[test]
fn oversized_strings_and_arrays_are_errors() {
    // Doubling a string past 1 MiB, growing an array past 2^22 items.
    let ran = run_text("let s = \"x\";\nloop { s += s; }\n");
    assert_error(&ran, "script.rhai:2:", &["larger than a script may make"]);
    let ran = run_text("let a = [1];\nloop { a += a; }\n");
    assert_error(&ran, "script.rhai:2:", &["larger than a script may make"]);
}

/// The progress bar is drawn on a terminal only: through a pipe, stderr has none; in
/// a pseudo-terminal (util-linux `script`), it shows.
#[test]
fn the_progress_bar_is_for_terminals() {
    let script = b"let rows = sweep(\"bar\", grid(#{ n: linspace(0.0, 1.0, 200) }), |p| { let x = 0; for i in 0..2000 { x += i; } x });\n";
    let piped = run_files(&[("script.rhai", script)], &[]);
    assert_eq!(piped.code(), Some(0), "{}", piped.text);
    assert!(
        !String::from_utf8_lossy(&piped.output.stderr).contains("sweep bar ["),
        "{}",
        piped.text
    );

    let dir = piped.results.parent().unwrap();
    let command = format!(
        "{} run {} --results {}",
        e2e::fixtures::runner_exe().display(),
        dir.join("script.rhai").display(),
        dir.join("tty-results").display()
    );
    let out = std::process::Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .output()
        .expect("util-linux script");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("sweep bar ["),
        "no progress bar on a terminal:\n{text}"
    );
}
