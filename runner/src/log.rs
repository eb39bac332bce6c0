//! Where an instance's log lines go: a sink of its own, which the version's logger
//! callback fills and errors read their last lines from.

use std::sync::{Arc, Mutex, MutexGuard};

use crate::error::LogLine;

/// Where an instance's log lines go. Each instance has its own.
pub type LogSink = Arc<Mutex<Vec<LogLine>>>;

/// Locks a sink; a poisoned one still takes and gives lines: the data is a plain Vec.
pub(crate) fn lock(sink: &LogSink) -> MutexGuard<'_, Vec<LogLine>> {
    sink.lock().unwrap_or_else(|e| e.into_inner())
}

/// Adds a line, and prints it to stderr first with `echo` unless it is an error
/// (Error and Fatal lines reach the user with the error that they explain).
pub(crate) fn push(sink: &LogSink, line: LogLine, echo: bool) {
    use crate::error::Status;
    if echo && line.status != Status::ERROR && line.status != Status::FATAL {
        eprintln!("{}: {line}", line.instance);
    }
    lock(sink).push(line);
}
