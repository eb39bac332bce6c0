//! [`export_fmu!`](crate::export_fmu): the C symbols of a model crate, FMI 2.0 and
//! FMI 3.0 side by side, each forwarding to its generic function in [`crate::ffi`] or
//! [`crate::v3::ffi`].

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
