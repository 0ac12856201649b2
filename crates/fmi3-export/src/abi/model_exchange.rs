//! The Model Exchange calls (and the directional and adjoint derivatives, both
//! interfaces): the pointers checked, the work in [`Instance`](crate::instance::Instance).

use super::call::{call, non_null, out, slice, slice_mut};
use crate::ctypes::*;
use crate::instance::{FmiResult, Status};
use fmu_model::model::Model;

pub unsafe extern "C" fn enter_continuous_time_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3EnterContinuousTimeMode", |comp| {
            comp.inst.enter_continuous_time_mode().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        call::<M>(c, F, |comp| {
            non_null(
                F,
                &[
                    (
                        discrete_states_need_update as *const (),
                        "discreteStatesNeedUpdate",
                    ),
                    (terminate_simulation as *const (), "terminateSimulation"),
                    (
                        nominals_changed as *const (),
                        "nominalsOfContinuousStatesChanged",
                    ),
                    (
                        values_changed as *const (),
                        "valuesOfContinuousStatesChanged",
                    ),
                    (next_event_time_defined as *const (), "nextEventTimeDefined"),
                    (next_event_time as *const (), "nextEventTime"),
                ],
            )?;
            let u = comp.inst.update_discrete_states()?;
            out(
                discrete_states_need_update,
                u.again,
                "discreteStatesNeedUpdate",
                F,
            )?;
            out(terminate_simulation, u.terminate, "terminateSimulation", F)?;
            out(
                nominals_changed,
                u.nominals_changed,
                "nominalsOfContinuousStatesChanged",
                F,
            )?;
            out(
                values_changed,
                u.states_changed,
                "valuesOfContinuousStatesChanged",
                F,
            )?;
            out(
                next_event_time_defined,
                u.next_time_event.is_some(),
                "nextEventTimeDefined",
                F,
            )?;
            out(
                next_event_time,
                u.next_time_event.unwrap_or(0.0),
                "nextEventTime",
                F,
            )?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    _no_set_fmu_state_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    const F: &str = "fmi3CompletedIntegratorStep";
    unsafe {
        call::<M>(c, F, |comp| {
            non_null(
                F,
                &[
                    (enter_event_mode as *const (), "enterEventMode"),
                    (terminate_simulation as *const (), "terminateSimulation"),
                ],
            )?;
            let (enter, terminate) = comp.inst.completed_integrator_step()?;
            out(enter_event_mode, enter, "enterEventMode", F)?;
            out(terminate_simulation, terminate, "terminateSimulation", F)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn set_time<M: Model>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3SetTime", |comp| {
            comp.inst.set_time(time).map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn set_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetContinuousStates";
    unsafe {
        call::<M>(c, F, |comp| {
            let x = slice(x, n, "continuousStates", F)?;
            comp.inst.set_continuous_states(x).map(|()| Status::Ok)
        })
    }
}

/// The body of the calls that fill one array of the model's.
unsafe fn fill<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    p: *mut fmi3Float64,
    n: usize,
    what: &'static str,
    f: impl FnOnce(&mut crate::instance::Instance<M>, &mut [f64]) -> FmiResult<()>,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |comp| {
            let x = slice_mut(p, n, what, function)?;
            f(&mut comp.inst, x).map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_continuous_state_derivatives<M: Model>(
    c: fmi3Instance,
    dx: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetContinuousStateDerivatives";
    unsafe { fill::<M>(c, F, dx, n, "derivatives", |i, x| i.get_derivatives(x)) }
}

pub unsafe extern "C" fn get_event_indicators<M: Model>(
    c: fmi3Instance,
    z: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetEventIndicators";
    unsafe {
        fill::<M>(c, F, z, n, "eventIndicators", |i, x| {
            i.get_event_indicators(x)
        })
    }
}

pub unsafe extern "C" fn get_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetContinuousStates";
    unsafe {
        fill::<M>(c, F, x, n, "continuousStates", |i, x| {
            i.get_continuous_states(x)
        })
    }
}

pub unsafe extern "C" fn get_nominals_of_continuous_states<M: Model>(
    c: fmi3Instance,
    nominals: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNominalsOfContinuousStates";
    unsafe { fill::<M>(c, F, nominals, n, "nominals", |i, x| i.get_nominals(x)) }
}

pub unsafe extern "C" fn get_number_of_event_indicators<M: Model>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfEventIndicators";
    unsafe {
        call::<M>(c, F, |comp| {
            let (_, nz) = comp.inst.counts(F)?;
            out(n, nz, "nEventIndicators", F).map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_number_of_continuous_states<M: Model>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfContinuousStates";
    unsafe {
        call::<M>(c, F, |comp| {
            let (nx, _) = comp.inst.counts(F)?;
            out(n, nx, "nContinuousStates", F).map(|()| Status::Ok)
        })
    }
}

/// fmi3GetDirectionalDerivative (`adjoint` false) and fmi3GetAdjointDerivative.
pub unsafe fn derivative<M: Model>(
    c: fmi3Instance,
    adjoint: bool,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let f = if adjoint {
        "fmi3GetAdjointDerivative"
    } else {
        "fmi3GetDirectionalDerivative"
    };
    unsafe {
        call::<M>(c, f, |comp| {
            let u = slice(unknowns, n_unknowns, "unknowns", f)?;
            let k = slice(knowns, n_knowns, "knowns", f)?;
            let s = slice(seed, n_seed, "seed", f)?;
            let out = slice_mut(sensitivity, n_sensitivity, "sensitivity", f)?;
            if adjoint {
                comp.inst.adjoint_derivative(u, k, s, out)?;
            } else {
                comp.inst.directional_derivative(u, k, s, out)?;
            }
            Ok(Status::Ok)
        })
    }
}
