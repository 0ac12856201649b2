//! FMI 2.0 Co-Simulation export, written once for every jointdf FMU.
//!
//! A model implements the safe [`Model`] trait: a variable table (the single source of
//! truth of its interface), metadata, `initialize` and `do_step`. [`export_fmu!`] turns
//! it into the `fmi2*` C functions of a shared library. In between:
//! - [`instance`]: the FMI 2.0 Co-Simulation state machine and get/set dispatch (safe);
//! - [`state`]: the versioned, checksummed serialized FMU state (safe);
//! - [`description`]: `modelDescription.xml`, GUID and HTML documentation (safe);
//! - [`parameters`]: parameters set by name with the checks of the C calls (safe);
//! - [`abi`]: the C ABI, the only `unsafe` code of the project, with `catch_unwind`
//!   on every entry point and logging through the importer's callback.
#![deny(unsafe_code)]

pub mod abi;
pub mod ctypes;
pub mod description;
pub mod instance;
pub mod model;
pub mod parameters;
pub mod state;

pub use model::*;
pub use parameters::{
    ParamValue, ParameterError, ParameterErrorKind, ParameterInfo, retune, with_parameters,
};

include!("macro.rs");
