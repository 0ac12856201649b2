//! Pure physics of jointdf: the 2R arm with nonlinear joints, its controllers and the
//! integrator built for nonsmooth joints. No FFI, no I/O, deterministic.
//!
//! * [`ode`]: an embedded Dormand–Prince 5(4) stepper with dense output and event
//!   location, fixed-size state, no allocation per step.
//! * [`robot`]: the coupled 2R arm of docs/model.md sec. 1-2 with a rigid, friction, backlash
//!   or flexible joint each, as a hybrid system ([`Robot`]); the FMU `Robot2R` wraps it.
//! * `controllers`: the VSC and PID controllers of sec. 3.
//!
//! Nothing here panics on any input: bad parameters are [`ParamError`]s, failed
//! integrations [`AdvanceError`]s.
#![forbid(unsafe_code)]

pub mod controllers;
mod memo;
pub mod ode;
pub mod robot;

pub use robot::{
    AdvanceError, JointEvent, JointEventKind, JointMode, JointModel, JointParams, MeEventUpdate,
    MeJacobian, Outputs, ParamError, Robot, RobotParams, SolverParams,
};
