//! The raw FMI 2.0 C ABI of an FMU binary: every `fmi2*` function as a public function
//! pointer, and the callbacks (the C logger shim, `calloc`/`free`) that route an
//! instance's log messages into its own [`LogSink`].
//!
//! This is the layer under [`crate::Instance`]; use it directly to call an FMU in ways
//! the safe wrapper forbids, such as an illegal call sequence:
//!
//! ```no_run
//! use std::ffi::CString;
//! use fmi2::abi::{self, Status};
//! use runner::fmi2::{Callbacks, Library};
//!
//! let lib = Library::load("unpacked/binaries/linux64/Engine.so".as_ref())?;
//! let callbacks = Callbacks::new(); // owns the log sink; must outlive the instance
//! let name = CString::new("e1").unwrap();
//! let guid = CString::new("{the guid of modelDescription.xml}").unwrap();
//! let resources = CString::new("file:///tmp/unpacked/resources").unwrap();
//! let c = unsafe {
//!     (lib.instantiate)(name.as_ptr(), abi::CO_SIMULATION, guid.as_ptr(),
//!                       resources.as_ptr(), callbacks.as_ptr(), abi::FALSE, abi::FALSE)
//! };
//! assert!(!c.is_null(), "{:?}", callbacks.lines());
//! // fmi2DoStep before initialization is an illegal call sequence:
//! let status = unsafe { (lib.do_step)(c, 0.0, 0.1, abi::TRUE) };
//! assert_eq!(status, Status::ERROR);
//! assert!(callbacks.lines().iter().any(|l| l.message.contains("illegal call sequence")));
//! unsafe { (lib.free_instance)(c) };
//! # Ok::<(), runner::Error>(())
//! ```
//!
//! A [`crate::Fmu`] gives the unpacked folder, the GUID and an `Arc<Library>` of an
//! FMI 2.0 `.fmu` file: `Fmu::load(path)?.library().fmi2()`.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::fmt;
use std::path::{Path, PathBuf};

use ::fmi2::abi::{self, CallbackFunctions, ComponentEnvironment, Status};

use crate::error::{Error, FmiVersion, LogLine, Result};
pub use crate::log::LogSink;
use crate::log::{lock, push};

extern "C" {
    /// The variadic `fmi2CallbackLogger`, in `c/logger.c`.
    fn runner_fmi2_logger(
        env: ComponentEnvironment,
        instance_name: *const c_char,
        status: Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(ptr: *mut c_void);
}

type ForwardFn = unsafe extern "C" fn(
    target: *const LogTarget,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// What `componentEnvironment` points at. The C shim reads only `forward`, the first
/// field (`repr(C)`), and calls it with the formatted message.
#[repr(C)]
struct LogTarget {
    forward: ForwardFn,
    sink: LogSink,
    /// Also print the lines to stderr as they arrive (for the CLI); Error and Fatal
    /// lines reach the user with the error that they explain instead.
    echo: bool,
}

/// # Safety
/// `target` is the `LogTarget` of a live [`Callbacks`]; the strings are NULL or
/// NUL-terminated.
unsafe extern "C" fn forward(
    target: *const LogTarget,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-NULL strings from the FMU are NUL-terminated (FMI 2.0).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let line = LogLine {
        instance: text(instance_name),
        status: crate::error::Status(status),
        category: text(category),
        message: text(message),
        version: FmiVersion::Fmi2,
    };
    // No panic may unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: see the function's contract.
        let target = unsafe { &*target };
        push(&target.sink, line, target.echo);
    });
}

/// An `fmi2CallbackFunctions` whose logger writes into a [`LogSink`], and whose
/// memory functions are `calloc`/`free`. Keep it alive (and unmoved is not needed: the
/// struct and its environment are boxed) until `fmi2FreeInstance` has returned: an
/// FMU may keep the pointer.
pub struct Callbacks {
    functions: Box<CallbackFunctions>,
    target: Box<LogTarget>,
}

// SAFETY: the raw pointers point into `target`, owned by this value; the sink is
// behind a Mutex, so the FMU may log from any thread.
unsafe impl Send for Callbacks {}

impl Callbacks {
    /// Callbacks with a new, empty sink.
    pub fn new() -> Callbacks {
        Callbacks::with_sink(LogSink::default(), false)
    }

    /// Callbacks that log into `sink`; with `echo`, lines of status OK, Warning and
    /// Discard are printed to stderr as well.
    pub fn with_sink(sink: LogSink, echo: bool) -> Callbacks {
        let target = Box::new(LogTarget {
            forward,
            sink,
            echo,
        });
        let env = &*target as *const LogTarget as ComponentEnvironment;
        let functions = Box::new(CallbackFunctions {
            // SAFETY: the C definition has exactly the signature of fmi2CallbackLogger.
            logger: Some(runner_fmi2_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: env,
        });
        Callbacks { functions, target }
    }

    /// The pointer to pass to `fmi2Instantiate`.
    pub fn as_ptr(&self) -> *const CallbackFunctions {
        &*self.functions
    }

    pub fn sink(&self) -> &LogSink {
        &self.target.sink
    }

    /// A copy of the lines logged so far.
    pub fn lines(&self) -> Vec<LogLine> {
        lock(self.sink()).clone()
    }
}

impl std::fmt::Debug for Callbacks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Callbacks")
    }
}

impl Default for Callbacks {
    fn default() -> Self {
        Callbacks::new()
    }
}

/// Declares [`Library`] from one list: field, type alias of `fmi2::abi`, C name.
macro_rules! library {
    ($($field:ident: $ty:ident = $name:literal,)*) => {
        /// An FMU binary with all 34 FMI 2.0 functions resolved. The pointers are
        /// valid while this value lives; calling them is `unsafe` and follows the FMI
        /// 2.0 standard's rules.
        pub struct Library {
            $(#[doc = concat!("`", $name, "`")] pub $field: abi::$ty,)*
            path: PathBuf,
            /// Set when any instance returned fmi2Fatal: see [`Library::is_fatal`].
            /// Shared with the instances, which test it before every call.
            fatal: std::sync::Arc<std::sync::atomic::AtomicBool>,
            _library: libloading::Library,
        }

        /// The C names in declaration order (checked against `fmi2::abi` by a test).
        #[cfg(test)]
        const DECLARED_NAMES: &[&str] = &[$($name),*];

        impl Library {
            /// Loads a shared library and resolves every FMI 2.0 function; fails on
            /// the first missing one, naming it.
            ///
            /// Every symbol the library needs is bound now (`RTLD_NOW`): one that
            /// nothing provides fails the load, naming it, rather than killing the
            /// process at its first call. Loading runs the library's initialisers:
            /// an FMU is trusted code.
            pub fn load(path: &Path) -> Result<Library> {
                let library = crate::dylib::open(path)?;
                $(
                    // SAFETY: the symbol is declared by FMI 2.0 with this type.
                    let $field = *unsafe { library.get::<abi::$ty>(concat!($name, "\0").as_bytes()) }
                        .map_err(|_| Error::MissingSymbol {
                            library: path.to_path_buf(),
                            symbol: $name,
                            version: FmiVersion::Fmi2,
                            required: "an FMI 2.0 binary must export all 34 of them",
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
    get_types_platform: Fmi2GetTypesPlatform = "fmi2GetTypesPlatform",
    get_version: Fmi2GetVersion = "fmi2GetVersion",
    set_debug_logging: Fmi2SetDebugLogging = "fmi2SetDebugLogging",
    instantiate: Fmi2Instantiate = "fmi2Instantiate",
    free_instance: Fmi2FreeInstance = "fmi2FreeInstance",
    setup_experiment: Fmi2SetupExperiment = "fmi2SetupExperiment",
    enter_initialization_mode: Fmi2EnterInitializationMode = "fmi2EnterInitializationMode",
    exit_initialization_mode: Fmi2ExitInitializationMode = "fmi2ExitInitializationMode",
    terminate: Fmi2Terminate = "fmi2Terminate",
    reset: Fmi2Reset = "fmi2Reset",
    get_real: Fmi2GetReal = "fmi2GetReal",
    get_integer: Fmi2GetInteger = "fmi2GetInteger",
    get_boolean: Fmi2GetBoolean = "fmi2GetBoolean",
    get_string: Fmi2GetString = "fmi2GetString",
    set_real: Fmi2SetReal = "fmi2SetReal",
    set_integer: Fmi2SetInteger = "fmi2SetInteger",
    set_boolean: Fmi2SetBoolean = "fmi2SetBoolean",
    set_string: Fmi2SetString = "fmi2SetString",
    get_fmu_state: Fmi2GetFmuState = "fmi2GetFMUstate",
    set_fmu_state: Fmi2SetFmuState = "fmi2SetFMUstate",
    free_fmu_state: Fmi2FreeFmuState = "fmi2FreeFMUstate",
    serialized_fmu_state_size: Fmi2SerializedFmuStateSize = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: Fmi2SerializeFmuState = "fmi2SerializeFMUstate",
    de_serialize_fmu_state: Fmi2DeSerializeFmuState = "fmi2DeSerializeFMUstate",
    get_directional_derivative: Fmi2GetDirectionalDerivative = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: Fmi2SetRealInputDerivatives = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: Fmi2GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives",
    do_step: Fmi2DoStep = "fmi2DoStep",
    cancel_step: Fmi2CancelStep = "fmi2CancelStep",
    get_status: Fmi2GetStatus = "fmi2GetStatus",
    get_real_status: Fmi2GetRealStatus = "fmi2GetRealStatus",
    get_integer_status: Fmi2GetIntegerStatus = "fmi2GetIntegerStatus",
    get_boolean_status: Fmi2GetBooleanStatus = "fmi2GetBooleanStatus",
    get_string_status: Fmi2GetStringStatus = "fmi2GetStringStatus",
}

impl Library {
    /// The shared library's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether an instance of this binary returned fmi2Fatal: "the model computations
    /// are irreparably corrupted for all FMU instances" (FMI 2.0), so no function of
    /// any of its instances may be called again, not even fmi2FreeInstance.
    // Checked before every call of every instance, also from other crates.
    #[inline]
    pub fn is_fatal(&self) -> bool {
        self.fatal.load(std::sync::atomic::Ordering::Acquire)
    }

    /// The flag [`Library::is_fatal`] reads, for an instance to test without going
    /// through the library.
    pub(crate) fn fatal_flag(&self) -> &std::sync::Arc<std::sync::atomic::AtomicBool> {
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
    fn declares_every_fmi2_function_in_order() {
        assert_eq!(DECLARED_NAMES, &abi::FUNCTION_NAMES[..]);
    }

    #[test]
    fn c_logger_formats_and_forwards() {
        let callbacks = Callbacks::new();
        // SAFETY: as_ptr points to the callback struct that `callbacks` owns.
        let functions = unsafe { &*callbacks.as_ptr() };
        let logger = functions.logger.unwrap();
        let env = functions.component_environment;
        let long = "x".repeat(5000);
        let long_c = std::ffi::CString::new(long.clone()).unwrap();
        // SAFETY: the shim's logger with its own environment, printf formats whose
        // arguments match, valid C strings (or NULL where the shim allows it).
        unsafe {
            logger(
                env,
                c"i1".as_ptr(),
                Status::WARNING,
                c"cat".as_ptr(),
                c"%s and %d".as_ptr(),
                c"text".as_ptr(),
                42 as c_int,
            );
            // A message longer than the shim's stack buffer, NULL category and name.
            logger(
                env,
                std::ptr::null(),
                Status::OK,
                std::ptr::null(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
            logger(
                env,
                c"i1".as_ptr(),
                Status::ERROR,
                c"c".as_ptr(),
                std::ptr::null(),
            );
        }
        let lines = callbacks.lines();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0].instance, "i1");
        assert_eq!(lines[0].status, crate::error::Status::WARNING);
        assert_eq!(lines[0].category, "cat");
        assert_eq!(lines[0].message, "text and 42");
        assert_eq!(lines[0].to_string(), "[fmi2Warning] cat: text and 42");
        assert_eq!(lines[1].message, long);
        assert_eq!(lines[1].category, "");
        assert_eq!(lines[1].instance, "");
        assert_eq!(lines[2].message, "");
    }

    #[test]
    fn memory_callbacks_work() {
        let callbacks = Callbacks::new();
        // SAFETY: as_ptr points to the callback struct that `callbacks` owns.
        let functions = unsafe { &*callbacks.as_ptr() };
        // SAFETY: calloc/free through the shim; the block is 4 u64 long and freed once.
        unsafe {
            let p = (functions.allocate_memory.unwrap())(4, 8) as *mut u64;
            assert!(!p.is_null());
            assert_eq!(*p.add(3), 0, "calloc zeroes");
            (functions.free_memory.unwrap())(p.cast());
        }
    }

    #[test]
    fn missing_library_is_named() {
        let e = Library::load(Path::new("/nonexistent/x.so"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/x.so"), "{e}");
    }
}
