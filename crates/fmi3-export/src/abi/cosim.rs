//! fmi3DoStep: no event mode, no early return (eventHandlingNeeded, terminateSimulation
//! and earlyReturn are always false), lastSuccessfulTime the time reached.

use super::call::{call, non_null, out};
use crate::ctypes::*;
use fmu_model::model::Model;

pub unsafe extern "C" fn do_step<M: Model>(
    c: fmi3Instance,
    current: fmi3Float64,
    step: fmi3Float64,
    _no_set_fmu_state_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    unsafe {
        call::<M>(c, F, |comp| {
            non_null(
                F,
                &[
                    (event_handling_needed as *const (), "eventHandlingNeeded"),
                    (terminate_simulation as *const (), "terminateSimulation"),
                    (early_return as *const (), "earlyReturn"),
                    (last_successful_time as *const (), "lastSuccessfulTime"),
                ],
            )?;
            let (status, reached) = comp.inst.do_step(current, step)?;
            out(event_handling_needed, false, "eventHandlingNeeded", F)?;
            out(terminate_simulation, false, "terminateSimulation", F)?;
            out(early_return, false, "earlyReturn", F)?;
            out(last_successful_time, reached, "lastSuccessfulTime", F)?;
            Ok(status)
        })
    }
}
