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

/// The instantiation token of `M`'s FMI 3.0 description, computed once.
pub(crate) fn token<M: Model>() -> Option<&'static CStr> {
    per_model::<M>(2, || crate::v3::instantiation_token::<M>().ok())
}

/// The GUID (FMI 2.0) or instantiation token (FMI 3.0) for the version of
/// `function`: what a serialized FMU state is bound to.
fn token_str<M: Model>(function: &str) -> &'static str {
    let token = if function.starts_with("fmi3") {
        token::<M>()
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
