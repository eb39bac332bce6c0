//! Reference results: what each scenario reports and writes, stored under a baseline
//! folder and compared with today's run, so that a changed model shows even where
//! every check still holds. `BASE/<scenario>/figures.json` holds the scenario's
//! figures and boundary searches; its CSV files lie beside it at the paths the
//! scenario wrote them. `runner test --bless` writes them anew (text with stable
//! formatting, no wall times or paths: a change is reviewed with `git diff`).
//!
//! How results are compared, unless the script says otherwise (`regress`):
//!
//! - figures, boundaries and table cells: `|x − ref| ≤ abs + rel·|ref|`, with
//!   [`REL`] and [`ABS`]: rounding and another platform's libm pass, a model change
//!   does not;
//! - a CSV file whose first column is `time`, a series: a tube after csv-compare's.
//!   Each of today's values must lie within the reference's range over
//!   `[t − δt, t + δt]`, widened by `δy = abs + rel·size`. The size is the larger of
//!   the reference column's range and its largest magnitude; `δt` is the reference's
//!   largest time step. So an event a step earlier or later passes where the curve is
//!   otherwise the same;
//! - a file gone or new, a column added or removed, rows missing, NaN against a
//!   number: each is named, never ignored.
//!
//! The check values are not stored: each check judges its own.

use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use crate::errors::FileError;
use crate::report::Report;
pub use crate::report::{Tolerance, ABS, REL};

/// Where a suite keeps its references unless told otherwise: `DIR/baseline`.
pub const BASELINE_DIR: &str = "baseline";

/// What `runner test` does with reference results (kept in a test shard's manifest,
/// so that a merge does as the shards did).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BaselineUse {
    /// Compare with the references under this folder.
    Compare(PathBuf),
    /// Write each passing scenario's results as its reference under this folder.
    Bless(PathBuf),
    /// Neither.
    Off,
}

impl BaselineUse {
    /// From `runner test`'s options: `--baseline BASE`, `--bless`, `--no-baseline`;
    /// by default the suite's own `DIR/baseline` where it exists.
    pub fn of(dir: &Path, base: Option<PathBuf>, bless: bool, off: bool) -> BaselineUse {
        let given = base.is_some();
        let base = base.unwrap_or_else(|| dir.join(BASELINE_DIR));
        if bless {
            BaselineUse::Bless(base)
        } else if off || !(given || base.is_dir()) {
            BaselineUse::Off
        } else {
            BaselineUse::Compare(base)
        }
    }
}

/// The file of a scenario's figures in its baseline folder.
pub const FIGURES: &str = "figures.json";
/// How many deviations a changed scenario lists.
pub const WORST: usize = 5;

/// One number outside its tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Deviation {
    /// The file (or `figures`).
    pub file: String,
    pub column: String,
    /// Where: `t=…` in a series, `row N` in a table, empty for a figure.
    pub at: String,
    pub value: f64,
    pub reference: f64,
    /// The allowed distance (the tube's δy, or abs + rel·|ref|).
    pub width: f64,
    /// How far outside, in widths (infinite for NaN against a number).
    pub excess: f64,
}

impl Deviation {
    /// A deviation whose file, column and place the caller fills in.
    fn unplaced(value: f64, reference: f64, width: f64, excess: f64) -> Deviation {
        Deviation {
            file: String::new(),
            column: String::new(),
            at: String::new(),
            value,
            reference,
            width,
            excess,
        }
    }
}

impl std::fmt::Display for Deviation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = if self.at.is_empty() {
            String::new()
        } else {
            format!(" at {}", self.at)
        };
        write!(
            f,
            "{}: {}{at}: {} against the reference {} (allowed ±{:.3e}, {:.3e} times that outside)",
            self.file, self.column, self.value, self.reference, self.width, self.excess
        )
    }
}

/// What became of a scenario against its reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Every result within its tolerance.
    Pass,
    /// A result moved, or a file or column came or went.
    Changed,
    /// No reference for this scenario yet.
    New,
    /// A reference is there, but the run is missing: the scenario stopped with an
    /// error before writing what it holds.
    Missing,
    /// `--bless` wrote its reference.
    Blessed,
    /// `--bless` left its reference as it was: the scenario failed or stopped, so
    /// there is nothing to accept.
    NotBlessed,
}

impl Status {
    pub fn word(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Changed => "changed",
            Status::New => "new",
            Status::Missing => "missing",
            Status::Blessed => "blessed",
            Status::NotBlessed => "kept",
        }
    }

    /// Whether this fails the scenario.
    pub fn fails(self) -> bool {
        !matches!(self, Status::Pass | Status::Blessed)
    }
}

/// A scenario compared with its reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Compared {
    pub status: Status,
    /// How many numbers were compared.
    pub numbers: usize,
    /// Files gone or new, columns added or removed, rows missing, by name.
    pub problems: Vec<String>,
    /// The numbers outside their tolerance, worst first ([`WORST`] of them).
    pub deviations: Vec<Deviation>,
    /// How many numbers were outside in all.
    pub outside: usize,
    /// The tubes of the series compared: file, δt and the relative δy.
    pub tubes: Vec<String>,
    /// Every series column with a value outside its tube: (file, column), in order.
    pub moved_series: Vec<(String, String)>,
}

impl Compared {
    /// A scenario with nothing compared.
    pub fn of(status: Status) -> Compared {
        Compared {
            status,
            numbers: 0,
            problems: Vec::new(),
            deviations: Vec::new(),
            outside: 0,
            tubes: Vec::new(),
            moved_series: Vec::new(),
        }
    }

    /// What a person reads of it: the problems, the worst deviations, the tubes.
    pub fn text(&self) -> String {
        let mut out = String::new();
        for p in &self.problems {
            out.push_str(&format!("  baseline: {p}\n"));
        }
        if self.outside > 0 {
            out.push_str(&format!(
                "  baseline: {} of {} numbers outside their tolerance; the worst:\n",
                self.outside, self.numbers
            ));
            for d in &self.deviations {
                out.push_str(&format!("    {d}\n"));
            }
        }
        if self.status.fails() && !self.tubes.is_empty() {
            out.push_str(&format!("  baseline tubes: {}\n", self.tubes.join("; ")));
        }
        out
    }
}

/// The results a scenario's reference holds: the CSV files it wrote (less those its
/// script skips) and its figures.
fn compared_files(report: &Report) -> Vec<String> {
    let mut files: Vec<String> = report
        .files
        .iter()
        .filter(|f| f.ends_with(".csv"))
        .filter(|f| !tolerance(report, f).skip)
        .cloned()
        .collect();
    files.sort();
    files.dedup();
    files
}

/// How the script asks `name` (a file or a figure) to be compared.
pub fn tolerance(report: &Report, name: &str) -> Tolerance {
    report
        .regress
        .iter()
        .find(|t| t.name == name)
        .cloned()
        .unwrap_or_else(|| Tolerance::default_for(name))
}

/// `figures.json`: the figures (less those skipped) and the boundary searches.
fn figures_json(report: &Report) -> Value {
    let figures: Map<String, Value> = report
        .figures
        .iter()
        .filter(|f| !tolerance(report, &f.name).skip)
        .map(|f| (f.name.clone(), f.value.clone()))
        .collect();
    let boundaries: Map<String, Value> = report
        .boundaries
        .iter()
        .map(|b| {
            let v = serde_json::json!({ "value": b.value, "low": b.low, "high": b.high });
            (b.name.clone(), v)
        })
        .collect();
    serde_json::json!({ "figures": figures, "boundaries": boundaries })
}

/// Why a scenario's reference could not be written.
#[derive(Debug, thiserror::Error)]
pub enum BlessError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{}: not a reference folder (it holds no {FIGURES}); --bless writes only where it wrote before or nothing is", .0.display())]
    NotReference(PathBuf),
}

/// Writes the reference of the scenario whose results are in `results` into
/// `reference` (emptied first, so that a file it no longer writes goes).
pub fn bless(results: &Path, report: &Report, reference: &Path) -> Result<(), BlessError> {
    // Only a reference is emptied: a folder without its figures.json is not ours.
    if reference.exists() && !reference.join(FIGURES).is_file() {
        return Err(BlessError::NotReference(reference.to_path_buf()));
    }
    match std::fs::remove_dir_all(reference) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(FileError::io("empty the reference folder", reference)(e).into())
        }
        _ => {}
    }
    std::fs::create_dir_all(reference).map_err(FileError::io("create the folder", reference))?;
    let figures = reference.join(FIGURES);
    let mut text = serde_json::to_string_pretty(&figures_json(report))
        .map_err(FileError::unwritable(&figures))?;
    text.push('\n');
    std::fs::write(&figures, text).map_err(FileError::io("write", &figures))?;
    for file in compared_files(report) {
        let (from, to) = (results.join(&file), reference.join(&file));
        if let Some(dir) = to.parent() {
            std::fs::create_dir_all(dir).map_err(FileError::io("create the folder", dir))?;
        }
        std::fs::copy(&from, &to)
            .map_err(FileError::io("copy a result into the reference", &from))?;
    }
    Ok(())
}

/// Compares the results in `results` with the reference in `reference`.
pub fn compare(results: &Path, report: &Report, reference: &Path) -> Compared {
    if !reference.join(FIGURES).is_file() {
        return Compared::of(Status::New);
    }
    if report.error.is_some() {
        return Compared::of(Status::Missing);
    }
    let mut c = Compared::of(Status::Pass);
    let mut found = Vec::new();
    match read_json(&reference.join(FIGURES)) {
        Ok(stored) => {
            let now = figures_json(report);
            for part in ["figures", "boundaries"] {
                compare_map(report, part, &stored[part], &now[part], &mut c, &mut found);
            }
        }
        Err(e) => c.problems.push(e),
    }
    let files = compared_files(report);
    for file in &files {
        let (now, then) = (results.join(file), reference.join(file));
        if !then.is_file() {
            c.problems
                .push(format!("{file}: new, not in the reference"));
            continue;
        }
        match (read_table(&now), read_table(&then)) {
            (Ok(now), Ok(then)) => compare_tables(
                file,
                &tolerance(report, file),
                &now,
                &then,
                &mut c,
                &mut found,
            ),
            (Err(e), _) | (_, Err(e)) => c.problems.push(format!("{file}: {e}")),
        }
    }
    for file in stored_files(reference) {
        if files.contains(&file) {
            continue;
        }
        if tolerance(report, &file).skip {
            c.problems.push(format!(
                "{file}: skipped by regress(), but still in the reference (--bless drops it)"
            ));
        } else {
            c.problems
                .push(format!("{file}: in the reference, not written by this run"));
        }
    }
    // A regress() that names nothing this run wrote or reported is a typo.
    for t in &report.regress {
        let known =
            report.files.contains(&t.name) || report.figures.iter().any(|f| f.name == t.name);
        if !known {
            c.problems.push(format!(
                "regress(\"{}\"): this run wrote no such file and reported no such figure",
                t.name
            ));
        }
    }
    for d in found.iter().filter(|d| d.at.starts_with("t=")) {
        let key = (d.file.clone(), d.column.clone());
        if !c.moved_series.contains(&key) {
            c.moved_series.push(key);
        }
    }
    found.sort_by(|a: &Deviation, b| b.excess.total_cmp(&a.excess));
    c.outside = found.len();
    found.truncate(WORST);
    c.deviations = found;
    if !c.problems.is_empty() || c.outside > 0 {
        c.status = Status::Changed;
    }
    c
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_slice(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The CSV files under a reference folder, by their path inside it.
fn stored_files(reference: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else if path.extension().is_some_and(|e| e == "csv") {
                if let Ok(rel) = path.strip_prefix(root) {
                    let parts: Vec<_> = rel
                        .components()
                        .map(|c| c.as_os_str().to_string_lossy())
                        .collect();
                    out.push(parts.join("/"));
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(reference, reference, &mut out);
    out.sort();
    out
}

/// Figures or boundaries, by name: each number within its tolerance, anything else
/// equal, and every name in both.
fn compare_map(
    report: &Report,
    part: &str,
    stored: &Value,
    now: &Value,
    c: &mut Compared,
    found: &mut Vec<Deviation>,
) {
    let empty = Map::new();
    let (stored, now) = (
        stored.as_object().unwrap_or(&empty),
        now.as_object().unwrap_or(&empty),
    );
    for (name, then) in stored {
        let Some(value) = now.get(name) else {
            let why = if tolerance(report, name).skip {
                "skipped by regress(), but still in the reference (--bless drops it)"
            } else {
                "in the reference, not reported by this run"
            };
            c.problems.push(format!("{part}: \"{name}\" is {why}"));
            continue;
        };
        let tol = tolerance(report, name);
        compare_value(part, name, &tol, value, then, c, found);
    }
    for name in now.keys().filter(|n| !stored.contains_key(*n)) {
        c.problems
            .push(format!("{part}: \"{name}\" is new, not in the reference"));
    }
}

fn compare_value(
    part: &str,
    name: &str,
    tol: &Tolerance,
    now: &Value,
    then: &Value,
    c: &mut Compared,
    found: &mut Vec<Deviation>,
) {
    match (now, then) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            c.numbers += 1;
            if let Some(d) = outside(a, b, tol.abs + tol.rel * b.abs()) {
                found.push(Deviation {
                    file: part.to_string(),
                    column: name.to_string(),
                    at: String::new(),
                    value: a,
                    reference: b,
                    ..d
                });
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                compare_value(part, &format!("{name}[{i}]"), tol, x, y, c, found);
            }
        }
        (Value::Object(a), Value::Object(b)) if a.len() == b.len() => {
            for (k, y) in b {
                match a.get(k) {
                    Some(x) => compare_value(part, &format!("{name}.{k}"), tol, x, y, c, found),
                    None => c
                        .problems
                        .push(format!("{part}: \"{name}\" has no \"{k}\"")),
                }
            }
        }
        _ if now == then => {}
        _ => c
            .problems
            .push(format!("{part}: \"{name}\" is {now}, the reference {then}")),
    }
}

/// A deviation (with only width and excess set) if `a` is farther than `width` from
/// `b`; NaN equals NaN and nothing else.
fn outside(a: f64, b: f64, width: f64) -> Option<Deviation> {
    let excess = match (a.is_nan(), b.is_nan()) {
        (true, true) => return None,
        (false, false) if (a - b).abs() <= width => return None,
        (false, false) => (a - b).abs() / width - 1.0,
        _ => f64::INFINITY,
    };
    Some(Deviation::unplaced(a, b, width, excess))
}

/// A CSV file: its column names and its rows of cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

pub fn read_table(path: &Path) -> Result<Table, String> {
    let text = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_table(&text)
}

pub fn parse_table(text: &[u8]) -> Result<Table, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text);
    let names = reader
        .headers()
        .map_err(|e| format!("its header: {e}"))?
        .iter()
        .map(|s| s.trim().to_string())
        .collect();
    let rows = reader
        .records()
        .enumerate()
        .map(|(i, r)| {
            r.map(|r| r.iter().map(|s| s.trim().to_string()).collect())
                .map_err(|e| format!("row {}: {e}", i + 2))
        })
        .collect::<Result<_, _>>()?;
    Ok(Table { names, rows })
}

/// A cell that holds a list of numbers, `[1.5, -2, null]` (null as NaN).
fn numbers_list(cell: &str) -> Option<Vec<f64>> {
    let list: Vec<Option<f64>> = serde_json::from_str(cell).ok()?;
    Some(list.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// A cell split into its numbers and the text around them (each number's place marked
/// by `\0`), so that a cell of records, e.g. `[#{"gap": 10.5, "ok": true}]`, compares
/// number by number while its keys and words must stay the same. A number starts
/// where no word does (the 3 of `x_3o` is part of a name).
fn numbers_in(cell: &str) -> (String, Vec<f64>) {
    let bytes = cell.as_bytes();
    let (mut text, mut found) = (String::new(), Vec::new());
    let mut i = 0;
    while i < bytes.len() {
        let word_before =
            i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || b"_.".contains(&bytes[i - 1]));
        let sign = b"+-".contains(&bytes[i]) as usize;
        let starts = !word_before && bytes.get(i + sign).is_some_and(|b| b.is_ascii_digit());
        if starts {
            // The longest run of number characters that parses.
            let mut end = i + sign;
            while end < bytes.len()
                && (bytes[end].is_ascii_digit() || b".eE+-".contains(&bytes[end]))
            {
                end += 1;
            }
            while end > i + sign {
                if let Ok(x) = cell[i..end].parse::<f64>() {
                    found.push(x);
                    text.push('\0');
                    i = end;
                    break;
                }
                end -= 1;
            }
            if end > i + sign {
                continue;
            }
        }
        let ch = cell[i..].chars().next().unwrap_or('\0');
        text.push(ch);
        i += ch.len_utf8();
    }
    (text, found)
}

fn number(cell: &str) -> Option<f64> {
    match cell {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => cell.parse().ok(),
    }
}

fn compare_tables(
    file: &str,
    tol: &Tolerance,
    now: &Table,
    then: &Table,
    c: &mut Compared,
    found: &mut Vec<Deviation>,
) {
    let wanted = |n: &String| tol.columns.is_empty() || tol.columns.contains(n);
    for n in tol.columns.iter().filter(|n| !then.names.contains(n)) {
        c.problems.push(format!(
            "{file}: regress() names the column \"{n}\", which the reference has not"
        ));
    }
    for n in then.names.iter().filter(|n| wanted(n)) {
        if !now.names.contains(n) {
            c.problems.push(format!("{file}: column \"{n}\" is gone"));
        }
    }
    for n in now.names.iter().filter(|n| wanted(n)) {
        if !then.names.contains(n) {
            c.problems.push(format!("{file}: column \"{n}\" is new"));
        }
    }
    let columns: Vec<(usize, usize, &String)> = then
        .names
        .iter()
        .enumerate()
        .filter(|(_, n)| wanted(n))
        .filter_map(|(j, n)| Some((now.names.iter().position(|m| m == n)?, j, n)))
        .collect();
    let series = then.names.first().is_some_and(|n| n == "time")
        && now.names.first().is_some_and(|n| n == "time");
    if series {
        compare_series(file, tol, now, then, &columns, c, found);
    } else {
        compare_cells(file, tol, now, then, &columns, c, found);
    }
}

fn compare_cells(
    file: &str,
    tol: &Tolerance,
    now: &Table,
    then: &Table,
    columns: &[(usize, usize, &String)],
    c: &mut Compared,
    found: &mut Vec<Deviation>,
) {
    if now.rows.len() != then.rows.len() {
        c.problems.push(format!(
            "{file}: {} rows, the reference {}",
            now.rows.len(),
            then.rows.len()
        ));
    }
    for (r, (a, b)) in now.rows.iter().zip(&then.rows).enumerate() {
        for &(i, j, name) in columns {
            let (x, y) = (
                a.get(i).map_or("", String::as_str),
                b.get(j).map_or("", String::as_str),
            );
            let cell =
                |x: f64, y: f64, column: String, c: &mut Compared, found: &mut Vec<Deviation>| {
                    c.numbers += 1;
                    if let Some(d) = outside(x, y, tol.abs + tol.rel * y.abs()) {
                        found.push(Deviation {
                            file: file.to_string(),
                            column,
                            at: format!("row {}", r + 1),
                            ..d
                        });
                    }
                };
            match (number(x), number(y)) {
                (Some(x), Some(y)) => cell(x, y, name.clone(), c, found),
                // A cell of numbers (a table's array), number by number.
                _ if numbers_list(x)
                    .zip(numbers_list(y))
                    .is_some_and(|(a, b)| a.len() == b.len()) =>
                {
                    let (a, b) = (
                        numbers_list(x).unwrap_or_default(),
                        numbers_list(y).unwrap_or_default(),
                    );
                    for (k, (x, y)) in a.into_iter().zip(b).enumerate() {
                        cell(x, y, format!("{name}[{k}]"), c, found);
                    }
                }
                _ if x == y => {}
                // Records and other text with numbers inside: the same text, and each
                // number within the tolerance.
                _ => match (numbers_in(x), numbers_in(y)) {
                    ((tx, a), (ty, b)) if tx == ty => {
                        for (k, (x, y)) in a.into_iter().zip(b).enumerate() {
                            cell(x, y, format!("{name}[{k}]"), c, found);
                        }
                    }
                    _ => c.problems.push(format!(
                        "{file}: {name}, row {}: \"{x}\", the reference \"{y}\"",
                        r + 1
                    )),
                },
            }
        }
    }
}

/// A column of numbers (NaN where a cell is none).
fn numbers(t: &Table, j: usize) -> Vec<f64> {
    t.rows
        .iter()
        .map(|r| r.get(j).and_then(|s| number(s)).unwrap_or(f64::NAN))
        .collect()
}

/// The tube's half-width in time for the reference times `tr`: as the script
/// states, else the reference's largest time step.
fn tube_dt(tr: &[f64], tol: &Tolerance) -> f64 {
    tol.time
        .unwrap_or_else(|| tr.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max))
}

/// One reference column's tube: δt in time, δy in value.
struct Tube<'a> {
    tr: &'a [f64],
    yr: Vec<f64>,
    dt: f64,
    width: f64,
}

impl<'a> Tube<'a> {
    fn new(tr: &'a [f64], yr: Vec<f64>, dt: f64, tol: &Tolerance) -> Tube<'a> {
        let (lo, hi) = yr
            .iter()
            .filter(|v| !v.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        // Relative to the column's range, or to its magnitude where that is larger
        // (a nearly constant column far from 0).
        let size = if hi >= lo {
            (hi - lo).max(hi.abs()).max(lo.abs())
        } else {
            0.0
        };
        Tube {
            tr,
            dt,
            width: tol.abs + tol.rel * size,
            yr,
        }
    }

    /// The band at `t` (least and greatest allowed value) and the reference there.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let (lo, hi, at_t) = band(self.tr, &self.yr, t, self.dt);
        (lo - self.width, hi + self.width, at_t)
    }

    /// `y` at `t` against the tube: a deviation (without its place) if outside.
    fn check(&self, t: f64, y: f64) -> Option<Deviation> {
        let (lo, hi, at_t) = self.at(t);
        if y.is_nan() || at_t.is_nan() {
            return outside(y, at_t, self.width);
        }
        (y < lo || y > hi)
            .then(|| Deviation::unplaced(y, at_t, self.width, (lo - y).max(y - hi) / self.width))
    }
}

fn compare_series(
    file: &str,
    tol: &Tolerance,
    now: &Table,
    then: &Table,
    columns: &[(usize, usize, &String)],
    c: &mut Compared,
    found: &mut Vec<Deviation>,
) {
    let (t, tr) = (numbers(now, 0), numbers(then, 0));
    let (Some(&first), Some(&last)) = (tr.first(), tr.last()) else {
        c.problems
            .push(format!("{file}: the reference has no rows"));
        return;
    };
    let dt = tube_dt(&tr, tol);
    let end = t.last().copied().unwrap_or(f64::NAN);
    // The tube is for shifts within the run: its ends are the reference's (up to
    // the rounding of a master's time), or rows are missing or added.
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
    if t.is_empty() || !same(end, last) || !same(t[0], first) || t.len() != tr.len() {
        c.problems.push(format!(
            "{file}: the run has {} rows from t={} to t={end}, the reference {} from t={first} to t={last}",
            t.len(),
            t.first().copied().unwrap_or(f64::NAN),
            tr.len()
        ));
    }
    c.tubes.push(format!(
        "{file}: ±{dt:e} s, ±{:e} of each column's size + {:e}",
        tol.rel, tol.abs
    ));
    for &(i, j, name) in columns.iter().filter(|(_, j, _)| *j != 0) {
        let tube = Tube::new(&tr, numbers(then, j), dt, tol);
        for (k, (&tk, &yk)) in t.iter().zip(&numbers(now, i)).enumerate() {
            if tk < first - dt || tk > last + dt {
                continue;
            }
            c.numbers += 1;
            if let Some(d) = tube.check(tk, yk) {
                found.push(Deviation {
                    file: file.to_string(),
                    column: name.clone(),
                    at: format!("t={tk} (row {})", k + 1),
                    ..d
                });
            }
        }
    }
}

/// A changed series drawn against its reference: both curves, the tube's edges at
/// the run's times, and the run's points outside it.
#[derive(Debug, Clone, PartialEq)]
pub struct TubePlot {
    pub reference: Vec<(f64, f64)>,
    pub run: Vec<(f64, f64)>,
    pub lower: Vec<(f64, f64)>,
    pub upper: Vec<(f64, f64)>,
    pub outside: Vec<(f64, f64)>,
    pub dt: f64,
    pub width: f64,
}

/// The [`TubePlot`] of `column` of the series `file`, today's in `results`, the
/// reference's in `reference`.
pub fn tube_plot(
    results: &Path,
    report: &Report,
    reference: &Path,
    file: &str,
    column: &str,
) -> Result<TubePlot, String> {
    let (now, then) = (
        read_table(&results.join(file))?,
        read_table(&reference.join(file))?,
    );
    let col = |t: &Table| {
        t.names
            .iter()
            .position(|n| n == column)
            .ok_or_else(|| format!("{file} has no column {column}"))
    };
    let (i, j) = (col(&now)?, col(&then)?);
    let (t, tr) = (numbers(&now, 0), numbers(&then, 0));
    let (y, yr) = (numbers(&now, i), numbers(&then, j));
    let tol = tolerance(report, file);
    let tube = Tube::new(&tr, yr.clone(), tube_dt(&tr, &tol), &tol);
    let finite = |(t, y): &(f64, f64)| t.is_finite() && y.is_finite();
    let mut plot = TubePlot {
        reference: tr.iter().copied().zip(yr).filter(finite).collect(),
        run: t
            .iter()
            .copied()
            .zip(y.iter().copied())
            .filter(finite)
            .collect(),
        lower: Vec::with_capacity(t.len()),
        upper: Vec::with_capacity(t.len()),
        outside: Vec::new(),
        dt: tube.dt,
        width: tube.width,
    };
    for (&tk, &yk) in t.iter().zip(&y) {
        let (lo, hi, _) = tube.at(tk);
        // Where the reference has no number nearby, the tube has no edge to draw.
        if lo.is_finite() && hi.is_finite() {
            plot.lower.push((tk, lo));
            plot.upper.push((tk, hi));
        }
        if tube.check(tk, yk).is_some() {
            plot.outside.push((tk, yk));
        }
    }
    Ok(plot)
}

/// The reference's least and greatest value over `[t − dt, t + dt]` (its vertices
/// inside and its values at the ends, linear between rows; NaN rows left out) and
/// its value at `t`.
fn band(tr: &[f64], yr: &[f64], t: f64, dt: f64) -> (f64, f64, f64) {
    let at = |s: f64| {
        let n = tr.len();
        let j = tr.partition_point(|&x| x <= s).clamp(1, n.max(2) - 1);
        if n == 1 {
            return yr[0];
        }
        let (t0, t1) = (tr[j - 1], tr[j]);
        let w = if t1 > t0 {
            ((s - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        // At a row, its value: a NaN neighbour does not spoil it.
        if w == 0.0 {
            yr[j - 1]
        } else if w == 1.0 {
            yr[j]
        } else {
            yr[j - 1] + w * (yr[j] - yr[j - 1])
        }
    };
    let (a, b) = (
        tr.partition_point(|&x| x < t - dt),
        tr.partition_point(|&x| x <= t + dt),
    );
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in yr[a..b].iter().copied().chain([at(t - dt), at(t + dt)]) {
        if !v.is_nan() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo, hi, at(t))
}

/// The reference folder of scenario `name` under `base`.
pub fn reference(base: &Path, name: &str) -> PathBuf {
    name.split('/')
        .fold(base.to_path_buf(), |p, part| p.join(part))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        parse_table(text.as_bytes()).unwrap()
    }

    fn run(now: &str, then: &str, tol: &Tolerance) -> Compared {
        let mut c = Compared::of(Status::Pass);
        let mut found = Vec::new();
        compare_tables("x.csv", tol, &table(now), &table(then), &mut c, &mut found);
        found.sort_by(|a, b| b.excess.total_cmp(&a.excess));
        c.outside = found.len();
        c.deviations = found;
        c
    }

    /// A sweep's column of records: the numbers inside compare within the tolerance,
    /// the keys and words exactly.
    #[test]
    fn records_in_a_cell_compare_number_by_number() {
        let then = "P,cells\n3e4,\"[#{\"\"gap\"\": 10.488138594444862, \"\"x_3o\"\": -5, \"\"ok\"\": false}]\"\n";
        let tol = Tolerance::default_for("x.csv");
        // 4e-15 relative, far inside 1e-6: passes.
        let close = then.replace("10.488138594444862", "10.48813859444491");
        let c = run(&close, then, &tol);
        assert!(c.problems.is_empty() && c.outside == 0, "{:?}", c.problems);
        assert_eq!(
            c.numbers, 3,
            "P, and the cell's 10.49 and -5 (x_3o's 3 is a name)"
        );
        // 1e-3 relative: outside, and named by the number's place in the cell.
        let far = then.replace("10.488138594444862", "10.499");
        let c = run(&far, then, &tol);
        assert_eq!(c.outside, 1);
        assert_eq!(c.deviations[0].column, "cells[0]");
        // Another key or word is a problem, not a number.
        for changed in [then.replace("gap", "gas"), then.replace("false", "true")] {
            let c = run(&changed, then, &tol);
            assert_eq!(c.problems.len(), 1, "{changed}: {:?}", c.problems);
        }
    }

    /// A step in u at t = 0.3 on a 0.1 s grid, and the same step one row later.
    const STEP: &str = "time,u\n0,0\n0.1,0\n0.2,0\n0.3,1\n0.4,1\n0.5,1\n";
    const LATER: &str = "time,u\n0,0\n0.1,0\n0.2,0\n0.3,0\n0.4,1\n0.5,1\n";

    #[test]
    fn an_event_a_step_later_is_inside_the_tube() {
        let c = run(LATER, STEP, &Tolerance::default_for("x.csv"));
        assert!(c.problems.is_empty() && c.outside == 0, "{c:?}");
        assert_eq!(c.numbers, 6);
        // Two steps later is not.
        let two = "time,u\n0,0\n0.1,0\n0.2,0\n0.3,0\n0.4,0\n0.5,1\n";
        let c = run(two, STEP, &Tolerance::default_for("x.csv"));
        assert_eq!(c.outside, 1, "{c:?}");
        assert_eq!(c.deviations[0].at, "t=0.4 (row 5)");
    }

    #[test]
    fn a_curve_moved_by_a_per_cent_is_outside_and_named() {
        // v settles at 2 from t = 1 s; today it settles 1 % higher. Where the
        // reference is flat over a step either way, the tube is as thin as its δy.
        let then = "time,v,w\n0,1,5\n1,2,5\n2,2,5\n3,2,5\n";
        let now = "time,v,w\n0,1,5\n1,2,5\n2,2.02,5\n3,2.02,5\n";
        let c = run(now, then, &Tolerance::default_for("x.csv"));
        assert_eq!(c.outside, 2, "{c:?}");
        let worst = &c.deviations[0];
        assert_eq!(
            (worst.column.as_str(), worst.value, worst.reference),
            ("v", 2.02, 2.0)
        );
        // The tube's width: 1e-6 of v's size (its largest magnitude, 2) plus 1e-9.
        assert!((worst.width - (2e-6 + 1e-9)).abs() < 1e-15);
        // Loose enough a tolerance lets it pass.
        let loose = Tolerance {
            rel: 0.05,
            ..Tolerance::default_for("x.csv")
        };
        assert_eq!(run(now, then, &loose).outside, 0);
    }

    #[test]
    fn columns_rows_and_nan_are_reported_by_name() {
        let then = "time,v,w\n0,1,5\n1,2,5\n2,3,5\n";
        let c = run(
            "time,v,z\n0,1,0\n1,NaN,0\n",
            then,
            &Tolerance::default_for("x.csv"),
        );
        assert!(
            c.problems
                .contains(&"x.csv: column \"w\" is gone".to_string()),
            "{c:?}"
        );
        assert!(
            c.problems
                .contains(&"x.csv: column \"z\" is new".to_string()),
            "{c:?}"
        );
        assert!(
            c.problems.iter().any(|p| p
                .contains("the run has 2 rows from t=0 to t=1, the reference 3 from t=0 to t=2")),
            "{c:?}"
        );
        assert_eq!(c.outside, 1);
        assert!(c.deviations[0].value.is_nan() && c.deviations[0].excess.is_infinite());
        // Only the columns asked for.
        let only_v = Tolerance {
            columns: vec!["v".into()],
            ..Tolerance::default_for("x.csv")
        };
        let c = run("time,v,z\n0,1,0\n1,2,0\n2,3,0\n", then, &only_v);
        assert!(c.problems.is_empty() && c.outside == 0, "{c:?}");
    }

    #[test]
    fn rows_missing_in_between_are_named_and_a_nan_row_spoils_no_neighbour() {
        let then = "time,v\n0,1\n1,1\n2,1\n3,1\n";
        let c = run("time,v\n0,1\n3,1\n", then, &Tolerance::default_for("x.csv"));
        assert_eq!(
            c.problems,
            ["x.csv: the run has 2 rows from t=0 to t=3, the reference 4 from t=0 to t=3"]
        );
        // A criterion known only at the end: the rows before it are NaN.
        let late = "time,v\n0,NaN\n1,NaN\n2,5\n";
        let c = run(late, late, &Tolerance::default_for("x.csv"));
        assert!(c.problems.is_empty() && c.outside == 0, "{c:?}");
    }

    #[test]
    fn tables_compare_cell_by_cell() {
        let then = "P_emax,ok\n30000,true\n40000,false\n";
        assert_eq!(run(then, then, &Tolerance::default_for("x.csv")).outside, 0);
        let c = run(
            "P_emax,ok\n30000.1,true\n40000,true\n",
            then,
            &Tolerance::default_for("x.csv"),
        );
        assert_eq!(c.outside, 2);
        assert_eq!(c.deviations.iter().filter(|d| d.at == "row 1").count(), 1);
        let c = run(
            "P_emax,ok\n30000,true\n",
            then,
            &Tolerance::default_for("x.csv"),
        );
        assert_eq!(c.problems, ["x.csv: 1 rows, the reference 2"]);
    }

    #[test]
    fn figures_within_and_outside() {
        let mut c = Compared::of(Status::Pass);
        let mut found = Vec::new();
        let tol = Tolerance::default_for("f");
        let v = |x: f64| serde_json::json!(x);
        compare_value(
            "figures",
            "f",
            &tol,
            &v(1.0 + 5e-7),
            &v(1.0),
            &mut c,
            &mut found,
        );
        compare_value("figures", "g", &tol, &v(1.01), &v(1.0), &mut c, &mut found);
        compare_value(
            "figures",
            "h",
            &tol,
            &serde_json::json!("a"),
            &serde_json::json!("b"),
            &mut c,
            &mut found,
        );
        assert_eq!(c.numbers, 2);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].column, "g");
        assert_eq!(c.problems, ["figures: \"h\" is \"a\", the reference \"b\""]);
    }
}
