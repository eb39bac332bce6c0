//! Results: rows of (time, values) handed to a [`Recorder`] as they are computed.
//!
//! [`CsvWriter`] writes the FMI cross-check convention: comma separated, names in double
//! quotes, `"time"` first, Booleans as 0/1, numbers as [`write_number`] writes them. It
//! writes `<out>.partial` row by row and renames it to `<out>` only when the run has ended
//! well. So a result file with the final name is always complete, and a failed run leaves
//! everything it had computed in `<out>.partial`. The rows are formatted straight into one
//! buffer. It goes to the file when it holds [`BUFFER_SIZE`] bytes, at least every
//! [`FLUSH_INTERVAL`], on error and on drop. So even a crash inside an FMU leaves all but the
//! last moment's rows. With [`CsvWriter::keep_on_crash`] it leaves all of them: on Unix a
//! signal handler writes the rows still in the buffer; on Windows each row is written at
//! once.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::error::{Error, Result};

/// How often a [`CsvWriter`] flushes its buffer during a run.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(500);

/// How many bytes of rows a [`CsvWriter`] collects before it writes them to the file:
/// enough that the system call is a small part of the rows' cost.
pub const BUFFER_SIZE: usize = 256 * 1024;

/// Receives the results of a run.
pub trait Recorder {
    /// The column names, after "time"; called once before the first row.
    fn header(&mut self, names: &[String]) -> Result<()>;
    fn row(&mut self, time: f64, values: &[f64]) -> Result<()>;
    /// Called before `header` when some columns are the elements of an FMI 3.0 array:
    /// (the array's name, its first column, its number of elements). A recorder that
    /// keeps one column per number, named `name[1]`, `name[2]`, …, ignores it.
    fn arrays(&mut self, _arrays: &[(String, usize, usize)]) {}
}

/// Results kept in memory: the rows' values in one vector, row after row (no
/// allocation per row).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub times: Vec<f64>,
    values: Vec<f64>,
}

impl Table {
    /// The number of rows.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The values of row `i` (in the order of `names`).
    pub fn row(&self, i: usize) -> &[f64] {
        let width = self.names.len();
        &self.values[i * width..(i + 1) * width]
    }

    /// Every row, in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        (0..self.len()).map(|i| self.row(i))
    }

    /// The value of column `c` in row `i`.
    pub fn value(&self, i: usize, c: usize) -> f64 {
        self.values[i * self.names.len() + c]
    }

    /// The values of column `c`, in row order.
    pub fn column_values(&self, c: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        (0..self.len()).map(move |i| self.value(i, c))
    }

    /// The values of one column, by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.names.iter().position(|n| n == name)?;
        Some(self.column_values(c).collect())
    }

    /// Room for `rows` more rows, so that recording them allocates nothing.
    pub fn reserve(&mut self, rows: usize) {
        self.times.reserve(rows);
        self.values.reserve(rows.saturating_mul(self.names.len()));
    }
}

impl Recorder for Table {
    fn header(&mut self, names: &[String]) -> Result<()> {
        self.names = names.to_vec();
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<()> {
        if values.len() != self.names.len() {
            return Err(Error::Setup(format!(
                "a row of {} values for {} columns",
                values.len(),
                self.names.len()
            )));
        }
        self.times.push(time);
        self.values.extend_from_slice(values);
        Ok(())
    }
}

/// A CSV result file written incrementally; see the module documentation.
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    partial: PathBuf,
    file: File,
    /// The rows not yet in the file.
    buffer: Vec<u8>,
    /// When the buffer was last written out, on `clock`.
    flushed: Duration,
    /// [`coarse_clock`]; another in tests, which must not wait for real time.
    clock: fn() -> Duration,
    /// The buffer is published to the crash handler after each row.
    crash_safe: bool,
    /// Arrays written as one column each, their elements separated by spaces, as
    /// FMPy's `write_csv` and fmusim write them: (name, first column, elements).
    arrays: Vec<(String, usize, usize)>,
}

/// Where a [`CsvWriter`] for `path` writes its rows while the run goes (renamed to
/// `path` when it finishes; kept, with the rows so far, when it fails or crashes).
pub fn partial_path(path: &Path) -> PathBuf {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    PathBuf::from(partial)
}

impl CsvWriter {
    /// Creates `<path>.partial`; [`CsvWriter::finish`] renames it to `path`.
    ///
    /// Removes an earlier run's `path` and `<path>.partial` first: otherwise, if this
    /// run fails, the old complete-looking `path` would sit beside this run's partial
    /// file and pass for its result.
    pub fn create(path: &Path) -> Result<CsvWriter> {
        CsvWriter::create_with_clock(path, coarse_clock)
    }

    /// [`CsvWriter::create`] with the clock that times [`FLUSH_INTERVAL`].
    fn create_with_clock(path: &Path, clock: fn() -> Duration) -> Result<CsvWriter> {
        let partial = partial_path(path);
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
            file,
            // Room for a last row of up to 64 KiB beyond the threshold: the buffer
            // grows (once) only for longer rows.
            buffer: Vec::with_capacity(BUFFER_SIZE + 64 * 1024),
            flushed: clock(),
            clock,
            crash_safe: false,
            arrays: Vec::new(),
        })
    }

    /// Keeps every row written so far if this process is ended by a crash or told to end. The
    /// crashes are SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT (an FMU that dereferences NULL or
    /// calls `abort()`); the ends SIGTERM, SIGINT, SIGHUP (a timeout, Ctrl-C). A handler for
    /// those signals writes the rows still in the buffer to the file. Then the process ends by
    /// the same signal as it would have. One writer of the process at a time (the last that
    /// called this); the handlers replace the standard library's stack-overflow report.
    ///
    /// On Windows a timeout terminates the process without a word, and no handler runs
    /// as safely as a signal handler. There each row is written to the file as it comes
    /// instead (a system call per row).
    pub fn keep_on_crash(&mut self) {
        crash::register(&self.file, &self.buffer);
        self.crash_safe = true;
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
    pub fn discard(mut self) {
        self.buffer.clear();
        let _ = std::fs::remove_file(&self.partial);
    }

    /// Flushes what was written so far, keeping the `.partial` name; returns it.
    pub fn abandon(mut self) -> PathBuf {
        let _ = self.flush();
        self.partial.clone()
    }

    /// Writes the buffer to the file. (After a failed write the buffer is dropped
    /// too: the error ends the run, and a retry could only repeat what went out.)
    fn flush(&mut self) -> Result<()> {
        self.flushed = (self.clock)();
        if self.crash_safe {
            // Before the write: a signal during it must not write the rows twice.
            crash::publish(&[]);
        }
        let written = self.file.write_all(&self.buffer);
        self.buffer.clear();
        // (The error, and its copy of the path, only if there is one.)
        written.map_err(|e| Error::io(&self.partial, "write")(e))
    }

    /// Called after every row: one comparison, and a clock read cheaper than `Instant::now` (see
    /// [`coarse_clock`]). (Saturating: a clock that went back, as a fallback clock may, only
    /// delays the flush.)
    #[inline]
    fn flush_if_due(&mut self) -> Result<()> {
        if self.buffer.len() >= BUFFER_SIZE
            || (self.clock)().saturating_sub(self.flushed) >= FLUSH_INTERVAL
        {
            self.flush()?;
        }
        Ok(())
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        if self.crash_safe {
            crash::unregister(&self.file);
        }
        let _ = self.file.write_all(&self.buffer);
    }
}

/// The signal handler of [`CsvWriter::keep_on_crash`] and what it writes: the file
/// and the buffer of the registered writer, published after each row. A handler may
/// only read these atomics and call `write` (async-signal-safe); the buffer's address
/// is stored before its length, so a signal between the two sees a valid prefix (a
/// grown buffer begins with the old one's bytes).
#[cfg(unix)]
mod crash {
    use std::fs::File;
    use std::os::fd::AsRawFd;
    use std::sync::atomic::{AtomicI32, AtomicPtr, AtomicUsize, Ordering::SeqCst};
    use std::sync::Once;

    /// Rows wait in the buffer: the handler writes them.
    pub const WRITE_THROUGH: bool = false;

    static FD: AtomicI32 = AtomicI32::new(-1);
    static PTR: AtomicPtr<u8> = AtomicPtr::new(std::ptr::null_mut());
    static LEN: AtomicUsize = AtomicUsize::new(0);

    const SIGNALS: [libc::c_int; 8] = [
        libc::SIGSEGV,
        libc::SIGBUS,
        libc::SIGILL,
        libc::SIGFPE,
        libc::SIGABRT,
        libc::SIGTERM,
        libc::SIGINT,
        libc::SIGHUP,
    ];

    pub fn register(file: &File, buffer: &[u8]) {
        static INSTALL: Once = Once::new();
        publish(buffer);
        FD.store(file.as_raw_fd(), SeqCst);
        INSTALL.call_once(|| {
            for signal in SIGNALS {
                // SAFETY: a zeroed sigaction is valid; `save_rows` is an
                // extern "C" fn(c_int) as SA_SIGINFO-less handlers are. SA_RESETHAND
                // restores the default action on entry, so the re-raised signal ends
                // the process; SA_ONSTACK runs it on the alternate stack if the
                // thread has one (the main thread does: a stack overflow still ends
                // the process, without the report).
                unsafe {
                    let mut action: libc::sigaction = std::mem::zeroed();
                    action.sa_sigaction = save_rows as *const () as libc::sighandler_t;
                    action.sa_flags = libc::SA_RESETHAND | libc::SA_ONSTACK;
                    libc::sigemptyset(&mut action.sa_mask);
                    libc::sigaction(signal, &action, std::ptr::null_mut());
                }
            }
        });
    }

    pub fn unregister(file: &File) {
        if FD
            .compare_exchange(file.as_raw_fd(), -1, SeqCst, SeqCst)
            .is_ok()
        {
            LEN.store(0, SeqCst);
        }
    }

    #[inline]
    pub fn publish(buffer: &[u8]) {
        PTR.store(buffer.as_ptr().cast_mut(), SeqCst);
        LEN.store(buffer.len(), SeqCst);
    }

    extern "C" fn save_rows(signal: libc::c_int) {
        let len = LEN.load(SeqCst);
        let ptr = PTR.load(SeqCst);
        let fd = FD.load(SeqCst);
        let mut done = 0;
        while fd >= 0 && !ptr.is_null() && done < len {
            // SAFETY: `ptr..ptr+len` is the registered writer's buffer (or a prefix of
            // it), alive while the writer is registered; write(2) is async-signal-safe.
            let n = unsafe { libc::write(fd, ptr.add(done).cast(), len - done) };
            if n <= 0 {
                break;
            }
            done += n as usize;
        }
        // SAFETY: raise(3) is async-signal-safe. The action is the default again
        // (SA_RESETHAND); the signal is blocked until this handler returns, and then
        // ends the process as it would have without the handler.
        unsafe { libc::raise(signal) };
    }
}

/// [`CsvWriter::keep_on_crash`] on Windows: every row goes to the file at once, so
/// there is nothing left to save when the process ends.
#[cfg(windows)]
mod crash {
    use std::fs::File;

    pub const WRITE_THROUGH: bool = true;

    pub fn register(_: &File, _: &[u8]) {}

    pub fn unregister(_: &File) {}

    pub fn publish(_: &[u8]) {}
}

impl Recorder for CsvWriter {
    fn arrays(&mut self, arrays: &[(String, usize, usize)]) {
        self.arrays = arrays.to_vec();
    }

    fn header(&mut self, names: &[String]) -> Result<()> {
        self.buffer.extend_from_slice(b"\"time\"");
        let mut column = 0;
        let mut arrays = self.arrays.iter().peekable();
        while column < names.len() {
            // An array's elements are one column, named as the array.
            let (name, width) = match arrays.next_if(|a| a.1 == column) {
                Some((name, _, n)) => (name.as_str(), (*n).max(1)),
                None => (names[column].as_str(), 1),
            };
            self.buffer.extend_from_slice(b",\"");
            self.buffer
                .extend_from_slice(name.replace('"', "\"\"").as_bytes());
            self.buffer.push(b'"');
            column += width;
        }
        self.buffer.push(b'\n');
        self.flush()
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<()> {
        push_number(&mut self.buffer, time);
        if self.arrays.is_empty() {
            for &v in values {
                self.buffer.push(b',');
                push_number(&mut self.buffer, v);
            }
        } else {
            self.row_with_arrays(values);
        }
        self.buffer.push(b'\n');
        if self.crash_safe {
            if crash::WRITE_THROUGH {
                return self.flush();
            }
            crash::publish(&self.buffer);
        }
        self.flush_if_due()
    }
}

impl CsvWriter {
    /// A row's values after the time, an array's elements separated by spaces.
    fn row_with_arrays(&mut self, values: &[f64]) {
        let mut column = 0;
        let mut arrays = self.arrays.iter().peekable();
        while column < values.len() {
            let width = arrays.next_if(|a| a.1 == column).map_or(1, |a| a.2.max(1));
            self.buffer.push(b',');
            for (i, &v) in values[column..(column + width).min(values.len())]
                .iter()
                .enumerate()
            {
                if i > 0 {
                    self.buffer.push(b' ');
                }
                push_number(&mut self.buffer, v);
            }
            column += width;
        }
    }
}

/// A monotonic clock cheap enough to read at every row. On Linux it is
/// `CLOCK_MONOTONIC_COARSE`, the time of the last timer tick: a few ms old, plenty for a
/// 500 ms interval, and cheaper to read than `Instant::now`. Elsewhere, or should the call
/// fail, it is the time since the first call of [`elapsed_clock`].
#[cfg(target_os = "linux")]
fn coarse_clock() -> Duration {
    let mut now = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `now` is a valid timespec to write, and clock_gettime writes only it.
    // (It fails only for a clock id the kernel lacks: COARSE came in Linux 2.6.32.)
    if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC_COARSE, &mut now) } != 0 {
        return elapsed_clock();
    }
    // A monotonic clock's fields are never negative.
    Duration::new(now.tv_sec as u64, now.tv_nsec as u32)
}

#[cfg(not(target_os = "linux"))]
fn coarse_clock() -> Duration {
    elapsed_clock()
}

/// The time since this function was first called.
fn elapsed_clock() -> Duration {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed()
}

/// The shortest text that reads back as the same `f64`; exponent notation below 1e-5 and
/// from 1e16 on; integers and Booleans (as 0/1) without a fraction. This is the text of
/// Rust's `{}` (`{:e}` outside that range), digit for digit, at a fraction of its cost. ryu
/// writes it, except where the two could choose differently: a value exactly halfway between
/// two shortest texts, which ryu rounds to even and Rust up. There Rust's own formatting
/// does.
pub fn write_number(out: &mut impl Write, v: f64) -> std::io::Result<()> {
    if tie_possible(v) {
        let a = v.abs();
        return if (1e-5..1e16).contains(&a) {
            write!(out, "{v}")
        } else {
            write!(out, "{v:e}")
        };
    }
    // ryu writes what Rust's `{}` does with the same exponent thresholds, up to a
    // ".0" after whole numbers; and "NaN", "inf", "-inf".
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format(v).as_bytes();
    out.write_all(text.strip_suffix(b".0").unwrap_or(text))
}

/// [`write_number`] appended to a byte buffer: what [`CsvWriter`] does per value.
#[inline]
pub fn push_number(out: &mut Vec<u8>, v: f64) {
    // Writing into a Vec cannot fail.
    let _ = write_number(out, v);
}

/// Whether `v` may lie exactly halfway between two shortest decimals: ryu then takes
/// the even last digit and Rust's `{}` the one above (1 + 2⁻¹⁷ = 1.00000762939453125
/// is 1.0000076293945312 to ryu, 1.0000076293945313 to Rust). That needs an exact
/// decimal expansion of 16 to 18 significant digits (a shortest text has 16 or 17),
/// which only values with few significant bits have. Checked exactly: `v = m·2^e`
/// with `m` odd is `m·5^(−e)·10^e` for `e < 0` and `c·2^(e−j)·10^j` (`c = m/5^j`)
/// otherwise, and this significand has 16 to 18 digits. Conservative from 15.
fn tie_possible(v: f64) -> bool {
    if !v.is_finite() || v == 0.0 {
        return false;
    }
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, biased - 1075)
    };
    let (m, e) = (m >> m.trailing_zeros(), e + m.trailing_zeros() as i32);
    let significand: u128 = if e < 0 {
        // m·5^k >= 5^28 > 10^19 for k > 27.
        let k = e.unsigned_abs();
        if k > 27 {
            return false;
        }
        u128::from(m) * 5u128.pow(k)
    } else {
        let (mut c, mut j) = (m, 0);
        while c % 5 == 0 && j < e {
            c /= 5;
            j += 1;
        }
        // c·2^64 > 10^19.
        if e - j >= 64 {
            return false;
        }
        u128::from(c) << (e - j)
    };
    (10u128.pow(15)..10u128.pow(18)).contains(&significand)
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
        assert_eq!(text(1.0 + 2f64.powi(-17)), "1.0000076293945313");
        assert_eq!(text(1.5e300), "1.5e300");
        for v in [1e-7, 0.1, 123456.789, 6.02e23, -3.3e-9] {
            assert_eq!(text(v).parse::<f64>().unwrap(), v);
        }
    }

    /// What the result files wrote before ryu: Rust's shortest round-trip `{}`, and
    /// `{:e}` below 1e-5 and from 1e16 on. The reference for `write_number`.
    fn std_text(v: f64) -> String {
        let a = v.abs();
        if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
            format!("{v}")
        } else {
            format!("{v:e}")
        }
    }

    #[test]
    fn numbers_are_written_as_rusts_formatting_writes_them() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-5,
            1e16,
            1e15,
            9007199254740992.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        // The neighbours of every power of ten, where the notation and the number
        // of digits change.
        for e in -324..=308 {
            let p: f64 = format!("1e{e}").parse().unwrap();
            for bits in [p.to_bits().wrapping_sub(1), p.to_bits(), p.to_bits() + 1] {
                values.extend([f64::from_bits(bits), -f64::from_bits(bits)]);
            }
        }
        // Whole numbers (printed without ".0"), and a million random bit patterns
        // (xorshift64: every exponent and mantissa alike).
        values.extend((0..2000).map(|i| i as f64 * 0.5 - 10.0));
        // Exact ties between two shortest texts, where ryu alone would differ.
        values.extend([
            1.0 + 2f64.powi(-17),
            2f64.powi(-25),
            4132212325766.5 + 0.03125,
            1658206780088562.0 + 0.25,
        ]);
        // Values with few significant bits, at every magnitude: ties live there.
        for e in -60..=80 {
            for m in [1u64, 3, 5, 7, 0x1f_ffff, 0xa5_a5a5, 0x1234_5678_9abc] {
                values.push(m as f64 * 2f64.powi(e));
                values.push(1.0 + m as f64 * 2f64.powi(-e.abs() - 10));
            }
        }
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..1_000_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push(f64::from_bits(x));
        }
        for v in values {
            assert_eq!(text(v), std_text(v), "bits {:#018x}", v.to_bits());
        }
    }

    #[test]
    fn an_array_is_one_column_of_space_separated_elements() {
        // As FMPy's write_csv and fmusim write an FMI 3.0 array: named once.
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("out.csv");
        let mut w = CsvWriter::create(&path).unwrap();
        let names: Vec<String> = ["y", "v[1]", "v[2]", "v[3]", "n", "w[1]"]
            .map(String::from)
            .into();
        w.arrays(&[("v".into(), 1, 3), ("w".into(), 5, 1)]);
        w.header(&names).unwrap();
        w.row(0.0, &[0.5, 1.0, 2.0, -3.0, 4.0, 0.25]).unwrap();
        w.finish().unwrap();
        let csv = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            csv,
            "\"time\",\"y\",\"v\",\"n\",\"w\"\n0,0.5,1 2 -3,4,0.25\n"
        );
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

    thread_local! {
        /// The time on [`test_clock`], set by the test (each test has its thread).
        static NOW: std::cell::Cell<Duration> = const { std::cell::Cell::new(Duration::ZERO) };
    }

    fn test_clock() -> Duration {
        NOW.with(|now| now.get())
    }

    #[test]
    fn rows_reach_the_file_when_the_buffer_is_full_and_when_the_interval_passed() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("out.csv");
        let on_disk = || {
            std::fs::metadata(tmp.path().join("out.csv.partial"))
                .unwrap()
                .len()
        };
        let advance = |by: Duration| NOW.with(|now| now.set(now.get() + by));
        NOW.with(|now| now.set(Duration::from_secs(1000)));
        let mut w = CsvWriter::create_with_clock(&path, test_clock).unwrap();
        w.header(&["x".into()]).unwrap();
        let header = on_disk();
        assert_eq!(
            header,
            "\"time\",\"x\"\n".len() as u64,
            "the header at once"
        );
        // "0.25,0.5\n": 9 bytes a row.
        let rows = BUFFER_SIZE / 9;
        for _ in 0..rows {
            w.row(0.25, &[0.5]).unwrap();
        }
        assert_eq!(on_disk(), header, "below BUFFER_SIZE the rows wait");
        w.row(0.25, &[0.5]).unwrap();
        assert_eq!(
            on_disk(),
            header + 9 * (rows as u64 + 1),
            "a full buffer goes out"
        );
        let flushed = header + 9 * (rows as u64 + 1);
        advance(FLUSH_INTERVAL - Duration::from_millis(1));
        w.row(0.25, &[0.5]).unwrap();
        assert_eq!(on_disk(), flushed, "within the interval the row waits");
        advance(Duration::from_millis(1));
        assert_eq!(on_disk(), flushed, "nothing written by itself");
        // The next row once the interval has passed takes the waiting one along.
        w.row(0.25, &[0.5]).unwrap();
        assert_eq!(on_disk(), flushed + 9 * 2);
        // A clock that goes back (to before the last flush) delays, and cannot panic.
        advance(FLUSH_INTERVAL / 2);
        w.row(0.25, &[0.5]).unwrap();
        NOW.with(|now| now.set(Duration::ZERO));
        w.row(0.25, &[0.5]).unwrap();
        assert_eq!(on_disk(), flushed + 9 * 2);
        w.finish().unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), flushed + 9 * 4);
    }

    /// Counts this thread's allocations, for the test below (a test binary's allocator:
    /// the other tests only pay a thread-local increment).
    struct Counting;

    thread_local! {
        static ALLOCATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    // SAFETY: forwards to the system allocator; the counter is a const-initialised
    // thread local, which itself never allocates.
    unsafe impl std::alloc::GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
            // SAFETY: the caller's layout, passed on.
            unsafe { std::alloc::System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
            // SAFETY: memory the system allocator gave, with its layout.
            unsafe { std::alloc::System.dealloc(ptr, layout) }
        }
    }

    #[global_allocator]
    static COUNTING: Counting = Counting;

    #[test]
    fn writing_rows_allocates_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let mut w = CsvWriter::create(&tmp.path().join("out.csv")).unwrap();
        w.header(&["a".into(), "b".into(), "c".into(), "d".into()])
            .unwrap();
        // A tie (written by Rust's formatting) among them.
        let values = [0.1 + 0.2, -3.3e-9, 1e300, 1.0 + 2f64.powi(-17)];
        let before = ALLOCATIONS.with(|n| n.get());
        // Some 2.5 MB: the buffer goes to the file several times.
        for i in 0..50_000 {
            w.row(i as f64 * 1e-3, &values).unwrap();
        }
        assert_eq!(ALLOCATIONS.with(|n| n.get()) - before, 0);
        w.finish().unwrap();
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

    /// The child of [`rows_survive_a_crash`]: writes 1000 rows (in the buffer: far
    /// from full, and flushed only at the header) into `$CRASH_TEST_CSV`, then ends by
    /// the signal `$CRASH_TEST_SIGNAL` (`abort` for `abort()`).
    #[cfg(unix)]
    #[test]
    #[ignore = "run by rows_survive_a_crash in a child process"]
    fn crash_child() {
        let path = std::env::var_os("CRASH_TEST_CSV").unwrap();
        let mut w = CsvWriter::create(Path::new(&path)).unwrap();
        w.header(&["x".into()]).unwrap();
        w.keep_on_crash();
        for i in 0..1000 {
            w.row(i as f64, &[2.0 * i as f64]).unwrap();
        }
        match std::env::var("CRASH_TEST_SIGNAL").unwrap().as_str() {
            "abort" => std::process::abort(),
            // SAFETY: raise(3) with a valid signal number.
            signal => unsafe { libc::raise(signal.parse().unwrap()) },
        };
        panic!("the signal did not end the process");
    }

    #[cfg(unix)]
    #[test]
    fn rows_survive_a_crash() {
        use std::os::unix::process::ExitStatusExt;
        let tmp = tempfile::tempdir().unwrap();
        for (how, signal) in [
            ("11", libc::SIGSEGV),
            ("abort", libc::SIGABRT),
            ("15", libc::SIGTERM),
        ] {
            let csv = tmp.path().join(format!("{how}.csv"));
            let status = std::process::Command::new(std::env::current_exe().unwrap())
                .args(["--exact", "results::tests::crash_child", "--ignored"])
                .env("CRASH_TEST_CSV", &csv)
                .env("CRASH_TEST_SIGNAL", how)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .status()
                .unwrap();
            // Ended by the same signal as without the handler.
            assert_eq!(status.signal(), Some(signal), "{how}: {status:?}");
            let text = std::fs::read_to_string(csv.with_extension("csv.partial")).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines.len(), 1001, "{how}: the header and every row");
            assert_eq!(lines[1000], "999,1998", "{how}");
        }
    }
}
