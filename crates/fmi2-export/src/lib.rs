//! FMI 2.0 export (Co-Simulation and Model Exchange), written once for every jointdf FMU.
//!
//! A model implements the safe, version-neutral [`Model`] trait of `fmu-model` (re-exported
//! here with the rest of that crate). [`export_fmu!`] turns it into the `fmi2*` C
//! functions of a shared library. In between, what is FMI 2.0's:
//! - [`instance`]: the FMI 2.0 Co-Simulation state machine and get/set dispatch (safe);
//! - [`state`]: the versioned, checksummed serialized FMU state (safe);
//! - [`description`]: `modelDescription.xml`, GUID and HTML documentation (safe);
//! - [`abi`]: the C ABI, the only `unsafe` code of the project, with `catch_unwind`
//!   on every entry point and logging through the importer's callback.
#![deny(unsafe_code)]

pub mod abi;
pub mod ctypes;
pub mod description;
pub mod instance;
pub mod state;

pub use fmu_model::model::*;
pub use fmu_model::parameters::{
    ParamValue, ParameterError, ParameterErrorKind, ParameterInfo, retune, with_parameters,
};
pub use fmu_model::{layout, model, parameters, values};

include!("macro.rs");
