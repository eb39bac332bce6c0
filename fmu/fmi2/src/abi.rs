//! The C ABI of FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), as Rust types.
//!
//! The exporter implements every function with exactly these signatures (checked at
//! compile time against the `Fmi2*` aliases) and the importer calls through them.

use std::ffi::{c_char, c_int, c_uint, c_void};

pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type FmuState = *mut c_void;
pub type ValueReference = c_uint;
pub type Real = f64;
pub type Integer = c_int;
/// `fmi2Boolean` is an `int`: `fmi2True` = 1, `fmi2False` = 0.
pub type Boolean = c_int;
pub type Byte = c_char;

pub const TRUE: Boolean = 1;
pub const FALSE: Boolean = 0;

/// What `fmi2GetTypesPlatform` returns for the standard types of this header.
pub const TYPES_PLATFORM: &std::ffi::CStr = c"default";
/// What `fmi2GetVersion` returns.
pub const VERSION: &std::ffi::CStr = c"2.0";

/// `fmi2Status`. A transparent `int` rather than a Rust enum: a value that comes back
/// from foreign code outside 0..=5 must not be undefined behaviour.
#[repr(transparent)]
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Status(pub c_int);

impl Status {
    pub const OK: Status = Status(0);
    pub const WARNING: Status = Status(1);
    pub const DISCARD: Status = Status(2);
    pub const ERROR: Status = Status(3);
    pub const FATAL: Status = Status(4);
    pub const PENDING: Status = Status(5);

    pub fn name(self) -> &'static str {
        match self.0 {
            0 => "fmi2OK",
            1 => "fmi2Warning",
            2 => "fmi2Discard",
            3 => "fmi2Error",
            4 => "fmi2Fatal",
            5 => "fmi2Pending",
            _ => "invalid fmi2Status",
        }
    }
}

impl std::fmt::Debug for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `fmi2Type`.
pub type Type = c_int;
pub const MODEL_EXCHANGE: Type = 0;
pub const CO_SIMULATION: Type = 1;

/// `fmi2StatusKind`.
pub type StatusKind = c_int;
pub const DO_STEP_STATUS: StatusKind = 0;
pub const PENDING_STATUS: StatusKind = 1;
pub const LAST_SUCCESSFUL_TIME: StatusKind = 2;
pub const TERMINATED: StatusKind = 3;

/// The importer's logger: printf-style, variadic. An FMU written in Rust calls it with
/// `"%s"` and the already formatted message; an importer written in Rust needs a C
/// shim to define one.
pub type CallbackLogger = unsafe extern "C" fn(
    env: ComponentEnvironment,
    instance_name: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
    ...
);
pub type CallbackAllocateMemory = unsafe extern "C" fn(n: usize, size: usize) -> *mut c_void;
pub type CallbackFreeMemory = unsafe extern "C" fn(obj: *mut c_void);
pub type StepFinished = unsafe extern "C" fn(env: ComponentEnvironment, status: Status);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<CallbackAllocateMemory>,
    pub free_memory: Option<CallbackFreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: ComponentEnvironment,
}

// The 34 function types of `fmi2FunctionTypes.h`.
pub type Fmi2GetTypesPlatform = unsafe extern "C" fn() -> *const c_char;
pub type Fmi2GetVersion = unsafe extern "C" fn() -> *const c_char;
pub type Fmi2SetDebugLogging =
    unsafe extern "C" fn(Component, Boolean, usize, *const *const c_char) -> Status;
pub type Fmi2Instantiate = unsafe extern "C" fn(
    instance_name: *const c_char,
    fmu_type: Type,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    visible: Boolean,
    logging_on: Boolean,
) -> Component;
pub type Fmi2FreeInstance = unsafe extern "C" fn(Component);
pub type Fmi2SetupExperiment = unsafe extern "C" fn(
    Component,
    tolerance_defined: Boolean,
    tolerance: Real,
    start_time: Real,
    stop_time_defined: Boolean,
    stop_time: Real,
) -> Status;
pub type Fmi2EnterInitializationMode = unsafe extern "C" fn(Component) -> Status;
pub type Fmi2ExitInitializationMode = unsafe extern "C" fn(Component) -> Status;
pub type Fmi2Terminate = unsafe extern "C" fn(Component) -> Status;
pub type Fmi2Reset = unsafe extern "C" fn(Component) -> Status;
pub type Fmi2GetReal =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Real) -> Status;
pub type Fmi2GetInteger =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Integer) -> Status;
pub type Fmi2GetBoolean =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Boolean) -> Status;
pub type Fmi2GetString =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut *const c_char) -> Status;
pub type Fmi2SetReal =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const Real) -> Status;
pub type Fmi2SetInteger =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const Integer) -> Status;
pub type Fmi2SetBoolean =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const Boolean) -> Status;
pub type Fmi2SetString =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const *const c_char) -> Status;
pub type Fmi2GetFmuState = unsafe extern "C" fn(Component, *mut FmuState) -> Status;
pub type Fmi2SetFmuState = unsafe extern "C" fn(Component, FmuState) -> Status;
pub type Fmi2FreeFmuState = unsafe extern "C" fn(Component, *mut FmuState) -> Status;
pub type Fmi2SerializedFmuStateSize =
    unsafe extern "C" fn(Component, FmuState, *mut usize) -> Status;
pub type Fmi2SerializeFmuState =
    unsafe extern "C" fn(Component, FmuState, *mut Byte, usize) -> Status;
pub type Fmi2DeSerializeFmuState =
    unsafe extern "C" fn(Component, *const Byte, usize, *mut FmuState) -> Status;
pub type Fmi2GetDirectionalDerivative = unsafe extern "C" fn(
    Component,
    *const ValueReference,
    usize,
    *const ValueReference,
    usize,
    *const Real,
    *mut Real,
) -> Status;
pub type Fmi2SetRealInputDerivatives = unsafe extern "C" fn(
    Component,
    *const ValueReference,
    usize,
    *const Integer,
    *const Real,
) -> Status;
pub type Fmi2GetRealOutputDerivatives = unsafe extern "C" fn(
    Component,
    *const ValueReference,
    usize,
    *const Integer,
    *mut Real,
) -> Status;
pub type Fmi2DoStep = unsafe extern "C" fn(
    Component,
    current_communication_point: Real,
    communication_step_size: Real,
    no_set_fmu_state_prior_to_current_point: Boolean,
) -> Status;
pub type Fmi2CancelStep = unsafe extern "C" fn(Component) -> Status;
pub type Fmi2GetStatus = unsafe extern "C" fn(Component, StatusKind, *mut Status) -> Status;
pub type Fmi2GetRealStatus = unsafe extern "C" fn(Component, StatusKind, *mut Real) -> Status;
pub type Fmi2GetIntegerStatus = unsafe extern "C" fn(Component, StatusKind, *mut Integer) -> Status;
pub type Fmi2GetBooleanStatus = unsafe extern "C" fn(Component, StatusKind, *mut Boolean) -> Status;
pub type Fmi2GetStringStatus =
    unsafe extern "C" fn(Component, StatusKind, *mut *const c_char) -> Status;

/// Every function a FMI 2.0 Co-Simulation binary exports, in the order of the standard.
/// Importers such as FMPy resolve all of them at load time.
pub const FUNCTION_NAMES: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
