//! Child processes that may crash or hang. An FMU runs in one (a `runner simulate`,
//! a sweep point, a scenario of `runner test`). Then a segfault, an `abort()` or an
//! endless loop ends that child, not the runner. This module says how a child ended,
//! in words ("SIGSEGV (signal 11)"). It waits for a child with a deadline, ends it, and
//! keeps the last lines it wrote (an FMU's log) for the message.
//!
//! What differs between platforms is in `process/unix.rs` (signals) and
//! `process/windows.rs` (exception codes, the standard output handle, crash dialogs),
//! which export the same functions.

use std::collections::VecDeque;
use std::io::{self, BufRead, BufReader, Read};
use std::process::{Child, ExitStatus};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

#[cfg(unix)]
mod unix;
#[cfg(unix)]
use unix::ask_to_end;
#[cfg(unix)]
pub use unix::{
    die_with_parent, killed_by, no_crash_dialogs, signal_name, signal_text, take_stdout,
};

#[cfg(windows)]
mod windows;
#[cfg(windows)]
use windows::ask_to_end;
#[cfg(windows)]
pub use windows::{die_with_parent, exception_text, killed_by, no_crash_dialogs, take_stdout};

/// How a process ended: "exit code 3", or what ended it ("SIGSEGV (signal 11)",
/// "access violation (exception 0xC0000005)").
pub fn describe(status: ExitStatus) -> String {
    match (status.code(), killed_by(status)) {
        (_, Some(cause)) => cause,
        (Some(code), None) => format!("exit code {code}"),
        (None, None) => status.to_string(),
    }
}

/// Waits for `child` to end, at most `limit` (forever if `None`); `None` if it is
/// still running then.
pub fn wait_until(child: &mut Child, limit: Option<Duration>) -> io::Result<Option<ExitStatus>> {
    let Some(limit) = limit else {
        return child.wait().map(Some);
    };
    let start = Instant::now();
    // Short sleeps at first (most children end quickly), then up to 50 ms.
    let mut pause = Duration::from_millis(1);
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Some(status));
        }
        let left = limit.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Ok(None);
        }
        std::thread::sleep(pause.min(left));
        pause = (pause * 2).min(Duration::from_millis(50));
    }
}

/// Ends `child`: asked to end first where the platform can ask (SIGTERM, so that it
/// can save what it has: `runner simulate` writes its rows), killed if it is still
/// there after `grace`. On Windows it is killed at once (TerminateProcess): there a
/// crash-safe result file holds every row already (see
/// [`crate::results::CsvWriter::keep_on_crash`]).
pub fn terminate(child: &mut Child, grace: Duration) -> io::Result<ExitStatus> {
    if let Some(status) = child.try_wait()? {
        return Ok(status);
    }
    if ask_to_end(child)? {
        if let Some(status) = wait_until(child, Some(grace))? {
            return Ok(status);
        }
    }
    child.kill()?;
    child.wait()
}

/// The peak resident memory of process `pid` (`VmHWM` of /proc/PID/status), in KiB.
pub fn peak_rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// The file descriptors this process has open (entries of /proc/self/fd).
pub fn open_files() -> Option<usize> {
    Some(std::fs::read_dir("/proc/self/fd").ok()?.count())
}

/// How many of a stream's last lines a [`Tail`] keeps.
pub const TAIL_LINES: usize = 20;

/// The last lines of a child's stream (its stderr: an FMU's log), read by a thread
/// of its own until the stream ends.
pub struct Tail {
    lines: Arc<Mutex<(u64, VecDeque<String>)>>,
    reader: Option<JoinHandle<()>>,
}

impl Tail {
    /// Reads `stream` to its end, keeping the last [`TAIL_LINES`] lines.
    pub fn read(stream: impl Read + Send + 'static) -> Tail {
        let lines = Arc::new(Mutex::new((0u64, VecDeque::new())));
        let shared = lines.clone();
        let reader = std::thread::spawn(move || {
            let mut stream = BufReader::new(stream);
            let mut buf = Vec::new();
            // Lines of any bytes (an FMU may log Latin-1); each at most 4 KiB kept.
            while matches!(stream.read_until(b'\n', &mut buf), Ok(n) if n > 0) {
                let end = buf.len().min(4096);
                let line = String::from_utf8_lossy(&buf[..end]).trim_end().to_string();
                buf.clear();
                let mut kept = shared.lock().unwrap_or_else(|e| e.into_inner());
                kept.0 += 1;
                kept.1.push_back(line);
                if kept.1.len() > TAIL_LINES {
                    kept.1.pop_front();
                }
            }
        });
        Tail {
            lines,
            reader: Some(reader),
        }
    }

    /// How many lines were read so far: a mark for [`Tail::since`].
    pub fn mark(&self) -> u64 {
        self.lines.lock().unwrap_or_else(|e| e.into_inner()).0
    }

    /// The kept lines read after `mark`, once the stream has ended (the child is
    /// gone) or after waiting at most 1 s for it.
    pub fn since(&mut self, mark: u64) -> Vec<String> {
        if let Some(reader) = self.reader.take() {
            let start = Instant::now();
            while !reader.is_finished() && start.elapsed() < Duration::from_secs(1) {
                std::thread::sleep(Duration::from_millis(5));
            }
            if reader.is_finished() {
                let _ = reader.join();
            } else {
                self.reader = Some(reader);
            }
        }
        let kept = self.lines.lock().unwrap_or_else(|e| e.into_inner());
        let (read, lines) = (kept.0, &kept.1);
        let new = read.saturating_sub(mark).min(lines.len() as u64) as usize;
        lines.iter().skip(lines.len() - new).cloned().collect()
    }
}

/// `lines` as the end of an error message: "; its last lines on stderr:" and the
/// lines indented, or nothing.
pub fn last_lines(lines: &[String]) -> String {
    if lines.is_empty() {
        return String::new();
    }
    let mut out = String::from("; its last lines on stderr:");
    for line in lines {
        out.push_str("\n    ");
        out.push_str(line);
    }
    out
}

#[cfg(test)]
#[cfg(unix)]
mod tests {
    use super::*;
    use std::process::{Command, Stdio};

    #[test]
    fn signals_in_words() {
        assert_eq!(signal_text(11), "SIGSEGV (signal 11)");
        assert_eq!(signal_text(6), "SIGABRT (signal 6)");
        assert_eq!(signal_text(63), "signal 63");
        let status = Command::new("sh")
            .args(["-c", "kill -SEGV $$"])
            .status()
            .unwrap();
        assert_eq!(describe(status), "SIGSEGV (signal 11)");
        let status = Command::new("sh").args(["-c", "exit 3"]).status().unwrap();
        assert_eq!(describe(status), "exit code 3");
        assert_eq!(killed_by(status), None);
    }

    #[test]
    fn a_hang_is_ended_and_a_tail_kept() {
        let mut child = Command::new("sh")
            .args([
                "-c",
                "for i in $(seq 1 30); do echo line $i >&2; done; trap 'echo bye >&2; exit 7' TERM; while :; do sleep 0.01; done",
            ])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut tail = Tail::read(child.stderr.take().unwrap());
        assert_eq!(
            wait_until(&mut child, Some(Duration::from_millis(300))).unwrap(),
            None
        );
        let mark = tail.mark();
        let status = terminate(&mut child, Duration::from_secs(5)).unwrap();
        // The trap ran: SIGTERM came first, and the child could say goodbye.
        assert_eq!(status.code(), Some(7), "{status:?}");
        assert!(mark >= 30, "{mark}");
        assert_eq!(tail.since(mark), ["bye"]);
        let all = tail.since(0);
        assert_eq!(all.len(), TAIL_LINES);
        assert_eq!(all[0], "line 12");
        assert_eq!(all[TAIL_LINES - 1], "bye");
    }

    #[test]
    fn a_child_deaf_to_sigterm_is_killed() {
        let mut child = Command::new("sh")
            .args(["-c", "trap '' TERM; while :; do sleep 0.01; done"])
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
        let status = terminate(&mut child, Duration::from_millis(200)).unwrap();
        assert_eq!(describe(status), "SIGKILL (signal 9)");
    }

    #[test]
    fn memory_and_files_of_this_process() {
        // (Counts only: other tests of this process open files at the same time.)
        assert!(peak_rss_kib(std::process::id()).is_some_and(|k| k > 100));
        assert!(open_files().is_some_and(|n| n >= 3));
    }
}
