//! Engine.so driven through its C ABI from Rust (runner's raw `fmi` layer): the FMI 2.0
//! state machine, argument checks, logging, FMU state round trips and two instances in
//! two threads.

use fmi2::abi::{self, Component, FmuState, Status};
use runner::fmi2::{Callbacks, Library, LogLine};
use runner::Fmu;
use std::ffi::{c_char, CString};
use std::sync::{Arc, OnceLock};

fn engine() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| Fmu::load(e2e::fmu("Engine")).expect("Engine.fmu loads"))
}

/// One raw instance: the library, its callbacks (owning the log sink) and the component.
struct Raw {
    lib: Arc<Library>,
    cb: Callbacks,
    c: Component,
}

// The instance is only ever used by one thread at a time (moved, never shared).
unsafe impl Send for Raw {}

impl Drop for Raw {
    fn drop(&mut self) {
        unsafe { (self.lib.free_instance)(self.c) }
    }
}

fn vr(name: &str) -> u32 {
    engine().variable(name).unwrap().value_reference
}

impl Raw {
    fn try_new(
        name: &str,
        guid: &str,
        fmu_type: abi::Type,
        logging: bool,
    ) -> (Option<Raw>, Vec<LogLine>) {
        let lib = engine().library().fmi2().unwrap().clone();
        let cb = Callbacks::new();
        let (n, g) = (CString::new(name).unwrap(), CString::new(guid).unwrap());
        let res = CString::new(engine().resource_uri()).unwrap();
        let c = unsafe {
            (lib.instantiate)(
                n.as_ptr(),
                fmu_type,
                g.as_ptr(),
                res.as_ptr(),
                cb.as_ptr(),
                abi::FALSE,
                logging as i32,
            )
        };
        let lines = cb.lines();
        ((!c.is_null()).then_some(Raw { lib, cb, c }), lines)
    }

    fn new() -> Raw {
        let (raw, lines) = Raw::try_new("engine", engine().guid(), abi::CO_SIMULATION, false);
        raw.unwrap_or_else(|| panic!("instantiate failed: {lines:?}"))
    }

    fn lines(&self) -> Vec<LogLine> {
        self.cb.lines()
    }

    fn last_error(&self) -> String {
        self.lines()
            .last()
            .map(|l| l.message.clone())
            .unwrap_or_default()
    }

    fn setup(&self, stop: Option<f64>) -> Status {
        unsafe {
            (self.lib.setup_experiment)(
                self.c,
                0,
                0.0,
                0.0,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        }
    }
    fn enter(&self) -> Status {
        unsafe { (self.lib.enter_initialization_mode)(self.c) }
    }
    fn exit(&self) -> Status {
        unsafe { (self.lib.exit_initialization_mode)(self.c) }
    }
    fn init(&self, stop: Option<f64>) {
        assert_eq!(self.setup(stop), Status::OK);
        assert_eq!(self.enter(), Status::OK);
        assert_eq!(self.exit(), Status::OK, "{:?}", self.lines());
    }
    fn step(&self, t: f64, h: f64) -> Status {
        unsafe { (self.lib.do_step)(self.c, t, h, abi::TRUE) }
    }
    fn set_real(&self, vrs: &[u32], v: &[f64]) -> Status {
        unsafe { (self.lib.set_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }
    fn get_real(&self, vrs: &[u32]) -> (Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { (self.lib.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    fn terminate(&self) -> Status {
        unsafe { (self.lib.terminate)(self.c) }
    }
}

/// Every line an FMU logs must carry one of its declared categories.
fn assert_categories(lines: &[LogLine]) {
    let declared = &engine().model_description().log_categories;
    for l in lines {
        assert!(
            declared.contains(&l.category),
            "line with undeclared category: {l:?}"
        );
    }
}

type Call = (&'static str, fn(&Raw) -> Status);

/// Every function that takes a component, with harmless arguments.
fn all_calls() -> Vec<Call> {
    fn vr0() -> [u32; 1] {
        [vr("throttle")]
    }
    vec![
        ("fmi2SetupExperiment", |r| r.setup(None)),
        ("fmi2EnterInitializationMode", |r| r.enter()),
        ("fmi2ExitInitializationMode", |r| r.exit()),
        ("fmi2Terminate", |r| r.terminate()),
        ("fmi2DoStep", |r| r.step(0.0, 0.01)),
        ("fmi2GetReal", |r| r.get_real(&vr0()).0),
        ("fmi2SetReal", |r| r.set_real(&vr0(), &[0.3])),
        ("fmi2GetBoolean", |r| {
            let mut b = 0;
            unsafe { (r.lib.get_boolean)(r.c, &vr("bench"), 1, &mut b) }
        }),
        ("fmi2SetBoolean", |r| unsafe {
            (r.lib.set_boolean)(r.c, &vr("bench"), 1, &abi::TRUE)
        }),
        // Integer and String with no variables (Engine has none): legal where the
        // function is, so only the state decides.
        ("fmi2GetInteger", |r| unsafe {
            (r.lib.get_integer)(r.c, std::ptr::null(), 0, std::ptr::null_mut())
        }),
        ("fmi2SetInteger", |r| unsafe {
            (r.lib.set_integer)(r.c, std::ptr::null(), 0, std::ptr::null())
        }),
        ("fmi2GetString", |r| unsafe {
            (r.lib.get_string)(r.c, std::ptr::null(), 0, std::ptr::null_mut())
        }),
        ("fmi2SetString", |r| unsafe {
            (r.lib.set_string)(r.c, std::ptr::null(), 0, std::ptr::null())
        }),
        ("fmi2GetRealStatus", |r| {
            let mut t = 0.0;
            unsafe { (r.lib.get_real_status)(r.c, abi::LAST_SUCCESSFUL_TIME, &mut t) }
        }),
        ("fmi2GetBooleanStatus", |r| {
            let mut b = 0;
            unsafe { (r.lib.get_boolean_status)(r.c, abi::TERMINATED, &mut b) }
        }),
    ]
}

/// The functions of `all_calls` that FMI 2.0 allows in each state (its state table for
/// Co-Simulation), for a variable that is an input (throttle) or a fixed parameter
/// (bench).
fn allowed_in(state: &str) -> Vec<&'static str> {
    const GET: [&str; 4] = [
        "fmi2GetReal",
        "fmi2GetBoolean",
        "fmi2GetInteger",
        "fmi2GetString",
    ];
    const SET: [&str; 4] = [
        "fmi2SetReal",
        "fmi2SetBoolean",
        "fmi2SetInteger",
        "fmi2SetString",
    ];
    const STATUS: [&str; 2] = ["fmi2GetRealStatus", "fmi2GetBooleanStatus"];
    match state {
        "instantiated" => [
            &["fmi2SetupExperiment", "fmi2EnterInitializationMode"][..],
            &SET,
        ]
        .concat(),
        "initializationMode" => [&["fmi2ExitInitializationMode"][..], &GET, &SET].concat(),
        // SetBoolean is allowed here; that `bench` is fixed is a per-variable rule
        // (tested in bad_arguments_are_errors_naming_what_was_wrong).
        "stepComplete" => [&["fmi2Terminate", "fmi2DoStep"][..], &GET, &SET, &STATUS].concat(),
        "terminated" | "error" => [&GET[..], &STATUS].concat(),
        _ => unreachable!(),
    }
}

fn in_state(state: &str) -> Raw {
    let r = Raw::new();
    match state {
        "instantiated" => {}
        "initializationMode" => {
            r.setup(None);
            r.enter();
        }
        "stepComplete" => r.init(None),
        "terminated" => {
            r.init(None);
            assert_eq!(r.terminate(), Status::OK);
        }
        "error" => {
            // A step the model refuses (2000 s at h_max = 1 µs would be 2e9 RK4
            // substeps, above the kit's 1e7) puts the instance in the error state.
            assert_eq!(r.set_real(&[vr("h_max")], &[1e-6]), Status::OK);
            r.init(None);
            assert_eq!(r.step(0.0, 2000.0), Status::ERROR);
            assert!(
                r.last_error()
                    .contains("would take 2e9 substeps of h_max = 0.000001 s"),
                "{}",
                r.last_error()
            );
        }
        _ => unreachable!(),
    }
    r
}

/// What can be read of an instance in `state` without changing it: the bits of
/// `OUT` and throttle (fmi2GetReal, where allowed) and of fmi2LastSuccessfulTime
/// (fmi2GetRealStatus, where allowed).
fn observe(r: &Raw, state: &str) -> (Option<Vec<u64>>, Option<u64>) {
    let allowed = allowed_in(state);
    let values = allowed.contains(&"fmi2GetReal").then(|| {
        let vrs: Vec<u32> = OUT.iter().chain(&["throttle"]).map(|n| vr(n)).collect();
        let (status, v) = r.get_real(&vrs);
        assert_eq!(status, Status::OK, "fmi2GetReal in {state}");
        v.iter().map(|x| x.to_bits()).collect()
    });
    let time = allowed.contains(&"fmi2GetRealStatus").then(|| {
        let mut t = f64::NAN;
        let status = unsafe { (r.lib.get_real_status)(r.c, abi::LAST_SUCCESSFUL_TIME, &mut t) };
        assert_eq!(status, Status::OK, "fmi2GetRealStatus in {state}");
        t.to_bits()
    });
    (values, time)
}

/// From `state`, the calls that take an instance to stepComplete, then 20 steps of 0.01 s.
/// The first call is the probe of the test below, which must be allowed. Returns the
/// outputs' bits, or `None` where the instance cannot step any more.
fn continuation(r: &Raw, state: &str) -> Option<Vec<u64>> {
    let t0 = match state {
        "instantiated" => {
            r.init(None);
            0.0
        }
        "initializationMode" => {
            assert_eq!(r.exit(), Status::OK, "{:?}", r.lines());
            0.0
        }
        "stepComplete" => {
            assert_eq!(r.step(0.0, 0.01), Status::OK, "{:?}", r.lines());
            0.01
        }
        _ => return None,
    };
    Some(run(r, t0, 0.01, 20))
}

#[test]
fn every_illegal_call_sequence_is_an_error_and_changes_nothing() {
    // Both sides of the table `allowed_in` (read off the standard). Every call it forbids is
    // refused as an illegal call sequence and leaves the instance as it was. Every call it
    // allows is not refused as one; it may still fail for a per-variable reason, such as
    // SetBoolean of the fixed `bench`.
    for state in [
        "instantiated",
        "initializationMode",
        "stepComplete",
        "terminated",
        "error",
    ] {
        // The same instance without a refused call, for the continuation.
        let reference = continuation(&in_state(state), state);
        for (name, call) in all_calls() {
            let r = in_state(state);
            let before = observe(&r, state);
            let logged = r.lines().len();
            let status = call(&r);
            let new_lines = r.lines()[logged..].to_vec();
            let illegal = new_lines
                .iter()
                .any(|l| l.message.contains("illegal call sequence"));
            if allowed_in(state).contains(&name) {
                assert!(!illegal, "{name} in {state} refused: {new_lines:?}");
                continue;
            }
            assert_eq!(status, Status::ERROR, "{name} in {state}");
            let msg = r.last_error();
            assert!(
                illegal && msg.contains(name) && msg.contains("illegal call sequence"),
                "{name} in {state}: {msg}"
            );
            // Nothing changed: what can be read is the same bits. A refused
            // SetReal(throttle, 0.3) left throttle at its value; a refused DoStep left the
            // time and the outputs. An allowed call still works, and where the instance can
            // go on, it goes on exactly as one that was never called.
            assert_eq!(observe(&r, state), before, "after {name} in {state}");
            if let Some(reference) = &reference {
                assert_eq!(
                    continuation(&r, state).as_ref(),
                    Some(reference),
                    "after {name} in {state}: another continuation"
                );
            } else {
                assert_eq!(
                    r.get_real(&[vr("torque")]).0,
                    Status::OK,
                    "after {name} in {state}: {:?}",
                    r.lines()
                );
            }
            assert_categories(&r.lines());
        }
    }
}

#[test]
fn bad_arguments_are_errors_naming_what_was_wrong() {
    let r = Raw::new();
    let cases: Vec<(Status, &str)> = vec![
        (r.set_real(&[999], &[1.0]), "unknown value reference 999"),
        (
            r.set_real(&[vr("e_n")], &[0.9]),
            "e_n = 0.9 is out of range: allowed (0, 0.75]",
        ),
        (
            r.set_real(&[vr("throttle")], &[f64::NAN]),
            "throttle = NaN is out of range",
        ),
        (
            r.set_real(&[vr("torque")], &[1.0]),
            "\"torque\" (causality Output",
        ),
        (
            r.set_real(&[vr("bench")], &[1.0]),
            "\"bench\", a Boolean variable",
        ),
        (
            unsafe { (r.lib.set_real)(r.c, std::ptr::null(), 1, [1.0].as_ptr()) },
            "vr is NULL",
        ),
        (
            unsafe { (r.lib.set_string)(r.c, &0, 1, [c"x".as_ptr()].as_ptr()) },
            "\"throttle\", a Real variable: use fmi2GetReal/fmi2SetReal, not fmi2SetString",
        ),
    ];
    for (status, msg) in &cases {
        assert_eq!(*status, Status::ERROR, "{msg}");
        assert!(
            r.lines().iter().any(|l| l.message.contains(msg)),
            "no line with {msg:?}: {:?}",
            r.lines()
        );
    }
    // A rejected multi-value call changes nothing, not even its valid values.
    assert_eq!(
        r.set_real(&[vr("P_emax"), vr("e_n")], &[45e3, 0.9]),
        Status::ERROR
    );
    r.init(Some(1.0));
    let t_emax = r.get_real(&[vr("T_emax")]).1[0];
    // T_emax = T_P (3 − e_n) / 2 (paper 1, eq. 8) for the start values P_emax = 60 kW,
    // n_P = 6000 rpm, e_n = 0.6: the FMU's number rounded in another order, a few ulps
    // (45 kW would differ by 25 %); 1e-12 relative is far above the ulps.
    let t_p = 60e3 / (6000.0 * std::f64::consts::PI / 30.0);
    assert!(
        (t_emax - t_p * (3.0 - 0.6) / 2.0).abs() < 1e-12 * t_emax,
        "P_emax was changed"
    );

    // Fixed parameters cannot change after initialisation; inputs can.
    assert_eq!(r.set_real(&[vr("P_emax")], &[50e3]), Status::ERROR);
    assert!(r
        .last_error()
        .contains("cannot be set in state StepComplete"));
    assert_eq!(r.set_real(&[vr("throttle")], &[0.5]), Status::OK);
    assert_eq!(
        unsafe { (r.lib.set_boolean)(r.c, &vr("bench"), 1, &abi::FALSE) },
        Status::ERROR
    );
    assert!(r
        .last_error()
        .contains("\"bench\" (causality Parameter, variability Fixed) cannot be set"));

    // DoStep: communication point, step size, stop time.
    assert_eq!(r.step(0.5, 0.1), Status::ERROR);
    assert!(r
        .last_error()
        .contains("currentCommunicationPoint = 0.5, but the FMU is at t = 0"));
    assert_eq!(r.step(0.0, -0.1), Status::ERROR);
    assert!(r.last_error().contains("must be positive"));
    assert_eq!(r.step(0.0, 1.5), Status::ERROR);
    assert!(r.last_error().contains("would pass the stop time 1"));
    assert_eq!(r.step(0.0, 0.5), Status::OK);

    // Capabilities not offered.
    let mut x = 0.0;
    let s = unsafe { (r.lib.get_directional_derivative)(r.c, &0, 1, &0, 1, &1.0, &mut x) };
    assert_eq!(s, Status::ERROR);
    assert!(r.last_error().contains("providesDirectionalDerivative"));
    assert_eq!(unsafe { (r.lib.cancel_step)(r.c) }, Status::ERROR);
    // An FMU state pointer that is not one of ours is refused, not dereferenced.
    let bogus = 0x1234usize as FmuState;
    assert_eq!(unsafe { (r.lib.set_fmu_state)(r.c, bogus) }, Status::ERROR);
    assert!(r
        .last_error()
        .contains("is not an FMU state of this instance"));
    // A NULL component is an error, not a crash.
    assert_eq!(
        unsafe { (r.lib.do_step)(std::ptr::null_mut(), 0.0, 0.1, 1) },
        Status::ERROR
    );
    assert_categories(&r.lines());
}

#[test]
fn instantiate_refuses_wrong_guid_type_and_name() {
    let (raw, lines) = Raw::try_new(
        "e",
        "{00000000-0000-0000-0000-000000000000}",
        abi::CO_SIMULATION,
        false,
    );
    assert!(raw.is_none());
    assert!(lines[0].message.contains("GUID mismatch"), "{lines:?}");
    assert!(lines[0].message.contains(engine().guid()), "{lines:?}");
    let (raw, lines) = Raw::try_new("e", engine().guid(), abi::MODEL_EXCHANGE, false);
    assert!(raw.is_none());
    assert!(
        lines[0]
            .message
            .contains("Model Exchange) is not supported"),
        "{lines:?}"
    );
    let (raw, lines) = Raw::try_new("", engine().guid(), abi::CO_SIMULATION, false);
    assert!(raw.is_none());
    assert!(
        lines[0].message.contains("instance name is empty"),
        "{lines:?}"
    );
    // No callbacks at all: NULL, no crash.
    let lib = engine().library().fmi2().unwrap();
    let g = CString::new(engine().guid()).unwrap();
    let c = unsafe {
        (lib.instantiate)(
            c"e".as_ptr(),
            abi::CO_SIMULATION,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn debug_logging_is_honoured() {
    let r = Raw::new(); // loggingOn = false
    r.init(None);
    assert_eq!(r.step(0.0, 0.01), Status::OK);
    assert!(r.lines().is_empty(), "logging off, yet: {:?}", r.lines());
    let cats = [c"logCalls".as_ptr()];
    assert_eq!(
        unsafe { (r.lib.set_debug_logging)(r.c, abi::TRUE, 1, cats.as_ptr()) },
        Status::OK
    );
    assert_eq!(r.step(0.01, 0.01), Status::OK);
    let lines = r.lines();
    assert!(
        lines
            .iter()
            .any(|l| l.category == "logCalls" && l.message == "fmi2DoStep"),
        "{lines:?}"
    );
    assert!(
        !lines.iter().any(|l| l.category == "logEvents"),
        "only logCalls was switched on"
    );
    let bad = [c"logEverything".as_ptr()];
    assert_eq!(
        unsafe { (r.lib.set_debug_logging)(r.c, abi::TRUE, 1, bad.as_ptr()) },
        Status::ERROR
    );
    assert!(r
        .last_error()
        .contains("unknown log category \"logEverything\""));
    // Text with printf directives inside a *message* (here the GUID the importer
    // passed, quoted back in the refusal) arrives verbatim: the FMU passes messages
    // as the argument of "%s", never as the format. Were it the format, the C shim's
    // vsnprintf would substitute "%s%x" and the text would not survive.
    let (_, lines) = Raw::try_new("e", "{50%s%x%d}", abi::CO_SIMULATION, false);
    assert!(lines[0].message.contains("\"{50%s%x%d}\""), "{lines:?}");
    assert_categories(&lines);
}

#[test]
fn fmu_state_handles_are_checked() {
    let (a, b) = (Raw::new(), Raw::new());
    a.init(None);
    b.init(None);
    let get = |r: &Raw, s: &mut FmuState| unsafe { (r.lib.get_fmu_state)(r.c, s) };
    let mut s: FmuState = std::ptr::null_mut();
    assert_eq!(get(&a, &mut s), Status::OK);
    let first = s;
    // Into an existing handle: the same handle, now holding the newer state.
    run(&a, 0.0, 0.01, 10);
    assert_eq!(get(&a, &mut s), Status::OK);
    assert_eq!(s, first);
    run(&a, 0.1, 0.01, 10);
    assert_eq!(unsafe { (a.lib.set_fmu_state)(a.c, s) }, Status::OK);
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { (a.lib.get_real_status)(a.c, abi::LAST_SUCCESSFUL_TIME, &mut t) },
        Status::OK
    );
    // fmi2LastSuccessfulTime is the end of the last step before the state was got:
    // `run` stepped from 0.0 + 9·0.01 by 0.01, so exactly that sum (the state taken
    // at 0 and the 20 steps since would give other times).
    let end = (0.0 + 9.0 * 0.01) + 0.01;
    assert_eq!(
        t, end,
        "restored to t = {t}, expected the overwritten {end}"
    );
    // Another instance's handle is unknown to this one.
    let mut sb: FmuState = std::ptr::null_mut();
    assert_eq!(get(&b, &mut sb), Status::OK);
    assert_eq!(unsafe { (a.lib.set_fmu_state)(a.c, sb) }, Status::ERROR);
    assert!(a
        .last_error()
        .contains("is not an FMU state of this instance"));
    // A double free is an error, not a double free.
    let mut copy = s;
    assert_eq!(unsafe { (a.lib.free_fmu_state)(a.c, &mut s) }, Status::OK);
    assert!(s.is_null());
    assert_eq!(
        unsafe { (a.lib.free_fmu_state)(a.c, &mut copy) },
        Status::ERROR
    );
    // A new state never reuses a freed handle, so the stale copy stays invalid.
    let mut fresh: FmuState = std::ptr::null_mut();
    assert_eq!(get(&a, &mut fresh), Status::OK);
    assert_ne!(fresh, copy);
    assert_eq!(unsafe { (a.lib.set_fmu_state)(a.c, copy) }, Status::ERROR);
}

/// FNV-1a 64, the checksum of the exporter's serialized state (its doc comment gives
/// the layout), written here from the algorithm's definition.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x100_0000_01b3)
    })
}

#[test]
fn a_forged_state_with_a_well_formed_checksum_still_gets_the_range_checks() {
    let r = Raw::new();
    r.init(None);
    let mut s: FmuState = std::ptr::null_mut();
    assert_eq!(unsafe { (r.lib.get_fmu_state)(r.c, &mut s) }, Status::OK);
    let mut size = 0usize;
    unsafe { (r.lib.serialized_fmu_state_size)(r.c, s, &mut size) };
    let mut bytes = vec![0u8; size];
    unsafe { (r.lib.serialize_fmu_state)(r.c, s, bytes.as_mut_ptr() as *mut c_char, size) };
    // Values start after magic (8), GUID length (2) and GUID, state (1), time and start
    // time (16), stop flag (1) and stop time (8), count (4).
    let guid_len = engine().guid().len();
    let values = 8 + 2 + guid_len + 1 + 16 + 1 + 8 + 4;
    let at = values + 8 * vr("e_n") as usize;
    assert_eq!(
        f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()),
        0.6,
        "layout"
    );
    bytes[at..at + 8].copy_from_slice(&5.0f64.to_le_bytes());
    let n = bytes.len() - 8;
    let sum = fnv1a(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    let mut forged: FmuState = std::ptr::null_mut();
    let ok = unsafe {
        (r.lib.de_serialize_fmu_state)(r.c, bytes.as_ptr() as *const c_char, size, &mut forged)
    };
    assert_eq!(
        ok,
        Status::OK,
        "well-formed bytes deserialize: {:?}",
        r.lines()
    );
    assert_eq!(unsafe { (r.lib.set_fmu_state)(r.c, forged) }, Status::ERROR);
    assert!(
        r.last_error()
            .contains("FMU state: e_n = 5 is out of range"),
        "{}",
        r.last_error()
    );
    // The instance is untouched and runs on.
    assert_eq!(r.step(0.0, 0.01), Status::OK);
}

#[test]
fn reset_from_the_error_state_gives_a_fresh_instance() {
    let r = in_state("error");
    assert_eq!(unsafe { (r.lib.reset)(r.c) }, Status::OK);
    // h_max is back at its start value: a normal run, equal to a fresh instance's.
    r.init(Some(10.0));
    let fresh = Raw::new();
    fresh.init(Some(10.0));
    assert_eq!(run(&r, 0.0, 0.01, 300), run(&fresh, 0.0, 0.01, 300));
}

const OUT: [&str; 4] = ["crank_speed", "torque", "throttle_position", "power"];

/// Steps `n` steps of `h` from `t`, returning the outputs' bit patterns.
fn run(r: &Raw, t: f64, h: f64, n: usize) -> Vec<u64> {
    let vrs: Vec<u32> = OUT.iter().map(|n| vr(n)).collect();
    let mut bits = Vec::new();
    for i in 0..n {
        assert_eq!(r.step(t + i as f64 * h, h), Status::OK, "{:?}", r.lines());
        bits.extend(r.get_real(&vrs).1.iter().map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn fmu_state_round_trips_continue_bit_identically() {
    let (t0, h, n) = (1.9, 0.01, 50); // across the throttle step at t = 2 s
    let r = Raw::new();
    r.init(None);
    run(&r, 0.0, h, 190);
    let mut s: FmuState = std::ptr::null_mut();
    assert_eq!(unsafe { (r.lib.get_fmu_state)(r.c, &mut s) }, Status::OK);
    let reference = run(&r, t0, h, n);

    // Set the state back: the same continuation, bit for bit.
    assert_eq!(unsafe { (r.lib.set_fmu_state)(r.c, s) }, Status::OK);
    assert_eq!(run(&r, t0, h, n), reference);

    // Serialize, free, deserialize, set: again the same.
    let mut size = 0usize;
    assert_eq!(
        unsafe { (r.lib.serialized_fmu_state_size)(r.c, s, &mut size) },
        Status::OK
    );
    let mut bytes = vec![0 as c_char; size];
    assert_eq!(
        unsafe { (r.lib.serialize_fmu_state)(r.c, s, bytes.as_mut_ptr(), size) },
        Status::OK
    );
    assert_eq!(unsafe { (r.lib.free_fmu_state)(r.c, &mut s) }, Status::OK);
    assert!(s.is_null());
    let mut s2: FmuState = std::ptr::null_mut();
    assert_eq!(
        unsafe { (r.lib.de_serialize_fmu_state)(r.c, bytes.as_ptr(), size, &mut s2) },
        Status::OK
    );
    assert_eq!(unsafe { (r.lib.set_fmu_state)(r.c, s2) }, Status::OK);
    assert_eq!(run(&r, t0, h, n), reference);

    // Into a fresh instance, which was never initialised itself.
    let fresh = Raw::new();
    let mut s3: FmuState = std::ptr::null_mut();
    assert_eq!(
        unsafe { (fresh.lib.de_serialize_fmu_state)(fresh.c, bytes.as_ptr(), size, &mut s3) },
        Status::OK
    );
    assert_eq!(
        unsafe { (fresh.lib.set_fmu_state)(fresh.c, s3) },
        Status::OK
    );
    assert_eq!(run(&fresh, t0, h, n), reference);

    // A corrupt state is an error with a message, not undefined behaviour.
    for i in [0, 9, size / 2, size - 1] {
        let mut bad = bytes.clone();
        bad[i] ^= 0x11;
        let mut s4: FmuState = std::ptr::null_mut();
        assert_eq!(
            unsafe { (r.lib.de_serialize_fmu_state)(r.c, bad.as_ptr(), size, &mut s4) },
            Status::ERROR
        );
        assert!(
            r.last_error().contains("corrupt serialized FMU state"),
            "{}",
            r.last_error()
        );
    }
    assert_eq!(
        unsafe { (r.lib.de_serialize_fmu_state)(r.c, bytes.as_ptr(), size - 3, &mut s3) },
        Status::ERROR
    );
    assert_categories(&r.lines());
}

/// A 10 s bench run of `P_emax`, in bits.
fn bench_run(p_emax: f64) -> Vec<u64> {
    let r = Raw::new();
    assert_eq!(r.set_real(&[vr("P_emax")], &[p_emax]), Status::OK);
    r.init(Some(10.0));
    run(&r, 0.0, 0.01, 1000)
}

#[test]
fn two_instances_in_two_threads_match_one_alone() {
    let alone = [bench_run(60e3), bench_run(45e3)];
    for _ in 0..3 {
        let a = std::thread::spawn(|| bench_run(60e3));
        let b = std::thread::spawn(|| bench_run(45e3));
        assert_eq!(a.join().unwrap(), alone[0]);
        assert_eq!(b.join().unwrap(), alone[1]);
    }
    assert_ne!(alone[0], alone[1]);
}

#[test]
fn status_queries_answer_as_the_standard_says() {
    // FMI 2.0 section 2.1.3: "fmi2Discard is returned also if the slave is not able to
    // return the required status information"; the Engine's steps are synchronous,
    // so the pending kinds are never available.
    let r = Raw::new();
    r.init(None);
    assert_eq!(r.step(0.0, 0.25), Status::OK);
    let lib = &r.lib;
    let mut status = Status::OK;
    for kind in [
        abi::DO_STEP_STATUS,
        abi::PENDING_STATUS,
        abi::LAST_SUCCESSFUL_TIME,
    ] {
        assert_eq!(
            unsafe { (lib.get_status)(r.c, kind, &mut status) },
            Status::DISCARD
        );
    }
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { (lib.get_real_status)(r.c, abi::LAST_SUCCESSFUL_TIME, &mut t) },
        Status::OK
    );
    assert_eq!(t, 0.25, "the end of the last step");
    assert_eq!(
        unsafe { (lib.get_real_status)(r.c, abi::TERMINATED, &mut t) },
        Status::DISCARD
    );
    let mut b = abi::TRUE;
    assert_eq!(
        unsafe { (lib.get_boolean_status)(r.c, abi::TERMINATED, &mut b) },
        Status::OK
    );
    assert_eq!(b, abi::FALSE, "the Engine never asks to stop");
    let mut i = 0;
    assert_eq!(
        unsafe { (lib.get_integer_status)(r.c, abi::DO_STEP_STATUS, &mut i) },
        Status::DISCARD
    );
    let mut s = std::ptr::null();
    assert_eq!(
        unsafe { (lib.get_string_status)(r.c, abi::PENDING_STATUS, &mut s) },
        Status::DISCARD
    );
    let discards: Vec<_> = r
        .lines()
        .into_iter()
        .filter(|l| l.status == runner::Status::DISCARD)
        .collect();
    assert!(
        discards.is_empty(),
        "with logging off, Discard messages are not logged: {discards:?}"
    );
    // A value that is no fmi2StatusKind, and a NULL value pointer, are errors.
    assert_eq!(
        unsafe { (lib.get_status)(r.c, 7, &mut status) },
        Status::ERROR
    );
    assert!(r.last_error().contains("7 is not an fmi2StatusKind"));
    assert_eq!(
        unsafe { (lib.get_real_status)(r.c, abi::LAST_SUCCESSFUL_TIME, std::ptr::null_mut()) },
        Status::ERROR
    );
    assert!(r.last_error().contains("value is NULL"));
    // Before the first step, as the state machine says: not in instantiated.
    let fresh = Raw::new();
    assert_eq!(
        unsafe { (fresh.lib.get_real_status)(fresh.c, abi::LAST_SUCCESSFUL_TIME, &mut t) },
        Status::ERROR
    );
    assert!(fresh.last_error().contains("illegal call sequence"));
}

#[test]
fn cancel_step_is_an_illegal_call_in_every_state() {
    // fmi2CancelStep is allowed only while a step is in progress (after fmi2Pending),
    // which a synchronous FMU never has.
    let r = Raw::new();
    let check = |what: &str| {
        assert_eq!(unsafe { (r.lib.cancel_step)(r.c) }, Status::ERROR, "{what}");
        assert!(
            r.last_error()
                .contains("fmi2CancelStep: illegal call sequence"),
            "{what}: {}",
            r.last_error()
        );
    };
    check("instantiated");
    assert_eq!(r.setup(None), Status::OK);
    assert_eq!(r.enter(), Status::OK);
    check("initialization mode");
    assert_eq!(r.exit(), Status::OK);
    check("step complete");
    assert_eq!(r.terminate(), Status::OK);
    check("terminated");
}

#[test]
fn pointers_that_are_not_instances_get_an_error() {
    let lib = engine().library().fmi2().unwrap().clone();
    // Memory that is not an instance (zeros, then a pattern): the tag does not match.
    let mut fake = vec![0u64; 64];
    let c = fake.as_mut_ptr() as abi::Component;
    assert_eq!(unsafe { (lib.do_step)(c, 0.0, 0.1, 1) }, Status::ERROR);
    fake.iter_mut().for_each(|w| *w = 0x0123_4567_89ab_cdef);
    assert_eq!(unsafe { (lib.terminate)(c) }, Status::ERROR);
    // A misaligned pointer is refused before it is read.
    let odd = (fake.as_mut_ptr() as usize + 1) as abi::Component;
    assert_eq!(unsafe { (lib.reset)(odd) }, Status::ERROR);
}

#[test]
fn a_freed_instance_is_refused_and_not_freed_twice() {
    // A call through a freed pointer reads freed memory. In this process another test thread
    // could be handed that memory for an instance of its own in between. So it runs alone in a
    // child process, where nothing allocates between the free and the calls. The kit has no
    // logger to report to (the instance and its callbacks are gone). So the refusal shows as
    // fmi2Error from fmi2Terminate and as a second fmi2FreeInstance that returns. A real double
    // free would make glibc abort the child ("free(): double free detected"), a signal, not
    // exit 0.
    let out = e2e::run_ignored_test("helper_calls_a_freed_instance", &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the child failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(FREED_TWICE),
        "the child did not reach the second fmi2FreeInstance:\n{stdout}"
    );
}

/// What the helper prints once its second fmi2FreeInstance returned.
const FREED_TWICE: &str = "second fmi2FreeInstance of a freed instance returned";

#[test]
#[ignore = "run by a_freed_instance_is_refused_and_not_freed_twice, in a child process"]
fn helper_calls_a_freed_instance() {
    let r = Raw::new();
    let (c, lib) = (r.c, r.lib.clone());
    drop(r); // fmi2FreeInstance
             // fmi2FreeInstance clears the tag before the memory goes back, so the dangling
             // pointer fails the tag check.
    assert_eq!(unsafe { (lib.terminate)(c) }, Status::ERROR);
    unsafe { (lib.free_instance)(c) };
    println!("{FREED_TWICE}");
}
