//! Model Exchange (FMI 2.0 sec. 3.2): the modes, time and states, derivatives, event
//! indicators, nominals and the event update; and fmi2GetDirectionalDerivative, which
//! both interfaces share. Pointers checked, the logic in [`crate::instance`].

use super::Component;
use super::call::{call, slice, slice_mut};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Status};
use crate::model::Model;

pub unsafe extern "C" fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2EnterEventMode", |comp| {
            comp.inst.enter_event_mode().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2EnterContinuousTimeMode", |comp| {
            comp.inst.enter_continuous_time_mode().map(|()| Status::Ok)
        })
    }
}

/// Writes `value` through `p`, a pointer the importer passes for a result.
unsafe fn write<T>(p: *mut T, value: T, what: &str, function: &str) -> FmiResult<()> {
    if p.is_null() {
        return Err(FmiError::error(format!("{function}: {what} is NULL")));
    }
    // SAFETY: a non-null pointer to a T the importer owns (FMI 2.0 calling convention).
    unsafe { p.write(value) };
    Ok(())
}

pub unsafe extern "C" fn new_discrete_states<M: Model>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    unsafe {
        call::<M>(c, F, |comp| {
            if event_info.is_null() {
                return Err(FmiError::error(format!("{F}: fmi2eventInfo is NULL")));
            }
            let u = comp.inst.new_discrete_states()?;
            let info = fmi2EventInfo {
                newDiscreteStatesNeeded: u.again.into(),
                terminateSimulation: u.terminate.into(),
                nominalsOfContinuousStatesChanged: u.nominals_changed.into(),
                valuesOfContinuousStatesChanged: u.states_changed.into(),
                nextEventTimeDefined: u.next_time_event.is_some().into(),
                nextEventTime: u.next_time_event.unwrap_or(0.0),
            };
            write(event_info, info, "fmi2eventInfo", F)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    unsafe {
        call::<M>(c, F, |comp| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return Err(FmiError::error(format!(
                    "{F}: enterEventMode or terminateSimulation is NULL"
                )));
            }
            let (enter, terminate) = comp.inst.completed_integrator_step()?;
            write(enter_event_mode, enter.into(), "enterEventMode", F)?;
            write(
                terminate_simulation,
                terminate.into(),
                "terminateSimulation",
                F,
            )?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SetTime", |comp| {
            comp.inst.set_time(time).map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    const F: &str = "fmi2SetContinuousStates";
    unsafe {
        call::<M>(c, F, |comp| {
            let x = slice(x, nx, "x", F)?;
            comp.inst.set_continuous_states(x).map(|()| Status::Ok)
        })
    }
}

/// The body of the four calls that fill one array of reals of length `n`.
#[inline(always)]
unsafe fn fill<M: Model>(
    c: fmi2Component,
    function: &'static str,
    what: &'static str,
    p: *mut fmi2Real,
    n: usize,
    get: impl FnOnce(&mut Component<M>, &mut [f64]) -> FmiResult<()>,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |comp| {
            let out = slice_mut(p, n, what, function)?;
            get(comp, out).map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_derivatives<M: Model>(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        fill::<M>(
            c,
            "fmi2GetDerivatives",
            "derivatives",
            derivatives,
            nx,
            |comp, dx| comp.inst.get_derivatives(dx),
        )
    }
}

pub unsafe extern "C" fn get_event_indicators<M: Model>(
    c: fmi2Component,
    event_indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe {
        fill::<M>(
            c,
            "fmi2GetEventIndicators",
            "eventIndicators",
            event_indicators,
            ni,
            |comp, z| comp.inst.get_event_indicators(z),
        )
    }
}

pub unsafe extern "C" fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        fill::<M>(c, "fmi2GetContinuousStates", "x", x, nx, |comp, x| {
            comp.inst.get_continuous_states(x)
        })
    }
}

pub unsafe extern "C" fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        fill::<M>(
            c,
            "fmi2GetNominalsOfContinuousStates",
            "x_nominal",
            x_nominal,
            nx,
            |comp, n| comp.inst.get_nominals(n),
        )
    }
}

pub unsafe extern "C" fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    vr_unknown: *const fmi2ValueReference,
    n_unknown: usize,
    vr_known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        call::<M>(c, F, |comp| {
            let unknowns = slice(vr_unknown, n_unknown, "vUnknown_ref", F)?;
            let knowns = slice(vr_known, n_known, "vKnown_ref", F)?;
            let seed = slice(dv_known, n_known, "dvKnown", F)?;
            let out = slice_mut(dv_unknown, n_unknown, "dvUnknown", F)?;
            comp.inst
                .directional_derivative(unknowns, knowns, seed, out)
                .map(|()| Status::Ok)
        })
    }
}
