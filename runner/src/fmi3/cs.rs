//! An FMI 3.0 Co-Simulation instance at the C ABI: each call made and its status
//! returned, nothing checked (that is the neutral [`crate::Instance`]'s work). It is
//! instantiated as FMPy's `simulate_fmu` and the Reference FMUs' fmusim do by
//! default: no event mode, no early return, no intermediate update. A Model
//! Exchange instance would be `me.rs` beside this one.

use std::ffi::{c_char, c_void, CStr};
use std::sync::Arc;

use ::fmi3::abi::{self, ValueReference};

use super::library::{Library, Logger};
use crate::dylib::copy_strings;
use crate::error::Status;

/// A live `fmi3Instance` made by `fmi3InstantiateCoSimulation`, freed when dropped
/// (unless its binary returned fmi3Fatal: then nothing may be called).
#[derive(Debug)]
pub(crate) struct Cs {
    library: Arc<Library>,
    instance: abi::Instance,
    /// Boxed inside; the FMU may keep the environment pointer until fmi3FreeInstance.
    logger: Logger,
    /// What `fmi2SetupExperiment` would take, for fmi3EnterInitializationMode.
    experiment: (Option<f64>, f64, Option<f64>),
    /// Booleans are C `bool`s in FMI 3.0, `int`s in the neutral API: converted here.
    /// Held as bytes, since a foreign FMU may write any byte and only 0 and 1 are
    /// valid Rust `bool`s.
    booleans: Vec<u8>,
    /// The last fmi3DoStep's `terminateSimulation` (a byte, as the booleans) and
    /// `lastSuccessfulTime`.
    terminate: u8,
    last_successful_time: f64,
}

// SAFETY: FMI 3.0 lets an instance be called from any thread as long as calls do not
// overlap; every call goes through `&mut self`, and the log sink is behind a Mutex.
unsafe impl Send for Cs {}

#[inline(always)]
fn status(s: abi::Status) -> Status {
    Status(s.0)
}

impl Cs {
    /// `fmi3InstantiateCoSimulation`; `Err` gives the logger back (with what the FMU
    /// logged) when it returned NULL. `resources` is a native path ending in a
    /// separator.
    pub(crate) fn instantiate(
        library: Arc<Library>,
        name: &CStr,
        token: &CStr,
        resources: &CStr,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Cs, Logger> {
        // SAFETY: the strings and the logger outlive the call; the logger lives on in
        // Cs. No intermediate variables (NULL, 0) and no intermediate-update callback.
        let instance = unsafe {
            (library.instantiate_co_simulation)(
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                abi::FALSE,
                logging_on,
                abi::FALSE,
                abi::FALSE,
                std::ptr::null(),
                0,
                logger.environment(),
                Some(logger.callback()),
                None,
            )
        };
        if instance.is_null() {
            return Err(logger);
        }
        Ok(Cs {
            library,
            instance,
            logger,
            experiment: (None, 0.0, None),
            booleans: Vec::new(),
            terminate: 0,
            last_successful_time: 0.0,
        })
    }

    pub(crate) fn library(&self) -> &Arc<Library> {
        &self.library
    }

    pub(crate) fn logger(&self) -> &Logger {
        &self.logger
    }

    pub(crate) fn component(&self) -> *mut c_void {
        self.instance
    }

    /// FMI 3.0 has no fmi3SetupExperiment: the values go to
    /// fmi3EnterInitializationMode.
    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        self.experiment = (tolerance, start_time, stop_time);
        Status::OK
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Status {
        let (tolerance, start, stop) = self.experiment;
        // SAFETY: a live instance in state Instantiated.
        status(unsafe {
            (self.library.enter_initialization_mode)(
                self.instance,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        })
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Status {
        // SAFETY: a live instance in Initialization Mode.
        status(unsafe { (self.library.exit_initialization_mode)(self.instance) })
    }

    /// `fmi3DoStep`; [`Cs::terminate_requested`] then says whether the FMU asked to
    /// end the simulation.
    // Out of line, as the other per-step calls: the neutral instance inlines its
    // match on the version into the step loop, which stays small for FMI 2.0.
    #[inline(never)]
    pub(crate) fn do_step(&mut self, time: f64, step: f64) -> Status {
        let (mut event, mut early) = (0u8, 0u8);
        // What an FMU that writes nothing on an error path leaves: no request to end,
        // the step's end.
        self.terminate = 0;
        self.last_successful_time = time + step;
        // SAFETY: a live instance in Step Mode; the out-pointers are valid locals and
        // fields, bytes passed as C `bool`s (same size and alignment) so that any byte
        // the FMU writes is read without undefined behaviour. We never restore an
        // earlier state.
        status(unsafe {
            (self.library.do_step)(
                self.instance,
                time,
                step,
                abi::TRUE,
                (&mut event as *mut u8).cast(),
                (&mut self.terminate as *mut u8).cast(),
                (&mut early as *mut u8).cast(),
                &mut self.last_successful_time,
            )
        })
    }

    /// Whether the last fmi3DoStep set `terminateSimulation`.
    #[inline(always)]
    pub(crate) fn terminate_requested(&self) -> bool {
        self.terminate != 0
    }

    /// After a discarded (or terminating) step: `terminateSimulation` and
    /// `lastSuccessfulTime` of that fmi3DoStep.
    pub(crate) fn discarded(&mut self) -> (bool, Option<f64>) {
        (self.terminate != 0, Some(self.last_successful_time))
    }

    pub(crate) fn terminate(&mut self) -> Status {
        // SAFETY: a live, initialized instance.
        status(unsafe { (self.library.terminate)(self.instance) })
    }

    pub(crate) fn reset(&mut self) -> Status {
        // SAFETY: a live instance; reset is allowed in every state but after fmi3Fatal.
        status(unsafe { (self.library.reset)(self.instance) })
    }

    /// `fmi3GetBoolean` into `int`s.
    pub(crate) fn get_boolean(&mut self, vrs: &[ValueReference], values: &mut [i32]) -> Status {
        self.booleans.clear();
        self.booleans.resize(values.len(), 0);
        // SAFETY: both buffers have vrs.len() elements (the caller checks values'); the
        // bytes stand for C `bool`s (same size and alignment), so any byte the FMU
        // writes is read without undefined behaviour.
        let s = status(unsafe {
            (self.library.get_boolean)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                self.booleans.as_mut_ptr().cast(),
                self.booleans.len(),
            )
        });
        for (v, &b) in values.iter_mut().zip(&self.booleans) {
            *v = i32::from(b != 0);
        }
        s
    }

    /// `fmi3SetBoolean` from `int`s (non-zero is true).
    pub(crate) fn set_boolean(&mut self, vrs: &[ValueReference], values: &[i32]) -> Status {
        self.booleans.clear();
        self.booleans
            .extend(values.iter().map(|&v| u8::from(v != 0)));
        // SAFETY: both buffers have vrs.len() elements (the caller checks values'); each
        // byte is 0 or 1, a valid C `bool`.
        status(unsafe {
            (self.library.set_boolean)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                self.booleans.as_ptr().cast(),
                self.booleans.len(),
            )
        })
    }

    /// `fmi3GetString` of scalar variables; the strings are copied before the FMU may
    /// reuse its buffers.
    pub(crate) fn get_string(&mut self, vrs: &[ValueReference]) -> (Status, Vec<String>) {
        let mut ptrs = vec![std::ptr::null(); vrs.len()];
        // SAFETY: ptrs has vrs.len() elements.
        let s = status(unsafe {
            (self.library.get_string)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_mut_ptr(),
                ptrs.len(),
            )
        });
        (s, copy_strings(&ptrs))
    }

    /// `fmi3SetString` of NUL-terminated strings, as many as `vrs`.
    pub(crate) fn set_string(&mut self, vrs: &[ValueReference], ptrs: &[*const c_char]) -> Status {
        // SAFETY: ptrs has vrs.len() NUL-terminated strings that outlive the call.
        status(unsafe {
            (self.library.set_string)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_ptr(),
                ptrs.len(),
            )
        })
    }
}

macro_rules! numbers {
    ($($get:ident, $set:ident: $t:ty;)*) => {
        impl Cs {
            $(
                /// `values` holds the variables' values, arrays' elements one after
                /// the other (as many as `vrs` for scalars; the caller checks).
                #[inline(never)]
                pub(crate) fn $get(&mut self, vrs: &[ValueReference], values: &mut [$t]) -> Status {
                    // SAFETY: both slices have vrs.len() elements.
                    status(unsafe {
                        (self.library.$get)(self.instance, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len())
                    })
                }

                /// Scalar variables: `vrs` and `values` have the same length (the
                /// caller checks).
                #[inline(never)]
                pub(crate) fn $set(&mut self, vrs: &[ValueReference], values: &[$t]) -> Status {
                    // SAFETY: both slices have vrs.len() elements.
                    status(unsafe {
                        (self.library.$set)(self.instance, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
                    })
                }
            )*
        }
    };
}

numbers! {
    get_float64, set_float64: abi::Float64;
    get_int32, set_int32: abi::Int32;
    get_int64, set_int64: abi::Int64;
}

impl Drop for Cs {
    fn drop(&mut self) {
        if self.library.is_fatal() {
            // After fmi3Fatal no function of any instance of the binary may be called.
            return;
        }
        // SAFETY: the instance is live and freed exactly once; the logger is still
        // alive (dropped after this function).
        unsafe { (self.library.free_instance)(self.instance) };
    }
}
