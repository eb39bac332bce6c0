//! The raw FMI 3.0 C ABI of an FMU binary: the functions a Co-Simulation importer
//! calls, as public function pointers, and the logger that routes an instance's
//! messages into its own [`LogSink`]. FMI 3.0's logger callback is not variadic (the
//! FMU formats the message), so no C shim is needed; it is not given the instance
//! name either, so the environment carries it.

use std::ffi::{c_char, CStr};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use ::fmi3::abi::{self, InstanceEnvironment, LogMessageCallback};

use crate::error::{Error, FmiVersion, LogLine, Result, Status};
use crate::log::{lock, push, LogSink};

/// What `instanceEnvironment` points at.
struct LogTarget {
    instance: String,
    sink: LogSink,
    /// Also print the lines to stderr as they arrive (for the CLI).
    echo: bool,
}

/// # Safety
/// `env` is the `LogTarget` of a live [`Logger`]; the strings are NULL or
/// NUL-terminated.
unsafe extern "C" fn log_message(
    env: InstanceEnvironment,
    status: abi::Status,
    category: abi::String,
    message: abi::String,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-NULL strings from the FMU are NUL-terminated (FMI 3.0).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let (category, message) = (text(category), text(message));
    // No panic may unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: see the function's contract.
        let target = unsafe { &*(env as *const LogTarget) };
        let line = LogLine {
            instance: target.instance.clone(),
            status: Status(status.0),
            category,
            message,
            version: FmiVersion::Fmi3,
        };
        push(&target.sink, line, target.echo);
    });
}

/// The logger of one FMI 3.0 instance and the environment it is called with. Keep it
/// alive until `fmi3FreeInstance` has returned: the FMU may keep the pointer.
pub struct Logger {
    target: Box<LogTarget>,
}

impl Logger {
    /// A logger into `sink` for the instance `instance`; with `echo`, lines of status
    /// OK, Warning and Discard are printed to stderr as well.
    pub fn new(instance: &str, sink: LogSink, echo: bool) -> Logger {
        Logger {
            target: Box::new(LogTarget {
                instance: instance.to_string(),
                sink,
                echo,
            }),
        }
    }

    /// The `instanceEnvironment` to pass to `fmi3Instantiate*`.
    pub fn environment(&self) -> InstanceEnvironment {
        &*self.target as *const LogTarget as InstanceEnvironment
    }

    /// The `logMessage` callback to pass with [`Logger::environment`].
    pub fn callback(&self) -> LogMessageCallback {
        log_message
    }

    pub fn sink(&self) -> &LogSink {
        &self.target.sink
    }

    /// A copy of the lines logged so far.
    pub fn lines(&self) -> Vec<LogLine> {
        lock(self.sink()).clone()
    }
}

impl fmt::Debug for Logger {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Logger")
    }
}

/// Declares [`Library`] from one list: field, type alias of `fmi3::abi`, C name.
macro_rules! library {
    ($($field:ident: $ty:ident = $name:literal,)*) => {
        /// An FMI 3.0 binary with the functions of a Co-Simulation importer resolved.
        /// The pointers are valid while this value lives; calling them is `unsafe` and
        /// follows the FMI 3.0 standard's rules.
        pub struct Library {
            $(#[doc = concat!("`", $name, "`")] pub $field: abi::$ty,)*
            path: PathBuf,
            /// Set when any instance returned fmi3Fatal: see [`Library::is_fatal`].
            /// Shared with the instances, which test it before every call.
            fatal: Arc<AtomicBool>,
            _library: libloading::Library,
        }

        /// The C names the runner resolves.
        pub const RESOLVED_NAMES: &[&str] = &[$($name),*];

        impl Library {
            /// Loads a shared library and resolves the functions the runner calls;
            /// fails on the first missing one, naming it. Other functions of FMI 3.0
            /// (Model Exchange, Scheduled Execution, clocks, derivatives, FMU states)
            /// need not be there.
            pub fn load(path: &Path) -> Result<Library> {
                let library = crate::dylib::open(path)?;
                $(
                    // SAFETY: the symbol is declared by FMI 3.0 with this type.
                    let $field = *unsafe { library.get::<abi::$ty>(concat!($name, "\0").as_bytes()) }
                        .map_err(|_| Error::MissingSymbol {
                            library: path.to_path_buf(),
                            symbol: $name,
                            version: FmiVersion::Fmi3,
                            required: "the runner calls it for a Co-Simulation FMU",
                        })?;
                )*
                Ok(Library {
                    $($field,)*
                    path: path.to_path_buf(),
                    fatal: Default::default(),
                    _library: library,
                })
            }
        }
    };
}

library! {
    get_version: Fmi3GetVersion = "fmi3GetVersion",
    set_debug_logging: Fmi3SetDebugLogging = "fmi3SetDebugLogging",
    instantiate_co_simulation: Fmi3InstantiateCoSimulation = "fmi3InstantiateCoSimulation",
    free_instance: Fmi3FreeInstance = "fmi3FreeInstance",
    enter_initialization_mode: Fmi3EnterInitializationMode = "fmi3EnterInitializationMode",
    exit_initialization_mode: Fmi3ExitInitializationMode = "fmi3ExitInitializationMode",
    terminate: Fmi3Terminate = "fmi3Terminate",
    reset: Fmi3Reset = "fmi3Reset",
    get_float64: Fmi3GetFloat64 = "fmi3GetFloat64",
    get_int32: Fmi3GetInt32 = "fmi3GetInt32",
    get_int64: Fmi3GetInt64 = "fmi3GetInt64",
    get_boolean: Fmi3GetBoolean = "fmi3GetBoolean",
    get_string: Fmi3GetString = "fmi3GetString",
    set_float64: Fmi3SetFloat64 = "fmi3SetFloat64",
    set_int32: Fmi3SetInt32 = "fmi3SetInt32",
    set_int64: Fmi3SetInt64 = "fmi3SetInt64",
    set_boolean: Fmi3SetBoolean = "fmi3SetBoolean",
    set_string: Fmi3SetString = "fmi3SetString",
    do_step: Fmi3DoStep = "fmi3DoStep",
}

impl Library {
    /// The shared library's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether an instance of this binary returned fmi3Fatal: "the model computations
    /// are irreparably corrupted for all FMU instances", so no function of any of its
    /// instances may be called again, not even fmi3FreeInstance.
    #[inline]
    pub fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::Acquire)
    }

    /// The flag [`Library::is_fatal`] reads, for an instance to test without going
    /// through the library.
    pub(crate) fn fatal_flag(&self) -> &Arc<AtomicBool> {
        &self.fatal
    }
}

impl fmt::Debug for Library {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Library").field("path", &self.path).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_functions_of_fmi3() {
        for name in RESOLVED_NAMES {
            assert!(abi::FUNCTION_NAMES.contains(name), "{name}");
        }
    }

    #[test]
    fn the_logger_names_its_instance() {
        let logger = Logger::new("i1", LogSink::default(), false);
        // SAFETY: the logger's own callback and environment, valid C strings or NULL.
        unsafe {
            (logger.callback())(
                logger.environment(),
                abi::Status::WARNING,
                c"cat".as_ptr(),
                c"text".as_ptr(),
            );
            (logger.callback())(
                logger.environment(),
                abi::Status::OK,
                std::ptr::null(),
                std::ptr::null(),
            );
        }
        let lines = logger.lines();
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0].instance, "i1");
        assert_eq!(lines[0].to_string(), "[fmi3Warning] cat: text");
        assert_eq!(
            (lines[1].category.as_str(), lines[1].message.as_str()),
            ("", "")
        );
    }

    #[test]
    fn missing_library_is_named() {
        let e = Library::load(Path::new("/nonexistent/x.so"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/x.so"), "{e}");
    }
}
