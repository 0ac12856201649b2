//! Co-Simulation: doStep, the status queries, and what this FMU does not support
//! (input/output derivatives, asynchronous steps). Each refuses a Model Exchange instance.

use super::call::{call, unsupported};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Instance, Interface, Status};
use crate::model::Model;

// Co-Simulation

pub unsafe extern "C" fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    unsafe {
        call::<M>(c, F, |comp| {
            comp.inst
                .require_cs(F, crate::instance::allowed::INPUT_DERIVATIVES)?;
            Err(unsupported(
                F,
                "canInterpolateInputs is false: inputs are held constant over a step",
            ))
        })
    }
}

pub unsafe extern "C" fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    unsafe {
        call::<M>(c, F, |comp| {
            comp.inst
                .require_cs(F, crate::instance::allowed::OUTPUT_DERIVATIVES)?;
            Err(unsupported(F, "maxOutputDerivativeOrder is 0"))
        })
    }
}

pub unsafe extern "C" fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2DoStep", |comp| {
            comp.inst
                .do_step(current_communication_point, communication_step_size)
        })
    }
}

pub unsafe extern "C" fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2CancelStep";
    unsafe {
        call::<M>(c, F, |comp| {
            comp.inst.require_interface(F, Interface::CoSimulation)?;
            Err(unsupported(
                F,
                "doStep is synchronous (canRunAsynchronuously is false)",
            ))
        })
    }
}

pub unsafe extern "C" fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    unsafe {
        call::<M>(c, F, |comp| {
            Err(comp.inst.unavailable_status(
                F,
                kind,
                "fmi2GetStatus answers only for asynchronous steps (canRunAsynchronuously is false)",
            ))
        })
    }
}

/// The body of fmi2GetRealStatus and fmi2GetBooleanStatus: the one status kind each can
/// give (`kind == given`, read by `read` into `value`); fmi2Discard for the others.
#[inline(always)]
unsafe fn status_value<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    kind: fmi2StatusKind,
    given: fmi2StatusKind,
    why: &'static str,
    value: *mut T,
    read: impl FnOnce(&Instance<M>) -> FmiResult<T>,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |comp| {
            if kind != given {
                return Err(comp.inst.unavailable_status(function, kind, why));
            }
            if value.is_null() {
                return Err(FmiError::error(format!("{function}: value is NULL")));
            }
            *value = read(&comp.inst)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        status_value::<M, _>(
            c,
            "fmi2GetRealStatus",
            kind,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            "the only Real status is fmi2LastSuccessfulTime",
            value,
            Instance::last_successful_time,
        )
    }
}

pub unsafe extern "C" fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    unsafe {
        call::<M>(c, F, |comp| {
            Err(comp
                .inst
                .unavailable_status(F, kind, "FMI 2.0 defines no Integer status"))
        })
    }
}

pub unsafe extern "C" fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        status_value::<M, _>(
            c,
            "fmi2GetBooleanStatus",
            kind,
            fmi2StatusKind_fmi2Terminated,
            "the only Boolean status is fmi2Terminated",
            value,
            |inst| inst.terminated_status().map(fmi2Boolean::from),
        )
    }
}

pub unsafe extern "C" fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    unsafe {
        call::<M>(c, F, |comp| {
            Err(comp.inst.unavailable_status(
                F,
                kind,
                "the only String status, fmi2PendingStatus, exists only for asynchronous steps",
            ))
        })
    }
}
