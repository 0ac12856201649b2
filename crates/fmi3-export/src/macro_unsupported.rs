/// Part of [`export_fmu3!`]: the functions this FMU does not offer (clocks,
/// configuration mode, per-element dependencies, output derivatives, step mode's event
/// mode, Scheduled Execution), each fmi3Error with a message (a NULL instance for
/// fmi3InstantiateScheduledExecution).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu3_unsupported {
    ($model:ty) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            name: $crate::ctypes::fmi3String,
            token: $crate::ctypes::fmi3String,
            resources: $crate::ctypes::fmi3String,
            visible: $crate::ctypes::fmi3Boolean,
            logging_on: $crate::ctypes::fmi3Boolean,
            env: $crate::ctypes::fmi3InstanceEnvironment,
            logger: $crate::ctypes::fmi3LogMessageCallback,
            clock_update: $crate::ctypes::fmi3ClockUpdateCallback,
            lock: $crate::ctypes::fmi3LockPreemptionCallback,
            unlock: $crate::ctypes::fmi3UnlockPreemptionCallback,
        ) -> $crate::ctypes::fmi3Instance {
            unsafe {
                $crate::abi::instantiate_scheduled_execution::<$model>(
                    name,
                    token,
                    resources,
                    visible,
                    logging_on,
                    env,
                    logger,
                    clock_update,
                    lock,
                    unlock,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
            c: $crate::ctypes::fmi3Instance,
            vr: $crate::ctypes::fmi3ValueReference,
            n: *mut usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetNumberOfVariableDependencies",
                    $crate::abi::NO_DEPENDENCIES,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetVariableDependencies(
            c: $crate::ctypes::fmi3Instance,
            dependent: $crate::ctypes::fmi3ValueReference,
            element_indices_of_dependent: *mut usize,
            independents: *mut $crate::ctypes::fmi3ValueReference,
            element_indices_of_independents: *mut usize,
            kinds: *mut $crate::ctypes::fmi3DependencyKind,
            n: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetVariableDependencies",
                    $crate::abi::NO_DEPENDENCIES,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterConfigurationMode(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3EnterConfigurationMode",
                    $crate::abi::NO_STRUCTURAL,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitConfigurationMode(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3ExitConfigurationMode",
                    $crate::abi::NO_STRUCTURAL,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalDecimal(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            intervals: *mut $crate::ctypes::fmi3Float64,
            qualifiers: *mut $crate::ctypes::fmi3IntervalQualifier,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetIntervalDecimal",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalFraction(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            counters: *mut $crate::ctypes::fmi3UInt64,
            resolutions: *mut $crate::ctypes::fmi3UInt64,
            qualifiers: *mut $crate::ctypes::fmi3IntervalQualifier,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetIntervalFraction",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftDecimal(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            shifts: *mut $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetShiftDecimal",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftFraction(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            counters: *mut $crate::ctypes::fmi3UInt64,
            resolutions: *mut $crate::ctypes::fmi3UInt64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetShiftFraction",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetIntervalDecimal(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            intervals: *const $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3SetIntervalDecimal",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetIntervalFraction(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            counters: *const $crate::ctypes::fmi3UInt64,
            resolutions: *const $crate::ctypes::fmi3UInt64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3SetIntervalFraction",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetShiftDecimal(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            shifts: *const $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3SetShiftDecimal",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetShiftFraction(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            counters: *const $crate::ctypes::fmi3UInt64,
            resolutions: *const $crate::ctypes::fmi3UInt64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3SetShiftFraction",
                    $crate::abi::NO_CLOCKS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3EvaluateDiscreteStates",
                    $crate::abi::NO_EVALUATE,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterStepMode(
            c: $crate::ctypes::fmi3Instance,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3EnterStepMode",
                    $crate::abi::NO_STEP_EVENTS,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetOutputDerivatives(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            orders: *const $crate::ctypes::fmi3Int32,
            values: *mut $crate::ctypes::fmi3Float64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3GetOutputDerivatives",
                    $crate::abi::NO_OUTPUT_DERIVATIVES,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ActivateModelPartition(
            c: $crate::ctypes::fmi3Instance,
            clock: $crate::ctypes::fmi3ValueReference,
            time: $crate::ctypes::fmi3Float64,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::not_provided::<$model>(
                    c,
                    "fmi3ActivateModelPartition",
                    $crate::abi::NO_SCHEDULED,
                )
            }
        }
    };
}
