//! The generic implementations of the `fmi3*` functions of FMI 3.0 Co-Simulation.
//! [`export_fmu!`](crate::export_fmu) defines the unprefixed C symbols beside the
//! `fmi2*` ones and forwards each to the function of the same name here.
//!
//! They run on the instance code of the FMI 2.0 functions (state machine, set checks,
//! tunable rebuilds, FMU states, logging, panics caught at the boundary): only the
//! arguments and the names differ. The internal states map one to one: FMI 3.0's
//! *Step Mode* is the kit's `StepComplete`; where a model ended within a step it waits
//! for `fmi3Terminate` in `StepFailed`, as for FMI 2.0.
//!
//! What the kit does not offer is refused: event mode, clocks, configuration mode,
//! intermediate update, derivatives, per-element dependencies, Model Exchange, Scheduled
//! Execution. The function returns fmi3Error and logs its name; the instantiate functions
//! of interfaces it does not offer return NULL and log a line.
//!
//! # Safety
//!
//! Every function here is `unsafe` for the importer's side of FMI 3.0, as in
//! [`crate::ffi`]. An instance is one that `fmi3InstantiateCoSimulation` of this binary
//! returned and that was not freed; arrays are valid for the lengths passed with them;
//! strings are NUL-terminated. NULL pointers, NULL arrays with non-zero lengths and foreign
//! instances (another model's, an FMI 2.0 one, a freed one) are checked and refused.

use crate::error::Error;
use crate::ffi::{c_str, call, ok, out, per_model, slice, slice_mut, token};
use crate::instance::{allowed, Instance, Sink, CAT_ERROR, CAT_EVENTS};
use crate::v3::description::{time_reference, TIME_NAME};
use crate::{Env, Kind, Model};
use fmi2::abi::Status as Status2;
use fmi3::abi::{self, InstanceEnvironment, LogMessageCallback, Status, ValueReference};
use std::ffi::{c_char, CStr};
use std::panic::catch_unwind;

/// An `fmi3Instance` as the kit's instance code takes it.
type Component = abi::Instance;

/// The fmi3 status of the kit's internal (fmi2) one: the same integers.
fn status(s: Status2) -> Status {
    Status(s.0)
}

/// [`crate::ffi::call`] with an fmi3 status.
///
/// # Safety
///
/// As for [`crate::ffi::call`].
#[inline(always)]
unsafe fn call3<M: Model>(
    c: Component,
    function: &'static str,
    mask: u32,
    f: impl FnOnce(&mut Instance<M>) -> Result<Status2, Error>,
) -> Status {
    // SAFETY: the module's contract; `call` checks the pointer's tag.
    status(unsafe { call::<M>(c, function, mask, f) })
}

/// # Safety
///
/// None: no arguments.
pub unsafe fn get_version() -> *const c_char {
    abi::VERSION.as_ptr()
}

/// The FMI 3.0 model description XML, or NULL if it cannot be written.
///
/// # Safety
///
/// None: no arguments; the string is static.
pub unsafe fn model_description<M: Model>() -> *const c_char {
    catch_unwind(|| {
        per_model::<M>(3, || crate::v3::model_description3_xml::<M>().ok())
            .map_or(std::ptr::null(), CStr::as_ptr)
    })
    .unwrap_or(std::ptr::null())
}

/// Logs through the importer's callback where there is no instance (a refused
/// instantiation of an interface the FMU does not offer).
///
/// # Safety
///
/// `logger`, if given, is the importer's callback, and `env` its environment.
unsafe fn log_without_instance(
    logger: Option<LogMessageCallback>,
    env: InstanceEnvironment,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let message = std::ffi::CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    // SAFETY: the importer's callback with its environment (FMI 3.0 section 2.3.1);
    // both strings are NUL-terminated and outlive the call.
    unsafe {
        logger(
            env,
            Status::ERROR,
            c"logStatusError".as_ptr(),
            message.as_ptr(),
        )
    }
}

/// # Safety
///
/// The module's contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    early_return_allowed: bool,
    _required_intermediate_variables: *const ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    _intermediate_update: Option<abi::IntermediateUpdateCallback>,
) -> Component {
    catch_unwind(|| {
        // A logger is optional in FMI 3.0: without one, nothing is logged.
        let sink = match log_message {
            Some(logger) => Sink::Fmi3 {
                logger,
                env: instance_environment,
            },
            None => Sink::Silent,
        };
        // SAFETY: importers pass NUL-terminated strings or NULL.
        let (name, token_in, resources) = unsafe {
            (
                c_str(instance_name),
                c_str(instantiation_token),
                c_str(resource_path),
            )
        };
        let name = name.map(CStr::to_owned).unwrap_or_default();
        let env = Env::from_path(resources.and_then(|r| r.to_str().ok()));
        let mut inst = Box::new(Instance::<M>::new(name.clone(), sink, env, logging_on));
        inst.tag = crate::instance::tag3::<M>();
        inst.early_return_allowed = early_return_allowed;
        let refuse = |inst: &Instance<M>, why: String| {
            inst.log(
                Status2::ERROR,
                CAT_ERROR,
                &format!("fmi3InstantiateCoSimulation: {why}"),
            );
            std::ptr::null_mut()
        };
        if name.as_bytes().is_empty() {
            return refuse(&inst, "the instance name is empty or NULL".into());
        }
        if event_mode_used {
            return refuse(
                &inst,
                "eventModeUsed is true, but event mode is not supported (hasEventMode=\"false\": the FMU has no events)".into(),
            );
        }
        if n_required_intermediate_variables > 0 {
            return refuse(
                &inst,
                format!(
                    "{n_required_intermediate_variables} required intermediate variables, but intermediate update is not supported (providesIntermediateUpdate=\"false\")"
                ),
            );
        }
        let Some(ours) = token::<M>() else {
            return refuse(&inst, "the model description cannot be written".into());
        };
        match token_in {
            Some(t) if t == ours => {}
            t => {
                return refuse(
                    &inst,
                    format!(
                        "instantiationToken mismatch: the importer passed {:?}, this binary is {:?}",
                        t.map(|t| t.to_string_lossy().into_owned())
                            .unwrap_or_else(|| "NULL".into()),
                        ours.to_string_lossy()
                    ),
                )
            }
        }
        Box::into_raw(inst) as Component
    })
    .unwrap_or(std::ptr::null_mut())
}

/// Model Exchange is not offered: NULL, and the reason logged.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
) -> Component {
    let _ = catch_unwind(|| {
        let why = format!(
            "fmi3InstantiateModelExchange: {} is a Co-Simulation FMU; Model Exchange is not supported",
            M::INFO.model_identifier
        );
        // SAFETY: the importer's logger and environment.
        unsafe { log_without_instance(log_message, instance_environment, &why) }
    });
    std::ptr::null_mut()
}

/// Scheduled Execution is not offered: NULL, and the reason logged.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
) -> Component {
    let _ = catch_unwind(|| {
        let why = format!(
            "fmi3InstantiateScheduledExecution: {} is a Co-Simulation FMU; Scheduled Execution is not supported",
            M::INFO.model_identifier
        );
        // SAFETY: the importer's logger and environment.
        unsafe { log_without_instance(log_message, instance_environment, &why) }
    });
    std::ptr::null_mut()
}

/// # Safety
///
/// The module's contract.
pub unsafe fn free_instance<M: Model>(c: Component) {
    // SAFETY: the module's contract.
    unsafe { crate::ffi::free_instance_as::<M>(c, "fmi3FreeInstance") }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Status {
    // SAFETY: the module's contract.
    status(unsafe {
        crate::ffi::set_debug_logging_as::<M>(c, on, n, categories, "fmi3SetDebugLogging")
    })
}

/// fmi3EnterInitializationMode takes what fmi2SetupExperiment took.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: Component,
    _tolerance_defined: bool,
    _tolerance: f64,
    start: f64,
    stop_defined: bool,
    stop: f64,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(
            c,
            "fmi3EnterInitializationMode",
            allowed::INSTANTIATED,
            |i| {
                i.setup_experiment(start, stop_defined.then_some(stop))?;
                i.enter_initialization_mode();
                Ok(Status2::OK)
            },
        )
    }
}

/// Ends initialisation in Step Mode (the importer cannot have asked for event mode).
///
/// # Safety
///
/// The module's contract.
pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, "fmi3ExitInitializationMode", allowed::INIT, |i| {
            ok(i.exit_initialization_mode())
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn terminate<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, "fmi3Terminate", allowed::TERMINATE, |i| {
            i.terminate();
            Ok(Status2::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn reset<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, "fmi3Reset", allowed::ANY_BUT_FATAL, |i| {
            i.reset();
            Ok(Status2::OK)
        })
    }
}

// --- variables ------------------------------------------------------------------------

/// Every variable of the kit is a scalar, so `nValues` equals `nValueReferences`.
fn check_counts(n_vr: usize, n_values: usize) -> Result<(), Error> {
    if n_vr == n_values {
        Ok(())
    } else {
        Err(Error::Argument(format!(
            "nValues = {n_values}, but nValueReferences = {n_vr}: every variable of this FMU is a scalar, so they must be equal"
        )))
    }
}

/// `time` among the value references of a call that cannot take it: set (it is
/// never set) or read as another type than Float64.
fn time_refused<M: Model>(
    vrs: &[u32],
    set: bool,
    kind: Kind,
    function: &'static str,
) -> Result<(), Error> {
    let t = time_reference::<M>();
    if !vrs.contains(&t) {
        return Ok(());
    }
    if set {
        return Err(Error::Independent(t));
    }
    if kind != Kind::Real {
        return Err(Error::WrongKind {
            vr: t,
            name: TIME_NAME,
            kind: Kind::Real,
            function,
        });
    }
    Ok(())
}

/// # Safety
///
/// The module's contract.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn get<M: Model, T>(
    c: Component,
    function: &'static str,
    kind: Kind,
    vr: *const ValueReference,
    n: usize,
    values: *mut T,
    n_values: usize,
    conv: impl Fn(f64) -> T,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, function, allowed::GET, |i| {
            check_counts(n, n_values)?;
            let vrs = slice(vr, n, "valueReferences")?;
            let out = slice_mut(values, n, "values")?;
            time_refused::<M>(vrs, false, kind, function)?;
            let t = time_reference::<M>();
            if kind == Kind::Real && vrs.contains(&t) {
                // `time` among the variables: one at a time.
                for (o, &r) in out.iter_mut().zip(vrs) {
                    if r == t {
                        *o = conv(i.live.time);
                    } else {
                        i.get(&[r], kind, function, std::slice::from_mut(o), &conv)?;
                    }
                }
                Ok(Status2::OK)
            } else {
                ok(i.get(vrs, kind, function, out, &conv))
            }
        })
    }
}

/// # Safety
///
/// The module's contract.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn set<M: Model, T: Copy>(
    c: Component,
    function: &'static str,
    kind: Kind,
    vr: *const ValueReference,
    n: usize,
    values: *const T,
    n_values: usize,
    conv: impl Fn(T) -> f64,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, function, allowed::SET, |i| {
            check_counts(n, n_values)?;
            let vrs = slice(vr, n, "valueReferences")?;
            let vals = slice(values, n, "values")?;
            time_refused::<M>(vrs, true, kind, function)?;
            ok(i.set(vrs, kind, |k| conv(vals[k]), function))
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_float64<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut f64,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { get::<M, f64>(c, "fmi3GetFloat64", Kind::Real, vr, n, v, nv, |x| x) }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_int32<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut i32,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { get::<M, i32>(c, "fmi3GetInt32", Kind::Integer, vr, n, v, nv, |x| x as i32) }
}

/// Booleans are written as bytes 0 and 1 (a C `bool`), through a `u8` pointer: the
/// importer's array may hold anything before the call, which must not be read as
/// a Rust `bool`.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn get_boolean<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut bool,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract; a C bool is one byte.
    unsafe {
        get::<M, u8>(
            c,
            "fmi3GetBoolean",
            Kind::Boolean,
            vr,
            n,
            v as *mut u8,
            nv,
            |x| (x != 0.0) as u8,
        )
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_float64<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const f64,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { set::<M, f64>(c, "fmi3SetFloat64", Kind::Real, vr, n, v, nv, |x| x) }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_int32<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const i32,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { set::<M, i32>(c, "fmi3SetInt32", Kind::Integer, vr, n, v, nv, f64::from) }
}

/// Booleans are read as bytes (any non-zero byte is true), never as a Rust `bool`.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn set_boolean<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const bool,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract; a C bool is one byte.
    unsafe {
        set::<M, u8>(
            c,
            "fmi3SetBoolean",
            Kind::Boolean,
            vr,
            n,
            v as *const u8,
            nv,
            |x| (x != 0) as u8 as f64,
        )
    }
}

/// # Safety
///
/// The module's contract. The strings returned stay valid until the next
/// fmi3GetString of this instance.
pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut *const c_char,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, "fmi3GetString", allowed::GET, |i| {
            check_counts(n, nv)?;
            let vrs = slice(vr, n, "valueReferences")?;
            let out = slice_mut(v, n, "values")?;
            time_refused::<M>(vrs, false, Kind::String, "fmi3GetString")?;
            for (o, s) in out.iter_mut().zip(i.get_strings(vrs, "fmi3GetString")?) {
                *o = s.as_ptr();
            }
            Ok(Status2::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const *const c_char,
    nv: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, "fmi3SetString", allowed::SET, |i| {
            check_counts(n, nv)?;
            let vrs = slice(vr, n, "valueReferences")?;
            time_refused::<M>(vrs, true, Kind::String, "fmi3SetString")?;
            let texts = slice(v, n, "values")?
                .iter()
                .map(|&p| {
                    c_str(p)
                        .ok_or(Error::Null("a string value"))?
                        .to_str()
                        .map_err(|_| Error::NotUtf8("a string value"))
                })
                .collect::<Result<Vec<_>, _>>()?;
            ok(i.set_strings(vrs, &texts, "fmi3SetString"))
        })
    }
}

/// A get or set of a type the kit has no variables of (Float32, the integers other
/// than Int32, Binary, Clock): fmi3Error naming the first value reference and the
/// function its variable needs; with no value references, nothing to do.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn other_type<M: Model>(
    c: Component,
    function: &'static str,
    set: bool,
    vr: *const ValueReference,
    n: usize,
) -> Status {
    let mask = if set { allowed::SET } else { allowed::GET };
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, function, mask, |_| {
            let vrs = slice(vr, n, "valueReferences")?;
            match vrs.first() {
                None => Ok(Status2::OK),
                Some(&r) if r == time_reference::<M>() => Err(Error::WrongKind {
                    vr: r,
                    name: TIME_NAME,
                    kind: Kind::Real,
                    function,
                }),
                Some(&r) => Err(Instance::<M>::bad_reference(r, function)),
            }
        })
    }
}

// --- stepping ---------------------------------------------------------------------------

/// One communication step. Where the model ends within it ([`crate::ModelError::ended`]),
/// the step returns fmi3OK with `terminateSimulation` true and `lastSuccessfulTime` the
/// end. That is how the Reference FMUs end a simulation; FMPy stops there and calls
/// fmi3Terminate. The reason is logged whatever the log categories. `earlyReturn` is true
/// if the importer allowed early return and the end is before the step's. The instance then
/// waits for fmi3Terminate: outputs can be read, another step is an illegal call.
///
/// # Safety
///
/// The module's contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: Component,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    const F: &str = "fmi3DoStep";
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, F, allowed::STEP, |i| {
            for (p, what) in [
                (event_handling_needed, "eventHandlingNeeded"),
                (terminate_simulation, "terminateSimulation"),
                (early_return, "earlyReturn"),
            ] {
                if p.is_null() {
                    return Err(Error::Null(what));
                }
            }
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            // The flags are written through raw pointers (a C bool each), never read.
            // (Inside the function's unsafe block: checked non-null above, the
            // importer's output arguments.)
            let flags = |terminate: bool, early: bool| {
                event_handling_needed.write(false);
                terminate_simulation.write(terminate);
                early_return.write(early);
            };
            match i.do_step(t, h) {
                Ok(()) => {
                    flags(false, false);
                    *last = i.live.time;
                    Ok(Status2::OK)
                }
                Err(e @ Error::Ended { at, .. }) => {
                    flags(true, i.early_return_allowed && at < t + h);
                    *last = at;
                    i.emit(Status2::OK, CAT_EVENTS, &format!("{F}: {e}"));
                    Ok(Status2::OK)
                }
                Err(e) => {
                    flags(false, false);
                    *last = i.live.time;
                    Err(e)
                }
            }
        })
    }
}

// --- FMU state --------------------------------------------------------------------------

/// # Safety
///
/// The module's contract.
pub unsafe fn get_fmu_state<M: Model>(c: Component, s: *mut abi::FmuState) -> Status {
    // SAFETY: the module's contract.
    status(unsafe { crate::ffi::get_fmu_state_as::<M>(c, s, "fmi3GetFMUState") })
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_fmu_state<M: Model>(c: Component, s: abi::FmuState) -> Status {
    // SAFETY: the module's contract.
    status(unsafe { crate::ffi::set_fmu_state_as::<M>(c, s, "fmi3SetFMUState") })
}

/// # Safety
///
/// The module's contract.
pub unsafe fn free_fmu_state<M: Model>(c: Component, s: *mut abi::FmuState) -> Status {
    // SAFETY: the module's contract.
    status(unsafe { crate::ffi::free_fmu_state_as::<M>(c, s, "fmi3FreeFMUState") })
}

/// # Safety
///
/// The module's contract.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    s: abi::FmuState,
    size: *mut usize,
) -> Status {
    // SAFETY: the module's contract.
    status(unsafe {
        crate::ffi::serialized_fmu_state_size_as::<M>(c, s, size, "fmi3SerializedFMUStateSize")
    })
}

/// # Safety
///
/// The module's contract.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    s: abi::FmuState,
    bytes: *mut u8,
    size: usize,
) -> Status {
    // SAFETY: the module's contract.
    status(unsafe {
        crate::ffi::serialize_fmu_state_as::<M>(c, s, bytes, size, "fmi3SerializeFMUState")
    })
}

/// # Safety
///
/// The module's contract.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Component,
    bytes: *const u8,
    size: usize,
    s: *mut abi::FmuState,
) -> Status {
    // SAFETY: the module's contract.
    status(unsafe {
        crate::ffi::de_serialize_fmu_state_as::<M>(c, bytes, size, s, "fmi3DeserializeFMUState")
    })
}

// --- what is not offered ----------------------------------------------------------------

/// Why each refused function is refused, as its log line says.
pub mod why {
    pub const EVENT_MODE: &str =
        "event mode (hasEventMode=\"false\": the FMU has no events; it is in Step Mode after fmi3ExitInitializationMode)";
    pub const CLOCKS: &str = "clocks (the FMU has none)";
    pub const CONFIGURATION: &str = "configuration mode (the FMU has no structural parameters)";
    pub const DIRECTIONAL: &str =
        "directional derivatives (providesDirectionalDerivatives=\"false\")";
    pub const ADJOINT: &str = "adjoint derivatives (providesAdjointDerivatives=\"false\")";
    pub const DEPENDENCIES: &str =
        "per-element dependencies (providesPerElementDependencies=\"false\"; <ModelStructure> has them)";
    pub const OUTPUT_DERIVATIVES: &str = "output derivatives (maxOutputDerivativeOrder=\"0\")";
    pub const MODEL_EXCHANGE: &str = "Model Exchange (this is a Co-Simulation instance)";
    pub const SCHEDULED: &str = "Scheduled Execution (this is a Co-Simulation instance)";
}

/// A function the FMU does not offer: fmi3Error, and the log line
/// "`function`: not supported: `why`", in every state but Fatal (an instance in
/// Fatal answers nothing).
///
/// # Safety
///
/// The module's contract.
pub unsafe fn refuse<M: Model>(c: Component, function: &'static str, why: &'static str) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call3::<M>(c, function, allowed::ANY_BUT_FATAL, |_| {
            Err(Error::NotOffered(why))
        })
    }
}
