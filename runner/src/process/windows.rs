//! How a process ends on Windows. A crash is an unhandled exception, whose code (an NTSTATUS
//! such as 0xC0000005, an access violation) becomes the exit code. A child cannot be asked to
//! end, only terminated. The standard output is a handle.

use std::fs::File;
use std::io;
use std::process::{Child, ExitStatus};

use windows_sys::Win32::System::Console::{
    GetStdHandle, SetStdHandle, STD_ERROR_HANDLE, STD_OUTPUT_HANDLE,
};
use windows_sys::Win32::System::Diagnostics::Debug::{
    SetErrorMode, SetUnhandledExceptionFilter, EXCEPTION_EXECUTE_HANDLER, EXCEPTION_POINTERS,
    SEM_FAILCRITICALERRORS, SEM_NOGPFAULTERRORBOX, SEM_NOOPENFILEERRORBOX,
};

/// The name of an exception code that ends a process, for the ones a crash gives.
fn exception_name(code: u32) -> Option<&'static str> {
    Some(match code {
        0x8000_0003 => "breakpoint",
        0xC000_0005 => "access violation",
        0xC000_001D => "illegal instruction",
        0xC000_008C => "array bounds exceeded",
        0xC000_008E => "floating-point division by zero",
        0xC000_0090 => "invalid floating-point operation",
        0xC000_0094 => "integer division by zero",
        0xC000_0095 => "integer overflow",
        0xC000_00FD => "stack overflow",
        0xC000_0135 => "a DLL was not found",
        0xC000_0139 => "an entry point was not found",
        0xC000_013A => "Ctrl-C",
        0xC000_0142 => "a DLL failed to initialise",
        0xC000_0374 => "heap corruption",
        // __fastfail: abort() of the Universal CRT, a Rust panic that aborts.
        0xC000_0409 => "fail-fast exit (abort, or a stack buffer overrun)",
        _ => return None,
    })
}

/// An exception code in words: "access violation (exception 0xC0000005)".
pub fn exception_text(code: u32) -> String {
    match exception_name(code) {
        Some(name) => format!("{name} (exception 0x{code:08X})"),
        None => format!("exception 0x{code:08X}"),
    }
}

/// The C runtime's `abort()` ends a process with this exit code, not an exception.
const ABORT_EXIT_CODE: u32 = 3;

/// What ended a process abnormally, in words, if something did: an exit code that is
/// an NTSTATUS of error severity (0xC…) or a breakpoint, an exception; exit code 3,
/// `abort()`. (A program may exit with such a code itself; no runner process does:
/// it exits with 0, 1 or 2.)
pub fn killed_by(status: ExitStatus) -> Option<String> {
    let code = status.code()? as u32;
    if code == ABORT_EXIT_CODE {
        return Some(format!("abort() (exit code {code})"));
    }
    (code >> 30 == 0b11 || code == 0x8000_0003).then(|| exception_text(code))
}

/// Windows cannot ask a process to end (no SIGTERM): `false`, to kill it at once.
pub(super) fn ask_to_end(_: &Child) -> io::Result<bool> {
    Ok(false)
}

/// Not available on Windows: a worker still ends when its input closes.
pub fn die_with_parent() {}

/// Takes this process's standard output for a protocol: returns a duplicate of its handle as
/// a file. From now on both the standard output handle and the C runtime's descriptor 1 (a C
/// FMU's `printf`) point at standard error. So nothing but the protocol reaches the reader.
pub fn take_stdout() -> io::Result<File> {
    use std::os::windows::io::AsHandle;
    io::Write::flush(&mut io::stdout())?;
    let protocol = io::stdout().as_handle().try_clone_to_owned()?;
    // SAFETY: _dup2 on the C runtime's standard descriptors (it closes the old
    // descriptor 1, whose handle `protocol` duplicated); GetStdHandle and
    // SetStdHandle only read and set this process's standard handles.
    unsafe {
        // Best effort: a process without a C runtime descriptor 1 has nothing to move.
        libc::dup2(2, 1);
        if SetStdHandle(STD_OUTPUT_HANDLE, GetStdHandle(STD_ERROR_HANDLE)) == 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(File::from(protocol))
}

/// Turns off the dialogs Windows shows when a process crashes or a DLL is missing. They would
/// hold a crashed child until someone clicks them away; the error mode is inherited by the
/// child processes started from now on. A crash then ends this process at once, with the
/// exception's code as its exit code, without starting a debugger (Windows Error Reporting;
/// Wine's winedbg, which ignores the error mode).
pub fn no_crash_dialogs() {
    // SAFETY: SetErrorMode changes only this process's error mode;
    // SetUnhandledExceptionFilter takes a function that is valid for the whole
    // process (a plain fn item).
    unsafe {
        SetErrorMode(SEM_FAILCRITICALERRORS | SEM_NOGPFAULTERRORBOX | SEM_NOOPENFILEERRORBOX);
        SetUnhandledExceptionFilter(Some(end_at_once));
    }
}

/// The last chance of an exception nothing handled: end the process with its code.
unsafe extern "system" fn end_at_once(_: *const EXCEPTION_POINTERS) -> i32 {
    EXCEPTION_EXECUTE_HANDLER
}
