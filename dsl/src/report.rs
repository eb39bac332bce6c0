//! What a script run found: its checks (each with its values) and the figures it
//! reported, its sweeps (with every failed point) and boundary searches, the files it
//! wrote, and the error that ended it early, if any. The verdict follows from them.
//! [`Report::summary`] is `summary.json`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    pub name: String,
    pub passed: bool,
    /// The values the check compared, by name.
    pub values: Map<String, Value>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    pub name: String,
    /// A number, or null when the script had none to report (then the figure fails the
    /// run: see [`Report::verdict`]).
    pub value: Value,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// A sweep point that failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedPoint {
    pub index: usize,
    pub id: String,
    pub point: Value,
    pub error: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSummary {
    pub name: String,
    pub points: usize,
    pub failed: Vec<FailedPoint>,
    /// Wall time of the whole sweep: in `timing.json`, not in `summary.json`, which is
    /// the same on every run of the same script (and for merged shards).
    #[serde(skip)]
    pub seconds: f64,
    /// Where its per-point records are (relative to the results folder).
    pub records: String,
    /// The result table (relative to the results folder).
    pub csv: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundarySummary {
    pub name: String,
    /// The end of the final interval on the side where the check holds.
    pub value: f64,
    pub low: f64,
    pub high: f64,
    pub tolerance: f64,
    /// The check holds above the boundary (else below it).
    pub holds_above: bool,
    /// Every evaluation, in order: (parameter, the check held).
    pub evaluations: Vec<(f64, bool)>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Every check passed, every figure has a value, every sweep point ran.
    Pass,
    /// The script ran to its end, but a check failed, a figure has no value or a sweep
    /// point failed.
    Fail,
    /// The script stopped with an error.
    Error,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Pass => "PASS",
            Verdict::Fail => "FAIL",
            Verdict::Error => "ERROR",
        }
    }
}

/// The relative tolerance of a comparison where the script states none.
pub const REL: f64 = 1e-6;
/// The absolute tolerance of a comparison where the script states none.
pub const ABS: f64 = 1e-9;
/// How one result is compared with its reference (`baseline`): a script's
/// `regress(name, #{ … })`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    /// A file the script wrote, or a figure's name.
    pub name: String,
    pub rel: f64,
    pub abs: f64,
    /// The tube's half-width in time, in seconds (series); none: the reference's largest step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Compare only these columns (empty: every column).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub columns: Vec<String>,
    /// Leave this result out of the comparison (and of the baseline).
    #[serde(skip_serializing_if = "std::ops::Not::not", default)]
    pub skip: bool,
}

impl Tolerance {
    pub fn default_for(name: &str) -> Tolerance {
        Tolerance {
            name: name.to_string(),
            rel: REL,
            abs: ABS,
            time: None,
            columns: Vec::new(),
            skip: false,
        }
    }
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    pub checks: Vec<Check>,
    pub figures: Vec<Figure>,
    pub sweeps: Vec<SweepSummary>,
    pub boundaries: Vec<BoundarySummary>,
    /// Files written, relative to the results folder, in order.
    pub files: Vec<String>,
    /// Notes for the user (an algebraic loop, a run that ended early).
    pub notes: Vec<String>,
    /// How the script asks its results to be compared with their references.
    pub regress: Vec<Tolerance>,
    pub error: Option<String>,
    /// Wall time of the script run.
    pub seconds: f64,
}

impl Report {
    pub fn verdict(&self) -> Verdict {
        if self.error.is_some() {
            Verdict::Error
        } else if self.checks.iter().all(|c| c.passed)
            && self.figures.iter().all(|f| !f.value.is_null())
            && self.sweeps.iter().all(|s| s.failed.is_empty())
        {
            Verdict::Pass
        } else {
            Verdict::Fail
        }
    }

    pub fn failed_checks(&self) -> usize {
        self.checks.iter().filter(|c| !c.passed).count()
    }

    pub fn failed_points(&self) -> usize {
        self.sweeps.iter().map(|s| s.failed.len()).sum()
    }

    /// The report of the `summary.json` at `path` (what `runner test` reads of each
    /// scenario's process, and a merge of test shards of each scenario).
    pub fn read(path: &Path) -> Result<Report, SummaryError> {
        Report::read_unnamed(path).map_err(|error| SummaryError::In {
            path: path.to_path_buf(),
            error: Box::new(error),
        })
    }

    /// [`Report::read`] with an error that does not name the file (a scenario's
    /// reason in `runner test`, which is the same wherever its results folder is).
    pub fn read_unnamed(path: &Path) -> Result<Report, SummaryError> {
        let text = std::fs::read(path)?;
        let v: Value = serde_json::from_slice(&text)?;
        Report::from_summary(&v)
    }

    /// The report that a `summary.json` ([`Report::summary`]) holds (without wall
    /// times: they are in `timing.json`).
    pub fn from_summary(summary: &Value) -> Result<Report, SummaryError> {
        fn field<T: serde::de::DeserializeOwned + Default>(
            summary: &Value,
            name: &'static str,
        ) -> Result<T, SummaryError> {
            match summary.get(name) {
                None | Some(Value::Null) => Ok(T::default()),
                Some(v) => serde_json::from_value(v.clone())
                    .map_err(|error| SummaryError::Field { name, error }),
            }
        }
        Ok(Report {
            checks: field(summary, "checks")?,
            figures: field(summary, "figures")?,
            sweeps: field(summary, "sweeps")?,
            boundaries: field(summary, "boundaries")?,
            files: field(summary, "files")?,
            notes: field(summary, "notes")?,
            regress: field(summary, "regress")?,
            error: field(summary, "error")?,
            // Not in summary.json, which is the same on every run: in timing.json.
            seconds: 0.0,
        })
    }

    /// `summary.json`: the script, the verdict, every check, figure, sweep, boundary
    /// search and file, and the error. No wall time and no path but the script's as
    /// it was named: the same script gives the same bytes on every machine, run whole
    /// or merged from shards (the times are in [`Report::timing`]).
    pub fn summary(&self, script: &Path) -> Value {
        serde_json::json!({
            "script": script.display().to_string(),
            "verdict": self.verdict(),
            "checks": self.checks,
            "figures": self.figures,
            "sweeps": self.sweeps,
            "boundaries": self.boundaries,
            "files": self.files,
            "notes": self.notes,
            "regress": self.regress,
            "error": self.error,
        })
    }

    /// `timing.json`: the wall time of the run and of each sweep.
    pub fn timing(&self) -> Value {
        let sweeps: Map<String, Value> = self
            .sweeps
            .iter()
            .map(|s| (s.name.clone(), s.seconds.into()))
            .collect();
        serde_json::json!({ "seconds": self.seconds, "sweeps": sweeps })
    }
}

/// A `summary.json` that cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    #[error("{0}")]
    Read(#[from] std::io::Error),
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    #[error("summary.json: \"{name}\": {error}")]
    Field {
        name: &'static str,
        error: serde_json::Error,
    },
    /// One of the others, naming the file.
    #[error("{}: {error}", path.display())]
    In {
        path: PathBuf,
        error: Box<SummaryError>,
    },
}

/// How the temporary files of [`write_atomic`] begin.
pub const PARTIAL_PREFIX: &str = ".partial-";

/// Writes `text` to `path` through a temporary file in the same folder and a rename,
/// so that a reader never sees half of it.
pub fn write_atomic(path: &Path, text: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(PARTIAL_PREFIX)
        .tempfile_in(dir)?;
    tmp.write_all(text)?;
    tmp.as_file().sync_data()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// `path` relative to `base` when it lies inside, else as it is.
pub fn relative(path: &Path, base: &Path) -> PathBuf {
    path.strip_prefix(base)
        .map(Path::to_path_buf)
        .unwrap_or_else(|_| path.to_path_buf())
}

/// A JSON value for the terminal: numbers to 6 significant digits.
pub fn show_value(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => format_g(x),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Null => "none".to_string(),
        other => other.to_string(),
    }
}

impl Report {
    /// The checks, figures, sweeps, boundary searches, notes, files and the verdict,
    /// as `runner run` prints them.
    pub fn text(&self, results: &Path) -> String {
        self.text_with(results, true)
    }

    /// [`Report::text`] without wall times, for files that must be the same on every
    /// run (JUnit XML).
    pub fn untimed_text(&self, results: &Path) -> String {
        self.text_with(results, false)
    }

    fn text_with(&self, results: &Path, timed: bool) -> String {
        let mut out = String::new();
        let mut line = |s: String| {
            out.push_str(&s);
            out.push('\n');
        };
        if !self.checks.is_empty() {
            line("checks".into());
            let width = self
                .checks
                .iter()
                .map(|c| c.name.chars().count())
                .max()
                .unwrap_or(0);
            for c in &self.checks {
                let values: Vec<String> = c
                    .values
                    .iter()
                    .map(|(k, v)| format!("{k}={}", show_value(v)))
                    .collect();
                line(format!(
                    "  {}  {:<width$}  {}",
                    if c.passed { "pass" } else { "FAIL" },
                    c.name,
                    values.join(", ")
                ));
            }
        }
        if !self.figures.is_empty() {
            line("figures".into());
            for f in &self.figures {
                let unit = f
                    .unit
                    .as_deref()
                    .map(|u| format!(" {u}"))
                    .unwrap_or_default();
                let missing = if f.value.is_null() {
                    "  (no value: FAIL)"
                } else {
                    ""
                };
                line(format!(
                    "  {} = {}{unit}{missing}",
                    f.name,
                    show_value(&f.value)
                ));
            }
        }
        for s in &self.sweeps {
            let time = if timed {
                format!(" in {:.2} s", s.seconds)
            } else {
                String::new()
            };
            line(format!(
                "sweep {}: {} points{time}, {} failed (records in {}, table {})",
                s.name,
                s.points,
                s.failed.len(),
                s.records,
                s.csv
            ));
            // The first few: a sweep whose every point fails usually fails for one reason.
            const SHOWN: usize = 5;
            for p in s.failed.iter().take(SHOWN) {
                line(format!(
                    "  point {} {}: {}",
                    p.index,
                    p.point,
                    p.error.replace('\n', "\n    ")
                ));
            }
            if s.failed.len() > SHOWN {
                line(format!(
                    "  and {} more failed points (all in summary.json and {}/)",
                    s.failed.len() - SHOWN,
                    s.records
                ));
            }
        }
        for b in &self.boundaries {
            line(format!(
                "boundary {}: {} (the check holds {} it; final interval [{}, {}], {} evaluations)",
                b.name,
                format_g(b.value),
                if b.holds_above { "above" } else { "below" },
                format_g(b.low),
                format_g(b.high),
                b.evaluations.len()
            ));
        }
        for n in &self.notes {
            line(format!("note: {n}"));
        }
        line(format!("results in {}", results.display()));
        for f in &self.files {
            line(format!("  {}", results.join(f).display()));
        }
        if let Some(e) = &self.error {
            line(format!("error: {e}"));
        }
        let failed = self.failed_checks();
        line(format!(
            "verdict: {} ({} checks, {failed} failed; {} figures; {} failed sweep points)",
            self.verdict().word(),
            self.checks.len(),
            self.figures.len(),
            self.failed_points()
        ));
        out
    }
}

/// Like C's `%g` with 6 digits.
pub fn format_g(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let exp = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&exp) {
        let text = format!("{x:.5e}");
        return match text.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => text,
        };
    }
    let decimals = (5 - exp).max(0) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_format() {
        assert_eq!(format_g(61234.5678), "61234.6");
        assert_eq!(format_g(0.000123456), "0.000123456");
        assert_eq!(format_g(2.0), "2");
        assert_eq!(format_g(-3.25), "-3.25");
        assert_eq!(format_g(1.5e7), "1.5e7");
        assert_eq!(format_g(1e-9), "1e-9");
    }

    #[test]
    fn verdicts() {
        let mut r = Report::default();
        assert_eq!(r.verdict(), Verdict::Pass);
        r.figures.push(Figure {
            name: "x".into(),
            value: Value::Null,
            unit: None,
        });
        assert_eq!(r.verdict(), Verdict::Fail, "a figure without a value");
        r.figures.clear();
        r.checks.push(Check {
            name: "c".into(),
            passed: false,
            values: Map::new(),
        });
        assert_eq!(r.verdict(), Verdict::Fail);
        r.error = Some("boom".into());
        assert_eq!(r.verdict(), Verdict::Error);
        let s = r.summary(Path::new("a.rhai"));
        assert_eq!(s["verdict"], "error");
        assert_eq!(s["checks"][0]["passed"], false);
        // What runner test reads back from a scenario's process.
        assert_eq!(Report::from_summary(&s).unwrap(), r);
    }

    #[test]
    fn atomic_writes_replace_whole_files() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }
}
