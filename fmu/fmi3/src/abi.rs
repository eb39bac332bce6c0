//! The C ABI of FMI 3.0 (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`), as Rust types.
//!
//! One alias per function of the standard (common, Model Exchange, Co-Simulation and
//! Scheduled Execution), named after it (`fmi3DoStep` → [`Fmi3DoStep`]), and
//! [`FUNCTION_NAMES`], the symbols a binary exports. The exporter implements its
//! functions with exactly these signatures (checked at compile time) and an importer
//! calls through them.
//!
//! Differences from FMI 2.0 that matter at this level:
//! - `fmi3Boolean` is a C `bool` (one byte), not an `int`;
//! - the logger is `(env, status, category, message)`, not variadic, so an importer written
//!   in Rust can define it without a C shim;
//! - there is no callback struct (the instantiate functions take the callbacks one by one);
//! - the resource location is a native path with a trailing separator, not a URI;
//! - every get/set function takes `nValues` besides `nValueReferences` (they differ for
//!   arrays).

use std::ffi::{c_char, c_void};

/// `fmi3Instance`.
pub type Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer, passed back to its callbacks.
pub type InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`.
pub type FmuState = *mut c_void;
/// `fmi3ValueReference`: unique across all variables of an FMU, whatever their type.
pub type ValueReference = u32;

pub type Float32 = f32;
pub type Float64 = f64;
pub type Int8 = i8;
pub type UInt8 = u8;
pub type Int16 = i16;
pub type UInt16 = u16;
pub type Int32 = i32;
pub type UInt32 = u32;
pub type Int64 = i64;
pub type UInt64 = u64;
/// `fmi3Boolean` is a C `bool`. Rust's `bool` has the same size and ABI; a byte other
/// than 0 or 1 is undefined behaviour in Rust, so code that reads arrays of booleans
/// from foreign memory may prefer to read them as [`UInt8`].
pub type Boolean = bool;
pub type Char = c_char;
/// `fmi3String`: a NUL-terminated UTF-8 string.
pub type String = *const c_char;
pub type Byte = u8;
/// `fmi3Binary`: a pointer to bytes whose length travels separately (`valueSizes`).
pub type Binary = *const Byte;
/// `fmi3Clock` is a C `bool`: active or inactive.
pub type Clock = bool;

pub const TRUE: Boolean = true;
pub const FALSE: Boolean = false;
pub const CLOCK_ACTIVE: Clock = true;
pub const CLOCK_INACTIVE: Clock = false;

/// What `fmi3GetVersion` returns (`fmi3Version` of `fmi3Functions.h`).
pub const VERSION: &std::ffi::CStr = c"3.0";

/// `fmi3Status`. A transparent `int` rather than a Rust enum: a value that comes back
/// from foreign code outside 0..=4 must not be undefined behaviour. (FMI 3.0 has no
/// `Pending`: asynchronous steps are gone.)
#[repr(transparent)]
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Status(pub std::ffi::c_int);

impl Status {
    pub const OK: Status = Status(0);
    pub const WARNING: Status = Status(1);
    pub const DISCARD: Status = Status(2);
    pub const ERROR: Status = Status(3);
    pub const FATAL: Status = Status(4);

    pub fn name(self) -> &'static str {
        match self.0 {
            0 => "fmi3OK",
            1 => "fmi3Warning",
            2 => "fmi3Discard",
            3 => "fmi3Error",
            4 => "fmi3Fatal",
            _ => "invalid fmi3Status",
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

/// `fmi3DependencyKind` (an enum in C: an `int`).
pub type DependencyKind = std::ffi::c_int;
pub const DEPENDENCY_INDEPENDENT: DependencyKind = 0;
pub const DEPENDENCY_CONSTANT: DependencyKind = 1;
pub const DEPENDENCY_FIXED: DependencyKind = 2;
pub const DEPENDENCY_TUNABLE: DependencyKind = 3;
pub const DEPENDENCY_DISCRETE: DependencyKind = 4;
pub const DEPENDENCY_DEPENDENT: DependencyKind = 5;

/// `fmi3IntervalQualifier` (an enum in C: an `int`).
pub type IntervalQualifier = std::ffi::c_int;
pub const INTERVAL_NOT_YET_KNOWN: IntervalQualifier = 0;
pub const INTERVAL_UNCHANGED: IntervalQualifier = 1;
pub const INTERVAL_CHANGED: IntervalQualifier = 2;

// --- callbacks ------------------------------------------------------------------------

/// `fmi3LogMessageCallback`: not variadic in FMI 3.0; `message` is already formatted.
/// The instance name is not passed: an importer that needs it keeps it in its
/// environment.
pub type LogMessageCallback = unsafe extern "C" fn(
    env: InstanceEnvironment,
    status: Status,
    category: String,
    message: String,
);
/// `fmi3ClockUpdateCallback` (Scheduled Execution).
pub type ClockUpdateCallback = unsafe extern "C" fn(env: InstanceEnvironment);
/// `fmi3IntermediateUpdateCallback` (Co-Simulation with intermediate update).
pub type IntermediateUpdateCallback = unsafe extern "C" fn(
    env: InstanceEnvironment,
    intermediate_update_time: Float64,
    intermediate_variable_set_requested: Boolean,
    intermediate_variable_get_allowed: Boolean,
    intermediate_step_finished: Boolean,
    can_return_early: Boolean,
    early_return_requested: *mut Boolean,
    early_return_time: *mut Float64,
);
/// `fmi3LockPreemptionCallback` (Scheduled Execution).
pub type LockPreemptionCallback = unsafe extern "C" fn();
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution).
pub type UnlockPreemptionCallback = unsafe extern "C" fn();

// --- common functions -------------------------------------------------------------------

pub type Fmi3GetVersion = unsafe extern "C" fn() -> *const c_char;
pub type Fmi3SetDebugLogging = unsafe extern "C" fn(
    instance: Instance,
    logging_on: Boolean,
    n_categories: usize,
    categories: *const String,
) -> Status;
pub type Fmi3InstantiateModelExchange = unsafe extern "C" fn(
    instance_name: String,
    instantiation_token: String,
    resource_path: String,
    visible: Boolean,
    logging_on: Boolean,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
) -> Instance;
pub type Fmi3InstantiateCoSimulation = unsafe extern "C" fn(
    instance_name: String,
    instantiation_token: String,
    resource_path: String,
    visible: Boolean,
    logging_on: Boolean,
    event_mode_used: Boolean,
    early_return_allowed: Boolean,
    required_intermediate_variables: *const ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    intermediate_update: Option<IntermediateUpdateCallback>,
) -> Instance;
pub type Fmi3InstantiateScheduledExecution = unsafe extern "C" fn(
    instance_name: String,
    instantiation_token: String,
    resource_path: String,
    visible: Boolean,
    logging_on: Boolean,
    instance_environment: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    clock_update: Option<ClockUpdateCallback>,
    lock_preemption: Option<LockPreemptionCallback>,
    unlock_preemption: Option<UnlockPreemptionCallback>,
) -> Instance;
pub type Fmi3FreeInstance = unsafe extern "C" fn(instance: Instance);
pub type Fmi3EnterInitializationMode = unsafe extern "C" fn(
    instance: Instance,
    tolerance_defined: Boolean,
    tolerance: Float64,
    start_time: Float64,
    stop_time_defined: Boolean,
    stop_time: Float64,
) -> Status;
pub type Fmi3ExitInitializationMode = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3EnterEventMode = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3Terminate = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3Reset = unsafe extern "C" fn(instance: Instance) -> Status;

/// The signature of `fmi3Get<T>` for the numeric types, Boolean and String:
/// `(instance, valueReferences, nValueReferences, values, nValues)`.
pub type Getter<T> = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut T,
    n_values: usize,
) -> Status;
/// The signature of `fmi3Set<T>` for the numeric types, Boolean and String.
pub type Setter<T> = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const T,
    n_values: usize,
) -> Status;

pub type Fmi3GetFloat32 = Getter<Float32>;
pub type Fmi3GetFloat64 = Getter<Float64>;
pub type Fmi3GetInt8 = Getter<Int8>;
pub type Fmi3GetUInt8 = Getter<UInt8>;
pub type Fmi3GetInt16 = Getter<Int16>;
pub type Fmi3GetUInt16 = Getter<UInt16>;
pub type Fmi3GetInt32 = Getter<Int32>;
pub type Fmi3GetUInt32 = Getter<UInt32>;
pub type Fmi3GetInt64 = Getter<Int64>;
pub type Fmi3GetUInt64 = Getter<UInt64>;
pub type Fmi3GetBoolean = Getter<Boolean>;
pub type Fmi3GetString = Getter<String>;
pub type Fmi3GetBinary = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    value_sizes: *mut usize,
    values: *mut Binary,
    n_values: usize,
) -> Status;
pub type Fmi3GetClock = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut Clock,
) -> Status;

pub type Fmi3SetFloat32 = Setter<Float32>;
pub type Fmi3SetFloat64 = Setter<Float64>;
pub type Fmi3SetInt8 = Setter<Int8>;
pub type Fmi3SetUInt8 = Setter<UInt8>;
pub type Fmi3SetInt16 = Setter<Int16>;
pub type Fmi3SetUInt16 = Setter<UInt16>;
pub type Fmi3SetInt32 = Setter<Int32>;
pub type Fmi3SetUInt32 = Setter<UInt32>;
pub type Fmi3SetInt64 = Setter<Int64>;
pub type Fmi3SetUInt64 = Setter<UInt64>;
pub type Fmi3SetBoolean = Setter<Boolean>;
pub type Fmi3SetString = Setter<String>;
pub type Fmi3SetBinary = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    value_sizes: *const usize,
    values: *const Binary,
    n_values: usize,
) -> Status;
pub type Fmi3SetClock = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const Clock,
) -> Status;

pub type Fmi3GetNumberOfVariableDependencies = unsafe extern "C" fn(
    instance: Instance,
    value_reference: ValueReference,
    n_dependencies: *mut usize,
) -> Status;
pub type Fmi3GetVariableDependencies = unsafe extern "C" fn(
    instance: Instance,
    dependent: ValueReference,
    element_indices_of_dependent: *mut usize,
    independents: *mut ValueReference,
    element_indices_of_independents: *mut usize,
    dependency_kinds: *mut DependencyKind,
    n_dependencies: usize,
) -> Status;

pub type Fmi3GetFmuState =
    unsafe extern "C" fn(instance: Instance, fmu_state: *mut FmuState) -> Status;
pub type Fmi3SetFmuState = unsafe extern "C" fn(instance: Instance, fmu_state: FmuState) -> Status;
pub type Fmi3FreeFmuState =
    unsafe extern "C" fn(instance: Instance, fmu_state: *mut FmuState) -> Status;
pub type Fmi3SerializedFmuStateSize =
    unsafe extern "C" fn(instance: Instance, fmu_state: FmuState, size: *mut usize) -> Status;
pub type Fmi3SerializeFmuState = unsafe extern "C" fn(
    instance: Instance,
    fmu_state: FmuState,
    serialized_state: *mut Byte,
    size: usize,
) -> Status;
pub type Fmi3DeserializeFmuState = unsafe extern "C" fn(
    instance: Instance,
    serialized_state: *const Byte,
    size: usize,
    fmu_state: *mut FmuState,
) -> Status;

/// The signature of `fmi3GetDirectionalDerivative` and `fmi3GetAdjointDerivative`.
pub type Derivative = unsafe extern "C" fn(
    instance: Instance,
    unknowns: *const ValueReference,
    n_unknowns: usize,
    knowns: *const ValueReference,
    n_knowns: usize,
    seed: *const Float64,
    n_seed: usize,
    sensitivity: *mut Float64,
    n_sensitivity: usize,
) -> Status;
pub type Fmi3GetDirectionalDerivative = Derivative;
pub type Fmi3GetAdjointDerivative = Derivative;

pub type Fmi3EnterConfigurationMode = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3ExitConfigurationMode = unsafe extern "C" fn(instance: Instance) -> Status;

pub type Fmi3GetIntervalDecimal = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    intervals: *mut Float64,
    qualifiers: *mut IntervalQualifier,
) -> Status;
pub type Fmi3GetIntervalFraction = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    counters: *mut UInt64,
    resolutions: *mut UInt64,
    qualifiers: *mut IntervalQualifier,
) -> Status;
pub type Fmi3GetShiftDecimal = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    shifts: *mut Float64,
) -> Status;
pub type Fmi3GetShiftFraction = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    counters: *mut UInt64,
    resolutions: *mut UInt64,
) -> Status;
pub type Fmi3SetIntervalDecimal = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    intervals: *const Float64,
) -> Status;
pub type Fmi3SetIntervalFraction = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    counters: *const UInt64,
    resolutions: *const UInt64,
) -> Status;
pub type Fmi3SetShiftDecimal = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    shifts: *const Float64,
) -> Status;
pub type Fmi3SetShiftFraction = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    counters: *const UInt64,
    resolutions: *const UInt64,
) -> Status;

pub type Fmi3EvaluateDiscreteStates = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3UpdateDiscreteStates = unsafe extern "C" fn(
    instance: Instance,
    discrete_states_need_update: *mut Boolean,
    terminate_simulation: *mut Boolean,
    nominals_of_continuous_states_changed: *mut Boolean,
    values_of_continuous_states_changed: *mut Boolean,
    next_event_time_defined: *mut Boolean,
    next_event_time: *mut Float64,
) -> Status;

// --- Model Exchange ---------------------------------------------------------------------

pub type Fmi3EnterContinuousTimeMode = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3CompletedIntegratorStep = unsafe extern "C" fn(
    instance: Instance,
    no_set_fmu_state_prior_to_current_point: Boolean,
    enter_event_mode: *mut Boolean,
    terminate_simulation: *mut Boolean,
) -> Status;
pub type Fmi3SetTime = unsafe extern "C" fn(instance: Instance, time: Float64) -> Status;
pub type Fmi3SetContinuousStates = unsafe extern "C" fn(
    instance: Instance,
    continuous_states: *const Float64,
    n_continuous_states: usize,
) -> Status;
pub type Fmi3GetContinuousStateDerivatives = unsafe extern "C" fn(
    instance: Instance,
    derivatives: *mut Float64,
    n_continuous_states: usize,
) -> Status;
pub type Fmi3GetEventIndicators = unsafe extern "C" fn(
    instance: Instance,
    event_indicators: *mut Float64,
    n_event_indicators: usize,
) -> Status;
pub type Fmi3GetContinuousStates = unsafe extern "C" fn(
    instance: Instance,
    continuous_states: *mut Float64,
    n_continuous_states: usize,
) -> Status;
pub type Fmi3GetNominalsOfContinuousStates = unsafe extern "C" fn(
    instance: Instance,
    nominals: *mut Float64,
    n_continuous_states: usize,
) -> Status;
pub type Fmi3GetNumberOfEventIndicators =
    unsafe extern "C" fn(instance: Instance, n_event_indicators: *mut usize) -> Status;
pub type Fmi3GetNumberOfContinuousStates =
    unsafe extern "C" fn(instance: Instance, n_continuous_states: *mut usize) -> Status;

// --- Co-Simulation ----------------------------------------------------------------------

pub type Fmi3EnterStepMode = unsafe extern "C" fn(instance: Instance) -> Status;
pub type Fmi3GetOutputDerivatives = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    orders: *const Int32,
    values: *mut Float64,
    n_values: usize,
) -> Status;
pub type Fmi3DoStep = unsafe extern "C" fn(
    instance: Instance,
    current_communication_point: Float64,
    communication_step_size: Float64,
    no_set_fmu_state_prior_to_current_point: Boolean,
    event_handling_needed: *mut Boolean,
    terminate_simulation: *mut Boolean,
    early_return: *mut Boolean,
    last_successful_time: *mut Float64,
) -> Status;

// --- Scheduled Execution ----------------------------------------------------------------

pub type Fmi3ActivateModelPartition = unsafe extern "C" fn(
    instance: Instance,
    clock_reference: ValueReference,
    activation_time: Float64,
) -> Status;

/// The functions of the common API, in the order of `fmi3Functions.h`: every FMU
/// exports them, whatever interface it offers.
pub const COMMON_FUNCTION_NAMES: [&str; 61] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
];

/// The functions of the Model Exchange interface.
pub const MODEL_EXCHANGE_FUNCTION_NAMES: [&str; 10] = [
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
];

/// The functions of the Co-Simulation interface.
pub const CO_SIMULATION_FUNCTION_NAMES: [&str; 3] = [
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
];

/// The functions of the Scheduled Execution interface.
pub const SCHEDULED_EXECUTION_FUNCTION_NAMES: [&str; 1] = ["fmi3ActivateModelPartition"];

/// Every function of FMI 3.0: common, Model Exchange, Co-Simulation, Scheduled
/// Execution, in that order. An FMU that offers only some interfaces may still export
/// all (ours do, refusing what they do not offer).
pub const FUNCTION_NAMES: [&str; 75] = {
    let mut all = [""; 75];
    let mut i = 0;
    while i < 61 {
        all[i] = COMMON_FUNCTION_NAMES[i];
        i += 1;
    }
    while i < 71 {
        all[i] = MODEL_EXCHANGE_FUNCTION_NAMES[i - 61];
        i += 1;
    }
    while i < 74 {
        all[i] = CO_SIMULATION_FUNCTION_NAMES[i - 71];
        i += 1;
    }
    all[74] = SCHEDULED_EXECUTION_FUNCTION_NAMES[0];
    all
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_complete() {
        let mut names: Vec<&str> = FUNCTION_NAMES.to_vec();
        assert!(names.iter().all(|n| n.starts_with("fmi3")));
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 75);
        assert_eq!(FUNCTION_NAMES[74], "fmi3ActivateModelPartition");
        assert_eq!(FUNCTION_NAMES[71], "fmi3EnterStepMode");
    }

    #[test]
    fn boolean_is_one_byte() {
        // A C99 bool on every platform FMI 3.0 names.
        assert_eq!(std::mem::size_of::<Boolean>(), 1);
        assert_eq!(std::mem::size_of::<Status>(), 4);
    }
}
