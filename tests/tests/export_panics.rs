//! A panic inside model code never unwinds across the C ABI. The export kit's fmi2 functions
//! turn it into fmi2Fatal with a log line; they are called in-process, with runner's C logger
//! shim as the importer's logger. The instance then refuses everything but fmi2FreeInstance.
//! The fmi3 functions do the same with fmi3Fatal; FMI 3.0's logger is not variadic, so the
//! test defines it in Rust.

use fmi2::abi::{self, Status};
use fmu_export::{ffi, variables, Env, Initially, Model, ModelError, ModelInfo, Values, Variable};
use runner::fmi2::Callbacks;

variables! {
    static VARIABLES;
    U = Variable::real("u", "1").input(0.0).describe("input; 13 makes outputs() panic");
    Y = Variable::real("y", "1").output(&[U], Initially::On(&[U])).describe("output");
}

struct Panicky;

impl Model for Panicky {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "Panicky",
        model_name: "Panicky",
        description: "panics in step and, for u = 13, in outputs",
        version: "0",
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 0.1,
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    type State = ();
    fn new(_: &Values, _: &Env) -> Result<Self, ModelError> {
        Ok(Panicky)
    }
    fn initialize(&self, _: &mut Values, _: f64) -> Result<(), ModelError> {
        Ok(())
    }
    fn outputs(&self, _: &(), v: &mut Values, _: f64) {
        assert!(v[U] != 13.0, "unlucky input");
        v[Y] = v[U];
    }
    fn step(&self, _: &mut (), _: &mut Values, t: f64, _: f64) -> Result<(), ModelError> {
        panic!("model bug at t = {t}")
    }
}

fn instance(cb: &Callbacks) -> abi::Component {
    let guid = std::ffi::CString::new(fmu_export::guid::<Panicky>().unwrap()).unwrap();
    let c = unsafe {
        ffi::instantiate::<Panicky>(
            c"p".as_ptr(),
            abi::CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            cb.as_ptr(),
            0,
            0,
        )
    };
    assert!(!c.is_null(), "{:?}", cb.lines());
    unsafe {
        assert_eq!(ffi::enter_initialization_mode::<Panicky>(c), Status::OK);
        assert_eq!(ffi::exit_initialization_mode::<Panicky>(c), Status::OK);
    }
    c
}

#[test]
fn a_panic_in_step_is_fatal_not_an_unwind() {
    let cb = Callbacks::new();
    let c = instance(&cb);
    assert_eq!(
        unsafe { ffi::do_step::<Panicky>(c, 0.0, 0.1, 1) },
        Status::FATAL
    );
    let last = cb.lines().pop().unwrap();
    assert_eq!(last.status, runner::Status::FATAL);
    assert_eq!(last.category, "logStatusFatal");
    assert!(
        last.message
            .contains("fmi2DoStep: internal error (panic): model bug at t = 0"),
        "{last:?}"
    );
    // Fatal: nothing but FreeInstance, fmi2CancelStep included.
    assert_eq!(unsafe { ffi::reset::<Panicky>(c) }, Status::ERROR);
    assert!(cb
        .lines()
        .pop()
        .unwrap()
        .message
        .contains("illegal call sequence"));
    assert_eq!(unsafe { ffi::cancel_step::<Panicky>(c) }, Status::ERROR);
    assert!(cb
        .lines()
        .pop()
        .unwrap()
        .message
        .contains("fmi2CancelStep: illegal call sequence: not allowed in state Fatal"));
    unsafe { ffi::free_instance::<Panicky>(c) };
}

#[test]
fn a_panic_in_outputs_during_get_is_fatal() {
    let cb = Callbacks::new();
    let c = instance(&cb);
    let (vr_u, vr_y) = (U.0 as u32, Y.0 as u32);
    assert_eq!(
        unsafe { ffi::set_real::<Panicky>(c, &vr_u, 1, &13.0) },
        Status::OK
    );
    let mut y = 0.0;
    assert_eq!(
        unsafe { ffi::get_real::<Panicky>(c, &vr_y, 1, &mut y) },
        Status::FATAL
    );
    assert!(cb.lines().pop().unwrap().message.contains("unlucky input"));
    unsafe { ffi::free_instance::<Panicky>(c) };
}

// --- FMI 3.0 --------------------------------------------------------------------------

use fmu_export::v3::ffi as ffi3;
use std::sync::Mutex;

type Lines3 = Mutex<Vec<(i32, String, String)>>;

/// The importer's fmi3LogMessageCallback: the environment is a `Lines3`.
unsafe extern "C" fn log3(
    env: *mut std::ffi::c_void,
    status: fmi3::abi::Status,
    category: *const std::ffi::c_char,
    message: *const std::ffi::c_char,
) {
    let text = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { std::ffi::CStr::from_ptr(p) }
                .to_string_lossy()
                .into_owned()
        }
    };
    let lines = unsafe { &*(env as *const Lines3) };
    lines
        .lock()
        .unwrap()
        .push((status.0, text(category), text(message)));
}

fn instance3(lines: &Lines3) -> fmi3::abi::Instance {
    let token =
        std::ffi::CString::new(fmu_export::instantiation_token::<Panicky>().unwrap()).unwrap();
    let c = unsafe {
        ffi3::instantiate_co_simulation::<Panicky>(
            c"p".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            lines as *const Lines3 as *mut std::ffi::c_void,
            Some(log3),
            None,
        )
    };
    assert!(!c.is_null(), "{:?}", lines.lock().unwrap());
    unsafe {
        assert_eq!(
            ffi3::enter_initialization_mode::<Panicky>(c, false, 0.0, 0.0, false, 0.0),
            fmi3::abi::Status::OK
        );
        assert_eq!(
            ffi3::exit_initialization_mode::<Panicky>(c),
            fmi3::abi::Status::OK
        );
    }
    c
}

#[test]
fn a_panic_in_step_is_fmi3_fatal_not_an_unwind() {
    let lines = Lines3::default();
    let c = instance3(&lines);
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    let status = unsafe {
        ffi3::do_step::<Panicky>(
            c,
            0.0,
            0.1,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    assert_eq!(status, fmi3::abi::Status::FATAL);
    let (s, category, message) = lines.lock().unwrap().pop().unwrap();
    assert_eq!((s, category.as_str()), (4, "logStatusFatal"));
    assert!(
        message.contains("fmi3DoStep: internal error (panic): model bug at t = 0"),
        "{message}"
    );
    // Fatal: nothing but fmi3FreeInstance.
    assert_eq!(
        unsafe { ffi3::reset::<Panicky>(c) },
        fmi3::abi::Status::ERROR
    );
    let (_, _, message) = lines.lock().unwrap().pop().unwrap();
    assert!(
        message.contains("fmi3Reset: illegal call sequence: not allowed in state Fatal"),
        "{message}"
    );
    unsafe { ffi3::free_instance::<Panicky>(c) };
}

#[test]
fn a_panic_in_outputs_during_fmi3_get_is_fatal() {
    let lines = Lines3::default();
    let c = instance3(&lines);
    let (vr_u, vr_y) = (U.0 as u32, Y.0 as u32);
    assert_eq!(
        unsafe { ffi3::set_float64::<Panicky>(c, &vr_u, 1, &13.0, 1) },
        fmi3::abi::Status::OK
    );
    let mut y = 0.0;
    assert_eq!(
        unsafe { ffi3::get_float64::<Panicky>(c, &vr_y, 1, &mut y, 1) },
        fmi3::abi::Status::FATAL
    );
    let (_, _, message) = lines.lock().unwrap().pop().unwrap();
    assert!(message.contains("unlucky input"), "{message}");
    unsafe { ffi3::free_instance::<Panicky>(c) };
}

/// An FMI 2.0 instance is no FMI 3.0 instance (and the reverse): the tags differ, so
/// each version's functions refuse the other's pointer without touching it.
#[test]
fn fmi2_and_fmi3_instances_are_not_mixed_up() {
    let cb = Callbacks::new();
    let c2 = instance(&cb);
    let lines = Lines3::default();
    let c3 = instance3(&lines);
    assert_eq!(
        unsafe { ffi3::terminate::<Panicky>(c2) },
        fmi3::abi::Status::ERROR
    );
    assert_eq!(unsafe { ffi::terminate::<Panicky>(c3) }, Status::ERROR);
    // Neither instance heard of it, and both still work.
    assert!(lines.lock().unwrap().is_empty());
    assert_eq!(unsafe { ffi::terminate::<Panicky>(c2) }, Status::OK);
    assert_eq!(
        unsafe { ffi3::terminate::<Panicky>(c3) },
        fmi3::abi::Status::OK
    );
    unsafe {
        ffi::free_instance::<Panicky>(c2);
        ffi3::free_instance::<Panicky>(c3);
    }
}
