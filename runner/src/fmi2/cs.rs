//! An FMI 2.0 Co-Simulation instance at the C ABI: each call made and its status
//! returned, nothing checked. The state machine, the refusals after a failure and the
//! errors are the neutral [`crate::Instance`]'s; a Model Exchange instance would be
//! `me.rs` beside this one.

use std::ffi::{c_char, c_void, CStr};
use std::sync::Arc;

use ::fmi2::abi::{self, Component, ValueReference};

use super::library::{Callbacks, Library};
use crate::dylib::copy_strings;
use crate::error::Status;

/// A live `fmi2Component` made by `fmi2Instantiate(fmi2CoSimulation)`, freed when
/// dropped (unless its binary returned fmi2Fatal: then nothing may be called).
#[derive(Debug)]
pub(crate) struct Cs {
    library: Arc<Library>,
    component: Component,
    /// Boxed inside; the FMU may keep the pointer until fmi2FreeInstance.
    callbacks: Callbacks,
}

// SAFETY: FMI 2.0 lets an instance be called from any thread as long as calls do not
// overlap; every call goes through `&mut self`, and the log sink is behind a Mutex.
unsafe impl Send for Cs {}

#[inline(always)]
fn status(s: abi::Status) -> Status {
    Status(s.0)
}

impl Cs {
    /// `fmi2Instantiate` as a Co-Simulation slave; `Err` gives the callbacks back
    /// (with what the FMU logged) when it returned NULL.
    pub(crate) fn instantiate(
        library: Arc<Library>,
        name: &CStr,
        guid: &CStr,
        resources: &CStr,
        callbacks: Callbacks,
        logging_on: bool,
    ) -> Result<Cs, Callbacks> {
        // SAFETY: the strings and callbacks outlive the call; callbacks live on in Cs.
        let component = unsafe {
            (library.instantiate)(
                name.as_ptr(),
                abi::CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                callbacks.as_ptr(),
                abi::FALSE,
                logging_on.into(),
            )
        };
        if component.is_null() {
            return Err(callbacks);
        }
        Ok(Cs {
            library,
            component,
            callbacks,
        })
    }

    pub(crate) fn library(&self) -> &Arc<Library> {
        &self.library
    }

    pub(crate) fn callbacks(&self) -> &Callbacks {
        &self.callbacks
    }

    pub(crate) fn component(&self) -> *mut c_void {
        self.component
    }

    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        // SAFETY: a live component; the caller keeps to the calling sequence.
        status(unsafe {
            (self.library.setup_experiment)(
                self.component,
                tolerance.is_some().into(),
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some().into(),
                stop_time.unwrap_or(0.0),
            )
        })
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Status {
        // SAFETY: a live component in state instantiated.
        status(unsafe { (self.library.enter_initialization_mode)(self.component) })
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Status {
        // SAFETY: a live component in initialization mode.
        status(unsafe { (self.library.exit_initialization_mode)(self.component) })
    }

    #[inline(always)]
    pub(crate) fn do_step(&mut self, time: f64, step: f64) -> Status {
        // SAFETY: a live, initialized component. We never restore an earlier state.
        status(unsafe { (self.library.do_step)(self.component, time, step, abi::TRUE) })
    }

    /// After a discarded step, what FMPy asks: `fmi2GetBooleanStatus(fmi2Terminated)`
    /// and `fmi2GetRealStatus(fmi2LastSuccessfulTime)` (`None` where it gave none).
    pub(crate) fn discarded(&mut self) -> (bool, Option<f64>) {
        let (lib, c) = (&self.library, self.component);
        let mut terminated = abi::FALSE;
        let mut last = 0.0;
        // SAFETY: both status queries are allowed in state stepFailed.
        let (s1, s2) = unsafe {
            (
                (lib.get_boolean_status)(c, abi::TERMINATED, &mut terminated),
                (lib.get_real_status)(c, abi::LAST_SUCCESSFUL_TIME, &mut last),
            )
        };
        (
            s1 == abi::Status::OK && terminated != abi::FALSE,
            (s2 == abi::Status::OK).then_some(last),
        )
    }

    pub(crate) fn terminate(&mut self) -> Status {
        // SAFETY: a live, initialized component.
        status(unsafe { (self.library.terminate)(self.component) })
    }

    pub(crate) fn reset(&mut self) -> Status {
        // SAFETY: a live component; reset is allowed in every state but after fmi2Fatal.
        status(unsafe { (self.library.reset)(self.component) })
    }

    /// `fmi2GetString`; the strings are copied before the FMU may reuse its buffers.
    pub(crate) fn get_string(&mut self, vrs: &[ValueReference]) -> (Status, Vec<String>) {
        let mut ptrs = vec![std::ptr::null(); vrs.len()];
        // SAFETY: ptrs has vrs.len() elements.
        let s = status(unsafe {
            (self.library.get_string)(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr())
        });
        (s, copy_strings(&ptrs))
    }

    /// `fmi2SetString` of NUL-terminated strings, as many as `vrs`.
    pub(crate) fn set_string(&mut self, vrs: &[ValueReference], ptrs: &[*const c_char]) -> Status {
        // SAFETY: ptrs has vrs.len() NUL-terminated strings that outlive the call.
        status(unsafe {
            (self.library.set_string)(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
        })
    }
}

macro_rules! numbers {
    ($($get:ident, $set:ident: $t:ty;)*) => {
        impl Cs {
            $(
                /// `vrs` and `values` have the same length (the caller checks).
                #[inline(always)]
                pub(crate) fn $get(&mut self, vrs: &[ValueReference], values: &mut [$t]) -> Status {
                    // SAFETY: both slices have vrs.len() elements.
                    status(unsafe {
                        (self.library.$get)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
                    })
                }

                /// `vrs` and `values` have the same length (the caller checks).
                #[inline(always)]
                pub(crate) fn $set(&mut self, vrs: &[ValueReference], values: &[$t]) -> Status {
                    // SAFETY: both slices have vrs.len() elements.
                    status(unsafe {
                        (self.library.$set)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
                    })
                }
            )*
        }
    };
}

numbers! {
    get_real, set_real: abi::Real;
    get_integer, set_integer: abi::Integer;
    get_boolean, set_boolean: abi::Boolean;
}

impl Drop for Cs {
    fn drop(&mut self) {
        if self.library.is_fatal() {
            // "It is not possible to call any other function" (FMI 2.0, fmi2Fatal),
            // for this instance or any other of the same binary.
            return;
        }
        // SAFETY: the component is live and freed exactly once; the callbacks are
        // still alive (dropped after this function).
        unsafe { (self.library.free_instance)(self.component) };
    }
}
