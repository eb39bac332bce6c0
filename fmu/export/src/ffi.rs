//! The generic implementations of the 34 `fmi2*` functions. [`export_fmu!`](crate::export_fmu) defines
//! the unprefixed C symbols of a model crate and forwards each to the function of the
//! same name here.
//!
//! Every function checks its pointers and catches panics: a panic becomes fmi2Fatal with a
//! log line, never an unwind across the C ABI. It also checks the FMI state machine: a call
//! not allowed in the current state returns fmi2Error, logs "illegal call sequence" and
//! leaves the instance as it was.
//!
//! # Safety
//!
//! Every function here is `unsafe` for one contract, the importer's side of FMI 2.0. A
//! component is one that `fmi2Instantiate` of this binary returned and that was not freed;
//! arrays are valid for the lengths passed with them; strings are NUL-terminated. What can
//! be checked is checked: NULL pointers and NULL arrays with a non-zero length get
//! fmi2Error. So does a foreign instance tag: a pointer to another model's instance, or to
//! a freed instance whose memory was not reused, gets fmi2Error instead of undefined
//! behaviour.

use crate::error::Error;
use crate::instance::{allowed, tag, Instance, Sink, CAT_CALLS, CAT_ERROR, CAT_FATAL, FREED};
use crate::snapshot::Snapshot;
use crate::{Env, Kind, Model};
use fmi2::abi::*;
use fmi2::rules::CsState;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub(crate) fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// The tag an instance made for the FMI version of `function` carries. FMI 2.0 and FMI 3.0
/// instances of one model differ, so an instance passed to the other version's function is
/// refused like any foreign pointer. The version of a function is its name's prefix (a
/// constant, folded where `call` is inlined).
#[inline(always)]
pub(crate) fn expected_tag<M: Model>(function: &str) -> u64 {
    if function.as_bytes().starts_with(b"fmi3") {
        crate::instance::tag3::<M>()
    } else {
        tag::<M>()
    }
}

/// The instance behind a component pointer, if the pointer is non-null, aligned, and
/// its first word is `expected`, the tag of a live instance of `M`.
///
/// # Safety
///
/// `c` is NULL or a pointer the importer got from `fmi2Instantiate` (see the module).
unsafe fn instance<'a, M: Model>(c: Component, expected: u64) -> Option<&'a mut Instance<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    // SAFETY: a non-null, aligned pointer that the importer passes as a component;
    // `Instance` is repr(C) with the u64 tag first, so for a real instance this reads
    // the tag. The volatile read keeps the check from being reasoned away.
    let t = unsafe { std::ptr::read_volatile(c as *const u64) };
    if t != expected {
        return None;
    }
    // SAFETY: the tag is that of a live Instance<M> (fmi2FreeInstance overwrites it),
    // which fmi2Instantiate allocated as a Box; the importer calls one function of an
    // instance at a time (FMI 2.0 section 2.1.4), so the reference is unique.
    Some(unsafe { &mut *(c as *mut Instance<M>) })
}

/// Runs `f` on the instance behind `c` if `function` is allowed in its state.
///
/// The common case, an allowed call that succeeds and logs nothing, is kept small: it runs
/// several times per communication step. Refusals, logging, errors and panics are handled
/// out of line, each as if the whole call had been guarded.
///
/// # Safety
///
/// `c` as for [`instance`]; `f` may dereference the importer's arguments under the
/// module's contract.
#[inline(always)]
pub(crate) unsafe fn call<M: Model>(
    c: Component,
    function: &'static str,
    mask: u32,
    f: impl FnOnce(&mut Instance<M>) -> Result<Status, Error>,
) -> Status {
    // SAFETY: the caller passes the importer's component (the module's contract).
    let Some(inst) = (unsafe { instance::<M>(c, expected_tag::<M>(function)) }) else {
        // Not an instance of this FMU: there is no logger to tell.
        return Status::ERROR;
    };
    let allowed = mask & crate::instance::bit(inst.live.state) != 0;
    let logs = inst.logs_calls();
    let inst: *mut Instance<M> = inst;
    if !allowed {
        return refused(inst, function);
    }
    if logs {
        let s = log_call(inst, function);
        if s != Status::OK {
            return s;
        }
    }
    // SAFETY: checked by `instance` just above; no other reference is live.
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *inst }))) {
        Ok(Ok(s)) => s,
        Ok(Err(e)) => failed(inst, function, e),
        Err(p) => panicked(inst, function, p),
    }
}

/// Runs `body` on the live instance `inst` of a call; a panic makes the instance
/// unusable (fmi2Fatal, logged) instead of unwinding across the C ABI.
fn guarded<M: Model>(
    inst: *mut Instance<M>,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Status {
    // SAFETY: `inst` is the call's instance, checked by `call`; no other reference
    // to it is live.
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *inst }))) {
        Ok(s) => s,
        Err(p) => panicked(inst, function, p),
    }
}

/// A call in a state where it is not allowed: fmi2Error, logged.
#[cold]
#[inline(never)]
fn refused<M: Model>(inst: *mut Instance<M>, function: &'static str) -> Status {
    guarded(inst, function, |inst| {
        let e = if function.starts_with("fmi3") {
            Error::IllegalCall3(inst.live.state)
        } else {
            Error::IllegalCall(inst.live.state)
        };
        inst.log_error(function, &e);
        Status::ERROR
    })
}

/// Logs the call, for the logCalls category: fmi2OK, or fmi2Fatal if that panicked.
#[cold]
#[inline(never)]
fn log_call<M: Model>(inst: *mut Instance<M>, function: &'static str) -> Status {
    guarded(inst, function, |inst| {
        inst.log(Status::OK, CAT_CALLS, function);
        Status::OK
    })
}

/// A call that failed: its error logged, its status returned.
#[cold]
#[inline(never)]
fn failed<M: Model>(inst: *mut Instance<M>, function: &'static str, e: Error) -> Status {
    guarded(inst, function, |inst| {
        inst.log_error(function, &e);
        e.status()
    })
}

/// A call that panicked: the instance is now unusable, hence fmi2Fatal.
#[cold]
#[inline(never)]
fn panicked<M: Model>(
    inst: *mut Instance<M>,
    function: &'static str,
    p: Box<dyn std::any::Any + Send>,
) -> Status {
    // SAFETY: `inst` is the call's instance; the reference of the code that
    // panicked is gone.
    let inst = unsafe { &mut *inst };
    inst.live.state = CsState::Fatal;
    let msg = format!("{function}: internal error (panic): {}", panic_text(&*p));
    // The logger itself may have panicked: do not let a second panic escape.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        inst.log(Status::FATAL, CAT_FATAL, &msg)
    }));
    Status::FATAL
}

/// `(p, n)` as a slice; a null `p` with `n > 0` is an error naming the argument.
///
/// # Safety
///
/// A non-null `p` points to `n` valid elements that outlive `'a`.
pub(crate) unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &'static str,
) -> Result<&'a [T], Error> {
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
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &'static str,
) -> Result<&'a mut [T], Error> {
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
pub(crate) unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: importers pass NUL-terminated strings or NULL.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// The place an output argument points to.
///
/// # Safety
///
/// A non-null `p` is valid for writes.
pub(crate) unsafe fn out<'a, T>(p: *mut T, what: &'static str) -> Result<&'a mut T, Error> {
    // SAFETY: the importer's output argument, valid when non-null.
    unsafe { p.as_mut() }.ok_or(Error::Null(what))
}

pub(crate) fn ok(r: Result<(), Error>) -> Result<Status, Error> {
    r.map(|()| Status::OK)
}

/// A C string computed once per model type. (Rust has no generic statics, so the
/// cache is keyed by type id; one binary normally holds one model.) `None` if `make`
/// fails.
pub(crate) fn per_model<M: Model>(
    slot: usize,
    make: fn() -> Option<String>,
) -> Option<&'static CStr> {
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

/// The GUID (FMI 2.0) or instantiation token (FMI 3.0) for the version of
/// `function`: what a serialized FMU state is bound to.
fn token_str<M: Model>(function: &str) -> &'static str {
    let token = if function.starts_with("fmi3") {
        crate::v3::ffi::token::<M>()
    } else {
        guid::<M>()
    };
    token.and_then(|g| g.to_str().ok()).unwrap_or_default()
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
    // SAFETY: the module's contract.
    unsafe { free_instance_as::<M>(c, "fmi2FreeInstance") }
}

/// fmi2FreeInstance or fmi3FreeInstance, by `function`.
///
/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn free_instance_as<M: Model>(c: Component, function: &'static str) {
    // SAFETY: the module's contract; `call` checks the pointer's tag.
    let status = unsafe { call::<M>(c, function, allowed::FREE, |_| Ok(Status::OK)) };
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
    unsafe { set_debug_logging_as::<M>(c, on != FALSE, n, categories, "fmi2SetDebugLogging") }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn set_debug_logging_as<M: Model>(
    c: Component,
    on: bool,
    n: usize,
    categories: *const *const c_char,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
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
            ok(i.set_debug_logging(on, &names))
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
            for (o, s) in out.iter_mut().zip(i.get_strings(vrs, "fmi2GetString")?) {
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
            ok(i.set_strings(vrs, &texts, "fmi2SetString"))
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
//
// One body per function for both versions (`function` names it, and selects the tag
// and the token a serialized state is bound to); `FmuState` is `void*` in both.

/// # Safety
///
/// The module's contract.
pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    // SAFETY: the module's contract.
    unsafe { get_fmu_state_as::<M>(c, state, "fmi2GetFMUstate") }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn get_fmu_state_as<M: Model>(
    c: Component,
    state: *mut FmuState,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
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
    unsafe { set_fmu_state_as::<M>(c, state, "fmi2SetFMUstate") }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn set_fmu_state_as<M: Model>(
    c: Component,
    state: FmuState,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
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
    unsafe { free_fmu_state_as::<M>(c, state, "fmi2FreeFMUstate") }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn free_fmu_state_as<M: Model>(
    c: Component,
    state: *mut FmuState,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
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
    unsafe { serialized_fmu_state_size_as::<M>(c, state, size, "fmi2SerializedFMUstateSize") }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn serialized_fmu_state_size_as<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
            let size = out(size, "size")?;
            *size = i
                .snapshot_mut(state)?
                .serialize(token_str::<M>(function))?
                .len();
            Ok(Status::OK)
        })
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
        serialize_fmu_state_as::<M>(c, state, bytes as *mut u8, size, "fmi2SerializeFMUstate")
    }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn serialize_fmu_state_as<M: Model>(
    c: Component,
    state: FmuState,
    bytes: *mut u8,
    size: usize,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
            let data = i.snapshot_mut(state)?.serialize(token_str::<M>(function))?;
            if data.len() != size {
                return Err(Error::SizeMismatch {
                    given: size,
                    needed: data.len(),
                });
            }
            slice_mut(bytes, size, "serializedState")?.copy_from_slice(&data);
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
        de_serialize_fmu_state_as::<M>(
            c,
            bytes as *const u8,
            size,
            state,
            "fmi2DeSerializeFMUstate",
        )
    }
}

/// # Safety
///
/// The module's contract.
pub(crate) unsafe fn de_serialize_fmu_state_as<M: Model>(
    c: Component,
    bytes: *const u8,
    size: usize,
    state: *mut FmuState,
    function: &'static str,
) -> Status {
    // SAFETY: the module's contract.
    unsafe {
        call::<M>(c, function, allowed::ANY_BUT_FATAL, |i| {
            let slot = out(state, "FMUstate")?;
            let data = slice(bytes, size, "serializedState")?;
            let snap = Snapshot::deserialize(data, token_str::<M>(function), M::VARIABLES.len())?;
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
// FMI 2.0 section 4.2.3 defines status kinds for a step in progress: fmi2DoStepStatus and
// fmi2PendingStatus (fmi2GetStatus, fmi2GetStringStatus for the latter). It also defines
// fmi2LastSuccessfulTime (fmi2GetRealStatus) and fmi2Terminated (fmi2GetBooleanStatus).
// "fmi2Discard is returned also if the slave is not able to return the required status
// information" (section 2.1.3). This kit's steps are synchronous, so no step is ever in
// progress. The pending kinds, and every kind asked of the wrong function, are therefore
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
/// [`Model`](crate::Model), plus `fmuExportModelDescription`. That function returns the
/// model description XML, so the packer takes it from the very binary it packs. Beside them
/// come the 75 `fmi3*` functions of FMI 3.0 ([`crate::v3::ffi`]) and
/// `fmuExportModelDescription3`, the FMI 3.0 description. Use it once, at the root of a
/// `cdylib` crate: `fmu_export::export_fmu!(Engine);`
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

        /// The FMI 3.0 functions beside the FMI 2.0 ones: the same instance code.
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        mod fmi3_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::fmi3::abi;
            use $crate::v3::ffi as v3;
            use $crate::v3::ffi::why;
            type M = $model;

            #[no_mangle]
            pub unsafe extern "C" fn fmuExportModelDescription3() -> *const c_char {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::model_description::<M>() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::get_version() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: abi::Instance,
                on: bool,
                n: usize,
                cats: *const *const c_char,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                _name: *const c_char,
                _token: *const c_char,
                _res: *const c_char,
                _visible: bool,
                _logging: bool,
                env: abi::InstanceEnvironment,
                log: Option<abi::LogMessageCallback>,
            ) -> abi::Instance {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::instantiate_model_exchange::<M>(env, log) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: *const c_char,
                token: *const c_char,
                res: *const c_char,
                visible: bool,
                logging: bool,
                event_mode: bool,
                early_return: bool,
                required: *const abi::ValueReference,
                n_required: usize,
                env: abi::InstanceEnvironment,
                log: Option<abi::LogMessageCallback>,
                update: Option<abi::IntermediateUpdateCallback>,
            ) -> abi::Instance {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe {
                    v3::instantiate_co_simulation::<M>(
                        name,
                        token,
                        res,
                        visible,
                        logging,
                        event_mode,
                        early_return,
                        required,
                        n_required,
                        env,
                        log,
                        update,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: *const c_char,
                _token: *const c_char,
                _res: *const c_char,
                _visible: bool,
                _logging: bool,
                env: abi::InstanceEnvironment,
                log: Option<abi::LogMessageCallback>,
                _clock: Option<abi::ClockUpdateCallback>,
                _lock: Option<abi::LockPreemptionCallback>,
                _unlock: Option<abi::UnlockPreemptionCallback>,
            ) -> abi::Instance {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::instantiate_scheduled_execution::<M>(env, log) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: abi::Instance) {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: abi::Instance,
                td: bool,
                tol: f64,
                start: f64,
                sd: bool,
                stop: f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::enter_initialization_mode::<M>(c, td, tol, start, sd, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3EnterEventMode", why::EVENT_MODE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat32(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut f32,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetFloat32", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut f64,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::get_float64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt8(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut i8,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetInt8", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt8(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut u8,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetUInt8", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt16(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut i16,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetInt16", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt16(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut u16,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetUInt16", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut i32,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::get_int32::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt32(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut u32,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetUInt32", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut i64,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetInt64", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt64(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut u64,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetUInt64", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut bool,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::get_boolean::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *mut *const c_char,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::get_string::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                _sizes: *mut usize,
                _v: *mut abi::Binary,
                _nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetBinary", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                _v: *mut abi::Clock,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3GetClock", false, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat32(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const f32,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetFloat32", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const f64,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::set_float64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt8(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const i8,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetInt8", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt8(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const u8,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetUInt8", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt16(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const i16,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetInt16", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt16(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const u16,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetUInt16", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const i32,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::set_int32::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt32(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const u32,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetUInt32", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const i64,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetInt64", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt64(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const u64,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetUInt64", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const bool,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::set_boolean::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                v: *const *const c_char,
                nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::set_string::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                _sizes: *const usize,
                _v: *const abi::Binary,
                _nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetBinary", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(
                c: abi::Instance,
                vr: *const abi::ValueReference,
                n: usize,
                _v: *const abi::Clock,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::other_type::<M>(c, "fmi3SetClock", true, vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: abi::Instance,
                _vr: abi::ValueReference,
                _n: *mut usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe {
                    v3::refuse::<M>(c, "fmi3GetNumberOfVariableDependencies", why::DEPENDENCIES)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: abi::Instance,
                _vr: abi::ValueReference,
                _ed: *mut usize,
                _ind: *mut abi::ValueReference,
                _ei: *mut usize,
                _kinds: *mut abi::DependencyKind,
                _n: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetVariableDependencies", why::DEPENDENCIES) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: abi::Instance,
                s: *mut abi::FmuState,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: abi::Instance,
                s: abi::FmuState,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: abi::Instance,
                s: *mut abi::FmuState,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: abi::Instance,
                s: abi::FmuState,
                size: *mut usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: abi::Instance,
                s: abi::FmuState,
                b: *mut abi::Byte,
                size: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::serialize_fmu_state::<M>(c, s, b, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: abi::Instance,
                b: *const abi::Byte,
                size: usize,
                s: *mut abi::FmuState,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::deserialize_fmu_state::<M>(c, b, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: abi::Instance,
                _u: *const abi::ValueReference,
                _nu: usize,
                _k: *const abi::ValueReference,
                _nk: usize,
                _seed: *const f64,
                _ns: usize,
                _sens: *mut f64,
                _nsens: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetDirectionalDerivative", why::DIRECTIONAL) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: abi::Instance,
                _u: *const abi::ValueReference,
                _nu: usize,
                _k: *const abi::ValueReference,
                _nk: usize,
                _seed: *const f64,
                _ns: usize,
                _sens: *mut f64,
                _nsens: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetAdjointDerivative", why::ADJOINT) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3EnterConfigurationMode", why::CONFIGURATION) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3ExitConfigurationMode", why::CONFIGURATION) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _i: *mut f64,
                _q: *mut abi::IntervalQualifier,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetIntervalDecimal", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _counters: *mut u64,
                _r: *mut u64,
                _q: *mut abi::IntervalQualifier,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetIntervalFraction", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _s: *mut f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetShiftDecimal", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _counters: *mut u64,
                _r: *mut u64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetShiftFraction", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _i: *const f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3SetIntervalDecimal", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _counters: *const u64,
                _r: *const u64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3SetIntervalFraction", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _s: *const f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3SetShiftDecimal", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _counters: *const u64,
                _r: *const u64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3SetShiftFraction", why::CLOCKS) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3EvaluateDiscreteStates", why::EVENT_MODE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: abi::Instance,
                _a: *mut bool,
                _b: *mut bool,
                _nominals_changed: *mut bool,
                _d: *mut bool,
                _e: *mut bool,
                _t: *mut f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3UpdateDiscreteStates", why::EVENT_MODE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3EnterContinuousTimeMode", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: abi::Instance,
                _no_set: bool,
                _enter: *mut bool,
                _term: *mut bool,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3CompletedIntegratorStep", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetTime(c: abi::Instance, _t: f64) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3SetTime", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: abi::Instance,
                _x: *const f64,
                _n: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3SetContinuousStates", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: abi::Instance,
                _x: *mut f64,
                _n: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe {
                    v3::refuse::<M>(c, "fmi3GetContinuousStateDerivatives", why::MODEL_EXCHANGE)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: abi::Instance,
                _x: *mut f64,
                _n: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetEventIndicators", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: abi::Instance,
                _x: *mut f64,
                _n: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetContinuousStates", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: abi::Instance,
                _x: *mut f64,
                _n: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe {
                    v3::refuse::<M>(c, "fmi3GetNominalsOfContinuousStates", why::MODEL_EXCHANGE)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: abi::Instance,
                _n: *mut usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetNumberOfEventIndicators", why::MODEL_EXCHANGE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: abi::Instance,
                _n: *mut usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe {
                    v3::refuse::<M>(c, "fmi3GetNumberOfContinuousStates", why::MODEL_EXCHANGE)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: abi::Instance) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3EnterStepMode", why::EVENT_MODE) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: abi::Instance,
                _vr: *const abi::ValueReference,
                _n: usize,
                _o: *const i32,
                _v: *mut f64,
                _nv: usize,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3GetOutputDerivatives", why::OUTPUT_DERIVATIVES) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: abi::Instance,
                t: f64,
                h: f64,
                no_prior: bool,
                event: *mut bool,
                term: *mut bool,
                early: *mut bool,
                last: *mut f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::do_step::<M>(c, t, h, no_prior, event, term, early, last) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: abi::Instance,
                _clock: abi::ValueReference,
                _t: f64,
            ) -> abi::Status {
                // SAFETY: called by the importer with FMI 3.0's arguments, which ffi checks.
                unsafe { v3::refuse::<M>(c, "fmi3ActivateModelPartition", why::SCHEDULED) }
            }

            // The signatures above are the standard's: checked against fmi3::abi.
            const _: abi::Fmi3GetVersion = fmi3GetVersion;
            const _: abi::Fmi3SetDebugLogging = fmi3SetDebugLogging;
            const _: abi::Fmi3InstantiateModelExchange = fmi3InstantiateModelExchange;
            const _: abi::Fmi3InstantiateCoSimulation = fmi3InstantiateCoSimulation;
            const _: abi::Fmi3InstantiateScheduledExecution = fmi3InstantiateScheduledExecution;
            const _: abi::Fmi3FreeInstance = fmi3FreeInstance;
            const _: abi::Fmi3EnterInitializationMode = fmi3EnterInitializationMode;
            const _: abi::Fmi3ExitInitializationMode = fmi3ExitInitializationMode;
            const _: abi::Fmi3EnterEventMode = fmi3EnterEventMode;
            const _: abi::Fmi3Terminate = fmi3Terminate;
            const _: abi::Fmi3Reset = fmi3Reset;
            const _: abi::Fmi3GetFloat32 = fmi3GetFloat32;
            const _: abi::Fmi3GetFloat64 = fmi3GetFloat64;
            const _: abi::Fmi3GetInt8 = fmi3GetInt8;
            const _: abi::Fmi3GetUInt8 = fmi3GetUInt8;
            const _: abi::Fmi3GetInt16 = fmi3GetInt16;
            const _: abi::Fmi3GetUInt16 = fmi3GetUInt16;
            const _: abi::Fmi3GetInt32 = fmi3GetInt32;
            const _: abi::Fmi3GetUInt32 = fmi3GetUInt32;
            const _: abi::Fmi3GetInt64 = fmi3GetInt64;
            const _: abi::Fmi3GetUInt64 = fmi3GetUInt64;
            const _: abi::Fmi3GetBoolean = fmi3GetBoolean;
            const _: abi::Fmi3GetString = fmi3GetString;
            const _: abi::Fmi3GetBinary = fmi3GetBinary;
            const _: abi::Fmi3GetClock = fmi3GetClock;
            const _: abi::Fmi3SetFloat32 = fmi3SetFloat32;
            const _: abi::Fmi3SetFloat64 = fmi3SetFloat64;
            const _: abi::Fmi3SetInt8 = fmi3SetInt8;
            const _: abi::Fmi3SetUInt8 = fmi3SetUInt8;
            const _: abi::Fmi3SetInt16 = fmi3SetInt16;
            const _: abi::Fmi3SetUInt16 = fmi3SetUInt16;
            const _: abi::Fmi3SetInt32 = fmi3SetInt32;
            const _: abi::Fmi3SetUInt32 = fmi3SetUInt32;
            const _: abi::Fmi3SetInt64 = fmi3SetInt64;
            const _: abi::Fmi3SetUInt64 = fmi3SetUInt64;
            const _: abi::Fmi3SetBoolean = fmi3SetBoolean;
            const _: abi::Fmi3SetString = fmi3SetString;
            const _: abi::Fmi3SetBinary = fmi3SetBinary;
            const _: abi::Fmi3SetClock = fmi3SetClock;
            const _: abi::Fmi3GetNumberOfVariableDependencies = fmi3GetNumberOfVariableDependencies;
            const _: abi::Fmi3GetVariableDependencies = fmi3GetVariableDependencies;
            const _: abi::Fmi3GetFmuState = fmi3GetFMUState;
            const _: abi::Fmi3SetFmuState = fmi3SetFMUState;
            const _: abi::Fmi3FreeFmuState = fmi3FreeFMUState;
            const _: abi::Fmi3SerializedFmuStateSize = fmi3SerializedFMUStateSize;
            const _: abi::Fmi3SerializeFmuState = fmi3SerializeFMUState;
            const _: abi::Fmi3DeserializeFmuState = fmi3DeserializeFMUState;
            const _: abi::Fmi3GetDirectionalDerivative = fmi3GetDirectionalDerivative;
            const _: abi::Fmi3GetAdjointDerivative = fmi3GetAdjointDerivative;
            const _: abi::Fmi3EnterConfigurationMode = fmi3EnterConfigurationMode;
            const _: abi::Fmi3ExitConfigurationMode = fmi3ExitConfigurationMode;
            const _: abi::Fmi3GetIntervalDecimal = fmi3GetIntervalDecimal;
            const _: abi::Fmi3GetIntervalFraction = fmi3GetIntervalFraction;
            const _: abi::Fmi3GetShiftDecimal = fmi3GetShiftDecimal;
            const _: abi::Fmi3GetShiftFraction = fmi3GetShiftFraction;
            const _: abi::Fmi3SetIntervalDecimal = fmi3SetIntervalDecimal;
            const _: abi::Fmi3SetIntervalFraction = fmi3SetIntervalFraction;
            const _: abi::Fmi3SetShiftDecimal = fmi3SetShiftDecimal;
            const _: abi::Fmi3SetShiftFraction = fmi3SetShiftFraction;
            const _: abi::Fmi3EvaluateDiscreteStates = fmi3EvaluateDiscreteStates;
            const _: abi::Fmi3UpdateDiscreteStates = fmi3UpdateDiscreteStates;
            const _: abi::Fmi3EnterContinuousTimeMode = fmi3EnterContinuousTimeMode;
            const _: abi::Fmi3CompletedIntegratorStep = fmi3CompletedIntegratorStep;
            const _: abi::Fmi3SetTime = fmi3SetTime;
            const _: abi::Fmi3SetContinuousStates = fmi3SetContinuousStates;
            const _: abi::Fmi3GetContinuousStateDerivatives = fmi3GetContinuousStateDerivatives;
            const _: abi::Fmi3GetEventIndicators = fmi3GetEventIndicators;
            const _: abi::Fmi3GetContinuousStates = fmi3GetContinuousStates;
            const _: abi::Fmi3GetNominalsOfContinuousStates = fmi3GetNominalsOfContinuousStates;
            const _: abi::Fmi3GetNumberOfEventIndicators = fmi3GetNumberOfEventIndicators;
            const _: abi::Fmi3GetNumberOfContinuousStates = fmi3GetNumberOfContinuousStates;
            const _: abi::Fmi3EnterStepMode = fmi3EnterStepMode;
            const _: abi::Fmi3GetOutputDerivatives = fmi3GetOutputDerivatives;
            const _: abi::Fmi3DoStep = fmi3DoStep;
            const _: abi::Fmi3ActivateModelPartition = fmi3ActivateModelPartition;
        }
    };
}
