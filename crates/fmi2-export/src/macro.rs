/// Exports the FMI 2.0 C API (every `fmi2*` function of the common, Co-Simulation and
/// Model Exchange parts of the standard) for one [`Model`]; the Model Exchange ones refuse
/// to instantiate unless [`Model::model_exchange`] is `Some`. Use it once, in a `cdylib`
/// crate: `fmi2_export::export_fmu!(my_crate::MyModel);`.
///
/// The exported functions are items of the module that invokes the macro (named by
/// their symbols, `fmi2DoStep`, ...; C types by full path, nothing else is brought into
/// scope) and forward to [`abi`](crate::abi). The crate's tests (feature `abi-check`,
/// where the C types are those of `fmi-sys`) expand the macro for a test model and
/// assign every emitted function to the official headers' `fmi2…TYPE` typedef, so a
/// wrong signature here fails their build (`tests/export_fmu_types.rs`).
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            unsafe { $crate::abi::get_types_platform() }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            unsafe { $crate::abi::get_version() }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::ctypes::fmi2Component,
            logging_on: $crate::ctypes::fmi2Boolean,
            n: usize,
            categories: *const $crate::ctypes::fmi2String,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_debug_logging::<$model>(c, logging_on, n, categories) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            name: $crate::ctypes::fmi2String,
            fmu_type: $crate::ctypes::fmi2Type,
            guid: $crate::ctypes::fmi2String,
            resources: $crate::ctypes::fmi2String,
            functions: *const $crate::ctypes::fmi2CallbackFunctions,
            visible: $crate::ctypes::fmi2Boolean,
            logging_on: $crate::ctypes::fmi2Boolean,
        ) -> $crate::ctypes::fmi2Component {
            unsafe {
                $crate::abi::instantiate::<$model>(
                    name, fmu_type, guid, resources, functions, visible, logging_on,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::ctypes::fmi2Component) {
            unsafe { $crate::abi::free_instance::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::ctypes::fmi2Component,
            tolerance_defined: $crate::ctypes::fmi2Boolean,
            tolerance: $crate::ctypes::fmi2Real,
            start_time: $crate::ctypes::fmi2Real,
            stop_time_defined: $crate::ctypes::fmi2Boolean,
            stop_time: $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe {
                $crate::abi::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::enter_initialization_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::exit_initialization_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::terminate::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::reset::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_real::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ctypes::fmi2Integer,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_integer::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ctypes::fmi2Boolean,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_boolean::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ctypes::fmi2String,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_string::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_real::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ctypes::fmi2Integer,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_integer::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ctypes::fmi2Boolean,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_boolean::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ctypes::fmi2String,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_string::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::ctypes::fmi2Component,
            state: *mut $crate::ctypes::fmi2FMUstate,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::ctypes::fmi2Component,
            state: $crate::ctypes::fmi2FMUstate,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::ctypes::fmi2Component,
            state: *mut $crate::ctypes::fmi2FMUstate,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::free_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::ctypes::fmi2Component,
            state: $crate::ctypes::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::serialized_fmu_state_size::<$model>(c, state, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::ctypes::fmi2Component,
            state: $crate::ctypes::fmi2FMUstate,
            buffer: *mut $crate::ctypes::fmi2Byte,
            size: usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::serialize_fmu_state::<$model>(c, state, buffer, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::ctypes::fmi2Component,
            buffer: *const $crate::ctypes::fmi2Byte,
            size: usize,
            state: *mut $crate::ctypes::fmi2FMUstate,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::deserialize_fmu_state::<$model>(c, buffer, size, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::ctypes::fmi2Component,
            vu: *const $crate::ctypes::fmi2ValueReference,
            nu: usize,
            vk: *const $crate::ctypes::fmi2ValueReference,
            nk: usize,
            dvk: *const $crate::ctypes::fmi2Real,
            dvu: *mut $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_directional_derivative::<$model>(c, vu, nu, vk, nk, dvk, dvu) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::ctypes::fmi2Integer,
            value: *const $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_real_input_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::ctypes::fmi2Component,
            vr: *const $crate::ctypes::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::ctypes::fmi2Integer,
            value: *mut $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_real_output_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::ctypes::fmi2Component,
            t: $crate::ctypes::fmi2Real,
            h: $crate::ctypes::fmi2Real,
            no_prior: $crate::ctypes::fmi2Boolean,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::do_step::<$model>(c, t, h, no_prior) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::cancel_step::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::ctypes::fmi2Component,
            kind: $crate::ctypes::fmi2StatusKind,
            value: *mut $crate::ctypes::fmi2Status,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::ctypes::fmi2Component,
            kind: $crate::ctypes::fmi2StatusKind,
            value: *mut $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_real_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::ctypes::fmi2Component,
            kind: $crate::ctypes::fmi2StatusKind,
            value: *mut $crate::ctypes::fmi2Integer,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_integer_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::ctypes::fmi2Component,
            kind: $crate::ctypes::fmi2StatusKind,
            value: *mut $crate::ctypes::fmi2Boolean,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_boolean_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::ctypes::fmi2Component,
            kind: $crate::ctypes::fmi2StatusKind,
            value: *mut $crate::ctypes::fmi2String,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_string_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterEventMode(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::enter_event_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(
            c: $crate::ctypes::fmi2Component,
            event_info: *mut $crate::ctypes::fmi2EventInfo,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::new_discrete_states::<$model>(c, event_info) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
            c: $crate::ctypes::fmi2Component,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::enter_continuous_time_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: $crate::ctypes::fmi2Component,
            no_prior: $crate::ctypes::fmi2Boolean,
            enter_event_mode: *mut $crate::ctypes::fmi2Boolean,
            terminate: *mut $crate::ctypes::fmi2Boolean,
        ) -> $crate::ctypes::fmi2Status {
            unsafe {
                $crate::abi::completed_integrator_step::<$model>(
                    c,
                    no_prior,
                    enter_event_mode,
                    terminate,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetTime(
            c: $crate::ctypes::fmi2Component,
            time: $crate::ctypes::fmi2Real,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_time::<$model>(c, time) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: $crate::ctypes::fmi2Component,
            x: *const $crate::ctypes::fmi2Real,
            nx: usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::set_continuous_states::<$model>(c, x, nx) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDerivatives(
            c: $crate::ctypes::fmi2Component,
            derivatives: *mut $crate::ctypes::fmi2Real,
            nx: usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_derivatives::<$model>(c, derivatives, nx) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: $crate::ctypes::fmi2Component,
            indicators: *mut $crate::ctypes::fmi2Real,
            ni: usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_event_indicators::<$model>(c, indicators, ni) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetContinuousStates(
            c: $crate::ctypes::fmi2Component,
            x: *mut $crate::ctypes::fmi2Real,
            nx: usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_continuous_states::<$model>(c, x, nx) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
            c: $crate::ctypes::fmi2Component,
            x_nominal: *mut $crate::ctypes::fmi2Real,
            nx: usize,
        ) -> $crate::ctypes::fmi2Status {
            unsafe { $crate::abi::get_nominals_of_continuous_states::<$model>(c, x_nominal, nx) }
        }
    };
}
