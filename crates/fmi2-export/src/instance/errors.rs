//! Why a call of [`Instance`](super::Instance) is refused: the messages the C layer logs
//! (for a refused set, from the reasons as data of `fmu_model::values`), built out of line (the calls that succeed carry none of it).

use crate::instance::FmiError;
use crate::model::{Kind, Model, Variable};

#[cold]
#[inline(never)]
pub(super) fn unknown_reference<M: Model>(function: &str, vr: u32) -> FmiError {
    FmiError::error(format!(
        "{function}: unknown value reference {vr} ({} has {} variables, 0..{})",
        M::info().model_identifier,
        M::variables().len(),
        M::variables().len().saturating_sub(1)
    ))
}

#[cold]
#[inline(never)]
pub(super) fn not_finite<M: Model>(function: &str, vrs: &[u32], out: &[f64]) -> FmiError {
    let i = out.iter().position(|x| !x.is_finite()).unwrap_or(0);
    FmiError::error(format!(
        "{function}: \"{}\" = {} is not finite: the equations overflow for the current \
         parameters and inputs",
        M::variables()[vrs[i] as usize].name,
        out[i]
    ))
}

#[cold]
#[inline(never)]
pub(super) fn wrong_type<M>(function: &str, vr: u32, var: &Variable<M>, kind: Kind) -> FmiError {
    FmiError::error(format!(
        "{function}: value reference {vr} is \"{}\", a {} variable, not {}",
        var.name,
        var.value.type_name(),
        kind.name()
    ))
}

pub(crate) use fmu_model::values::{Refusal, SetFailure};

/// The message fmi2Set* logs for a refusal of `var` (value reference `vr`).
#[cold]
#[inline(never)]
pub(super) fn refusal_error<M>(
    function: &str,
    vr: u32,
    var: &Variable<M>,
    refusal: &Refusal,
) -> FmiError {
    let name = var.name;
    match refusal {
        Refusal::WrongType { got, .. } => wrong_type(function, vr, var, *got),
        Refusal::NotSettable(causality) => FmiError::error(format!(
            "{function}: \"{name}\" is an {}: it cannot be set",
            causality.as_str()
        )),
        Refusal::FixedAfterInitialization => FmiError::error(format!(
            "{function}: \"{name}\" is a fixed parameter: it can only be set before \
             fmi2ExitInitializationMode"
        )),
        Refusal::ParameterInContinuousTimeMode => FmiError::error(format!(
            "{function}: \"{name}\" is a parameter: in continuous-time mode it cannot be set \
             (tunable parameters are set in event mode)"
        )),
        Refusal::NotFinite(x) => FmiError::error(format!(
            "{function}: \"{name}\" = {x} rejected: values must be finite"
        )),
        Refusal::OutOfRange { value, min, max } => FmiError::error(format!(
            "{function}: \"{name}\" = {value} is outside its range [{}, {}]",
            min.map_or("-inf".into(), |v| v.to_string()),
            max.map_or("inf".into(), |v| v.to_string())
        )),
    }
}
