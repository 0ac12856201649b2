//! The subcommands of `jointdf`, one module each (`run(Args) -> Result<(), Failure>`).

pub mod df;
pub mod predict;
pub mod rattle;
pub mod simulate;
pub mod stick_slip;
pub mod study;
pub mod sweep;
