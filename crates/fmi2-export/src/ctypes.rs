//! The C types of the FMI 2.0 API (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`).
//!
//! [`own`] defines them here, so that the shipped FMUs carry no import-side code. With
//! the `abi-check` feature (on in this crate's tests) the ABI layer is compiled against
//! the bindgen translation of the official headers (`fmi-sys`) instead, and the tests
//! assert that every exported function has the exact type of the header's `fmi2…TYPE`
//! typedef and that [`own`] matches the headers type for type and field for field.
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

/// The project's own definitions, identical in layout to the official headers.
pub mod own {
    use std::ffi::{c_char, c_int, c_uint, c_void};

    pub type fmi2Component = *mut c_void;
    pub type fmi2ComponentEnvironment = *mut c_void;
    pub type fmi2FMUstate = *mut c_void;
    pub type fmi2ValueReference = c_uint;
    pub type fmi2Real = f64;
    pub type fmi2Integer = c_int;
    pub type fmi2Boolean = c_int;
    pub type fmi2Char = c_char;
    pub type fmi2String = *const fmi2Char;
    pub type fmi2Byte = c_char;
    pub type fmi2Status = c_uint;
    pub type fmi2Type = c_uint;
    pub type fmi2StatusKind = c_uint;

    pub const fmi2Status_fmi2OK: fmi2Status = 0;
    pub const fmi2Status_fmi2Warning: fmi2Status = 1;
    pub const fmi2Status_fmi2Discard: fmi2Status = 2;
    pub const fmi2Status_fmi2Error: fmi2Status = 3;
    pub const fmi2Status_fmi2Fatal: fmi2Status = 4;
    pub const fmi2Type_fmi2ModelExchange: fmi2Type = 0;
    pub const fmi2Type_fmi2CoSimulation: fmi2Type = 1;
    pub const fmi2StatusKind_fmi2LastSuccessfulTime: fmi2StatusKind = 2;
    pub const fmi2StatusKind_fmi2Terminated: fmi2StatusKind = 3;

    pub type fmi2CallbackLogger = Option<
        unsafe extern "C" fn(
            componentEnvironment: fmi2ComponentEnvironment,
            instanceName: fmi2String,
            status: fmi2Status,
            category: fmi2String,
            message: fmi2String,
            ...
        ),
    >;
    pub type fmi2CallbackAllocateMemory =
        Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
    pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
    pub type fmi2StepFinished = Option<
        unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status),
    >;

    #[repr(C)]
    #[derive(Debug, Copy, Clone)]
    pub struct fmi2CallbackFunctions {
        pub logger: fmi2CallbackLogger,
        pub allocateMemory: fmi2CallbackAllocateMemory,
        pub freeMemory: fmi2CallbackFreeMemory,
        pub stepFinished: fmi2StepFinished,
        pub componentEnvironment: fmi2ComponentEnvironment,
    }

    #[repr(C)]
    #[derive(Debug, Copy, Clone)]
    pub struct fmi2EventInfo {
        pub newDiscreteStatesNeeded: fmi2Boolean,
        pub terminateSimulation: fmi2Boolean,
        pub nominalsOfContinuousStatesChanged: fmi2Boolean,
        pub valuesOfContinuousStatesChanged: fmi2Boolean,
        pub nextEventTimeDefined: fmi2Boolean,
        pub nextEventTime: fmi2Real,
    }
}

#[cfg(not(feature = "abi-check"))]
pub use own::*;

#[cfg(feature = "abi-check")]
pub use fmi_sys::fmi2::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component,
    fmi2ComponentEnvironment, fmi2EventInfo, fmi2FMUstate, fmi2Integer, fmi2Real, fmi2Status,
    fmi2Status_fmi2Discard, fmi2Status_fmi2Error, fmi2Status_fmi2Fatal, fmi2Status_fmi2OK,
    fmi2Status_fmi2Warning, fmi2StatusKind, fmi2StatusKind_fmi2LastSuccessfulTime,
    fmi2StatusKind_fmi2Terminated, fmi2String, fmi2Type, fmi2Type_fmi2CoSimulation,
    fmi2Type_fmi2ModelExchange, fmi2ValueReference,
};
