//! Results: rows of (time, values) handed to a [`Recorder`] as they are computed.
//!
//! [`CsvWriter`] writes the FMI cross-check convention: comma separated, names in
//! double quotes, `"time"` first, Booleans as 0/1. It writes `<out>.partial` row by
//! row and renames it to `<out>` only when the run has ended well, so a result file
//! with the final name is always complete, and a failed run leaves everything it had
//! computed in `<out>.partial`. The buffer is flushed at least every
//! [`FLUSH_INTERVAL`], on error and on drop, so even a crash inside an FMU leaves all
//! but the last moment's rows.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// How often a [`CsvWriter`] flushes its buffer during a run.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(500);

/// Receives the results of a run.
pub trait Recorder {
    /// The column names, after "time"; called once before the first row.
    fn header(&mut self, names: &[String]) -> Result<()>;
    fn row(&mut self, time: f64, values: &[f64]) -> Result<()>;
}

/// Results kept in memory.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub times: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// The values of one column, by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

impl Recorder for Table {
    fn header(&mut self, names: &[String]) -> Result<()> {
        self.names = names.to_vec();
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.times.push(time);
        self.rows.push(values.to_vec());
        Ok(())
    }
}

/// A CSV result file written incrementally; see the module documentation.
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    partial: PathBuf,
    out: BufWriter<File>,
    flushed: Instant,
}

impl CsvWriter {
    /// Creates `<path>.partial`; [`CsvWriter::finish`] renames it to `path`.
    ///
    /// Removes an earlier run's `path` and `<path>.partial` first: otherwise, if this
    /// run fails, the old complete-looking `path` would sit beside this run's partial
    /// file and pass for its result.
    pub fn create(path: &Path) -> Result<CsvWriter> {
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        for stale in [path, &partial] {
            match std::fs::remove_file(stale) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(Error::io(stale, "remove the previous result file")(e))
                }
                _ => {}
            }
        }
        let file = File::create(&partial).map_err(Error::io(&partial, "create the result file"))?;
        Ok(CsvWriter {
            path: path.to_path_buf(),
            partial,
            out: BufWriter::new(file),
            flushed: Instant::now(),
        })
    }

    /// Where the rows are while the run is going (and after it failed).
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// Flushes and renames the file to its final name.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.flush()?;
        std::fs::rename(&self.partial, &self.path)
            .map_err(Error::io(&self.path, "rename the finished result file to"))?;
        Ok(self.path.clone())
    }

    /// Removes the result file: for a run that never started, nothing to keep.
    pub fn discard(self) {
        let _ = std::fs::remove_file(&self.partial);
    }

    /// Flushes what was written so far, keeping the `.partial` name; returns it.
    pub fn abandon(mut self) -> PathBuf {
        let _ = self.flush();
        self.partial.clone()
    }

    fn flush(&mut self) -> Result<()> {
        self.flushed = Instant::now();
        self.out.flush().map_err(Error::io(&self.partial, "write"))
    }

    fn write(&mut self, f: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<()> {
        f(&mut self.out).map_err(Error::io(&self.partial, "write"))?;
        if self.flushed.elapsed() >= FLUSH_INTERVAL {
            self.flush()?;
        }
        Ok(())
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}

impl Recorder for CsvWriter {
    fn header(&mut self, names: &[String]) -> Result<()> {
        self.write(|out| {
            out.write_all(b"\"time\"")?;
            for name in names {
                write!(out, ",\"{}\"", name.replace('"', "\"\""))?;
            }
            out.write_all(b"\n")
        })?;
        self.flush()
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.write(|out| {
            write_number(out, time)?;
            for &v in values {
                out.write_all(b",")?;
                write_number(out, v)?;
            }
            out.write_all(b"\n")
        })
    }
}

/// The shortest text that reads back as the same `f64`; exponent notation for very
/// large and very small magnitudes. Integers and Booleans (as 0/1) print without a
/// fraction.
pub fn write_number(out: &mut impl Write, v: f64) -> std::io::Result<()> {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(v: f64) -> String {
        let mut s = Vec::new();
        write_number(&mut s, v).unwrap();
        String::from_utf8(s).unwrap()
    }

    #[test]
    fn numbers_round_trip() {
        assert_eq!(text(0.0), "0");
        assert_eq!(text(1.0), "1");
        assert_eq!(text(-0.25), "-0.25");
        assert_eq!(text(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(text(1e-7), "1e-7");
        assert_eq!(text(1.5e300), "1.5e300");
        for v in [1e-7, 0.1, 123456.789, 6.02e23, -3.3e-9] {
            assert_eq!(text(v).parse::<f64>().unwrap(), v);
        }
    }

    #[test]
    fn partial_until_finished() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("out.csv");
        let mut w = CsvWriter::create(&path).unwrap();
        w.header(&["a".into(), "say \"hi\"".into()]).unwrap();
        w.row(0.0, &[1.0, 0.5]).unwrap();
        w.row(0.1, &[0.0, 2.0]).unwrap();
        let partial = w.partial_path().to_path_buf();
        assert!(partial.ends_with("out.csv.partial"));
        assert!(!path.exists());
        let done = w.finish().unwrap();
        assert_eq!(done, path);
        assert!(!partial.exists());
        let csv = std::fs::read_to_string(&path).unwrap();
        assert_eq!(csv, "\"time\",\"a\",\"say \"\"hi\"\"\"\n0,1,0.5\n0.1,0,2\n");

        let failed = tmp.path().join("failed.csv");
        let mut w = CsvWriter::create(&failed).unwrap();
        w.header(&["x".into()]).unwrap();
        w.row(0.0, &[1.0]).unwrap();
        let kept = w.abandon();
        assert_eq!(
            std::fs::read_to_string(kept).unwrap(),
            "\"time\",\"x\"\n0,1\n"
        );
        assert!(!failed.exists());
    }

    #[test]
    fn a_new_run_removes_the_previous_results() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("out.csv");
        let partial = tmp.path().join("out.csv.partial");
        std::fs::write(&path, "\"time\"\n0\n").unwrap();
        std::fs::write(&partial, "\"time\"\nold rows\n").unwrap();
        let mut w = CsvWriter::create(&path).unwrap();
        // The run fails: only its own partial rows remain, no stale out.csv beside them.
        w.header(&["x".into()]).unwrap();
        let kept = w.abandon();
        assert!(!path.exists(), "the previous out.csv was left in place");
        assert_eq!(std::fs::read_to_string(kept).unwrap(), "\"time\",\"x\"\n");
    }
}
