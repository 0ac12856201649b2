//! What this FMU does not offer, refused with fmi3Error and a message (a get or set of a
//! type with no value references is fmi3OK: there is nothing to do): the variable types
//! the tables do not use, clocks and their intervals and shifts, configuration mode
//! (no structural parameters), fmi3EvaluateDiscreteStates, fmi3EnterStepMode (no
//! Co-Simulation event mode), output derivatives (maxOutputDerivativeOrder 0),
//! per-element dependencies, Scheduled Execution's fmi3ActivateModelPartition.

use super::call::{call, slice, unsupported};
use super::values::check_counts;
use crate::ctypes::*;
use crate::instance::Status;
use fmu_model::model::Model;

/// fmi3Get<ty> / fmi3Set<ty> of a type no variable has (`get`: a getter).
pub unsafe fn no_such_type<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    ty: &'static str,
    get: bool,
    vr: *const fmi3ValueReference,
    nvr: usize,
    nvalues: Option<usize>,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |comp| {
            if let Some(n) = nvalues {
                check_counts(function, nvr, n)?;
            }
            let vrs = slice(vr, nvr, "valueReferences", function)?;
            comp.inst.no_variables_of(function, ty, vrs, get)?;
            Ok(Status::Ok)
        })
    }
}

/// A function this FMU does not provide: fmi3Error, `why` logged.
pub unsafe fn not_provided<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    why: &'static str,
) -> fmi3Status {
    unsafe { call::<M>(c, function, |_| Err(unsupported(function, why))) }
}

pub const NO_CLOCKS: &str = "it has no clocks";
pub const NO_STRUCTURAL: &str = "it has no structural parameters (no configuration mode)";
pub const NO_EVALUATE: &str = "providesEvaluateDiscreteStates is false";
pub const NO_STEP_EVENTS: &str = "it has no event mode in Co-Simulation (hasEventMode is false): step mode is entered \
     by fmi3ExitInitializationMode";
pub const NO_OUTPUT_DERIVATIVES: &str = "maxOutputDerivativeOrder is 0";
pub const NO_DEPENDENCIES: &str = "providesPerElementDependencies is false (the \
     dependencies are those of the modelDescription's ModelStructure)";
pub const NO_SCHEDULED: &str = "it provides Model Exchange and Co-Simulation only";
