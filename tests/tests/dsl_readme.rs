//! `dsl/README.md` documents every script function with a runnable example. Each example
//! runs through the `runner` binary and passes. Every example makes its own checks against
//! values worked out independently: closed forms, the paper's formulas, other runs. The few
//! that only produce output (a figure, a table or a plot) have that output checked here.
//! Every function the engine registers has its section.

use e2e::scenario::run_text;
use e2e::workspace_root;

/// (heading, code) of every ```rhai block, with the nearest heading above it.
fn examples() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(workspace_root().join("dsl/README.md")).unwrap();
    let mut out = Vec::new();
    let mut heading = String::new();
    let mut code: Option<String> = None;
    for line in text.lines() {
        match &mut code {
            Some(c) if line.trim_start() == "```" => {
                out.push((heading.clone(), std::mem::take(c)));
                code = None;
            }
            Some(c) => {
                c.push_str(line);
                c.push('\n');
            }
            None if line.starts_with("```rhai") => code = Some(String::new()),
            None if line.starts_with('#') => {
                heading = line.trim_start_matches('#').trim().to_string()
            }
            None => {}
        }
    }
    out
}

/// The examples that make no check of their own (what they show is output: a figure, a
/// table, a plot) are checked here on that output. Any other example without a check is a
/// failure, since it would prove only that it did not error.
fn output_of(heading: &str, ran: &e2e::scenario::Ran) -> Result<(), String> {
    let svg = |name: &str, labels: &[&str]| -> Result<(), String> {
        let text = std::fs::read_to_string(ran.results.join(format!("{name}.svg")))
            .map_err(|e| format!("{name}.svg: {e}"))?;
        let png = ran.results.join(format!("{name}.png"));
        if !png.is_file() {
            return Err(format!("no {}", png.display()));
        }
        match labels.iter().find(|l| !text.contains(*l)) {
            Some(l) => Err(format!("{name}.svg has no label {l:?}")),
            None => Ok(()),
        }
    };
    if heading.starts_with("`report(") {
        // x_1o = (v_1² − v_2²) / (2 g (φ + f)), worked out here: 8.7096... m.
        let expected = (25.0f64 * 25.0 - 22.2 * 22.2) / (2.0 * 9.81 * 0.768);
        let figure = &ran.summary["figures"][0];
        return if figure["name"] == "x_1o"
            && figure["unit"] == "m"
            && figure["value"].as_f64() == Some(expected)
        {
            Ok(())
        } else {
            Err(format!("figure {figure}, expected x_1o = {expected} m"))
        };
    }
    if heading.starts_with("`table(") {
        let lines: Vec<&str> = ran.text.lines().collect();
        let row = |cells: &[&str]| {
            lines.iter().any(|l| {
                let words: Vec<&str> = l
                    .split(|c: char| c.is_whitespace() || c == '|')
                    .filter(|w| !w.is_empty())
                    .collect();
                words == cells
            })
        };
        return if row(&["gear", "margin"]) && row(&["3", "1.25"]) && row(&["4", "-0.5"]) {
            Ok(())
        } else {
            Err(format!(
                "the table's rows are not in the output:\n{}",
                ran.text
            ))
        };
    }
    if heading.starts_with("`p.line(") {
        return svg("series", &["a line and points", "model", "measured"]);
    }
    if heading.starts_with("`p.hline(") {
        return svg(
            "limits",
            &["reference lines", "safe above", "t_b", "margin"],
        );
    }
    if heading.starts_with("`p.cells(") {
        return svg("map", &["margin over x and y", "margin"]);
    }
    Err("the example makes no check".into())
}

#[test]
fn every_example_runs_and_passes() {
    let examples = examples();
    assert!(examples.len() >= 40, "{} examples", examples.len());
    let mut failed = Vec::new();
    for (heading, code) in &examples {
        let ran = run_text(code);
        if ran.code() != Some(0) || ran.verdict() != "pass" {
            failed.push(format!("{heading}:\n{code}\n{}", ran.text));
            continue;
        }
        let checks = ran.summary["checks"].as_array().map_or(0, Vec::len);
        if checks == 0 {
            if let Err(why) = output_of(heading, &ran) {
                failed.push(format!("{heading}:\n{code}\n{why}"));
            }
        }
    }
    assert!(
        failed.is_empty(),
        "{} examples failed:\n{}",
        failed.len(),
        failed.join("\n---\n")
    );
}

#[test]
fn every_function_has_a_section() {
    let text = std::fs::read_to_string(workspace_root().join("dsl/README.md")).unwrap();
    let headings: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.starts_with("####"))
        .map(|l| {
            l.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .collect()
        })
        .collect();
    let names = dsl::function_names();
    assert!(names.len() >= 50, "{names:?}");
    let missing: Vec<&String> = names
        .iter()
        .filter(|n| !headings.iter().any(|words| words.contains(&n.as_str())))
        .collect();
    assert!(
        missing.is_empty(),
        "functions without a section in dsl/README.md: {missing:?}"
    );
}
