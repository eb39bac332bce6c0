//! A panic inside model code never unwinds across the C ABI: the export kit's fmi2
//! functions (called in-process, with runner's C logger shim as the importer's
//! logger) turn it into fmi2Fatal with a log line, and the instance then refuses
//! everything but fmi2FreeInstance.

use fmi2::abi::{self, Status};
use fmu_export::{ffi, variables, Env, Model, ModelError, ModelInfo, Values, Variable};
use runner::fmi2::Callbacks;

variables! {
    static VARIABLES;
    U = Variable::real("u", "1").input(0.0).describe("input; 13 makes outputs() panic");
    Y = Variable::real("y", "1").output(&["u"], &["u"]).describe("output");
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
