//! A safe FMU instance whose type follows the FMI 2.0 Co-Simulation state machine:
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
//! as the standard demands.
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

use std::ffi::{CStr, CString};
use std::marker::PhantomData;
use std::sync::Arc;

use fmi2::abi::{self, Component, Status, ValueReference};

use crate::error::{Error, Log, Result, LOG_LINES_IN_ERRORS};
use crate::fmi::{lock, Callbacks, Library, LogLine, LogSink};
use crate::fmu::Fmu;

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
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)` (`None` where it gave none).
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

#[derive(Debug)]
struct Core {
    library: Arc<Library>,
    component: Component,
    /// Boxed inside; the FMU may keep the pointer until fmi2FreeInstance.
    callbacks: Callbacks,
    name: String,
    /// The `.fmu` (or folder) it was instantiated from, for error messages.
    fmu: std::path::PathBuf,
    /// fmi2ExitInitializationMode succeeded: from here on, fmi2Terminate is due
    /// before fmi2FreeInstance (and not before: it is illegal in initialization mode).
    initialized: bool,
    terminated: bool,
    /// The first call that failed: after it only the standard's few calls are made.
    failed: Option<(&'static str, Status)>,
}

// SAFETY: FMI 2.0 lets an instance be called from any thread as long as calls do not
// overlap; every call goes through `&mut self`, and the log sink is behind a Mutex.
unsafe impl Send for Core {}

impl Instance<Instantiated> {
    /// `fmi2Instantiate` as a Co-Simulation slave, with a log sink of its own.
    pub fn instantiate(fmu: &Fmu, name: &str, options: InstanceOptions) -> Result<Self> {
        let c_name = c_string(name, "instance name")?;
        let guid = c_string(fmu.guid(), "GUID")?;
        let resources = c_string(&fmu.resource_uri(), "resource location")?;
        let callbacks = Callbacks::with_sink(LogSink::default(), options.echo);
        let library = Arc::clone(fmu.library());
        if library.is_fatal() {
            return Err(Error::Setup(format!(
                "instance \"{name}\" of {}: cannot call fmi2Instantiate: another instance \
                 of this FMU returned fmi2Fatal before (load the FMU anew to start over)",
                fmu.path().display()
            )));
        }
        // SAFETY: the strings and callbacks outlive the call; callbacks live on in Core.
        let component = unsafe {
            (library.instantiate)(
                c_name.as_ptr(),
                abi::CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                callbacks.as_ptr(),
                abi::FALSE,
                options.logging_on.into(),
            )
        };
        if component.is_null() {
            return Err(Error::Instantiate {
                fmu: fmu.path().to_path_buf(),
                instance: name.to_string(),
                guid: fmu.guid().to_string(),
                log: Log(callbacks.lines()),
            });
        }
        Ok(Instance::wrap(Core {
            library,
            component,
            callbacks,
            name: name.to_string(),
            fmu: fmu.path().to_path_buf(),
            initialized: false,
            terminated: false,
            failed: None,
        }))
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        self.core.usable("fmi2SetupExperiment")?;
        // SAFETY: a live component in the state fmi2SetupExperiment requires.
        let status = unsafe {
            (self.core.library.setup_experiment)(
                self.core.component,
                tolerance.is_some().into(),
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some().into(),
                stop_time.unwrap_or(0.0),
            )
        };
        self.core.check("fmi2SetupExperiment", status)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(mut self) -> Result<Instance<Initializing>> {
        self.core.usable("fmi2EnterInitializationMode")?;
        // SAFETY: a live component in state instantiated.
        let status = unsafe { (self.core.library.enter_initialization_mode)(self.core.component) };
        self.core.check("fmi2EnterInitializationMode", status)?;
        Ok(Instance::wrap(self.core))
    }
}

impl Instance<Initializing> {
    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(mut self) -> Result<Instance<Stepping>> {
        self.core.usable("fmi2ExitInitializationMode")?;
        // SAFETY: a live component in initialization mode.
        let status = unsafe { (self.core.library.exit_initialization_mode)(self.core.component) };
        self.core.check("fmi2ExitInitializationMode", status)?;
        self.core.initialized = true;
        Ok(Instance::wrap(self.core))
    }
}

impl Instance<Stepping> {
    /// `fmi2DoStep` from `time` over `step`. `fmi2Discard` is an outcome, not an
    /// error: the caller decides how to end the run.
    // Called at every step, from other crates too: `#[inline]` lets the checks fold
    // into the caller's loop; the failure paths stay out of line.
    #[inline]
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        self.core.usable("fmi2DoStep")?;
        // SAFETY: a live, initialized component. We never restore an earlier state.
        let status =
            unsafe { (self.core.library.do_step)(self.core.component, time, step, abi::TRUE) };
        if status == Status::DISCARD {
            self.core.failed = Some(("fmi2DoStep", status));
            return Ok(self.discarded());
        }
        self.core.check("fmi2DoStep", status)?;
        Ok(StepOutcome::Complete)
    }

    /// What the FMU says after a discarded step, as FMPy asks it.
    #[cold]
    #[inline(never)]
    fn discarded(&mut self) -> StepOutcome {
        let (lib, c) = (&self.core.library, self.core.component);
        let mut terminated = abi::FALSE;
        let mut last = 0.0;
        // SAFETY: both status queries are allowed in state stepFailed.
        let (s1, s2) = unsafe {
            (
                (lib.get_boolean_status)(c, abi::TERMINATED, &mut terminated),
                (lib.get_real_status)(c, abi::LAST_SUCCESSFUL_TIME, &mut last),
            )
        };
        StepOutcome::Discarded {
            terminated: s1 == Status::OK && terminated != abi::FALSE,
            last_successful_time: (s2 == Status::OK).then_some(last),
        }
    }

    /// `fmi2Terminate`, then `fmi2FreeInstance` (by dropping).
    pub fn terminate(mut self) -> Result<()> {
        self.core.terminate()
    }

    /// `fmi2Reset`: back to the instantiated state.
    pub fn reset(mut self) -> Result<Instance<Instantiated>> {
        if let Some((failed, Status::FATAL)) = self.core.failed {
            return Err(Error::Setup(format!(
                "instance \"{}\": cannot reset: {failed} returned fmi2Fatal before",
                self.core.name
            )));
        }
        // SAFETY: a live component; reset is allowed in every state but after fmi2Fatal.
        let status = unsafe { (self.core.library.reset)(self.core.component) };
        self.core.check("fmi2Reset", status)?;
        self.core.initialized = false;
        self.core.terminated = false;
        self.core.failed = None;
        Ok(Instance::wrap(self.core))
    }
}

macro_rules! getter {
    ($get:ident, $t:ty, $name:literal) => {
        #[doc = concat!("`", $name, "` of `vrs` into `values` (of the same length).")]
        // Called at every step: see `do_step`.
        #[inline]
        pub fn $get(&mut self, vrs: &[ValueReference], values: &mut [$t]) -> Result<()> {
            self.core.readable($name)?;
            self.core.same_length($name, vrs.len(), values.len())?;
            // SAFETY: both slices have vrs.len() elements.
            let status = unsafe {
                (self.core.library.$get)(
                    self.core.component,
                    vrs.as_ptr(),
                    vrs.len(),
                    values.as_mut_ptr(),
                )
            };
            self.core.check($name, status)
        }
    };
}

macro_rules! setter {
    ($set:ident, $t:ty, $name:literal) => {
        #[doc = concat!("`", $name, "` of `vrs` to `values` (of the same length).")]
        // Called at every step: see `do_step`.
        #[inline]
        pub fn $set(&mut self, vrs: &[ValueReference], values: &[$t]) -> Result<()> {
            self.core.usable($name)?;
            self.core.same_length($name, vrs.len(), values.len())?;
            // SAFETY: both slices have vrs.len() elements.
            let status = unsafe {
                (self.core.library.$set)(
                    self.core.component,
                    vrs.as_ptr(),
                    vrs.len(),
                    values.as_ptr(),
                )
            };
            self.core.check($name, status)
        }
    };
}

/// The getters: FMI 2.0 allows `fmi2Get*` from initialization mode on, not in state
/// instantiated.
impl<S: Readable> Instance<S> {
    getter!(get_real, abi::Real, "fmi2GetReal");
    getter!(get_integer, abi::Integer, "fmi2GetInteger");
    getter!(get_boolean, abi::Boolean, "fmi2GetBoolean");

    /// `fmi2GetString`; the strings are copied before the FMU may reuse its buffers.
    pub fn get_string(&mut self, vrs: &[ValueReference]) -> Result<Vec<String>> {
        self.core.readable("fmi2GetString")?;
        let mut ptrs = vec![std::ptr::null(); vrs.len()];
        // SAFETY: ptrs has vrs.len() elements.
        let status = unsafe {
            (self.core.library.get_string)(
                self.core.component,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_mut_ptr(),
            )
        };
        self.core.check("fmi2GetString", status)?;
        Ok(ptrs
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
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

    /// This instance's log sink.
    pub fn log_sink(&self) -> &LogSink {
        self.core.callbacks.sink()
    }

    /// A copy of everything this instance logged so far.
    pub fn log(&self) -> Vec<LogLine> {
        self.core.callbacks.lines()
    }

    /// The raw component, for calls this wrapper does not offer.
    pub fn component(&self) -> Component {
        self.core.component
    }

    pub fn library(&self) -> &Arc<Library> {
        &self.core.library
    }

    setter!(set_real, abi::Real, "fmi2SetReal");
    setter!(set_integer, abi::Integer, "fmi2SetInteger");
    setter!(set_boolean, abi::Boolean, "fmi2SetBoolean");

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[ValueReference], values: &[&str]) -> Result<()> {
        self.core.usable("fmi2SetString")?;
        self.core
            .same_length("fmi2SetString", vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| c_string(v, "string value"))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<_> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: ptrs has vrs.len() NUL-terminated strings that outlive the call.
        let status = unsafe {
            (self.core.library.set_string)(
                self.core.component,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_ptr(),
            )
        };
        self.core.check("fmi2SetString", status)
    }
}

impl Core {
    /// Refuses a call after a failure: the standard allows only a few calls then.
    /// Inlined into every call (some at every step); the refusal is built out of line.
    #[inline]
    fn usable(&self, function: &'static str) -> Result<()> {
        match self.failure_so_far() {
            None => Ok(()),
            Some(failed) => Err(self.refused(function, failed)),
        }
    }

    /// This instance's first failure, or a fmi2Fatal of another instance of the same
    /// binary, which ends every instance of it.
    #[inline]
    fn failure_so_far(&self) -> Option<(&'static str, Status)> {
        match self.failed {
            None if self.library.is_fatal() => {
                Some(("another instance of this FMU", Status::FATAL))
            }
            failed => failed,
        }
    }

    #[cold]
    #[inline(never)]
    fn refused(&self, function: &'static str, (failed, status): (&'static str, Status)) -> Error {
        Error::Setup(format!(
            "instance \"{}\": cannot call {function}: {failed} returned {status} before",
            self.name
        ))
    }

    /// Reads stay allowed after fmi2Error (FMI 2.0 allows fmi2Get* in the error
    /// state, which is how one inspects a failure), not after fmi2Fatal.
    /// (The usual case, no failure, is one test; the rest is out of line.)
    #[inline]
    fn readable(&self, function: &'static str) -> Result<()> {
        match self.failure_so_far() {
            None => Ok(()),
            Some(failed) => self.readable_after(function, failed),
        }
    }

    #[cold]
    #[inline(never)]
    fn readable_after(&self, function: &'static str, failed: (&'static str, Status)) -> Result<()> {
        match failed {
            (_, Status::FATAL) => Err(self.refused(function, failed)),
            _ => Ok(()),
        }
    }

    /// Inlined into every get/set (called at every step); the error is built out of line.
    #[inline]
    fn same_length(&self, function: &'static str, vrs: usize, values: usize) -> Result<()> {
        if vrs == values {
            return Ok(());
        }
        Err(self.length_mismatch(function, vrs, values))
    }

    #[cold]
    #[inline(never)]
    fn length_mismatch(&self, function: &'static str, vrs: usize, values: usize) -> Error {
        Error::Setup(format!(
            "instance \"{}\": {function} with {vrs} value references but {values} values",
            self.name
        ))
    }

    /// OK and Warning pass (the FMU's warning is in the log); anything else is an
    /// error carrying the FMU's last log lines (built out of line, like `usable`'s).
    #[inline]
    fn check(&mut self, function: &'static str, status: Status) -> Result<()> {
        if status == Status::OK || status == Status::WARNING {
            return Ok(());
        }
        Err(self.failure(function, status))
    }

    #[cold]
    #[inline(never)]
    fn failure(&mut self, function: &'static str, status: Status) -> Error {
        // Discard outside fmi2DoStep leaves the instance usable (e.g. a rejected value).
        if status != Status::DISCARD {
            self.failed = Some((function, status));
        }
        if status == Status::FATAL {
            self.library.mark_fatal();
        }
        Error::Call {
            instance: self.name.clone(),
            fmu: self.fmu.clone(),
            function,
            status,
            log: self.recent_log(),
        }
    }

    fn recent_log(&self) -> Log {
        let lines = lock(self.callbacks.sink());
        let from = lines.len().saturating_sub(LOG_LINES_IN_ERRORS);
        Log(lines[from..].to_vec())
    }

    fn terminate(&mut self) -> Result<()> {
        self.usable_for_terminate()?;
        self.terminated = true;
        // SAFETY: a live, initialized component.
        let status = unsafe { (self.library.terminate)(self.component) };
        self.check("fmi2Terminate", status)
    }

    /// fmi2Terminate is allowed after a discarded step (state stepFailed), not after
    /// an error.
    fn usable_for_terminate(&self) -> Result<()> {
        match self.failure_so_far() {
            Some((_, Status::DISCARD)) => Ok(()),
            _ => self.usable("fmi2Terminate"),
        }
    }
}

impl Drop for Core {
    fn drop(&mut self) {
        if matches!(self.failure_so_far(), Some((_, Status::FATAL))) {
            // "It is not possible to call any other function" (FMI 2.0, fmi2Fatal),
            // for this instance or any other of the same binary.
            return;
        }
        // Not in initialization mode (fmi2Terminate is illegal there: it is allowed in
        // stepComplete, stepFailed and stepCanceled only), nor after an error.
        if self.initialized && !self.terminated && self.usable_for_terminate().is_ok() {
            // The result cannot be reported from drop; the FMU logs its own reasons.
            let _ = self.terminate();
        }
        // SAFETY: the component is live and freed exactly once; the callbacks are
        // still alive (dropped after this function).
        unsafe { (self.library.free_instance)(self.component) };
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
