//! Get and set of variables on an [`Instance`]: each reference checked before anything
//! is read, a set through `fmu_model::values::try_set` (type, causality, variability at
//! the instance's stage, finiteness, range; all or nothing, a rejected tuning rolled
//! back). Value references: the table's positions (as in FMI 2.0), then the
//! independent variable `time` and the event indicators ([`crate::description`]).

use super::{FmiError, FmiResult, Instance, Phase, allowed};
use crate::description::{indicator_count, time_vr};
use fmu_model::model::{Kind, Model, Value, Variable};
use fmu_model::values::{self, Refusal, SetFailure, Stage, Typed};

/// The FMI 3.0 type name of a table type.
pub fn type_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "Float64",
        Kind::Integer => "Int32",
        Kind::Boolean => "Boolean",
        Kind::String => "String",
    }
}

/// What a Float64 value reference reads.
enum Float {
    Table(usize),
    Time,
    Indicator(usize),
}

impl<M: Model> Instance<M> {
    #[inline]
    pub(super) fn refresh(&mut self) {
        if self.dirty {
            self.model.update_outputs();
            self.dirty = false;
        }
    }

    /// The error for a reference that is no variable of type `ty` (unknown, or of
    /// another type).
    #[cold]
    #[inline(never)]
    pub(super) fn bad_reference(&self, function: &str, vr: u32, ty: &str) -> FmiError {
        let vars = M::variables();
        let what = if let Some(var) = vars.get(vr as usize) {
            format!(
                "\"{}\", a {} variable",
                var.name,
                type_name(var.value.kind())
            )
        } else if vr == time_vr::<M>() {
            "\"time\", the independent Float64 variable".to_owned()
        } else if (vr as usize) < vars.len() + 1 + indicator_count::<M>() {
            "an event indicator, a Float64 variable".to_owned()
        } else {
            return FmiError::error(format!(
                "{function}: unknown value reference {vr} ({} has value references 0..{})",
                M::info().model_identifier,
                vars.len() + indicator_count::<M>()
            ));
        };
        FmiError::error(format!(
            "{function}: value reference {vr} is {what}, not {ty}"
        ))
    }

    fn float_ref(&self, vr: u32) -> Option<Float> {
        let n = M::variables().len();
        match M::variables().get(vr as usize) {
            Some(Variable {
                value: Value::Real(_),
                ..
            }) => Some(Float::Table(vr as usize)),
            Some(_) => None,
            None if vr as usize == n => Some(Float::Time),
            None => {
                let k = (vr as usize).checked_sub(n + 1)?;
                (k < indicator_count::<M>()).then_some(Float::Indicator(k))
            }
        }
    }

    /// fmi3GetFloat64: table Reals, `time` and the event indicators; a value that is not
    /// finite is refused (an importer never receives NaN with fmi3OK).
    pub fn get_float64(&mut self, function: &str, vrs: &[u32], out: &mut [f64]) -> FmiResult<()> {
        self.require(function, allowed::GET)?;
        let mut indicators = false;
        for &vr in vrs {
            match self.float_ref(vr) {
                Some(Float::Indicator(_)) => indicators = true,
                Some(_) => {}
                None => return Err(self.bad_reference(function, vr, "Float64")),
            }
        }
        self.refresh();
        let z = if indicators {
            let mut z = vec![0.0; indicator_count::<M>()];
            self.on_current_model(function, |m| m.event_indicators(&mut z))?;
            z
        } else {
            Vec::new()
        };
        let vars = M::variables();
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = match self.float_ref(vr) {
                Some(Float::Table(i)) => match &vars[i].value {
                    Value::Real(a) => (a.get)(&self.model),
                    _ => unreachable!("float_ref admits Reals only"),
                },
                Some(Float::Time) => self.time,
                Some(Float::Indicator(k)) => z[k],
                None => unreachable!("checked above"),
            };
        }
        match out.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(i) => Err(FmiError::error(format!(
                "{function}: value reference {} = {} is not finite: the equations overflow \
                 for the current parameters and inputs",
                vrs[i], out[i]
            ))),
        }
    }

    /// fmi3GetInt32, fmi3GetBoolean: variables of the table of type `kind`.
    pub fn get<T>(
        &mut self,
        function: &str,
        kind: Kind,
        vrs: &[u32],
        read: impl Fn(&Value<M>, &M) -> Option<T>,
        out: &mut [T],
    ) -> FmiResult<()> {
        self.require(function, allowed::GET)?;
        for &vr in vrs {
            if M::variables().get(vr as usize).map(|v| v.value.kind()) != Some(kind) {
                return Err(self.bad_reference(function, vr, type_name(kind)));
            }
        }
        self.refresh();
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            if let Some(v) = read(&M::variables()[vr as usize].value, &self.model) {
                *slot = v;
            }
        }
        Ok(())
    }

    /// A get or set of a type no variable of this FMU has (Float32, Int8, ..., Binary,
    /// Clock): legal with no value references, an error naming the first otherwise.
    pub fn no_variables_of(
        &self,
        function: &str,
        ty: &str,
        vrs: &[u32],
        get: bool,
    ) -> FmiResult<()> {
        self.require(function, if get { allowed::GET } else { allowed::SET })?;
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => Err(self.bad_reference(function, vr, ty)),
        }
    }

    /// The stage of the parameter rules in the current state.
    fn stage(&self) -> Stage {
        match self.phase {
            Phase::EventMode | Phase::StepMode => Stage::Stepping,
            Phase::ContinuousTimeMode => Stage::ContinuousTime,
            _ => Stage::Setup,
        }
    }

    /// fmi3SetFloat64, fmi3SetInt32, fmi3SetBoolean: all or nothing. `discrete`: not in
    /// continuous-time mode.
    pub fn set<T>(
        &mut self,
        function: &str,
        discrete: bool,
        vrs: &[u32],
        vals: &[T],
        typed: impl Fn(&T) -> Typed,
    ) -> FmiResult<()> {
        let phases = if discrete {
            allowed::SET_DISCRETE
        } else {
            allowed::SET
        };
        self.require(function, phases)?;
        let stage = self.stage();
        match values::try_set(&mut self.model, stage, vrs, vals, &typed) {
            Ok(()) => {
                self.dirty = true;
                Ok(())
            }
            Err(SetFailure::UnknownReference(i)) => {
                let ty = type_name(typed(&vals[i]).kind());
                Err(self.set_unknown(function, vrs[i], ty))
            }
            Err(SetFailure::Refused { index, refusal }) => {
                let var = &M::variables()[vrs[index] as usize];
                Err(refusal_error(function, vrs[index], var, &refusal))
            }
            Err(SetFailure::Rejected(message)) => Err(FmiError::error(format!(
                "{function}: {message}; the old values are kept"
            ))),
        }
    }

    #[cold]
    fn set_unknown(&self, function: &str, vr: u32, ty: &str) -> FmiError {
        if self.float_ref(vr).is_some() {
            FmiError::error(format!(
                "{function}: value reference {vr} (the independent variable or an event \
                 indicator) cannot be set"
            ))
        } else {
            self.bad_reference(function, vr, ty)
        }
    }
}

/// The message fmi3Set* logs for a refusal of `var` (value reference `vr`).
#[cold]
#[inline(never)]
fn refusal_error<M>(function: &str, vr: u32, var: &Variable<M>, refusal: &Refusal) -> FmiError {
    let name = var.name;
    FmiError::error(match refusal {
        Refusal::WrongType { expected, got } => format!(
            "{function}: value reference {vr} is \"{name}\", a {} variable, not {}",
            type_name(*expected),
            type_name(*got)
        ),
        Refusal::NotSettable(causality) => format!(
            "{function}: \"{name}\" is an {}: it cannot be set",
            causality.as_str()
        ),
        Refusal::FixedAfterInitialization => format!(
            "{function}: \"{name}\" is a fixed parameter: it can only be set before \
             fmi3ExitInitializationMode"
        ),
        Refusal::ParameterInContinuousTimeMode => format!(
            "{function}: \"{name}\" is a parameter: in continuous-time mode it cannot be set \
             (tunable parameters are set in event mode)"
        ),
        Refusal::NotFinite(x) => {
            format!("{function}: \"{name}\" = {x} rejected: values must be finite")
        }
        Refusal::OutOfRange { value, min, max } => format!(
            "{function}: \"{name}\" = {value} is outside its range [{}, {}]",
            min.map_or("-inf".into(), |v| v.to_string()),
            max.map_or("inf".into(), |v| v.to_string())
        ),
    })
}
