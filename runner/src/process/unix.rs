//! How a process ends on Unix: by a signal, named in words; SIGTERM to ask a child
//! to end; the standard output taken with `dup`.

use std::fs::File;
use std::io;
use std::os::unix::process::ExitStatusExt;
use std::process::{Child, ExitStatus};

/// The name of a signal (`SIGSEGV`), for the ones a crash or a kill sends.
pub fn signal_name(signal: i32) -> Option<&'static str> {
    Some(match signal {
        libc::SIGHUP => "SIGHUP",
        libc::SIGINT => "SIGINT",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGILL => "SIGILL",
        libc::SIGTRAP => "SIGTRAP",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGUSR1 => "SIGUSR1",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGUSR2 => "SIGUSR2",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGALRM => "SIGALRM",
        libc::SIGTERM => "SIGTERM",
        libc::SIGXCPU => "SIGXCPU",
        libc::SIGXFSZ => "SIGXFSZ",
        libc::SIGSYS => "SIGSYS",
        _ => return None,
    })
}

/// A signal in words: "SIGSEGV (signal 11)".
pub fn signal_text(signal: i32) -> String {
    match signal_name(signal) {
        Some(name) => format!("{name} (signal {signal})"),
        None => format!("signal {signal}"),
    }
}

/// The signal that ended a process, in words, if a signal ended it.
pub fn killed_by(status: ExitStatus) -> Option<String> {
    status.signal().map(signal_text)
}

/// Sends SIGTERM to `child`, which is still running; `true`: it was asked.
pub(super) fn ask_to_end(child: &Child) -> io::Result<bool> {
    let pid = libc::pid_t::try_from(child.id())
        .map_err(|_| io::Error::other("the child's process id does not fit a pid_t"))?;
    // SAFETY: kill(2) with a process id of our own child, which has not been reaped
    // (the caller's try_wait found it running), so the id is not reused yet.
    unsafe { libc::kill(pid, libc::SIGTERM) };
    Ok(true)
}

/// In a child process: ends it (SIGKILL) when the process that started it ends, so
/// that no worker outlives a supervisor that was killed. Best effort: where it is
/// not available (macOS) the child still ends when its input closes.
pub fn die_with_parent() {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: prctl(PR_SET_PDEATHSIG) takes a signal number and changes nothing
        // but this process's own death signal.
        unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) };
        // SAFETY: getppid cannot fail. If the parent ended before the prctl, the
        // process was already given to init (or a subreaper): end now.
        if unsafe { libc::getppid() } == 1 {
            std::process::exit(1);
        }
    }
}

/// Takes this process's standard output for a protocol and returns it as a file. Everything
/// else written to file descriptor 1 from now on (a C FMU's `printf`) goes to standard error,
/// so that nothing but the protocol reaches the reader.
pub fn take_stdout() -> io::Result<File> {
    use std::os::fd::FromRawFd;
    io::Write::flush(&mut io::stdout())?;
    // SAFETY: dup and dup2 on the standard descriptors, which are open; the new
    // descriptor is owned by the returned File alone.
    unsafe {
        let protocol = libc::dup(1);
        if protocol < 0 || libc::dup2(2, 1) < 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(File::from_raw_fd(protocol))
    }
}

/// Nothing to do on Unix: a crash ends the process without a dialog.
pub fn no_crash_dialogs() {}
