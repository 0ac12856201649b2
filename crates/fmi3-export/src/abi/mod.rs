//! The C ABI: one generic function per FMI 3.0 entry point; the
//! [`export_fmu3!`](crate::export_fmu3) macro gives each its `fmi3*` symbol for one
//! model. The crate's only `unsafe` code. Every function
//! - checks its pointers (null instance, null arrays with a non-zero length, an instance
//!   or FMU state that is not one of ours) before touching them,
//! - runs the call inside `catch_unwind`: a panic becomes fmi3Error plus a log message
//!   and leaves the instance in the error state, it never unwinds into the importer,
//! - converts to and from C types, and leaves all logic to [`Instance`], which is safe.
//!
//! By concern: `call` the wrapper of every entry point, `lifecycle` instantiation,
//! initialization and logging, `values` get and set, `fmu_state` saved and serialized
//! states, `cosim` stepping, `model_exchange` the Model Exchange calls and the
//! derivatives, `unsupported` what this FMU does not offer (other variable types,
//! clocks, configuration mode, Scheduled Execution).
#![allow(unsafe_code)]
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::ctypes::*;
use crate::instance::{Instance, Snapshot};
use fmu_model::model::Model;

mod call;
mod cosim;
mod fmu_state;
mod lifecycle;
mod model_exchange;
mod unsupported;
mod values;

pub use cosim::*;
pub use fmu_state::*;
pub use lifecycle::*;
pub use model_exchange::*;
pub use unsupported::*;
pub use values::*;

const INSTANCE_MAGIC: u64 = 0x4a44_4649_4e53_5433; // "JDFINST3"
const STATE_MAGIC: u64 = 0x4a44_4653_5441_5433; // "JDFSTAT3"
const DEAD: u64 = 0xdead_dead_dead_dead;

/// What `fmi3Instance` points to.
#[repr(C)]
pub struct Component<M: Model> {
    magic: u64,
    logger: fmi3LogMessageCallback,
    environment: fmi3InstanceEnvironment,
    token: String,
    inst: Instance<M>,
}

/// Common prefix of every saved state, read before the model-specific part.
#[repr(C)]
struct StateHeader {
    magic: u64,
    model_identifier: &'static str,
}

/// What `fmi3FMUState` points to.
#[repr(C)]
pub struct SavedState<M: Model> {
    header: StateHeader,
    snapshot: Snapshot<M>,
    /// The serialized form, computed by fmi3SerializedFMUStateSize and reused.
    bytes: Option<Vec<u8>>,
}
