//! FMI 3.0 export (Co-Simulation and Model Exchange), beside `fmi2-export`, on the same
//! model layer (`fmu-model`): one variable table and one model serve both versions.
//!
//! [`export_fmu3!`] turns a [`Model`](fmu_model::Model) into the `fmi3*` C functions of
//! a shared library. In between, what is FMI 3.0's:
//! - [`instance`]: the FMI 3.0 state machine (Co-Simulation without event mode, Model
//!   Exchange) and get/set dispatch, in safe Rust, on `fmu_model::values`;
//! - [`description`]: the FMI 3.0 `modelDescription.xml` and its instantiation token;
//! - [`abi`]: the C ABI, with `catch_unwind` on every entry point and logging through
//!   the importer's callback (the crate's only `unsafe` code).
#![deny(unsafe_code)]

pub mod abi;
pub mod ctypes;
pub mod description;
pub mod instance;

pub use fmu_model;

include!("macro.rs");
include!("macro_values.rs");
include!("macro_unsupported.rs");
