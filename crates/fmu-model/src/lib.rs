//! The model layer of jointdf's FMUs, the same for every FMI version.
//!
//! A model implements the safe [`Model`] trait: a variable table (the single source of
//! truth of its interface: get/set dispatch, the modelDescription of each FMI version,
//! its GUID or instantiation token), metadata, `initialize`, `do_step` and, for Model
//! Exchange, states, derivatives and events. The export layers (`fmi2-export`, one per
//! FMI version) put the C ABI, the version's state machine and its XML around it; what
//! they share is here:
//! - [`model`]: the trait and the variable table's types;
//! - [`layout`]: the continuous-state vector the table declares;
//! - [`values`]: setting variables with the checks of every set function, all or nothing;
//! - [`parameters`]: parameters set by name with those checks (`jointdf sweep`, tests);
//! - [`sensitivity`]: derivatives with respect to a parameter, by finite differences;
//! - [`state`]: the versioned, checksummed byte format of a serialized FMU state;
//! - [`status`]: the status of a call and the error of a refused one;
//! - [`step`]: the checks of a Co-Simulation step's arguments;
//! - [`units`]: the SI base units of the units the tables use, the XML form of a Real.
#![forbid(unsafe_code)]

pub mod layout;
pub mod model;
pub mod parameters;
pub mod sensitivity;
pub mod state;
pub mod status;
pub mod step;
pub mod units;
pub mod values;

pub use model::*;
pub use parameters::{
    ParamValue, ParameterError, ParameterErrorKind, ParameterInfo, retune, with_parameters,
};
