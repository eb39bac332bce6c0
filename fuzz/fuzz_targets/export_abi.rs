//! The export kit's C ABI (the Engine's fmi2* functions, called in-process) driven by
//! any sequence of calls with any arguments, as a careless or hostile importer would:
//! every call returns a legal status (never fmi2Pending, never a crash or an unwind),
//! and after fmi2Fatal every call but fmi2FreeInstance is refused.
//!
//! The driver keeps the importer's side of the contract that C cannot check: arrays
//! are as long as the lengths passed (or NULL), strings are NUL-terminated, and a
//! freed component is not used again. FMU-state handles may be anything: the kit
//! treats them as tokens.
#![no_main]

use engine::Engine;
use fmi2::abi::{self, Component, FmuState, Status};
use fmu_export::ffi;
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;
use runner::fmi2::Callbacks;
use std::ffi::{c_char, CString};

type M = Engine;

#[derive(Arbitrary, Debug)]
enum Call {
    Instantiate {
        right_guid: bool,
        name: String,
        model_exchange: bool,
        logging: bool,
    },
    Setup {
        start: f64,
        stop: Option<f64>,
    },
    Enter,
    Exit,
    Terminate,
    Reset,
    Free,
    Logging {
        on: bool,
        categories: Vec<String>,
    },
    SetReal {
        vrs: Vec<u32>,
        values: Vec<f64>,
        null_values: bool,
    },
    GetReal {
        vrs: Vec<u32>,
    },
    SetInteger {
        vrs: Vec<u32>,
        values: Vec<i32>,
    },
    GetInteger {
        vrs: Vec<u32>,
    },
    SetBoolean {
        vrs: Vec<u32>,
        values: Vec<i32>,
    },
    GetBoolean {
        vrs: Vec<u32>,
    },
    SetString {
        vrs: Vec<u32>,
        values: Vec<String>,
    },
    GetString {
        vrs: Vec<u32>,
    },
    Step {
        on_time: bool,
        t: f64,
        h: f64,
    },
    Cancel,
    GetState {
        into: Option<u8>,
    },
    SetState {
        which: u8,
        token: usize,
    },
    FreeState {
        which: u8,
    },
    Serialize {
        which: u8,
        size_delta: i8,
    },
    Deserialize {
        bytes: Vec<u8>,
        from_saved: Option<(u8, u16, u8)>,
    },
    Status {
        function: u8,
        kind: i32,
    },
    Derivative,
}

struct Importer {
    cb: Callbacks,
    c: Component,
    time: f64,
    fatal: bool,
    handles: Vec<FmuState>,
    saved: Vec<Vec<u8>>,
}

fn legal(s: Status) {
    assert!((0..=4).contains(&s.0), "illegal status {s:?}");
}

fn pick<T: Copy>(v: &[T], i: u8) -> Option<T> {
    (!v.is_empty()).then(|| v[i as usize % v.len()])
}

fn c_strings(v: &[String]) -> Vec<CString> {
    v.iter()
        .map(|s| CString::new(s.replace('\0', "")).unwrap_or_default())
        .collect()
}

impl Importer {
    /// One call; the component may be NULL (before instantiation, after a free).
    unsafe fn call(&mut self, call: &Call) -> Option<Status> {
        let c = self.c;
        // SAFETY: every pointer below is a live local of the stated length, or NULL;
        // `c` is a live instance of this binary or NULL.
        let s = unsafe {
            match call {
                Call::Instantiate {
                    right_guid,
                    name,
                    model_exchange,
                    logging,
                } => {
                    if !c.is_null() {
                        return None;
                    }
                    let guid = CString::new(fmu_export::guid::<M>().unwrap_or_default())
                        .unwrap_or_default();
                    let wrong = c"{00000000-0000-0000-0000-000000000000}";
                    let name = CString::new(name.replace('\0', "")).unwrap_or_default();
                    self.c = ffi::instantiate::<M>(
                        name.as_ptr(),
                        if *model_exchange {
                            abi::MODEL_EXCHANGE
                        } else {
                            abi::CO_SIMULATION
                        },
                        if *right_guid {
                            guid.as_ptr()
                        } else {
                            wrong.as_ptr()
                        },
                        std::ptr::null(),
                        self.cb.as_ptr(),
                        abi::FALSE,
                        *logging as i32,
                    );
                    self.time = 0.0;
                    self.fatal = false;
                    return None;
                }
                Call::Setup { start, stop } => {
                    let s = ffi::setup_experiment::<M>(
                        c,
                        0,
                        0.0,
                        *start,
                        stop.is_some() as i32,
                        stop.unwrap_or(0.0),
                    );
                    if s == Status::OK {
                        self.time = *start;
                    }
                    s
                }
                Call::Enter => ffi::enter_initialization_mode::<M>(c),
                Call::Exit => ffi::exit_initialization_mode::<M>(c),
                Call::Terminate => ffi::terminate::<M>(c),
                Call::Reset => {
                    let s = ffi::reset::<M>(c);
                    if s == Status::OK {
                        self.time = 0.0;
                    }
                    s
                }
                Call::Free => {
                    if c.is_null() {
                        return None;
                    }
                    ffi::free_instance::<M>(c);
                    self.c = std::ptr::null_mut();
                    self.handles.clear();
                    return None;
                }
                Call::Logging { on, categories } => {
                    let owned = c_strings(categories);
                    let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
                    ffi::set_debug_logging::<M>(c, *on as i32, ptrs.len(), ptrs.as_ptr())
                }
                Call::SetReal {
                    vrs,
                    values,
                    null_values,
                } => {
                    let mut v = values.clone();
                    v.resize(vrs.len(), 0.5);
                    let p = if *null_values {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    ffi::set_real::<M>(c, vrs.as_ptr(), vrs.len(), p)
                }
                Call::GetReal { vrs } => {
                    let mut out = vec![0.0; vrs.len()];
                    ffi::get_real::<M>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
                Call::SetInteger { vrs, values } => {
                    let mut v = values.clone();
                    v.resize(vrs.len(), 0);
                    ffi::set_integer::<M>(c, vrs.as_ptr(), vrs.len(), v.as_ptr())
                }
                Call::GetInteger { vrs } => {
                    let mut out = vec![0; vrs.len()];
                    ffi::get_integer::<M>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
                Call::SetBoolean { vrs, values } => {
                    let mut v = values.clone();
                    v.resize(vrs.len(), 0);
                    ffi::set_boolean::<M>(c, vrs.as_ptr(), vrs.len(), v.as_ptr())
                }
                Call::GetBoolean { vrs } => {
                    let mut out = vec![0; vrs.len()];
                    ffi::get_boolean::<M>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
                Call::SetString { vrs, values } => {
                    let mut owned = c_strings(values);
                    owned.resize(vrs.len(), CString::default());
                    let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
                    ffi::set_string::<M>(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
                }
                Call::GetString { vrs } => {
                    let mut out = vec![std::ptr::null(); vrs.len()];
                    ffi::get_string::<M>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                }
                Call::Step { on_time, t, h } => {
                    // A long legal step costs its RK4 substeps (h / h_max): keep the
                    // run short; steps the Engine refuses outright (> 1e9 substeps)
                    // stay in.
                    if h.abs() > 100.0 && h.abs() < 1e6 {
                        return None;
                    }
                    let t = if *on_time { self.time } else { *t };
                    let s = ffi::do_step::<M>(c, t, *h, abi::TRUE);
                    if s == Status::OK {
                        self.time = t + h;
                    }
                    s
                }
                Call::Cancel => ffi::cancel_step::<M>(c),
                Call::GetState { into } => {
                    let mut h = into
                        .and_then(|i| pick(&self.handles, i))
                        .unwrap_or(std::ptr::null_mut());
                    let s = ffi::get_fmu_state::<M>(c, &mut h);
                    if s == Status::OK && !self.handles.contains(&h) {
                        self.handles.push(h);
                    }
                    s
                }
                Call::SetState { which, token } => {
                    let h = pick(&self.handles, *which).unwrap_or(*token as FmuState);
                    ffi::set_fmu_state::<M>(c, h)
                }
                Call::FreeState { which } => {
                    let mut h = pick(&self.handles, *which).unwrap_or(std::ptr::null_mut());
                    let s = ffi::free_fmu_state::<M>(c, &mut h);
                    self.handles.retain(|&k| !h.is_null() || k != h);
                    s
                }
                Call::Serialize { which, size_delta } => {
                    let h = pick(&self.handles, *which).unwrap_or(std::ptr::null_mut());
                    let mut size = 0usize;
                    let s = ffi::serialized_fmu_state_size::<M>(c, h, &mut size);
                    legal(s);
                    if s != Status::OK {
                        return Some(s);
                    }
                    // Sometimes a wrong size: the kit must refuse it, not overrun.
                    let asked = (size as i64 + *size_delta as i64).max(0) as usize;
                    let mut buf = vec![0u8; asked.max(size)];
                    let s = ffi::serialize_fmu_state::<M>(
                        c,
                        h,
                        buf.as_mut_ptr() as *mut abi::Byte,
                        asked,
                    );
                    if s == Status::OK {
                        buf.truncate(asked);
                        self.saved.push(buf);
                    }
                    s
                }
                Call::Deserialize { bytes, from_saved } => {
                    // Fuzz bytes, or a real serialized state with one byte changed.
                    let data = match from_saved.and_then(|(i, at, x)| {
                        let mut b = self
                            .saved
                            .get(i as usize % self.saved.len().max(1))?
                            .clone();
                        if !b.is_empty() && x != 0 {
                            let k = at as usize % b.len();
                            b[k] ^= x;
                        }
                        Some(b)
                    }) {
                        Some(b) => b,
                        None => bytes.clone(),
                    };
                    let mut h = std::ptr::null_mut();
                    let s = ffi::de_serialize_fmu_state::<M>(
                        c,
                        data.as_ptr() as *const abi::Byte,
                        data.len(),
                        &mut h,
                    );
                    if s == Status::OK {
                        self.handles.push(h);
                    }
                    s
                }
                Call::Status { function, kind } => match function % 5 {
                    0 => {
                        let mut v = Status::OK;
                        ffi::get_status::<M>(c, *kind, &mut v)
                    }
                    1 => {
                        let mut v = 0.0;
                        ffi::get_real_status::<M>(c, *kind, &mut v)
                    }
                    2 => {
                        let mut v = 0;
                        ffi::get_integer_status::<M>(c, *kind, &mut v)
                    }
                    3 => {
                        let mut v = 0;
                        ffi::get_boolean_status::<M>(c, *kind, &mut v)
                    }
                    _ => {
                        let mut v = std::ptr::null();
                        ffi::get_string_status::<M>(c, *kind, &mut v)
                    }
                },
                Call::Derivative => {
                    let (vr, mut out) = (0u32, 0.0);
                    ffi::get_directional_derivative::<M>(c, &vr, 1, &vr, 1, &1.0, &mut out)
                }
            }
        };
        Some(s)
    }
}

fuzz_target!(|calls: Vec<Call>| {
    let mut imp = Importer {
        cb: Callbacks::new(),
        c: std::ptr::null_mut(),
        time: 0.0,
        fatal: false,
        handles: Vec::new(),
        saved: Vec::new(),
    };
    for call in calls.iter().take(64) {
        let was_fatal = imp.fatal && !imp.c.is_null();
        // SAFETY: the driver keeps the importer's contract (see the module docs).
        let Some(s) = (unsafe { imp.call(call) }) else {
            continue;
        };
        legal(s);
        if was_fatal {
            assert_eq!(s, Status::ERROR, "{call:?} was not refused after fmi2Fatal");
        }
        imp.fatal |= s == Status::FATAL;
    }
    if !imp.c.is_null() {
        // SAFETY: a live instance, freed once.
        unsafe { ffi::free_instance::<M>(imp.c) };
    }
});
