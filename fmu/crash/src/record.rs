//! Displacement records: CSV files with two columns, time \[s\] and displacement \[m\].
//!
//! Lines starting with `#` are comments and blank lines are skipped. The first remaining
//! line is a header when none of its cells is a number (e.g. `time \[s\],displacement \[m\]`).
//! Every other line is one sample. A record is refused, with the file, line and column named,
//! when:
//! - it cannot be read;
//! - a cell is empty or not a finite number;
//! - a line has other than two cells;
//! - the time does not increase;
//! - it has fewer than 3 samples (the forward differences of acceleration need three).

use crate::Error;
use std::path::Path;

/// The fewest samples a record may have.
pub const MIN_SAMPLES: usize = 3;

/// A displacement record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Where it came from, for messages.
    pub name: String,
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    /// The FNV-1a hash of the text it was parsed from: what an FMU state remembers of
    /// its record, to refuse being restored with a file that has changed.
    pub checksum: u64,
}

/// The 64-bit FNV-1a hash (Fowler, Noll, Vo): a change detector, not a cryptographic
/// digest.
pub fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Reads a record file. A relative path is relative to the working directory of the
/// process (for the FMU: of the importer that loaded it).
pub fn read(path: &Path) -> Result<Record, Error> {
    let name = path.display().to_string();
    let text = std::fs::read(path).map_err(|e| Error::new(format!("{name}: cannot read: {e}")))?;
    parse(&text, &name)
}

fn number(cell: &str) -> Option<f64> {
    cell.parse::<f64>().ok()
}

/// Parses record text; `name` is the file name used in messages.
pub fn parse(text: &[u8], name: &str) -> Result<Record, Error> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text);
    let mut record = Record {
        name: name.to_string(),
        t: Vec::new(),
        x: Vec::new(),
        checksum: checksum(text),
    };
    let mut first = true;
    let mut last_line = 0;
    for row in reader.records() {
        let row = row.map_err(|e| {
            let at = e
                .position()
                .map(|p| format!(", line {}", p.line()))
                .unwrap_or_default();
            Error::new(format!("{name}{at}: {e}"))
        })?;
        let line = row.position().map_or(0, |p| p.line());
        last_line = line;
        if row.iter().all(str::is_empty) {
            continue;
        }
        if std::mem::take(&mut first) && row.iter().all(|c| number(c).is_none()) {
            continue;
        }
        if row.len() != 2 {
            return Err(Error::new(format!(
                "{name}, line {line}: {} cells, expected 2 (time [s], displacement [m])",
                row.len()
            )));
        }
        let cell = |column: usize| -> Result<f64, Error> {
            let text = &row[column - 1];
            let at = format!("{name}, line {line}, column {column}");
            match number(text) {
                _ if text.is_empty() => Err(Error::new(format!("{at}: empty cell"))),
                Some(v) if v.is_finite() => Ok(v),
                _ => Err(Error::new(format!(
                    "{at}: \"{text}\" is not a finite number"
                ))),
            }
        };
        let (t, x) = (cell(1)?, cell(2)?);
        if let Some(&t0) = record.t.last() {
            if t <= t0 {
                return Err(Error::new(format!(
                    "{name}, line {line}, column 1: time {t} s does not increase (the sample \
                     before is at {t0} s)"
                )));
            }
        }
        record.t.push(t);
        record.x.push(x);
    }
    if record.t.is_empty() {
        return Err(Error::new(format!("{name}: the record is empty")));
    }
    if record.t.len() < MIN_SAMPLES {
        return Err(Error::new(format!(
            "{name}, line {last_line}: the record ends after {} samples; at least {MIN_SAMPLES} \
             are needed",
            record.t.len()
        )));
    }
    Ok(record)
}
