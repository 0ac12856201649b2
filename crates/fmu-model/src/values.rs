//! Setting variables of a model through its table, with the checks every FMI version's
//! set functions make (type, causality, variability for the stage of the instance,
//! finiteness, declared range), all or nothing, a tuning the model rejects rolled back.
//! An export layer maps its state machine's state to a [`Stage`] and its C values to
//! [`Typed`], and turns a [`SetFailure`] into its own message.

use crate::model::{Causality, Kind, Model, Value, Variability, Variable};

/// A typed value to set.
#[derive(Clone, Debug, PartialEq)]
pub enum Typed {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Typed {
    /// The base type of the value.
    pub fn kind(&self) -> Kind {
        match self {
            Typed::Real(_) => Kind::Real,
            Typed::Integer(_) => Kind::Integer,
            Typed::Boolean(_) => Kind::Boolean,
            Typed::String(_) => Kind::String,
        }
    }
}

/// Where an instance is, as far as setting parameters goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Before initialization ends: every parameter and input may be set.
    Setup,
    /// Stepping (or in event mode): tunable parameters (then [`Model::retune`]) and inputs.
    Stepping,
    /// Model Exchange's continuous-time mode: inputs only.
    ContinuousTime,
}

/// Why a value may not be assigned to a variable now.
#[derive(Clone, Debug, PartialEq)]
pub enum Refusal {
    WrongType {
        expected: Kind,
        got: Kind,
    },
    /// An output or a local.
    NotSettable(Causality),
    FixedAfterInitialization,
    /// A parameter set in Model Exchange's continuous-time mode (tunable ones may be set
    /// in event mode only).
    ParameterInContinuousTimeMode,
    NotFinite(f64),
    OutOfRange {
        value: f64,
        min: Option<f64>,
        max: Option<f64>,
    },
}

/// Why [`try_set`] changed nothing; `index` is the position in the call's arrays.
#[derive(Clone, Debug, PartialEq)]
pub enum SetFailure {
    UnknownReference(usize),
    Refused {
        index: usize,
        refusal: Refusal,
    },
    /// The model's [`Model::retune`] refused the new tuning (its message).
    Rejected(String),
}

/// Whether `x` is finite and within the declared range of `var`.
pub fn admissible<M>(var: &Variable<M>, x: f64) -> bool {
    x.is_finite() && var.min.is_none_or(|min| x >= min) && var.max.is_none_or(|max| x <= max)
}

/// Checks that `value` may be assigned to `var` at `stage`; returns whether it is a
/// tunable parameter changed while stepping (the model must then accept it).
pub fn check_value<M>(var: &Variable<M>, value: &Typed, stage: Stage) -> Result<bool, Refusal> {
    if var.value.kind() != value.kind() {
        return Err(Refusal::WrongType {
            expected: var.value.kind(),
            got: value.kind(),
        });
    }
    let retune = match (var.causality, stage) {
        (Causality::Output | Causality::Local, _) => {
            return Err(Refusal::NotSettable(var.causality));
        }
        (Causality::Parameter, Stage::Stepping) if var.variability != Variability::Tunable => {
            return Err(Refusal::FixedAfterInitialization);
        }
        (Causality::Parameter, Stage::ContinuousTime) => {
            return Err(Refusal::ParameterInContinuousTimeMode);
        }
        (Causality::Parameter, Stage::Stepping) => true,
        _ => false,
    };
    let numeric = match value {
        Typed::Real(x) => Some(*x),
        Typed::Integer(i) => Some(f64::from(*i)),
        _ => None,
    };
    if let Some(x) = numeric {
        if !x.is_finite() {
            return Err(Refusal::NotFinite(x));
        }
        if !admissible(var, x) {
            return Err(Refusal::OutOfRange {
                value: x,
                min: var.min,
                max: var.max,
            });
        }
    }
    Ok(retune)
}

/// Sets variables of `model`: every reference and value is checked first; nothing is
/// changed unless all are valid and, for a tunable parameter changed while stepping,
/// the model accepts the new tuning. `typed` wraps one value; no allocation unless a
/// tunable parameter changes.
pub fn try_set<M: Model, T>(
    model: &mut M,
    stage: Stage,
    vrs: &[u32],
    values: &[T],
    typed: impl Fn(&T) -> Typed,
) -> Result<(), SetFailure> {
    let vars = M::variables();
    let mut retune = false;
    for (index, (&vr, value)) in vrs.iter().zip(values).enumerate() {
        let var = vars
            .get(vr as usize)
            .ok_or(SetFailure::UnknownReference(index))?;
        retune |= check_value(var, &typed(value), stage)
            .map_err(|refusal| SetFailure::Refused { index, refusal })?;
    }
    let old: Vec<Typed> = if retune {
        vrs.iter()
            .map(|&vr| current(&vars[vr as usize].value, model))
            .collect()
    } else {
        Vec::new()
    };
    for (&vr, value) in vrs.iter().zip(values) {
        assign(&vars[vr as usize].value, model, typed(value));
    }
    if retune && let Err(message) = model.retune() {
        for (&vr, value) in vrs.iter().zip(old) {
            assign(&vars[vr as usize].value, model, value);
        }
        return Err(SetFailure::Rejected(message));
    }
    Ok(())
}

/// The current value of a variable.
pub fn current<M>(value: &Value<M>, model: &M) -> Typed {
    match value {
        Value::Real(a) => Typed::Real((a.get)(model)),
        Value::Integer(a) => Typed::Integer((a.get)(model)),
        Value::Boolean(a) => Typed::Boolean((a.get)(model)),
        Value::String(a) => Typed::String((a.get)(model)),
    }
}

/// Applies a value already checked for type and settability.
fn assign<M>(value: &Value<M>, model: &mut M, v: Typed) {
    match (value, v) {
        (Value::Real(a), Typed::Real(x)) => a.set.map_or((), |set| set(model, x)),
        (Value::Integer(a), Typed::Integer(x)) => a.set.map_or((), |set| set(model, x)),
        (Value::Boolean(a), Typed::Boolean(x)) => a.set.map_or((), |set| set(model, x)),
        (Value::String(a), Typed::String(x)) => a.set.map_or((), |set| set(model, x)),
        _ => {}
    }
}

/// Checks that every settable variable of `model` holds a value it could be set to
/// (finite, in its declared range): what a state decoded from bytes must satisfy.
pub fn check_settable_values<M: Model>(model: &M) -> Result<(), String> {
    for var in M::variables().iter().filter(|v| v.value.settable()) {
        let x = match &var.value {
            Value::Real(a) => (a.get)(model),
            Value::Integer(a) => f64::from((a.get)(model)),
            _ => continue,
        };
        if !admissible(var, x) {
            return Err(format!(
                "\"{}\" = {x} is not a value it can be set to",
                var.name
            ));
        }
    }
    Ok(())
}
