/// Exports the FMI 3.0 C API (all 75 `fmi3*` functions of `fmi3Functions.h`: common,
/// Model Exchange, Co-Simulation, and Scheduled Execution's, refused) for one model; the
/// Model Exchange instantiation refuses unless `Model::model_exchange` is `Some`. Use it
/// once, in a `cdylib` crate: `fmi3_export::export_fmu3!(my_crate::MyModel);`.
///
/// The functions are items of the invoking module, named by their symbols, forwarding
/// to [`abi`](crate::abi) (C types by full path): here the lifecycle, FMU states, the
/// derivatives, Model Exchange and Co-Simulation; the get/set of every type in
/// `macro_values.rs`, what this FMU does not offer in `macro_unsupported.rs`.
/// tests/export_fmu3_types.rs expands it for a test model and assigns every function to
/// the official headers' `fmi3...TYPE` (fmi-sys), so a wrong signature fails its build.
#[macro_export]
macro_rules! export_fmu3 {
    ($model:ty) => {
        $crate::__export_fmu3_values!($model);
        $crate::__export_fmu3_unsupported!($model);
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            unsafe { $crate::abi::get_version() }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetDebugLogging(
            c: $crate::ctypes::fmi3Instance,
            on: $crate::ctypes::fmi3Boolean,
            n: usize,
            categories: *const $crate::ctypes::fmi3String,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_debug_logging::<$model>(c, on, n, categories) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            name: $crate::ctypes::fmi3String,
            token: $crate::ctypes::fmi3String,
            resources: $crate::ctypes::fmi3String,
            visible: $crate::ctypes::fmi3Boolean,
            logging_on: $crate::ctypes::fmi3Boolean,
            env: $crate::ctypes::fmi3InstanceEnvironment,
            logger: $crate::ctypes::fmi3LogMessageCallback,
        ) -> $crate::ctypes::fmi3Instance {
            unsafe {
                $crate::abi::instantiate_model_exchange::<$model>(
                    name,
                    token,
                    resources,
                    visible,
                    logging_on,
                    env,
                    logger,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            name: $crate::ctypes::fmi3String,
            token: $crate::ctypes::fmi3String,
            resources: $crate::ctypes::fmi3String,
            visible: $crate::ctypes::fmi3Boolean,
            logging_on: $crate::ctypes::fmi3Boolean,
            event_mode_used: $crate::ctypes::fmi3Boolean,
            early_return_allowed: $crate::ctypes::fmi3Boolean,
            required: *const $crate::ctypes::fmi3ValueReference,
            n_required: usize,
            env: $crate::ctypes::fmi3InstanceEnvironment,
            logger: $crate::ctypes::fmi3LogMessageCallback,
            intermediate: $crate::ctypes::fmi3IntermediateUpdateCallback,
        ) -> $crate::ctypes::fmi3Instance {
            unsafe {
                $crate::abi::instantiate_co_simulation::<$model>(
                    name,
                    token,
                    resources,
                    visible,
                    logging_on,
                    event_mode_used,
                    early_return_allowed,
                    required,
                    n_required,
                    env,
                    logger,
                    intermediate,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeInstance(c: $crate::ctypes::fmi3Instance) {
            unsafe { $crate::abi::free_instance::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(
            c: $crate::ctypes::fmi3Instance,
            tolerance_defined: $crate::ctypes::fmi3Boolean,
            tolerance: $crate::ctypes::fmi3Float64,
            start: $crate::ctypes::fmi3Float64,
            stop_defined: $crate::ctypes::fmi3Boolean,
            stop: $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::enter_initialization_mode::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start,
                    stop_defined,
                    stop,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::exit_initialization_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterEventMode(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::enter_event_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Terminate(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::terminate::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Reset(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::reset::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::enter_continuous_time_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFMUState(
            c: $crate::ctypes::fmi3Instance,
            state: *mut $crate::ctypes::fmi3FMUState,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFMUState(
            c: $crate::ctypes::fmi3Instance,
            state: $crate::ctypes::fmi3FMUState,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeFMUState(
            c: $crate::ctypes::fmi3Instance,
            state: *mut $crate::ctypes::fmi3FMUState,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::free_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
            c: $crate::ctypes::fmi3Instance,
            state: $crate::ctypes::fmi3FMUState,
            size: *mut usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::serialized_fmu_state_size::<$model>(c, state, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializeFMUState(
            c: $crate::ctypes::fmi3Instance,
            state: $crate::ctypes::fmi3FMUState,
            buffer: *mut $crate::ctypes::fmi3Byte,
            size: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::serialize_fmu_state::<$model>(c, state, buffer, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(
            c: $crate::ctypes::fmi3Instance,
            buffer: *const $crate::ctypes::fmi3Byte,
            size: usize,
            state: *mut $crate::ctypes::fmi3FMUState,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::deserialize_fmu_state::<$model>(c, buffer, size, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
            c: $crate::ctypes::fmi3Instance,
            unknowns: *const $crate::ctypes::fmi3ValueReference,
            n_unknowns: usize,
            knowns: *const $crate::ctypes::fmi3ValueReference,
            n_knowns: usize,
            seed: *const $crate::ctypes::fmi3Float64,
            n_seed: usize,
            sensitivity: *mut $crate::ctypes::fmi3Float64,
            n_sensitivity: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::derivative::<$model>(
                    c,
                    false,
                    unknowns,
                    n_unknowns,
                    knowns,
                    n_knowns,
                    seed,
                    n_seed,
                    sensitivity,
                    n_sensitivity,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetAdjointDerivative(
            c: $crate::ctypes::fmi3Instance,
            unknowns: *const $crate::ctypes::fmi3ValueReference,
            n_unknowns: usize,
            knowns: *const $crate::ctypes::fmi3ValueReference,
            n_knowns: usize,
            seed: *const $crate::ctypes::fmi3Float64,
            n_seed: usize,
            sensitivity: *mut $crate::ctypes::fmi3Float64,
            n_sensitivity: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::derivative::<$model>(
                    c,
                    true,
                    unknowns,
                    n_unknowns,
                    knowns,
                    n_knowns,
                    seed,
                    n_seed,
                    sensitivity,
                    n_sensitivity,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
            c: $crate::ctypes::fmi3Instance,
            need_update: *mut $crate::ctypes::fmi3Boolean,
            terminate: *mut $crate::ctypes::fmi3Boolean,
            nominals_changed: *mut $crate::ctypes::fmi3Boolean,
            values_changed: *mut $crate::ctypes::fmi3Boolean,
            next_defined: *mut $crate::ctypes::fmi3Boolean,
            next_time: *mut $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::update_discrete_states::<$model>(
                    c,
                    need_update,
                    terminate,
                    nominals_changed,
                    values_changed,
                    next_defined,
                    next_time,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
            c: $crate::ctypes::fmi3Instance,
            no_set_prior: $crate::ctypes::fmi3Boolean,
            enter_event_mode: *mut $crate::ctypes::fmi3Boolean,
            terminate: *mut $crate::ctypes::fmi3Boolean,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::completed_integrator_step::<$model>(
                    c,
                    no_set_prior,
                    enter_event_mode,
                    terminate,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetTime(
            c: $crate::ctypes::fmi3Instance,
            time: $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_time::<$model>(c, time) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetContinuousStates(
            c: $crate::ctypes::fmi3Instance,
            x: *const $crate::ctypes::fmi3Float64,
            n: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_continuous_states::<$model>(c, x, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
            c: $crate::ctypes::fmi3Instance,
            derivatives: *mut $crate::ctypes::fmi3Float64,
            n: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_continuous_state_derivatives::<$model>(c, derivatives, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetEventIndicators(
            c: $crate::ctypes::fmi3Instance,
            z: *mut $crate::ctypes::fmi3Float64,
            n: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_event_indicators::<$model>(c, z, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStates(
            c: $crate::ctypes::fmi3Instance,
            x: *mut $crate::ctypes::fmi3Float64,
            n: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_continuous_states::<$model>(c, x, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
            c: $crate::ctypes::fmi3Instance,
            nominals: *mut $crate::ctypes::fmi3Float64,
            n: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_nominals_of_continuous_states::<$model>(c, nominals, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
            c: $crate::ctypes::fmi3Instance,
            n: *mut usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_number_of_event_indicators::<$model>(c, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
            c: $crate::ctypes::fmi3Instance,
            n: *mut usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_number_of_continuous_states::<$model>(c, n) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DoStep(
            c: $crate::ctypes::fmi3Instance,
            t: $crate::ctypes::fmi3Float64,
            h: $crate::ctypes::fmi3Float64,
            no_set_prior: $crate::ctypes::fmi3Boolean,
            event_needed: *mut $crate::ctypes::fmi3Boolean,
            terminate: *mut $crate::ctypes::fmi3Boolean,
            early_return: *mut $crate::ctypes::fmi3Boolean,
            last_time: *mut $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::do_step::<$model>(
                    c,
                    t,
                    h,
                    no_set_prior,
                    event_needed,
                    terminate,
                    early_return,
                    last_time,
                )
            }
        }
    };
}
