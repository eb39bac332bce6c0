//! `runner test --report FILE`: the suite as one static HTML page a person reads
//! in any browser, offline (no script, no font or style from elsewhere). It shows the
//! summary table, then each failed scenario with why. Each series that moved gets a
//! plot of the reference and this run, the tube drawn and the points outside marked.

use crate::baseline::{self, Status};
use crate::report::Verdict;
use crate::suite::{Suite, COLUMNS};

/// Plots of a changed scenario at most: its worst columns.
const PLOTS: usize = 4;

const STYLE: &str = "body{font-family:sans-serif;margin:2em;color:#222}\
table{border-collapse:collapse}td,th{padding:.25em .8em;border-bottom:1px solid #ddd;text-align:left}\
td.n{text-align:right}tr.fail td:nth-child(2),tr.error td:nth-child(2){color:#b00;font-weight:bold}\
tr.pass td:nth-child(2){color:#070}pre{background:#f6f6f6;padding:.8em;overflow-x:auto}\
section{margin-top:2.5em}figure{margin:1em 0}figcaption{font-size:.9em;color:#555}";

fn esc(text: &str) -> String {
    quick_xml::escape::escape(text).into_owned()
}

/// An id for a scenario's section from its name.
fn anchor(name: &str) -> String {
    let id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    format!("s-{id}")
}

/// The page of `suite`.
pub fn page(suite: &Suite) -> String {
    let title = format!("runner test {}", suite.dir.display());
    let mut rows = String::new();
    let mut sections = String::new();
    for (i, (name, o)) in suite.scenarios.iter().enumerate() {
        let r = &o.report;
        let line = suite.line(i);
        let verdict = line.verdict;
        let compared = suite.compared(i);
        let class = match verdict {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::Error => "error",
        };
        let cell = if verdict == Verdict::Pass {
            esc(name)
        } else {
            format!("<a href=\"#{}\">{}</a>", anchor(name), esc(name))
        };
        rows.push_str(&format!(
            "<tr class=\"{class}\"><td>{cell}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td class=\"n\">{:.2}</td></tr>\n",
            verdict.word(),
            line.checks,
            line.failed,
            line.figures,
            line.baseline,
            line.seconds
        ));
        if verdict == Verdict::Pass {
            continue;
        }
        let mut text = r.untimed_text(std::path::Path::new(name));
        text.push_str(&suite.suite_reasons(i));
        sections.push_str(&format!(
            "<section id=\"{}\"><h2>{}</h2>\n<pre>{}</pre>\n",
            anchor(name),
            esc(name),
            esc(&text)
        ));
        if let (Some(c), Some(base)) = (compared, &suite.baseline) {
            if c.status == Status::Changed {
                let reference = baseline::reference(&base.dir, name);
                for (file, column) in c.moved_series.iter().take(PLOTS) {
                    let figure = baseline::tube_plot(&o.results, r, &reference, file, column)
                        .and_then(|t| {
                            let title = format!("{name}: {file}");
                            let svg = crate::plot::tube_svg(&title, column, &t)?;
                            Ok((svg, t.outside.len(), t.run.len()))
                        });
                    sections.push_str(&match figure {
                        Ok((svg, outside, rows)) => format!(
                            "<figure>{svg}<figcaption>{} in {}: {outside} of {rows} rows outside the tube</figcaption></figure>\n",
                            esc(column),
                            esc(file)
                        ),
                        Err(e) => format!(
                            "<p>{}: {}: no plot: {}</p>\n",
                            esc(file),
                            esc(column),
                            esc(&e)
                        ),
                    });
                }
                if c.moved_series.len() > PLOTS {
                    sections.push_str(&format!(
                        "<p>{} more series moved: {}</p>\n",
                        c.moved_series.len() - PLOTS,
                        esc(&c.moved_series[PLOTS..]
                            .iter()
                            .map(|(f, col)| format!("{f}: {col}"))
                            .collect::<Vec<_>>()
                            .join(", "))
                    ));
                }
            }
        }
        sections.push_str("</section>\n");
    }
    let failing = suite.failing();
    let head: String = COLUMNS
        .iter()
        .map(|c| format!("<th>{}</th>", esc(c)))
        .collect();
    let baseline_line = suite.baseline.as_ref().map_or_else(String::new, |b| {
        format!(
            "<p>Compared with the reference results in <code>{}</code>.</p>\n",
            esc(&b.dir.display().to_string())
        )
    });
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n<p><strong>{} scenarios, {} passed, {failing} failed: {}</strong></p>\n{baseline_line}<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{rows}</tbody>\n</table>\n{sections}</body>\n</html>\n",
        suite.scenarios.len(),
        suite.scenarios.len() - failing,
        suite.verdict().word(),
        t = esc(&title),
    )
}
