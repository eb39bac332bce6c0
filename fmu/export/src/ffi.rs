//! The generic implementations of the 34 `fmi2*` functions. [`export_fmu!`](crate::export_fmu) defines
//! the unprefixed C symbols of a model crate and forwards each to the function of the
//! same name here.
//!
//! Every function checks its pointers, catches panics (a panic becomes fmi2Fatal with
//! a log line, never an unwind across the C ABI) and checks the FMI state machine:
//! a call in a state where it is not allowed returns fmi2Error and logs "illegal call
//! sequence", and leaves the instance as it was.

use crate::instance::{allowed, Instance, State, CAT_CALLS, CAT_FATAL};
use crate::snapshot::Snapshot;
use crate::{Kind, Model};
use fmi2::abi::*;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// Runs `f` on the instance behind `c` if `function` is allowed in its state.
unsafe fn call<M: Model>(
    c: Component,
    function: &str,
    mask: u32,
    f: impl FnOnce(&mut Instance<M>) -> Result<Status, String>,
) -> Status {
    if c.is_null() {
        return Status::ERROR;
    }
    let inst = c as *mut Instance<M>;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a non-null component is one that fmi2Instantiate returned.
        let inst = unsafe { &mut *inst };
        if mask & inst.state.bit() == 0 {
            inst.log(
                Status::ERROR,
                crate::instance::CAT_ERROR,
                &format!(
                    "{function}: illegal call sequence: not allowed in state {:?}",
                    inst.state
                ),
            );
            return Status::ERROR;
        }
        if inst.logs_calls() {
            inst.log(Status::OK, CAT_CALLS, function);
        }
        match f(inst) {
            Ok(s) => s,
            Err(e) => {
                inst.log(
                    Status::ERROR,
                    crate::instance::CAT_ERROR,
                    &format!("{function}: {e}"),
                );
                Status::ERROR
            }
        }
    }));
    result.unwrap_or_else(|p| {
        // SAFETY: as above; the instance is now unusable, hence Fatal.
        let inst = unsafe { &mut *inst };
        inst.state = State::Fatal;
        let msg = format!("{function}: internal error (panic): {}", panic_text(&*p));
        // The logger itself may have panicked: do not let a second panic escape.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            inst.log(Status::FATAL, CAT_FATAL, &msg)
        }));
        Status::FATAL
    })
}

/// `(p, n)` as a slice; a null `p` with `n > 0` is an error naming the argument.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(format!("{what} is NULL but its length is {n}"))
    } else {
        // SAFETY: the importer passes `n` valid elements, as FMI 2.0 requires.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(format!("{what} is NULL but its length is {n}"))
    } else {
        // SAFETY: as in `slice`.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn ok(r: Result<(), String>) -> Result<Status, String> {
    r.map(|()| Status::OK)
}

/// A C string computed once per model type. (Rust has no generic statics, so the
/// cache is keyed by type id; one binary normally holds one model.)
fn per_model<M: Model>(slot: usize, make: fn() -> String) -> &'static CStr {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    type Cache = Mutex<HashMap<(std::any::TypeId, usize), &'static CStr>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let mut map = CACHE
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    map.entry((std::any::TypeId::of::<M>(), slot))
        .or_insert_with(|| {
            let text = make().replace('\0', "");
            Box::leak(CString::new(text).expect("NULs removed").into_boxed_c_str())
        })
}

fn guid<M: Model>() -> &'static CStr {
    per_model::<M>(0, || {
        crate::guid::<M>().unwrap_or_else(|e| format!("invalid table: {e}"))
    })
}

pub unsafe fn get_types_platform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

pub unsafe fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

pub unsafe fn model_description<M: Model>() -> *const c_char {
    catch_unwind(|| {
        per_model::<M>(1, || {
            crate::model_description_xml::<M>().unwrap_or_else(|e| format!("ERROR: {e}"))
        })
        .as_ptr()
    })
    .unwrap_or(c"ERROR: panic while writing the model description".as_ptr())
}

pub unsafe fn instantiate<M: Model>(
    instance_name: *const c_char,
    fmu_type: Type,
    guid_in: *const c_char,
    _resource_location: *const c_char,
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
        let env = functions.component_environment;
        let cstr = |p: *const c_char| {
            // SAFETY: importers pass NUL-terminated strings or NULL.
            (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
        };
        let name = cstr(instance_name).map(CStr::to_owned).unwrap_or_default();
        let inst = Box::new(Instance::<M>::new(
            name.clone(),
            logger,
            env,
            logging_on != FALSE,
        ));
        let refuse = |why: String| {
            inst.log(
                Status::ERROR,
                crate::instance::CAT_ERROR,
                &format!("fmi2Instantiate: {why}"),
            );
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
        let ours = guid::<M>();
        match cstr(guid_in) {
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

pub unsafe fn free_instance<M: Model>(c: Component) {
    let status = unsafe { call::<M>(c, "fmi2FreeInstance", allowed::FREE, |_| Ok(Status::OK)) };
    if status == Status::OK {
        // SAFETY: a component from fmi2Instantiate, freed once (the importer's duty).
        let _ = catch_unwind(|| drop(unsafe { Box::from_raw(c as *mut Instance<M>) }));
    }
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    on: Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2SetDebugLogging", allowed::ANY_BUT_FATAL, |i| {
            let cats = slice(categories, n, "categories")?;
            let names = cats
                .iter()
                .map(|&p| {
                    if p.is_null() {
                        Err("a category name is NULL".to_string())
                    } else {
                        // SAFETY: non-null C string from the importer.
                        Ok(CStr::from_ptr(p)
                            .to_str()
                            .map_err(|_| "a category name is not UTF-8".to_string())?)
                    }
                })
                .collect::<Result<Vec<_>, _>>()?;
            ok(i.set_debug_logging(on != FALSE, &names))
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: Component,
    _tolerance_defined: Boolean,
    _tolerance: Real,
    start: Real,
    stop_defined: Boolean,
    stop: Real,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2SetupExperiment", allowed::INSTANTIATED, |i| {
            ok(i.setup_experiment(start, (stop_defined != FALSE).then_some(stop)))
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: Component) -> Status {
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

pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> Status {
    unsafe {
        call::<M>(c, "fmi2ExitInitializationMode", allowed::INIT, |i| {
            ok(i.exit_initialization_mode())
        })
    }
}

pub unsafe fn terminate<M: Model>(c: Component) -> Status {
    unsafe {
        call::<M>(c, "fmi2Terminate", allowed::TERMINATE, |i| {
            i.terminate();
            Ok(Status::OK)
        })
    }
}

pub unsafe fn reset<M: Model>(c: Component) -> Status {
    unsafe {
        call::<M>(c, "fmi2Reset", allowed::ANY_BUT_FATAL, |i| {
            i.reset();
            Ok(Status::OK)
        })
    }
}

unsafe fn get<M: Model, T>(
    c: Component,
    function: &str,
    kind: Kind,
    vr: *const ValueReference,
    n: usize,
    out: *mut T,
    // Generic rather than a fn pointer, so that the conversion is inlined into the loop.
    conv: impl Fn(f64) -> T,
) -> Status {
    unsafe {
        call::<M>(c, function, allowed::GET, |i| {
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(out, n, "value")?;
            ok(i.get(vrs, kind, function, out, &conv))
        })
    }
}

unsafe fn set<M: Model, T: Copy>(
    c: Component,
    function: &str,
    kind: Kind,
    vr: *const ValueReference,
    n: usize,
    value: *const T,
    conv: impl Fn(T) -> f64,
) -> Status {
    unsafe {
        call::<M>(c, function, allowed::SET, |i| {
            let vrs = slice(vr, n, "vr")?;
            // Converted as read: no Vec allocated per call.
            let vals = slice(value, n, "value")?;
            ok(i.set(vrs, kind, |k| conv(vals[k]), function))
        })
    }
}

pub unsafe fn get_real<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut Real,
) -> Status {
    unsafe { get::<M, Real>(c, "fmi2GetReal", Kind::Real, vr, n, v, |x| x) }
}
pub unsafe fn get_integer<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut Integer,
) -> Status {
    unsafe {
        get::<M, Integer>(c, "fmi2GetInteger", Kind::Integer, vr, n, v, |x| {
            x as Integer
        })
    }
}
pub unsafe fn get_boolean<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *mut Boolean,
) -> Status {
    unsafe {
        get::<M, Boolean>(c, "fmi2GetBoolean", Kind::Boolean, vr, n, v, |x| {
            (x != 0.0) as Boolean
        })
    }
}
pub unsafe fn set_real<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const Real,
) -> Status {
    unsafe { set::<M, Real>(c, "fmi2SetReal", Kind::Real, vr, n, v, |x| x) }
}
pub unsafe fn set_integer<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const Integer,
) -> Status {
    unsafe { set::<M, Integer>(c, "fmi2SetInteger", Kind::Integer, vr, n, v, f64::from) }
}
pub unsafe fn set_boolean<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const Boolean,
) -> Status {
    unsafe {
        set::<M, Boolean>(c, "fmi2SetBoolean", Kind::Boolean, vr, n, v, |x| {
            (x != FALSE) as u8 as f64
        })
    }
}

/// No model of ours has String variables: every value reference is unknown.
fn no_strings(vrs: &[u32], function: &str) -> Result<Status, String> {
    match vrs.first() {
        None => Ok(Status::OK),
        Some(vr) => Err(format!(
            "{function}: unknown value reference {vr}: this FMU has no String variables"
        )),
    }
}

pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    _v: *mut *const c_char,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetString", allowed::GET, |_| {
            no_strings(slice(vr, n, "vr")?, "fmi2GetString")
        })
    }
}
pub unsafe fn set_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    _v: *const *const c_char,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2SetString", allowed::SET, |_| {
            no_strings(slice(vr, n, "vr")?, "fmi2SetString")
        })
    }
}

pub unsafe fn do_step<M: Model>(c: Component, t: Real, h: Real, _no_set_prior: Boolean) -> Status {
    unsafe { call::<M>(c, "fmi2DoStep", allowed::STEP, |i| ok(i.do_step(t, h))) }
}

pub unsafe fn cancel_step<M: Model>(c: Component) -> Status {
    unsafe {
        call::<M>(c, "fmi2CancelStep", allowed::FREE, |_| {
            Err("fmi2DoStep is synchronous (never fmi2Pending): there is no step to cancel".into())
        })
    }
}

// --- FMU state ------------------------------------------------------------------------

pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let slot = state.as_mut().ok_or("FMUstate is NULL")?;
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

pub unsafe fn set_fmu_state<M: Model>(c: Component, state: FmuState) -> Status {
    unsafe {
        call::<M>(c, "fmi2SetFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let s = i.snapshot_mut(state)?.clone();
            ok(i.restore(s))
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    unsafe {
        call::<M>(c, "fmi2FreeFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let slot = state.as_mut().ok_or("FMUstate is NULL")?;
            if !slot.is_null() {
                i.free_snapshot(*slot)?;
                *slot = std::ptr::null_mut();
            }
            Ok(Status::OK)
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Status {
    unsafe {
        call::<M>(
            c,
            "fmi2SerializedFMUstateSize",
            allowed::ANY_BUT_FATAL,
            |i| {
                let size = size.as_mut().ok_or("size is NULL")?;
                *size = i
                    .snapshot_mut(state)?
                    .serialize(guid::<M>().to_str().unwrap())
                    .len();
                Ok(Status::OK)
            },
        )
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    state: FmuState,
    bytes: *mut Byte,
    size: usize,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2SerializeFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let data = i
                .snapshot_mut(state)?
                .serialize(guid::<M>().to_str().unwrap());
            if data.len() != size {
                return Err(format!(
                    "size = {size}, but the serialized state has {} bytes (fmi2SerializedFMUstateSize)",
                    data.len()
                ));
            }
            let out = slice_mut(bytes as *mut u8, size, "serializedState")?;
            out.copy_from_slice(&data);
            Ok(Status::OK)
        })
    }
}

pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: Component,
    bytes: *const Byte,
    size: usize,
    state: *mut FmuState,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2DeSerializeFMUstate", allowed::ANY_BUT_FATAL, |i| {
            let slot = state.as_mut().ok_or("FMUstate is NULL")?;
            let data = slice(bytes as *const u8, size, "serializedState")?;
            let snap =
                Snapshot::deserialize(data, guid::<M>().to_str().unwrap(), M::VARIABLES.len())?;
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

fn not_offered(what: &str) -> Result<Status, String> {
    Err(format!("not supported: {what}"))
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: Component,
    _: *const ValueReference,
    _: usize,
    _: *const ValueReference,
    _: usize,
    _: *const Real,
    _: *mut Real,
) -> Status {
    unsafe {
        call::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            allowed::ANY_BUT_FATAL,
            |_| not_offered("providesDirectionalDerivative=\"false\""),
        )
    }
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: Component,
    _: *const ValueReference,
    _: usize,
    _: *const Integer,
    _: *const Real,
) -> Status {
    unsafe {
        call::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            allowed::ANY_BUT_FATAL,
            |_| not_offered("canInterpolateInputs=\"false\""),
        )
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: Component,
    _: *const ValueReference,
    _: usize,
    _: *const Integer,
    _: *mut Real,
) -> Status {
    unsafe {
        call::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            allowed::ANY_BUT_FATAL,
            |_| not_offered("maxOutputDerivativeOrder=\"0\""),
        )
    }
}

// --- status ----------------------------------------------------------------------------

pub unsafe fn get_status<M: Model>(c: Component, _kind: StatusKind, _v: *mut Status) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetStatus", allowed::STATUS, |_| {
            not_offered("fmi2GetStatus: fmi2DoStep is synchronous, there is no pending status")
        })
    }
}

pub unsafe fn get_real_status<M: Model>(c: Component, kind: StatusKind, v: *mut Real) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetRealStatus", allowed::STATUS, |i| {
            let v = v.as_mut().ok_or("value is NULL")?;
            if kind != LAST_SUCCESSFUL_TIME {
                return not_offered("fmi2GetRealStatus offers fmi2LastSuccessfulTime only");
            }
            *v = i.time;
            Ok(Status::OK)
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(
    c: Component,
    _kind: StatusKind,
    _v: *mut Integer,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetIntegerStatus", allowed::STATUS, |_| {
            not_offered("fmi2GetIntegerStatus: no integer status kinds")
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: Component,
    kind: StatusKind,
    v: *mut Boolean,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetBooleanStatus", allowed::STATUS, |_| {
            let v = v.as_mut().ok_or("value is NULL")?;
            if kind != TERMINATED {
                return not_offered("fmi2GetBooleanStatus offers fmi2Terminated only");
            }
            // Our models never ask to end a simulation early.
            *v = FALSE;
            Ok(Status::OK)
        })
    }
}

pub unsafe fn get_string_status<M: Model>(
    c: Component,
    _kind: StatusKind,
    _v: *mut *const c_char,
) -> Status {
    unsafe {
        call::<M>(c, "fmi2GetStringStatus", allowed::STATUS, |_| {
            not_offered(
                "fmi2GetStringStatus: fmi2DoStep is synchronous, there is no pending status",
            )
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
            use std::ffi::c_char;
            use $crate::ffi;
            use $crate::fmi2::abi::*;
            type M = $model;

            #[no_mangle]
            pub unsafe extern "C" fn fmuExportModelDescription() -> *const c_char {
                unsafe { ffi::model_description::<M>() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                unsafe { ffi::get_types_platform() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
                unsafe { ffi::get_version() }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: Component,
                on: Boolean,
                n: usize,
                cats: *const *const c_char,
            ) -> Status {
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
                unsafe { ffi::instantiate::<M>(name, ty, guid, res, f, visible, logging) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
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
                unsafe { ffi::setup_experiment::<M>(c, td, tol, start, sd, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
                unsafe { ffi::enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
                unsafe { ffi::exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: Component) -> Status {
                unsafe { ffi::terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: Component) -> Status {
                unsafe { ffi::reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Real,
            ) -> Status {
                unsafe { ffi::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Integer,
            ) -> Status {
                unsafe { ffi::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Boolean,
            ) -> Status {
                unsafe { ffi::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut *const c_char,
            ) -> Status {
                unsafe { ffi::get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Real,
            ) -> Status {
                unsafe { ffi::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Integer,
            ) -> Status {
                unsafe { ffi::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Boolean,
            ) -> Status {
                unsafe { ffi::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const *const c_char,
            ) -> Status {
                unsafe { ffi::set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, s: *mut FmuState) -> Status {
                unsafe { ffi::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, s: FmuState) -> Status {
                unsafe { ffi::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, s: *mut FmuState) -> Status {
                unsafe { ffi::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: Component,
                s: FmuState,
                size: *mut usize,
            ) -> Status {
                unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: Component,
                s: FmuState,
                b: *mut Byte,
                size: usize,
            ) -> Status {
                unsafe { ffi::serialize_fmu_state::<M>(c, s, b, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: Component,
                b: *const Byte,
                size: usize,
                s: *mut FmuState,
            ) -> Status {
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
                unsafe { ffi::get_real_output_derivatives::<M>(c, vr, n, o, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: Component,
                t: Real,
                h: Real,
                no_prior: Boolean,
            ) -> Status {
                unsafe { ffi::do_step::<M>(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: Component) -> Status {
                unsafe { ffi::cancel_step::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: Component,
                k: StatusKind,
                v: *mut Status,
            ) -> Status {
                unsafe { ffi::get_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: Component,
                k: StatusKind,
                v: *mut Real,
            ) -> Status {
                unsafe { ffi::get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: Component,
                k: StatusKind,
                v: *mut Integer,
            ) -> Status {
                unsafe { ffi::get_integer_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: Component,
                k: StatusKind,
                v: *mut Boolean,
            ) -> Status {
                unsafe { ffi::get_boolean_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: Component,
                k: StatusKind,
                v: *mut *const c_char,
            ) -> Status {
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
