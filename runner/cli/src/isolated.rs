//! `runner simulate` in a child process: the command runs itself again (with the hidden
//! `--child`, which runs in that process) and waits. So an FMU that crashes (SIGSEGV,
//! `abort()`) or hangs ends with a message naming the signal (or the timeout) and the last
//! good time. The rows before it are kept in `<out>.partial`. A run that ends normally is
//! the child's own, byte for byte: its output, its messages, its exit code.

use std::path::Path;
use std::process::{Command, ExitCode};
use std::time::Duration;

use runner::process;

/// How long a timed-out child may take to save its rows after SIGTERM before it is
/// killed: writing the buffer (at most some hundred KiB) takes milliseconds.
const GRACE: Duration = Duration::from_secs(2);

/// Runs this command again with `--child`, its result file `output`, and waits
/// at most `timeout` seconds for it.
pub fn simulate(output: &Path, timeout: Option<f64>) -> ExitCode {
    let failed = |message: String| {
        eprintln!("error: {message}");
        ExitCode::FAILURE
    };
    let exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => return failed(format!("cannot find the runner's own executable: {e}")),
    };
    let mut child = match Command::new(&exe)
        .args(std::env::args_os().skip(1))
        .arg("--child")
        .spawn()
    {
        Ok(child) => child,
        Err(e) => return failed(format!("cannot start {}: {e}", exe.display())),
    };
    let limit = timeout.map(Duration::from_secs_f64);
    let (status, timed_out) = match process::wait_until(&mut child, limit) {
        Ok(Some(status)) => (status, false),
        Ok(None) => match process::terminate(&mut child, GRACE) {
            Ok(status) => (status, true),
            Err(e) => return failed(format!("cannot stop the simulation: {e}")),
        },
        Err(e) => return failed(format!("cannot wait for the simulation: {e}")),
    };
    let what = match (timed_out, process::killed_by(status)) {
        (false, None) => {
            // The child ended by itself and said what it had to say.
            return ExitCode::from(status.code().map_or(1, |c| c.clamp(0, 255) as u8));
        }
        (true, _) => format!(
            "the simulation did not finish within {} s (--timeout) and was stopped",
            timeout.unwrap_or_default()
        ),
        (false, Some(signal)) => format!("the FMU crashed: {signal}"),
    };
    let partial = runner::results::partial_path(output);
    let after = match last_row_time(&partial) {
        Some(t) => format!(" after t = {t} (the last row written)"),
        None if partial.is_file() => " before the first row was written".to_string(),
        None => String::new(),
    };
    if partial.is_file() {
        failed(format!(
            "{what}{after}\nthe results up to there are in {}",
            partial.display()
        ))
    } else if output.is_file() {
        failed(format!(
            "{what} after the run had finished; the results are complete in {}",
            output.display()
        ))
    } else {
        failed(format!("{what} before it wrote any result"))
    }
}

/// The time of the last complete row of a result file (its first column), if it has
/// one after the header.
fn last_row_time(path: &Path) -> Option<f64> {
    let text = std::fs::read(path).ok()?;
    // A row is complete when its newline was written.
    let end = text.iter().rposition(|&b| b == b'\n')?;
    let start = text[..end]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let line = std::str::from_utf8(&text[start..end]).ok()?;
    line.split(',').next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_complete_row() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("out.csv.partial");
        std::fs::write(&p, "\"time\",\"y\"\n").unwrap();
        assert_eq!(last_row_time(&p), None);
        std::fs::write(&p, "\"time\",\"y\"\n0,1\n0.1,2\n0.2,3").unwrap();
        assert_eq!(last_row_time(&p), Some(0.1));
        std::fs::write(&p, "\"time\",\"y\"\n0,1\n0.1,2\n").unwrap();
        assert_eq!(last_row_time(&p), Some(0.1));
        assert_eq!(
            runner::results::partial_path(Path::new("a/b.csv")),
            Path::new("a/b.csv.partial")
        );
    }
}
