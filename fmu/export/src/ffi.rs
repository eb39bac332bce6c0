//! The generic implementations of the 34 `fmi2*` functions. [`export_fmu!`](crate::export_fmu) defines
//! the unprefixed C symbols of a model crate and forwards each to the function of the
//! same name here.
//!
//! Every function checks its pointers, catches panics (a panic becomes fmi2Fatal with
//! a log line, never an unwind across the C ABI) and checks the FMI state machine:
//! a call in a state where it is not allowed returns fmi2Error and logs "illegal call
//! sequence", and leaves the instance as it was.
//!
//! # Safety
//!
//! Every function here is `unsafe` for one contract, the importer's side of FMI 2.0:
//! a component is one that `fmi2Instantiate` of this binary returned and that was not
//! freed; arrays are valid for the lengths passed with them; strings are
//! NUL-terminated. What can be checked is checked: NULL pointers (fmi2Error), a
//! NULL array with a non-zero length (fmi2Error), and the instance's tag, so that a
//! pointer to another model's instance, or to a freed instance whose memory was not
//! reused, gets fmi2Error instead of undefined behaviour.

use crate::error::Error;
use crate::instance::{allowed, tag, Instance, Sink, CAT_CALLS, CAT_ERROR, CAT_FATAL, FREED};
use crate::snapshot::Snapshot;
use crate::{Env, Kind, Model};
use fmi2::abi::*;
use fmi2::rules::CsState;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// The instance behind a component pointer, if the pointer is non-null, aligned, and
/// its first word is the tag of a live instance of `M`.
///
/// # Safety
///
/// `c` is NULL or a pointer the importer got from `fmi2Instantiate` (see the module).
unsafe fn instance<'a, M: Model>(c: Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    // SAFETY: a non-null, aligned pointer that the importer passes as a component;
    // `Instance` is repr(C) with the u64 tag first, so for a real instance this reads
    // the tag. The volatile read keeps the check from being reasoned away.
    let t = unsafe { std::ptr::read_volatile(c as *const u64) };
    if t != tag::<M>() {
        return None;
    }
    // SAFETY: the tag is that of a live Instance<M> (fmi2FreeInstance overwrites it),
    // which fmi2Instantiate allocated as a Box; the importer calls one function of an
    // instance at a time (FMI 2.0 section 2.1.4), so the reference is unique.
    Some(unsafe { &mut *(c as *mut Instance<M>) })
}

/// Runs `f` on the instance behind `c` if `function` is allowed in its state.
///
/// # Safety
///
/// `c` as for [`instance`]; `f` may dereference the importer's arguments under the
/// module's contract.
#[inline(always)]
unsafe fn call<M: Model>(
    c: Component,
    function: &'static str,
    mask: u32,
    f: impl FnOnce(&mut Instance<M>) -> Result<Status, Error>,
) -> Status {
    // SAFETY: the caller passes the importer's component (the module's contract).
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        // Not an instance of this FMU: there is no logger to tell.
        return Status::ERROR;
    };
    let inst: *mut Instance<M> = inst;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: checked by `instance` just above; no other reference is live.
        let inst = unsafe { &mut *inst };
        if mask & crate::instance::bit(inst.live.state) == 0 {
            inst.log_error(function, &Error::IllegalCall(inst.live.state));
            return Status::ERROR;
        }
        if inst.logs_calls() {
            inst.log(Status::OK, CAT_CALLS, function);
        }
        match f(inst) {
            Ok(s) => s,
            Err(e) => {
                inst.log_error(function, &e);
                e.status()
            }
        }
    }));
    result.unwrap_or_else(|p| {
        // SAFETY: as above; the reference of the panicked closure is gone. The
        // instance is now unusable, hence Fatal.
        let inst = unsafe { &mut *inst };
        inst.live.state = CsState::Fatal;
        let msg = format!("{function}: internal error (panic): {}", panic_text(&*p));
        // The logger itself may have panicked: do not let a second panic escape.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            inst.log(Status::FATAL, CAT_FATAL, &msg)
        }));
        Status::FATAL
    })
}

/// `(p, n)` as a slice; a null `p` with `n > 0` is an error naming the argument.
///
/// # Safety
///
/// A non-null `p` points to `n` valid elements that outlive `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &'static str) -> Result<&'a [T], Error> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(Error::NullArray { what, len: n })
    } else {
        // SAFETY: the importer passes `n` valid elements, as FMI 2.0 requires.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// As [`slice`], writable.
///
/// # Safety
///
/// A non-null `p` points to `n` writable elements, not aliased, that outlive `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &'static str) -> Result<&'a mut [T], Error> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(Error::NullArray { what, len: n })
    } else {
        // SAFETY: as in `slice`; the importer's output array is its own.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A C string argument (NULL allowed).
///
/// # Safety
///
/// A non-null `p` is NUL-terminated and outlives `'a`.
unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: importers pass NUL-terminated strings or NULL.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// The place an output argument points to.
///
/// # Safety
///
/// A non-null `p` is valid for writes.
unsafe fn out<'a, T>(p: *mut T, what: &'static str) -> Result<&'a mut T, Error> {
    // SAFETY: the importer's output argument, valid when non-null.
    unsafe { p.as_mut() }.ok_or(Error::Null(what))
}

fn ok(r: Result<(), Error>) -> Result<Status, Error> {
    r.map(|()| Status::OK)
}

/// A C string computed once per model type. (Rust has no generic statics, so the
/// cache is keyed by type id; one binary normally holds one model.) `None` if `make`
/// fails.
fn per_model<M: Model>(slot: usize, make: fn() -> Option<String>) -> Option<&'static CStr> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    type Cache = Mutex<HashMap<(std::any::TypeId, usize), Option<&'static CStr>>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let mut map = CACHE
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    *map.entry((std::any::TypeId::of::<M>(), slot))
        .or_insert_with(|| {
            let text = CString::new(make()?).ok()?;
            Some(Box::leak(text.into_boxed_c_str()))
        })
}

/// The GUID of `M`'s description; `None` only if the description cannot be written
/// (the table itself is checked at build time).
fn guid<M: Model>() -> Option<&'static CStr> {
    per_model::<M>(0, || crate::guid::<M>().ok())
}

fn guid_str<M: Model>() -> &'static str {
    guid::<M>()
        .and_then(|g| g.to_str().ok())
        .unwrap_or_default()
}

/// # Safety
///
/// None: no arguments.
pub unsafe fn get_types_platform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

/// # Safety
///
/// None: no arguments.
pub unsafe fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

/// The model description XML, or NULL if it cannot be written.
///
/// # Safety
///
/// None: no arguments; the string is static.
pub unsafe fn model_description<M: Model>() -> *const c_char {
    catch_unwind(|| {
        per_model::<M>(1, || crate::model_description_xml::<M>().ok())
            .map_or(std::ptr::null(), CStr::as_ptr)
    })
    .unwrap_or(std::ptr::null())
}

/// # Safety
///
/// The module's contract.
pub unsafe fn instantiate<M: Model>(
    instance_name: *const c_char,
    fmu_type: Type,
    guid_in: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    catch_unwind(|| {
        // SAFETY: a non-null pointer to the importer's callback struct.
        let Some(functions) = (unsafe { functions.as_ref() }) else {
            return std::ptr::null_mut();
        };
        let Some(logger) = functions.logger else {
            return std::ptr::null_mut();
        };
        let sink = Sink::Importer {
            logger,
            env: functions.component_environment,
        };
        // SAFETY: importers pass NUL-terminated strings or NULL.
        let (name, guid_in, resources) = unsafe {
            (
                c_str(instance_name),
                c_str(guid_in),
                c_str(resource_location),
            )
        };
        let name = name.map(CStr::to_owned).unwrap_or_default();
        let env = Env::from_uri(resources.and_then(|r| r.to_str().ok()));
        let inst = Box::new(Instance::<M>::new(
            name.clone(),
            sink,
            env,
            logging_on != FALSE,
        ));
        let refuse = |why: String| {
            inst.log(Status::ERROR, CAT_ERROR, &format!("fmi2Instantiate: {why}"));
            std::ptr::null_mut()
        };
        if name.as_bytes().is_empty() {
            return refuse("the instance name is empty or NULL".into());
        }
        if fmu_type != CO_SIMULATION {
            return refuse(format!(
                "{} is a Co-Simulation FMU; fmuType {fmu_type} (Model Exchange) is not supported",
                M::INFO.model_identifier
            ));
        }
        let Some(ours) = guid::<M>() else {
            return refuse("the model description cannot be written".into());
        };
        match guid_in {
            Some(g) if g == ours => {}
            g => {
                return refuse(format!(
                    "GUID mismatch: the importer passed {:?}, this binary is {:?}",
                    g.map(|g| g.to_string_lossy().into_owned())
                        .unwrap_or_else(|| "NULL".into()),
                    ours.to_string_lossy()
                ))
            }
        }
        Box::into_raw(inst) as Component
    })
    .unwrap_or(std::ptr::null_mut())
}

/// # Safety
///
/// The module's contract.
pub unsafe fn free_instance<M: Model>(c: Component) {
    // SAFETY: the module's contract; `call` checks the pointer's tag.
    let status = unsafe { call::<M>(c, "fmi2FreeInstance", allowed::FREE, |_| Ok(Status::OK)) };
    if status == Status::OK {
        let _ = catch_unwind(|| {
            // SAFETY: `call` found M's tag, so this is a live instance that
            // fmi2Instantiate made with Box::into_raw; the importer frees it once,
            // and the tag is cleared first, so a second call is refused.
            unsafe {
                let inst = c as *mut Instance<M>;
                (*inst).tag = FREED;
                drop(Box::from_raw(inst));
            }
        });
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    on: Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2SetDebugLogging", allowed::ANY_BUT_FATAL, |i| {
            let cats = slice(categories, n, "categories")?;
            let names = cats
                .iter()
                .map(|&p| {
                    c_str(p)
                        .ok_or(Error::Null("a category name"))?
                        .to_str()
                        .map_err(|_| Error::NotUtf8("a category name"))
                })
                .collect::<Result<Vec<_>, _>>()?;
            ok(i.set_debug_logging(on != FALSE, &names))
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn setup_experiment<M: Model>(
    c: Component,
    _tolerance_defined: Boolean,
    _tolerance: Real,
    start: Real,
    stop_defined: Boolean,
    stop: Real,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2SetupExperiment", allowed::INSTANTIATED, |i| {
            ok(i.setup_experiment(start, (stop_defined != FALSE).then_some(stop)))
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn enter_initialization_mode<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(
            c,
            "fmi2EnterInitializationMode",
            allowed::INSTANTIATED,
            |i| {
                i.enter_initialization_mode();
                Ok(Status::OK)
            },
        )
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2ExitInitializationMode", allowed::INIT, |i| {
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
        call::<M>(c, "fmi2Terminate", allowed::TERMINATE, |i| {
            i.terminate();
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn reset<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2Reset", allowed::ANY_BUT_FATAL, |i| {
            i.reset();
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
#[inline(always)]
unsafe fn get<M: Model, T>(
    c: Component,
    function: &'static str,
    kind: Kind,
    vr: *const ValueReference,
    n: usize,
    out: *mut T,
    // Generic rather than a fn pointer, so that the conversion is inlined into the loop.
    conv: impl Fn(f64) -> T,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::GET, |i| {
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(out, n, "value")?;
            ok(i.get(vrs, kind, function, out, &conv))
        })
    }
}

/// # Safety
///
/// The module's contract.
#[inline(always)]
unsafe fn set<M: Model, T: Copy>(
    c: Component,
    function: &'static str,
    kind: Kind,
    vr: *const ValueReference,
    n: usize,
    value: *const T,
    conv: impl Fn(T) -> f64,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::SET, |i| {
            let vrs = slice(vr, n, "vr")?;
            // Converted as read: no Vec allocated per call.
            let vals = slice(value, n, "value")?;
            ok(i.set(vrs, kind, |k| conv(vals[k]), function))
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_real<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut Real,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { get::<M, Real>(c, "fmi2GetReal", Kind::Real, vr, n, v, |x| x) }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_integer<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut Integer,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        get::<M, Integer>(c, "fmi2GetInteger", Kind::Integer, vr, n, v, |x| {
            x as Integer
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_boolean<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut Boolean,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        get::<M, Boolean>(c, "fmi2GetBoolean", Kind::Boolean, vr, n, v, |x| {
            (x != 0.0) as Boolean
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_real<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const Real,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { set::<M, Real>(c, "fmi2SetReal", Kind::Real, vr, n, v, |x| x) }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_integer<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const Integer,
) -> Status {
    // SAFETY: the module's contract.
    unsafe { set::<M, Integer>(c, "fmi2SetInteger", Kind::Integer, vr, n, v, f64::from) }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_boolean<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const Boolean,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        set::<M, Boolean>(c, "fmi2SetBoolean", Kind::Boolean, vr, n, v, |x| {
            (x != FALSE) as u8 as f64
        })
    }
}

/// # Safety
///
/// The module's contract. The strings returned stay valid until the next
/// fmi2GetString of this instance.
pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut *const c_char,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetString", allowed::GET, |i| {
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(v, n, "value")?;
            for (o, s) in out.iter_mut().zip(i.get_strings(vrs)?) {
                *o = s.as_ptr();
            }
            Ok(Status::OK)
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
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2SetString", allowed::SET, |i| {
            let vrs = slice(vr, n, "vr")?;
            let texts = slice(v, n, "value")?
                .iter()
                .map(|&p| {
                    c_str(p)
                        .ok_or(Error::Null("a string value"))?
                        .to_str()
                        .map_err(|_| Error::NotUtf8("a string value"))
                })
                .collect::<Result<Vec<_>, _>>()?;
            ok(i.set_strings(vrs, &texts))
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn do_step<M: Model>(c: Component, t: Real, h: Real, _no_set_prior: Boolean) -> Status {
    // SAFETY: the module's contract.
    unsafe { call::<M>(c, "fmi2DoStep", allowed::STEP, |i| ok(i.do_step(t, h))) }
}

/// fmi2CancelStep is allowed only while a step is in progress (after fmi2DoStep
/// returned fmi2Pending), which never happens here: in every state it is an illegal
/// call sequence, as every other function outside its states.
///
/// # Safety
///
/// The module's contract.
pub unsafe fn cancel_step<M: Model>(c: Component) -> Status {
    // SAFETY: the module's contract.
    unsafe { call::<M>(c, "fmi2CancelStep", allowed::CANCEL, |_| Ok(Status::OK)) }
}

// --- FMU state ------------------------------------------------------------------------

/// # Safety
///
/// The module's contract.
pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let slot = out(state, "FMUstate")?;
            let snap = i.snapshot();
            if slot.is_null() {
                *slot = i.keep(snap);
            } else {
                *i.snapshot_mut(*slot)? = snap;
            }
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_fmu_state<M: Model>(c: Component, state: FmuState) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2SetFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let s = i.snapshot_mut(state)?.clone();
            ok(i.restore(s))
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn free_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2FreeFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let slot = out(state, "FMUstate")?;
            if !slot.is_null() {
                i.free_snapshot(*slot)?;
                *slot = std::ptr::null_mut();
            }
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(
            c,
            "fmi2SerializedFMUstateSize",
            allowed::ANY_BUT_FATAL,
            |i| {
                let size = out(size, "size")?;
                *size = i.snapshot_mut(state)?.serialize(guid_str::<M>())?.len();
                Ok(Status::OK)
            },
        )
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    state: FmuState,
    bytes: *mut Byte,
    size: usize,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2SerializeFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let data = i.snapshot_mut(state)?.serialize(guid_str::<M>())?;
            if data.len() != size {
                return Err(Error::SizeMismatch {
                    given: size,
                    needed: data.len(),
                });
            }
            slice_mut(bytes as *mut u8, size, "serializedState")?.copy_from_slice(&data);
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: Component,
    bytes: *const Byte,
    size: usize,
    state: *mut FmuState,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2DeSerializeFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let slot = out(state, "FMUstate")?;
            let data = slice(bytes as *const u8, size, "serializedState")?;
            let snap = Snapshot::deserialize(data, guid_str::<M>(), M::VARIABLES.len())?;
            if slot.is_null() {
                *slot = i.keep(snap);
            } else {
                *i.snapshot_mut(*slot)? = snap;
            }
            Ok(Status::OK)
        })
    }
}

// --- capabilities not offered ------------------------------------------------------------

/// # Safety
///
/// The module's contract.
pub unsafe fn get_directional_derivative<M: Model>(
    c: Component,
    _: *const ValueReference,
    _: usize,
    _: *const ValueReference,
    _: usize,
    _: *const Real,
    _: *mut Real,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            allowed::ANY_BUT_FATAL,
            |_| Err(Error::NotOffered("providesDirectionalDerivative=\"false\"")),
        )
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: Component,
    _: *const ValueReference,
    _: usize,
    _: *const Integer,
    _: *const Real,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            allowed::ANY_BUT_FATAL,
            |_| Err(Error::NotOffered("canInterpolateInputs=\"false\"")),
        )
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: Component,
    _: *const ValueReference,
    _: usize,
    _: *const Integer,
    _: *mut Real,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            allowed::ANY_BUT_FATAL,
            |_| Err(Error::NotOffered("maxOutputDerivativeOrder=\"0\"")),
        )
    }
}

// --- status ----------------------------------------------------------------------------
//
// FMI 2.0 section 4.2.3 defines fmi2DoStepStatus and fmi2PendingStatus (fmi2GetStatus,
// and fmi2GetStringStatus for the latter) for a step in progress, fmi2LastSuccessfulTime
// (fmi2GetRealStatus) and fmi2Terminated (fmi2GetBooleanStatus); "fmi2Discard is
// returned also if the slave is not able to return the required status information"
// (section 2.1.3). This kit's steps are synchronous, so there is never a step in
// progress: the pending kinds, and every kind asked of the wrong function, are
// fmi2Discard. A value that is no fmi2StatusKind at all is an error.

fn status_kind(kind: StatusKind) -> Result<&'static str, Error> {
    match kind {
        DO_STEP_STATUS => Ok("fmi2DoStepStatus"),
        PENDING_STATUS => Ok("fmi2PendingStatus"),
        LAST_SUCCESSFUL_TIME => Ok("fmi2LastSuccessfulTime"),
        TERMINATED => Ok("fmi2Terminated"),
        _ => Err(Error::Argument(format!("{kind} is not an fmi2StatusKind"))),
    }
}

fn not_available(function: &'static str, kind: StatusKind) -> Result<Status, Error> {
    let name = status_kind(kind)?;
    Err(Error::StatusNotAvailable(match (function, name) {
        (_, "fmi2DoStepStatus" | "fmi2PendingStatus") => {
            "no step is in progress: fmi2DoStep is synchronous and never returns fmi2Pending"
        }
        ("fmi2GetStatus", _) => "fmi2GetStatus answers fmi2DoStepStatus and fmi2PendingStatus only",
        ("fmi2GetRealStatus", _) => "fmi2GetRealStatus answers fmi2LastSuccessfulTime only",
        ("fmi2GetBooleanStatus", _) => "fmi2GetBooleanStatus answers fmi2Terminated only",
        ("fmi2GetIntegerStatus", _) => "FMI 2.0 defines no status kind for fmi2GetIntegerStatus",
        _ => "fmi2GetStringStatus answers fmi2PendingStatus only",
    }))
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_status<M: Model>(c: Component, kind: StatusKind, v: *mut Status) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetStatus", allowed::STATUS, |_| {
            out(v, "value")?;
            not_available("fmi2GetStatus", kind)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_real_status<M: Model>(c: Component, kind: StatusKind, v: *mut Real) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetRealStatus", allowed::STATUS, |i| {
            let v = out(v, "value")?;
            if kind != LAST_SUCCESSFUL_TIME {
                return not_available("fmi2GetRealStatus", kind);
            }
            *v = i.live.time;
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_integer_status<M: Model>(
    c: Component,
    kind: StatusKind,
    v: *mut Integer,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetIntegerStatus", allowed::STATUS, |_| {
            out(v, "value")?;
            not_available("fmi2GetIntegerStatus", kind)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_boolean_status<M: Model>(
    c: Component,
    kind: StatusKind,
    v: *mut Boolean,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetBooleanStatus", allowed::STATUS, |i| {
            let v = out(v, "value")?;
            if kind != TERMINATED {
                return not_available("fmi2GetBooleanStatus", kind);
            }
            *v = if i.terminated() { TRUE } else { FALSE };
            Ok(Status::OK)
        })
    }
}

/// # Safety
///
/// The module's contract.
pub unsafe fn get_string_status<M: Model>(
    c: Component,
    kind: StatusKind,
    v: *mut *const c_char,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, "fmi2GetStringStatus", allowed::STATUS, |_| {
            out(v, "value")?;
            not_available("fmi2GetStringStatus", kind)
        })
    }
}

/// Defines the 34 unprefixed `fmi2*` functions of FMI 2.0 Co-Simulation for a
/// [`Model`](crate::Model), plus `fmuExportModelDescription`, which returns the
/// model description XML so that the packer takes it from the very binary it packs.
/// Use it once, at the root of a `cdylib` crate: `fmu_export::export_fmu!(Engine);`
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        mod fmi2_exports {
            use super::*;
            // A bad variable table is a build error here, not a runtime surprise.
            const _: () = $crate::assert_table(<$model as $crate::Model>::VARIABLES);
            use std::ffi::c_char;
            use $crate::ffi;
            use $crate::fmi2::abi::*;
            type M = $model;

            #[no_mangle]
            pub unsafe extern "C" fn fmuExportModelDescription() -> *const c_char {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::model_description::<M>() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_types_platform() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_version() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: Component,
                on: Boolean,
                n: usize,
                cats: *const *const c_char,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: *const c_char,
                ty: Type,
                guid: *const c_char,
                res: *const c_char,
                f: *const CallbackFunctions,
                visible: Boolean,
                logging: Boolean,
            ) -> Component {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::instantiate::<M>(name, ty, guid, res, f, visible, logging) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: Component,
                td: Boolean,
                tol: Real,
                start: Real,
                sd: Boolean,
                stop: Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::setup_experiment::<M>(c, td, tol, start, sd, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: Component) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: Component) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Integer,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Boolean,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut *const c_char,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Integer,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Boolean,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const *const c_char,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, s: *mut FmuState) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, s: FmuState) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, s: *mut FmuState) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: Component,
                s: FmuState,
                size: *mut usize,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: Component,
                s: FmuState,
                b: *mut Byte,
                size: usize,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::serialize_fmu_state::<M>(c, s, b, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: Component,
                b: *const Byte,
                size: usize,
                s: *mut FmuState,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::de_serialize_fmu_state::<M>(c, b, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: Component,
                u: *const ValueReference,
                nu: usize,
                k: *const ValueReference,
                nk: usize,
                dk: *const Real,
                du: *mut Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_directional_derivative::<M>(c, u, nu, k, nk, dk, du) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                o: *const Integer,
                v: *const Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::set_real_input_derivatives::<M>(c, vr, n, o, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                o: *const Integer,
                v: *mut Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_real_output_derivatives::<M>(c, vr, n, o, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: Component,
                t: Real,
                h: Real,
                no_prior: Boolean,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::do_step::<M>(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: Component) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::cancel_step::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: Component,
                k: StatusKind,
                v: *mut Status,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: Component,
                k: StatusKind,
                v: *mut Real,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: Component,
                k: StatusKind,
                v: *mut Integer,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_integer_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: Component,
                k: StatusKind,
                v: *mut Boolean,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_boolean_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: Component,
                k: StatusKind,
                v: *mut *const c_char,
            ) -> Status {
                // SAFETY: called by the importer with FMI 2.0's arguments, which ffi checks.
                unsafe { ffi::get_string_status::<M>(c, k, v) }
            }

            // The signatures above are the standard's: checked against fmi2::abi.
            const _: Fmi2GetTypesPlatform = fmi2GetTypesPlatform;
            const _: Fmi2GetVersion = fmi2GetVersion;
            const _: Fmi2SetDebugLogging = fmi2SetDebugLogging;
            const _: Fmi2Instantiate = fmi2Instantiate;
            const _: Fmi2FreeInstance = fmi2FreeInstance;
            const _: Fmi2SetupExperiment = fmi2SetupExperiment;
            const _: Fmi2EnterInitializationMode = fmi2EnterInitializationMode;
            const _: Fmi2ExitInitializationMode = fmi2ExitInitializationMode;
            const _: Fmi2Terminate = fmi2Terminate;
            const _: Fmi2Reset = fmi2Reset;
            const _: Fmi2GetReal = fmi2GetReal;
            const _: Fmi2GetInteger = fmi2GetInteger;
            const _: Fmi2GetBoolean = fmi2GetBoolean;
            const _: Fmi2GetString = fmi2GetString;
            const _: Fmi2SetReal = fmi2SetReal;
            const _: Fmi2SetInteger = fmi2SetInteger;
            const _: Fmi2SetBoolean = fmi2SetBoolean;
            const _: Fmi2SetString = fmi2SetString;
            const _: Fmi2GetFmuState = fmi2GetFMUstate;
            const _: Fmi2SetFmuState = fmi2SetFMUstate;
            const _: Fmi2FreeFmuState = fmi2FreeFMUstate;
            const _: Fmi2SerializedFmuStateSize = fmi2SerializedFMUstateSize;
            const _: Fmi2SerializeFmuState = fmi2SerializeFMUstate;
            const _: Fmi2DeSerializeFmuState = fmi2DeSerializeFMUstate;
            const _: Fmi2GetDirectionalDerivative = fmi2GetDirectionalDerivative;
            const _: Fmi2SetRealInputDerivatives = fmi2SetRealInputDerivatives;
            const _: Fmi2GetRealOutputDerivatives = fmi2GetRealOutputDerivatives;
            const _: Fmi2DoStep = fmi2DoStep;
            const _: Fmi2CancelStep = fmi2CancelStep;
            const _: Fmi2GetStatus = fmi2GetStatus;
            const _: Fmi2GetRealStatus = fmi2GetRealStatus;
            const _: Fmi2GetIntegerStatus = fmi2GetIntegerStatus;
            const _: Fmi2GetBooleanStatus = fmi2GetBooleanStatus;
            const _: Fmi2GetStringStatus = fmi2GetStringStatus;
        }
    };
}
