//! External inputs: tables read from CSV files (the FMI cross-check format: first
//! column time, one column per input, header names optionally quoted) and Rust
//! closures of time.

use std::path::Path;
use std::sync::Arc;

use crate::model::{VarType, Variability, Variable};

use crate::error::{Error, Result};

/// How a table is read between its rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear between rows (Real inputs).
    Linear,
    /// The value of the last row at or before the time (Integer and Boolean inputs).
    Hold,
}

impl Interpolation {
    /// How values of `var` go between communication points: linear for a continuous
    /// Real; held for everything else (Integers, Booleans, discrete Reals, and
    /// parameters, which change only where they are set), as FMPy reads its input
    /// files.
    pub fn of(var: &Variable) -> Interpolation {
        if var.var_type == VarType::Float64 && var.variability == Variability::Continuous {
            Interpolation::Linear
        } else {
            Interpolation::Hold
        }
    }

    /// The value at `t` of a table with rows at `times` and values `value(i)`: the
    /// first and last values outside the time range; at a repeated time (an event) the
    /// later row applies.
    pub fn at(self, times: &[f64], t: f64, value: impl Fn(usize) -> f64) -> f64 {
        // The number of rows at or before t: the row that applies is the one before.
        let after = times.partition_point(|&ti| ti <= t);
        if after == 0 {
            return value(0);
        }
        let i = after - 1;
        if self == Interpolation::Hold || after == times.len() {
            return value(i);
        }
        // times[i] <= t < times[i + 1], so the division is by a positive width.
        let w = (t - times[i]) / (times[i + 1] - times[i]);
        value(i) + w * (value(i + 1) - value(i))
    }
}

/// The columns of an input CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvInput {
    /// The column names after "time".
    pub names: Vec<String>,
    pub times: Arc<[f64]>,
    /// One vector per name, as long as `times`.
    pub columns: Vec<Vec<f64>>,
}

impl CsvInput {
    pub fn read(path: &Path) -> Result<CsvInput> {
        let file = std::fs::File::open(path).map_err(Error::io(path, "open the input file"))?;
        Self::from_reader(path, file)
    }

    /// Parses CSV text; `path` names the source in errors.
    pub fn from_reader(path: &Path, mut reader: impl std::io::Read) -> Result<CsvInput> {
        let err = |line: u64, reason: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            reason,
        };
        // In memory, to number the lines from the bytes: the csv crate's own numbers
        // are one short after a CRLF line end (a file saved on Windows).
        let mut data = Vec::new();
        reader
            .read_to_end(&mut data)
            .map_err(Error::io(path, "read the input file"))?;
        let line_at = |position: Option<&csv::Position>| {
            position.map_or(0, |p| line_of(&data, p.byte() as usize))
        };
        let mut csv = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(data.as_slice());
        let header = csv.headers().map_err(|e| err(1, e.to_string()))?.clone();
        if header.is_empty() {
            return Err(err(
                1,
                "the file is empty; expected a header \"time\",...".into(),
            ));
        }
        let names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
        let mut times = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for record in csv.records() {
            let record = record.map_err(|e| err(line_at(e.position()), e.to_string()))?;
            let line = line_at(record.position());
            let mut cells = record.iter();
            let time = parse_cell(cells.next().unwrap_or_default())
                .ok_or_else(|| err(line, format!("time \"{}\" is not a number", &record[0])))?;
            if times.last().is_some_and(|&last| time < last) {
                return Err(err(
                    line,
                    format!("time {time} is before the previous row's; time must not decrease"),
                ));
            }
            times.push(time);
            for ((name, column), cell) in names.iter().zip(&mut columns).zip(cells) {
                let v = parse_cell(cell).ok_or_else(|| {
                    err(
                        line,
                        format!("column \"{name}\": \"{cell}\" is not a number"),
                    )
                })?;
                column.push(v);
            }
        }
        if times.is_empty() {
            return Err(err(2, "the file has a header but no rows".into()));
        }
        Ok(CsvInput {
            names,
            times: times.into(),
            columns,
        })
    }
}

/// The line (from 1) of the record that starts at byte `at` of `data`: a record's
/// position may point at the `\n` of the CRLF before it, which belongs to the line
/// before.
fn line_of(data: &[u8], at: usize) -> u64 {
    let at = at.min(data.len());
    let before = data[..at].iter().filter(|&&b| b == b'\n').count();
    1 + before as u64 + u64::from(data.get(at) == Some(&b'\n'))
}

/// A finite number, or a Boolean written as `true`/`false`.
fn parse_cell(cell: &str) -> Option<f64> {
    match cell {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => cell.parse::<f64>().ok().filter(|v| v.is_finite()),
    }
}

/// An external input signal.
pub enum Signal {
    Table {
        times: Arc<[f64]>,
        values: Vec<f64>,
        interpolation: Interpolation,
    },
    Function(Box<dyn FnMut(f64) -> f64 + Send>),
}

impl std::fmt::Debug for Signal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Signal::Table { interpolation, .. } => write!(f, "Signal::Table({interpolation:?})"),
            Signal::Function(_) => f.write_str("Signal::Function"),
        }
    }
}

impl Signal {
    /// The value at `t`. A table holds its first and last values outside its time
    /// range; at a repeated time (an event) the later row applies.
    pub fn at(&mut self, t: f64) -> f64 {
        match self {
            Signal::Function(f) => f(t),
            Signal::Table {
                times,
                values,
                interpolation,
            } => interpolation.at(times, t, |i| values[i]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(text: &str) -> Result<CsvInput> {
        CsvInput::from_reader(Path::new("in.csv"), text.as_bytes())
    }

    #[test]
    fn reads_the_cross_check_format() {
        let input = csv("\"time\",\"u\",\"n\"\n0,0,1\n1,2,2\n1,4,3\n2,4,true\n").unwrap();
        assert_eq!(input.names, ["u", "n"]);
        assert_eq!(&*input.times, &[0.0, 1.0, 1.0, 2.0]);
        assert_eq!(input.columns[1], [1.0, 2.0, 3.0, 1.0]);
    }

    /// A file saved on Windows ends its lines with CRLF: the same table, and the
    /// last name has no `\r`.
    #[test]
    fn crlf_line_ends_read_as_lf() {
        let lf = csv("\"time\",\"u\",\"n\"\n0,0,1\n1,2,2\n").unwrap();
        let crlf = csv("\"time\",\"u\",\"n\"\r\n0,0,1\r\n1,2,2\r\n").unwrap();
        assert_eq!(crlf, lf);
        assert_eq!(crlf.names, ["u", "n"]);
        let e = csv("time,u\r\n0,0\r\n1,x\r\n").unwrap_err().to_string();
        assert!(e.contains("in.csv:3") && e.contains("\"x\""), "{e}");
    }

    #[test]
    fn interpolates_and_holds() {
        let input = csv("time,u\n0,0\n1,2\n1,4\n3,0\n").unwrap();
        let table = |interpolation| Signal::Table {
            times: input.times.clone(),
            values: input.columns[0].clone(),
            interpolation,
        };
        let mut linear = table(Interpolation::Linear);
        assert_eq!(linear.at(-1.0), 0.0);
        assert_eq!(linear.at(0.5), 1.0);
        assert_eq!(linear.at(1.0), 4.0, "after the event at t=1");
        assert_eq!(linear.at(2.0), 2.0);
        assert_eq!(linear.at(5.0), 0.0);
        let mut hold = table(Interpolation::Hold);
        assert_eq!(hold.at(0.99), 0.0);
        assert_eq!(hold.at(1.5), 4.0);
        assert_eq!(hold.at(3.0), 0.0);
    }

    #[test]
    fn errors_name_the_line() {
        let e = csv("time,u\n0,0\n1,x\n").unwrap_err().to_string();
        assert!(e.contains("in.csv:3") && e.contains("\"x\""), "{e}");
        let e = csv("time,u\n1,0\n0,1\n").unwrap_err().to_string();
        assert!(e.contains("in.csv:3") && e.contains("decrease"), "{e}");
        let e = csv("time,u\n").unwrap_err().to_string();
        assert!(e.contains("no rows"), "{e}");
        let e = csv("time,u\n0,1,2\n").unwrap_err().to_string();
        assert!(e.contains("in.csv:2"), "{e}");
    }
}
