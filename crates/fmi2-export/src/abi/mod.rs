//! The C ABI: one generic function per FMI 2.0 entry point (common, Co-Simulation and
//! Model Exchange). The
//! [`export_fmu!`](crate::export_fmu) macro gives each its `fmi2*` symbol for one model.
//!
//! This is the only module of the project with `unsafe` code. Every function
//! - checks its pointers (null component, null arrays with a non-zero length, a
//!   component or FMU state that is not one of ours) before touching them,
//! - runs the call inside `catch_unwind`: a panic becomes fmi2Error plus a log message
//!   and leaves the instance in the error state, it never unwinds into the importer,
//! - converts to and from C types, and leaves all logic to [`Instance`], which is safe.
//!
//! By concern: `call` the wrapper of every entry point (component and pointer checks,
//! `catch_unwind`, logging), `lifecycle` instantiation, initialization and logging
//! setup, `values` get and set, `fmu_state` saved and serialized states, `cosim`
//! stepping, status and the unsupported derivatives, `model_exchange` the Model Exchange
//! calls and directional derivatives. The `allow(unsafe_code)` below is
//! the crate's only one and covers this module tree.
#![allow(unsafe_code)]
#![allow(clippy::missing_safety_doc)]

use std::ffi::CString;

use crate::ctypes::*;
use crate::instance::{Instance, Snapshot};
use crate::model::Model;

mod call;
mod cosim;
mod fmu_state;
mod lifecycle;
mod model_exchange;
mod values;

pub use cosim::*;
pub use fmu_state::*;
pub use lifecycle::*;
pub use model_exchange::*;
pub use values::*;

const INSTANCE_MAGIC: u64 = 0x4a44_4649_4e53_5432; // "JDFINST2"
const STATE_MAGIC: u64 = 0x4a44_4653_5441_5432; // "JDFSTAT2"
const DEAD: u64 = 0xdead_dead_dead_dead;

/// What `fmi2Component` points to.
#[repr(C)]
pub struct Component<M: Model> {
    magic: u64,
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    name: CString,
    guid: String,
    strings: Vec<CString>,
    inst: Instance<M>,
}

/// Common prefix of every saved state, read before the model-specific part.
#[repr(C)]
struct StateHeader {
    magic: u64,
    model_identifier: &'static str,
}

/// What `fmi2FMUstate` points to.
#[repr(C)]
pub struct SavedState<M: Model> {
    header: StateHeader,
    snapshot: Snapshot<M>,
    /// The serialized form, computed by fmi2SerializedFMUstateSize and reused.
    bytes: Option<Vec<u8>>,
}
