//! Parameters set by name, safely, with exactly the checks an FMI importer meets.
//!
//! [`with_parameters`] builds a model as an importer would: a fresh model, each value
//! set through the same code as the export layers' set functions (fmi2SetReal/Integer/
//! Boolean/String) before initialization, then the work of the end of initialization
//! ([`Model::initialize`]). [`retune`] sets tunable parameters of an initialized model
//! through the same code while stepping (fixed parameters refused, then
//! [`Model::retune`]), all or nothing. Both run on [`crate::values::try_set`], the body
//! of every set function: there is no second copy of the checks. What differs from the C calls: values are named (an
//! unknown name gets the closest parameter names), only parameters may be set (an input
//! or an output is refused), and a Real parameter also accepts an Integer value
//! (`K = 10` in TOML or on a command line).
//!
//! [`list`] gives a model's parameters from its variable table, for help texts.

use std::fmt;

use crate::model::{Causality, Kind, Model, Value, Variability, Variable};
use crate::values::{Refusal, SetFailure, Stage, Typed, try_set};

/// A value given for a parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl ParamValue {
    /// The FMI base type of the value.
    pub fn kind(&self) -> Kind {
        match self {
            Self::Real(_) => Kind::Real,
            Self::Integer(_) => Kind::Integer,
            Self::Boolean(_) => Kind::Boolean,
            Self::String(_) => Kind::String,
        }
    }

    /// The value as set on a variable of type `kind`: an Integer for a Real becomes a
    /// Real; any other mismatch is left for the type check.
    fn typed(&self, kind: Kind) -> Typed {
        match (self, kind) {
            (Self::Integer(i), Kind::Real) => Typed::Real(f64::from(*i)),
            (Self::Real(x), _) => Typed::Real(*x),
            (Self::Integer(i), _) => Typed::Integer(*i),
            (Self::Boolean(b), _) => Typed::Boolean(*b),
            (Self::String(s), _) => Typed::String(s.clone()),
        }
    }
}

/// The current value of `value` in `model`.
fn current<M>(value: &Value<M>, model: &M) -> ParamValue {
    match value {
        Value::Real(a) => ParamValue::Real((a.get)(model)),
        Value::Integer(a) => ParamValue::Integer((a.get)(model)),
        Value::Boolean(a) => ParamValue::Boolean((a.get)(model)),
        Value::String(a) => ParamValue::String((a.get)(model)),
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Real(x) => write!(f, "{x}"),
            Self::Integer(i) => write!(f, "{i}"),
            Self::Boolean(b) => write!(f, "{b}"),
            Self::String(s) => write!(f, "{s:?}"),
        }
    }
}

impl From<f64> for ParamValue {
    fn from(x: f64) -> Self {
        Self::Real(x)
    }
}

impl From<i32> for ParamValue {
    fn from(i: i32) -> Self {
        Self::Integer(i)
    }
}

impl From<bool> for ParamValue {
    fn from(b: bool) -> Self {
        Self::Boolean(b)
    }
}

impl From<&str> for ParamValue {
    fn from(s: &str) -> Self {
        Self::String(s.to_owned())
    }
}

impl From<String> for ParamValue {
    fn from(s: String) -> Self {
        Self::String(s)
    }
}

/// Why a parameter value was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterErrorKind {
    /// No variable has this name; the up to 3 closest parameter names, best first.
    UnknownName { closest: Vec<&'static str> },
    /// The variable exists but is an input, an output or a local.
    NotAParameter { causality: Causality },
    /// The value has another FMI type than the parameter (an Integer for a Real is
    /// accepted).
    WrongType { expected: Kind, got: Kind },
    /// A Real that is NaN or infinite.
    NotFinite,
    /// Outside the declared range `[min, max]` (`None`: unbounded on that side).
    OutOfRange { min: Option<f64>, max: Option<f64> },
    /// A fixed parameter given to [`retune`]: it can only be set before initialization.
    FixedAfterInitialization,
    /// The model's [`Model::initialize`] (for [`with_parameters`]) or [`Model::retune`]
    /// (for [`retune`]) refused the values, with its message.
    Rejected { message: String },
}

/// A refused parameter value: what, for which variable and value, of which model.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterError {
    /// The model identifier.
    pub model: &'static str,
    /// The variable concerned: the name given (for every kind but `Rejected`), or for
    /// `Rejected` the parameter the model's message names, if it names one.
    pub variable: Option<String>,
    /// The value given for it (for `Rejected`: the value it had when the model refused).
    pub value: Option<ParamValue>,
    pub kind: ParameterErrorKind,
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.model)?;
        match (&self.variable, &self.value) {
            (Some(name), Some(value)) => write!(f, "{name} = {value}: ")?,
            (Some(name), None) => write!(f, "{name}: ")?,
            (None, _) => {}
        }
        match &self.kind {
            ParameterErrorKind::UnknownName { closest } if closest.is_empty() => {
                write!(f, "no such parameter (the model has none)")
            }
            ParameterErrorKind::UnknownName { closest } => {
                write!(f, "no such parameter (closest: {})", closest.join(", "))
            }
            ParameterErrorKind::NotAParameter { causality } => write!(
                f,
                "an {}, not a parameter: it cannot be set",
                causality.as_str()
            ),
            ParameterErrorKind::WrongType { expected, got } => write!(
                f,
                "a {} value for a {} parameter",
                got.name(),
                expected.name()
            ),
            ParameterErrorKind::NotFinite => write!(f, "values must be finite"),
            ParameterErrorKind::OutOfRange { min, max } => write!(
                f,
                "outside the declared range [{}, {}]",
                min.map_or("-inf".into(), |v| v.to_string()),
                max.map_or("inf".into(), |v| v.to_string())
            ),
            ParameterErrorKind::FixedAfterInitialization => write!(
                f,
                "a fixed parameter: it can only be set before initialization"
            ),
            ParameterErrorKind::Rejected { message } => {
                write!(f, "rejected by the model: {}", message.replace('\n', " "))
            }
        }
    }
}

impl std::error::Error for ParameterError {}

/// A fresh model of type `M` with `values` set as an importer sets them before
/// fmi2ExitInitializationMode (the checks of fmi2Set*: type, finite, declared range),
/// in order, then initialized at time 0 ([`Model::initialize`], as
/// fmi2ExitInitializationMode does). Its outputs are up to date.
pub fn with_parameters<M: Model>(values: &[(&str, ParamValue)]) -> Result<M, ParameterError> {
    let mut model = M::new();
    apply(&mut model, Stage::Setup, values)?;
    let mut initialized = model.clone();
    initialized
        .initialize(0.0)
        .map_err(|message| rejected::<M>(values, &model, message))?;
    initialized.update_outputs();
    Ok(initialized)
}

/// Sets `values` on `model`, a model that was initialized, as an importer sets them
/// while stepping: only tunable parameters, with the checks of fmi2Set*, then
/// [`Model::retune`]. All or nothing: on an error `model` is unchanged.
pub fn retune<M: Model>(
    model: &mut M,
    values: &[(&str, ParamValue)],
) -> Result<(), ParameterError> {
    let mut tuned = model.clone();
    apply(&mut tuned, Stage::Stepping, values)?;
    tuned.update_outputs();
    *model = tuned;
    Ok(())
}

/// The names of the parameters of `M`, in table order.
fn parameter_names<M: Model>() -> Vec<&'static str> {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| v.name)
        .collect()
}

/// Resolves the names, then sets every value in one [`try_set`] (the body of every set
/// function) at `stage`.
fn apply<M: Model>(
    model: &mut M,
    stage: Stage,
    values: &[(&str, ParamValue)],
) -> Result<(), ParameterError> {
    let vars = M::variables();
    let error = |name: &str, value: &ParamValue, kind| ParameterError {
        model: M::info().model_identifier,
        variable: Some(name.to_owned()),
        value: Some(value.clone()),
        kind,
    };
    let mut vrs = Vec::with_capacity(values.len());
    let mut typed = Vec::with_capacity(values.len());
    for (name, value) in values {
        let Some(vr) = vars.iter().position(|v| v.name == *name) else {
            let closest = jointdf_util::closest(name, &parameter_names::<M>());
            return Err(error(
                name,
                value,
                ParameterErrorKind::UnknownName { closest },
            ));
        };
        let var = &vars[vr];
        if var.causality != Causality::Parameter {
            let kind = ParameterErrorKind::NotAParameter {
                causality: var.causality,
            };
            return Err(error(name, value, kind));
        }
        vrs.push(vr as u32);
        typed.push(value.typed(var.value.kind()));
    }
    try_set(model, stage, &vrs, &typed, Typed::clone).map_err(|failure| match failure {
        SetFailure::Refused { index, refusal } => {
            let (name, value) = &values[index];
            error(name, value, refusal_kind(refusal))
        }
        // Every reference was resolved from the table above.
        SetFailure::UnknownReference(index) => {
            let (name, value) = &values[index];
            let closest = jointdf_util::closest(name, &parameter_names::<M>());
            error(name, value, ParameterErrorKind::UnknownName { closest })
        }
        SetFailure::Rejected(message) => rejected::<M>(values, model, message),
    })
}

fn refusal_kind(refusal: Refusal) -> ParameterErrorKind {
    match refusal {
        Refusal::WrongType { expected, got } => ParameterErrorKind::WrongType { expected, got },
        Refusal::NotSettable(causality) => ParameterErrorKind::NotAParameter { causality },
        // retune sets on a Co-Simulation instance: no continuous-time mode there.
        Refusal::FixedAfterInitialization | Refusal::ParameterInContinuousTimeMode => {
            ParameterErrorKind::FixedAfterInitialization
        }
        Refusal::NotFinite(_) => ParameterErrorKind::NotFinite,
        Refusal::OutOfRange { min, max, .. } => ParameterErrorKind::OutOfRange { min, max },
    }
}

/// Whether `name` occurs in `text` as a whole word; the byte offset of its first such
/// occurrence.
fn word_at(text: &str, name: &str) -> Option<usize> {
    let ident = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
    text.match_indices(name).map(|(i, _)| i).find(|&i| {
        !ident(text[..i].chars().next_back()) && !ident(text[i + name.len()..].chars().next())
    })
}

/// A refusal by the model: the parameter its message names first (if any), with the
/// value given for it, else its value in `model`.
fn rejected<M: Model>(values: &[(&str, ParamValue)], model: &M, message: String) -> ParameterError {
    let named = M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .filter_map(|v| word_at(&message, v.name).map(|at| (at, v)))
        .min_by_key(|(at, v)| (*at, std::cmp::Reverse(v.name.len())));
    let (variable, value) = match named {
        Some((_, var)) => {
            let given = values.iter().rev().find(|(n, _)| *n == var.name);
            let value = given.map_or_else(|| current(&var.value, model), |(_, v)| v.clone());
            (Some(var.name.to_owned()), Some(value))
        }
        None => (None, None),
    };
    ParameterError {
        model: M::info().model_identifier,
        variable,
        value,
        kind: ParameterErrorKind::Rejected { message },
    }
}

/// One parameter of a model, from its variable table.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterInfo {
    pub name: &'static str,
    pub kind: Kind,
    /// The start value (the value of a fresh model, as in the modelDescription).
    pub start: ParamValue,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub unit: Option<&'static str>,
    pub description: &'static str,
    /// Fixed (set before initialization only) or tunable (also while stepping).
    pub variability: Variability,
}

impl ParameterInfo {
    fn of<M: Model>(var: &Variable<M>, defaults: &M) -> Self {
        Self {
            name: var.name,
            kind: var.value.kind(),
            start: current(&var.value, defaults),
            min: var.min,
            max: var.max,
            unit: var.unit,
            description: var.description,
            variability: var.variability,
        }
    }
}

/// One line for a help text: `K: Real = 0 in [0, inf] N.m/(rad/s^order), tunable: Gain ...`.
impl fmt::Display for ParameterInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {} = {}", self.name, self.kind.name(), self.start)?;
        if self.min.is_some() || self.max.is_some() {
            write!(
                f,
                " in [{}, {}]",
                self.min.map_or("-inf".into(), |v| v.to_string()),
                self.max.map_or("inf".into(), |v| v.to_string())
            )?;
        }
        if let Some(unit) = self.unit {
            write!(f, " {unit}")?;
        }
        write!(f, ", {}: {}", self.variability.as_str(), self.description)
    }
}

/// The parameters of `M`, in table order, with their start values.
pub fn list<M: Model>() -> Vec<ParameterInfo> {
    let defaults = M::new();
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| ParameterInfo::of(v, &defaults))
        .collect()
}
