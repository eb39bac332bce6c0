//! A safe Co-Simulation instance of an FMI 2.0 or 3.0 FMU, whose type follows the
//! state machine the two versions share:
//!
//! ```text
//! Instance::instantiate ─▶ Instance<Instantiated> ─enter_initialization_mode─▶
//!     Instance<Initializing> ─exit_initialization_mode─▶ Instance<Stepping> ⟲ do_step
//! ```
//!
//! A call the standard does not allow in a state does not exist on that state's type:
//! the setters exist in every state, the getters only from initialization mode on
//! ([`Readable`]), `fmi2DoStep` and `fmi2Terminate` only once initialized. Dropping an
//! instance calls `fmi2Terminate` (only if `fmi2ExitInitializationMode` succeeded and
//! no error happened since: FMI 2.0 allows it in stepComplete, stepFailed and
//! stepCanceled only) and then `fmi2FreeInstance`; after `fmi2Fatal` it calls nothing,
//! as the standard demands. The same holds for the `fmi3` functions.
//!
//! The calls go to the version's instance at the C ABI (`fmi2::cs`, `fmi3::cs`); this
//! type keeps what both share: the states, the refusals after a failure, the errors.
//! The API is FMI 2.0's (`fmi2SetupExperiment` comes before initialization mode; an
//! FMI 3.0 instance passes its arguments to `fmi3EnterInitializationMode`), with
//! Booleans as `i32` whatever the version.
//!
//! Reading a variable before initialization mode does not compile:
//!
//! ```compile_fail
//! # fn f(i: &mut runner::Instance<runner::Instantiated>) -> runner::Result<()> {
//! let mut y = [0.0];
//! i.get_real(&[1], &mut y)?; // fmi2GetReal is illegal in state instantiated
//! # Ok(()) }
//! ```
//!
//! from initialization mode on it does:
//!
//! ```
//! # fn f(i: &mut runner::Instance<runner::Initializing>) -> runner::Result<()> {
//! let mut y = [0.0];
//! i.get_real(&[1], &mut y)?;
//! # Ok(()) }
//! ```

use std::ffi::{c_void, CString};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::cache::EntryLock;
use crate::error::{Error, FmiVersion, Log, LogLine, Result, Status, LOG_LINES_IN_ERRORS};
use crate::fmu::{Binary, Fmu};
use crate::log::{lock, LogSink};
use crate::{fmi2, fmi3};

/// A value reference: `fmi2ValueReference`, `fmi3ValueReference`.
pub type ValueReference = u32;

/// State marker: instantiated, before initialization.
#[derive(Debug)]
pub enum Instantiated {}
/// State marker: in initialization mode.
#[derive(Debug)]
pub enum Initializing {}
/// State marker: initialized; `fmi2DoStep` may be called.
#[derive(Debug)]
pub enum Stepping {}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Initializing {}
    impl Sealed for super::Stepping {}
}

/// The states in which FMI 2.0 allows `fmi2Get*`: initialization mode and after (not
/// instantiated, where outputs are not computed yet).
pub trait Readable: sealed::Sealed {}
impl Readable for Initializing {}
impl Readable for Stepping {}

/// How to instantiate.
#[derive(Debug, Clone, Copy, Default)]
pub struct InstanceOptions {
    /// `loggingOn` of `fmi2Instantiate`.
    pub logging_on: bool,
    /// Print the FMU's log lines to stderr as they arrive (errors come with the
    /// error they explain instead).
    pub echo: bool,
}

/// What became of a `fmi2DoStep`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    Complete,
    /// `fmi2Discard`: the FMU could not complete the step. `terminated` is its answer
    /// to `fmi2GetBooleanStatus(fmi2Terminated)`, `last_successful_time` to
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)` (`None` where it gave none). For
    /// FMI 3.0: `fmi3Discard`, or a step that completed and asked to terminate the
    /// simulation (then [`Instance::step_discarded`] is false), with `fmi3DoStep`'s
    /// own `terminateSimulation` and `lastSuccessfulTime`.
    Discarded {
        terminated: bool,
        last_successful_time: Option<f64>,
    },
}

/// An FMU instance in state `S`; see the module documentation.
#[derive(Debug)]
pub struct Instance<S> {
    core: Core,
    state: PhantomData<S>,
}

/// The version's instance at the C ABI.
#[derive(Debug)]
enum Raw {
    Fmi2(fmi2::cs::Cs),
    Fmi3(fmi3::cs::Cs),
}

/// A function by its name in each version: `[fmi2 name, fmi3 name]`. Chosen only
/// where a message needs it, out of the step loop.
type Name = [&'static str; 2];

#[derive(Debug)]
struct Core {
    raw: Raw,
    /// The binary's fatal flag (set when any of its instances returned a fatal
    /// status), tested before every call without matching on the version.
    fatal: Arc<AtomicBool>,
    version: FmiVersion,
    name: String,
    /// The `.fmu` (or folder) it was instantiated from, for error messages.
    fmu: std::path::PathBuf,
    /// fmi2ExitInitializationMode succeeded: from here on, fmi2Terminate is due
    /// before fmi2FreeInstance (and not before: it is illegal in initialization mode).
    initialized: bool,
    terminated: bool,
    /// The first call that failed: after it only the standard's few calls are made.
    failed: Option<(&'static str, Status)>,
    /// The FMU's cache entry stays locked while an instance of it lives (after
    /// `raw`: released once the instance is freed).
    _entry: Option<Arc<EntryLock>>,
}

impl Instance<Instantiated> {
    /// `fmi2Instantiate` (or `fmi3InstantiateCoSimulation`) as a Co-Simulation slave,
    /// with a log sink of its own.
    pub fn instantiate(fmu: &Fmu, name: &str, options: InstanceOptions) -> Result<Self> {
        let version = fmu.version();
        let function = match version {
            FmiVersion::Fmi2 => "fmi2Instantiate",
            FmiVersion::Fmi3 => "fmi3InstantiateCoSimulation",
        };
        let c_name = c_string(name, "instance name")?;
        let guid = c_string(fmu.guid(), "GUID")?;
        if fmu.library().is_fatal() {
            return Err(Error::Setup(format!(
                "instance \"{name}\" of {}: cannot call {function}: another instance \
                 of this FMU returned {} before (load the FMU anew to start over)",
                fmu.path().display(),
                Status::FATAL.name(version)
            )));
        }
        let refused = |log: Vec<LogLine>| Error::Instantiate {
            fmu: fmu.path().to_path_buf(),
            instance: name.to_string(),
            function,
            guid: fmu.guid().to_string(),
            log: Log(log),
        };
        let raw = match fmu.library() {
            Binary::Fmi2(library) => {
                let resources = c_string(&fmu.resource_uri(), "resource location")?;
                let callbacks = fmi2::Callbacks::with_sink(LogSink::default(), options.echo);
                fmi2::cs::Cs::instantiate(
                    Arc::clone(library),
                    &c_name,
                    &guid,
                    &resources,
                    callbacks,
                    options.logging_on,
                )
                .map(Raw::Fmi2)
                .map_err(|callbacks| refused(callbacks.lines()))?
            }
            Binary::Fmi3(library) => {
                let resources = c_string(&fmu.resource_path(), "resource path")?;
                let logger = fmi3::Logger::new(name, LogSink::default(), options.echo);
                fmi3::cs::Cs::instantiate(
                    Arc::clone(library),
                    &c_name,
                    &guid,
                    &resources,
                    logger,
                    options.logging_on,
                )
                .map(Raw::Fmi3)
                .map_err(|logger| refused(logger.lines()))?
            }
        };
        let fatal = match &raw {
            Raw::Fmi2(r) => Arc::clone(r.library().fatal_flag()),
            Raw::Fmi3(r) => Arc::clone(r.library().fatal_flag()),
        };
        Ok(Instance::wrap(Core {
            raw,
            fatal,
            version,
            name: name.to_string(),
            fmu: fmu.path().to_path_buf(),
            initialized: false,
            terminated: false,
            failed: None,
            _entry: fmu.entry().cloned(),
        }))
    }

    /// `fmi2SetupExperiment`. An FMI 3.0 instance keeps the values for
    /// `fmi3EnterInitializationMode`, which takes them.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        const NAME: Name = ["fmi2SetupExperiment", "fmi3EnterInitializationMode"];
        self.core.usable(NAME)?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(r) => r.setup_experiment(tolerance, start_time, stop_time),
            Raw::Fmi3(r) => r.setup_experiment(tolerance, start_time, stop_time),
        };
        self.core.check(NAME, status)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(mut self) -> Result<Instance<Initializing>> {
        const NAME: Name = ["fmi2EnterInitializationMode", "fmi3EnterInitializationMode"];
        self.core.usable(NAME)?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(r) => r.enter_initialization_mode(),
            Raw::Fmi3(r) => r.enter_initialization_mode(),
        };
        self.core.check(NAME, status)?;
        Ok(Instance::wrap(self.core))
    }
}

impl Instance<Initializing> {
    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(mut self) -> Result<Instance<Stepping>> {
        const NAME: Name = ["fmi2ExitInitializationMode", "fmi3ExitInitializationMode"];
        self.core.usable(NAME)?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(r) => r.exit_initialization_mode(),
            Raw::Fmi3(r) => r.exit_initialization_mode(),
        };
        self.core.check(NAME, status)?;
        self.core.initialized = true;
        Ok(Instance::wrap(self.core))
    }
}

impl Instance<Stepping> {
    /// `fmi2DoStep` from `time` over `step`. `fmi2Discard` is an outcome, not an
    /// error: the caller decides how to end the run.
    // Called at every step, from other crates too: inlining lets the checks fold
    // into the caller's loop (the version's match grows the body past what `#[inline]`
    // alone inlines); the failure paths and the FMI 3.0 calls stay out of line.
    #[inline(always)]
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        const NAME: Name = ["fmi2DoStep", "fmi3DoStep"];
        self.core.usable(NAME)?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(r) => r.do_step(time, step),
            Raw::Fmi3(r) => {
                let status = r.do_step(time, step);
                // A step that completed and asks to end the run ends it as a
                // discarded step does, but leaves the instance usable.
                if r.terminate_requested() && (status == Status::OK || status == Status::WARNING) {
                    return Ok(self.discarded());
                }
                status
            }
        };
        if status == Status::DISCARD {
            self.core.failed = Some((self.core.pick(NAME), status));
            return Ok(self.discarded());
        }
        self.core.check(NAME, status)?;
        Ok(StepOutcome::Complete)
    }

    /// What the FMU says after a discarded step, as FMPy asks it.
    #[cold]
    #[inline(never)]
    fn discarded(&mut self) -> StepOutcome {
        let (terminated, last_successful_time) = match &mut self.core.raw {
            Raw::Fmi2(r) => r.discarded(),
            Raw::Fmi3(r) => r.discarded(),
        };
        StepOutcome::Discarded {
            terminated,
            last_successful_time,
        }
    }

    /// Whether the step that ended the run was discarded (fmi2Discard, fmi3Discard),
    /// rather than completed with FMI 3.0's `terminateSimulation`, after which the
    /// instance stays usable.
    pub fn step_discarded(&self) -> bool {
        matches!(self.core.failed, Some((_, Status::DISCARD)))
    }

    /// `fmi2Terminate`, then `fmi2FreeInstance` (by dropping).
    pub fn terminate(mut self) -> Result<()> {
        self.core.terminate()
    }

    /// `fmi2Reset`: back to the instantiated state.
    pub fn reset(mut self) -> Result<Instance<Instantiated>> {
        const NAME: Name = ["fmi2Reset", "fmi3Reset"];
        if let Some((failed, Status::FATAL)) = self.core.failed {
            return Err(Error::Setup(format!(
                "instance \"{}\": cannot reset: {failed} returned {} before",
                self.core.name,
                Status::FATAL.name(self.core.version)
            )));
        }
        let status = match &mut self.core.raw {
            Raw::Fmi2(r) => r.reset(),
            Raw::Fmi3(r) => r.reset(),
        };
        self.core.check(NAME, status)?;
        self.core.initialized = false;
        self.core.terminated = false;
        self.core.failed = None;
        Ok(Instance::wrap(self.core))
    }
}

macro_rules! getter {
    ($get:ident, $t:ty, $fmi2:ident, $fmi3:ident, $name2:literal, $name3:literal) => {
        #[doc = concat!("`", $name2, "` (`", $name3, "`) of `vrs` into `values` (of the same length).")]
        // Called at every step: see `do_step`.
        #[inline(always)]
        pub fn $get(&mut self, vrs: &[ValueReference], values: &mut [$t]) -> Result<()> {
            const NAME: Name = [$name2, $name3];
            self.core.readable(NAME)?;
            self.core.same_length(NAME, vrs.len(), values.len())?;
            let status = match &mut self.core.raw {
                Raw::Fmi2(r) => r.$fmi2(vrs, values),
                Raw::Fmi3(r) => r.$fmi3(vrs, values),
            };
            self.core.check(NAME, status)
        }
    };
}

macro_rules! setter {
    ($set:ident, $t:ty, $fmi2:ident, $fmi3:ident, $name2:literal, $name3:literal) => {
        #[doc = concat!("`", $name2, "` (`", $name3, "`) of `vrs` to `values` (of the same length).")]
        // Called at every step: see `do_step`.
        #[inline(always)]
        pub fn $set(&mut self, vrs: &[ValueReference], values: &[$t]) -> Result<()> {
            const NAME: Name = [$name2, $name3];
            self.core.usable(NAME)?;
            self.core.same_length(NAME, vrs.len(), values.len())?;
            let status = match &mut self.core.raw {
                Raw::Fmi2(r) => r.$fmi2(vrs, values),
                Raw::Fmi3(r) => r.$fmi3(vrs, values),
            };
            self.core.check(NAME, status)
        }
    };
}

/// The getters: FMI 2.0 allows `fmi2Get*` from initialization mode on, not in state
/// instantiated.
impl<S: Readable> Instance<S> {
    getter!(
        get_real,
        f64,
        get_real,
        get_float64,
        "fmi2GetReal",
        "fmi3GetFloat64"
    );
    getter!(
        get_integer,
        i32,
        get_integer,
        get_int32,
        "fmi2GetInteger",
        "fmi3GetInt32"
    );
    getter!(
        get_boolean,
        i32,
        get_boolean,
        get_boolean,
        "fmi2GetBoolean",
        "fmi3GetBoolean"
    );

    /// `fmi3GetInt64`; FMI 2.0 has no 64-bit integers.
    pub fn get_int64(&mut self, vrs: &[ValueReference], values: &mut [i64]) -> Result<()> {
        const NAME: Name = ["fmi2GetInteger", "fmi3GetInt64"];
        self.core.readable(NAME)?;
        self.core.same_length(NAME, vrs.len(), values.len())?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(_) => return Err(self.core.no_int64()),
            Raw::Fmi3(r) => r.get_int64(vrs, values),
        };
        self.core.check(NAME, status)
    }

    /// `fmi3GetFloat64` of FMI 3.0 arrays: `values` holds all their elements, one
    /// array after the other (the caller sizes it). FMI 2.0 has no arrays.
    pub fn get_real_arrays(&mut self, vrs: &[ValueReference], values: &mut [f64]) -> Result<()> {
        const NAME: Name = ["fmi2GetReal", "fmi3GetFloat64"];
        self.core.readable(NAME)?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(_) => return Err(self.core.no_arrays()),
            Raw::Fmi3(r) => r.get_float64(vrs, values),
        };
        self.core.check(NAME, status)
    }

    /// `fmi2GetString`; the strings are copied before the FMU may reuse its buffers.
    pub fn get_string(&mut self, vrs: &[ValueReference]) -> Result<Vec<String>> {
        const NAME: Name = ["fmi2GetString", "fmi3GetString"];
        self.core.readable(NAME)?;
        let (status, strings) = match &mut self.core.raw {
            Raw::Fmi2(r) => r.get_string(vrs),
            Raw::Fmi3(r) => r.get_string(vrs),
        };
        self.core.check(NAME, status)?;
        Ok(strings)
    }
}

/// Calls allowed in every state before termination (the FMU checks the finer rules of
/// which variable may be set when, and answers fmi2Error with a log line).
impl<S> Instance<S> {
    fn wrap(core: Core) -> Self {
        Instance {
            core,
            state: PhantomData,
        }
    }

    pub fn name(&self) -> &str {
        &self.core.name
    }

    /// The FMI version of the FMU it is an instance of.
    pub fn version(&self) -> FmiVersion {
        self.core.version
    }

    /// This instance's log sink.
    pub fn log_sink(&self) -> &LogSink {
        match &self.core.raw {
            Raw::Fmi2(r) => r.callbacks().sink(),
            Raw::Fmi3(r) => r.logger().sink(),
        }
    }

    /// A copy of everything this instance logged so far.
    pub fn log(&self) -> Vec<LogLine> {
        lock(self.log_sink()).clone()
    }

    /// The raw component (`fmi2Component`, `fmi3Instance`), for calls this wrapper
    /// does not offer.
    pub fn component(&self) -> *mut c_void {
        match &self.core.raw {
            Raw::Fmi2(r) => r.component(),
            Raw::Fmi3(r) => r.component(),
        }
    }

    /// The binary, whose functions take [`Instance::component`].
    pub fn library(&self) -> Binary {
        match &self.core.raw {
            Raw::Fmi2(r) => Binary::Fmi2(Arc::clone(r.library())),
            Raw::Fmi3(r) => Binary::Fmi3(Arc::clone(r.library())),
        }
    }

    setter!(
        set_real,
        f64,
        set_real,
        set_float64,
        "fmi2SetReal",
        "fmi3SetFloat64"
    );
    setter!(
        set_integer,
        i32,
        set_integer,
        set_int32,
        "fmi2SetInteger",
        "fmi3SetInt32"
    );
    setter!(
        set_boolean,
        i32,
        set_boolean,
        set_boolean,
        "fmi2SetBoolean",
        "fmi3SetBoolean"
    );

    /// `fmi3SetInt64`; FMI 2.0 has no 64-bit integers.
    pub fn set_int64(&mut self, vrs: &[ValueReference], values: &[i64]) -> Result<()> {
        const NAME: Name = ["fmi2SetInteger", "fmi3SetInt64"];
        self.core.usable(NAME)?;
        self.core.same_length(NAME, vrs.len(), values.len())?;
        let status = match &mut self.core.raw {
            Raw::Fmi2(_) => return Err(self.core.no_int64()),
            Raw::Fmi3(r) => r.set_int64(vrs, values),
        };
        self.core.check(NAME, status)
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[ValueReference], values: &[&str]) -> Result<()> {
        const NAME: Name = ["fmi2SetString", "fmi3SetString"];
        self.core.usable(NAME)?;
        self.core.same_length(NAME, vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| c_string(v, "string value"))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<_> = owned.iter().map(|s| s.as_ptr()).collect();
        let status = match &mut self.core.raw {
            Raw::Fmi2(r) => r.set_string(vrs, &ptrs),
            Raw::Fmi3(r) => r.set_string(vrs, &ptrs),
        };
        self.core.check(NAME, status)
    }
}

impl Core {
    /// The function's name in this instance's version.
    #[inline]
    fn pick(&self, name: Name) -> &'static str {
        match self.version {
            FmiVersion::Fmi2 => name[0],
            FmiVersion::Fmi3 => name[1],
        }
    }

    #[inline]
    fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::Acquire)
    }

    /// Refuses a call after a failure: the standard allows only a few calls then.
    /// Inlined into every call (some at every step); the refusal is built out of line.
    #[inline]
    fn usable(&self, function: Name) -> Result<()> {
        match self.failure_so_far() {
            None => Ok(()),
            Some(failed) => Err(self.refused(function, failed)),
        }
    }

    /// This instance's first failure, or a fatal status of another instance of the
    /// same binary, which ends every instance of it.
    #[inline]
    fn failure_so_far(&self) -> Option<(&'static str, Status)> {
        match self.failed {
            None if self.is_fatal() => Some(("another instance of this FMU", Status::FATAL)),
            failed => failed,
        }
    }

    #[cold]
    #[inline(never)]
    fn refused(&self, function: Name, (failed, status): (&'static str, Status)) -> Error {
        Error::Setup(format!(
            "instance \"{}\": cannot call {}: {failed} returned {} before",
            self.name,
            self.pick(function),
            status.name(self.version)
        ))
    }

    /// Reads stay allowed after fmi2Error (FMI 2.0 allows fmi2Get* in the error
    /// state, which is how one inspects a failure), not after fmi2Fatal.
    /// (The usual case, no failure, is one test; the rest is out of line.)
    #[inline]
    fn readable(&self, function: Name) -> Result<()> {
        match self.failure_so_far() {
            None => Ok(()),
            Some(failed) => self.readable_after(function, failed),
        }
    }

    #[cold]
    #[inline(never)]
    fn readable_after(&self, function: Name, failed: (&'static str, Status)) -> Result<()> {
        match failed {
            (_, Status::FATAL) => Err(self.refused(function, failed)),
            _ => Ok(()),
        }
    }

    /// Inlined into every get/set (called at every step); the error is built out of line.
    #[inline]
    fn same_length(&self, function: Name, vrs: usize, values: usize) -> Result<()> {
        if vrs == values {
            return Ok(());
        }
        Err(self.length_mismatch(function, vrs, values))
    }

    #[cold]
    #[inline(never)]
    fn length_mismatch(&self, function: Name, vrs: usize, values: usize) -> Error {
        Error::Setup(format!(
            "instance \"{}\": {} with {vrs} value references but {values} values",
            self.name,
            self.pick(function)
        ))
    }

    #[cold]
    #[inline(never)]
    fn no_arrays(&self) -> Error {
        Error::Setup(format!(
            "instance \"{}\": {} has no array variables",
            self.name,
            self.version.standard()
        ))
    }

    #[cold]
    #[inline(never)]
    fn no_int64(&self) -> Error {
        Error::Setup(format!(
            "instance \"{}\": {} has no 64-bit integer variables",
            self.name,
            self.version.standard()
        ))
    }

    /// OK and Warning pass (the FMU's warning is in the log); anything else is an
    /// error carrying the FMU's last log lines (built out of line, like `usable`'s).
    #[inline]
    fn check(&mut self, function: Name, status: Status) -> Result<()> {
        if status == Status::OK || status == Status::WARNING {
            return Ok(());
        }
        Err(self.failure(function, status))
    }

    #[cold]
    #[inline(never)]
    fn failure(&mut self, function: Name, status: Status) -> Error {
        let function = self.pick(function);
        // Discard outside fmi2DoStep leaves the instance usable (e.g. a rejected value).
        if status != Status::DISCARD {
            self.failed = Some((function, status));
        }
        if status == Status::FATAL {
            self.fatal.store(true, Ordering::Release);
        }
        Error::Call {
            instance: self.name.clone(),
            fmu: self.fmu.clone(),
            function,
            status,
            version: self.version,
            log: self.recent_log(),
        }
    }

    fn recent_log(&self) -> Log {
        let sink = match &self.raw {
            Raw::Fmi2(r) => r.callbacks().sink(),
            Raw::Fmi3(r) => r.logger().sink(),
        };
        let lines = lock(sink);
        let from = lines.len().saturating_sub(LOG_LINES_IN_ERRORS);
        Log(lines[from..].to_vec())
    }

    fn terminate(&mut self) -> Result<()> {
        const NAME: Name = ["fmi2Terminate", "fmi3Terminate"];
        self.usable_for_terminate()?;
        self.terminated = true;
        let status = match &mut self.raw {
            Raw::Fmi2(r) => r.terminate(),
            Raw::Fmi3(r) => r.terminate(),
        };
        self.check(NAME, status)
    }

    /// fmi2Terminate is allowed after a discarded step (state stepFailed), not after
    /// an error.
    fn usable_for_terminate(&self) -> Result<()> {
        match self.failure_so_far() {
            Some((_, Status::DISCARD)) => Ok(()),
            _ => self.usable(["fmi2Terminate", "fmi3Terminate"]),
        }
    }
}

impl Drop for Core {
    fn drop(&mut self) {
        if matches!(self.failure_so_far(), Some((_, Status::FATAL))) {
            // "It is not possible to call any other function" (FMI 2.0, fmi2Fatal),
            // for this instance or any other of the same binary; the raw instance
            // does not free itself then either.
            return;
        }
        // Not in initialization mode (fmi2Terminate is illegal there: it is allowed in
        // stepComplete, stepFailed and stepCanceled only), nor after an error.
        if self.initialized && !self.terminated && self.usable_for_terminate().is_ok() {
            // The result cannot be reported from drop; the FMU logs its own reasons.
            let _ = self.terminate();
        }
        // The raw instance frees itself (fmi2FreeInstance) when it drops, next.
    }
}

fn c_string(text: &str, what: &str) -> Result<CString> {
    CString::new(text).map_err(|_| Error::BadValue {
        text: text.to_string(),
        reason: format!("the {what} contains a NUL character"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn instances_are_send() {
        assert_send::<Instance<Instantiated>>();
        assert_send::<Instance<Initializing>>();
        assert_send::<Instance<Stepping>>();
    }
}
