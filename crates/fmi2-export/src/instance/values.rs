//! Get and set of variables on an [`Instance`]: each reference and value checked before
//! anything is read or changed (causality, variability and phase, declared range,
//! finiteness), a multi-value set all or nothing, a value the model rejects rolled back.

use super::Phase::{ContinuousTimeMode, EventMode, StepComplete};
use super::errors::{
    Refusal, SetFailure, not_finite, refusal_error, unknown_reference, wrong_type,
};
use super::{FmiError, FmiResult, Instance, allowed};
use crate::model::{Access, Causality, Kind, Model, Value, Variability, Variable};
pub use fmu_model::values::Typed;
use fmu_model::values::{self, Stage};

impl<M: Model> Instance<M> {
    #[inline]
    pub(super) fn lookup(&self, function: &str, vr: u32) -> FmiResult<&'static Variable<M>> {
        match M::variables().get(vr as usize) {
            Some(var) => Ok(var),
            None => Err(unknown_reference::<M>(function, vr)),
        }
    }

    #[inline]
    pub(super) fn refresh(&mut self) {
        if self.dirty {
            self.model.update_outputs();
            self.dirty = false;
        }
    }

    /// Reads variables of one type; `read` receives each variable's value. Every
    /// reference is checked before anything is read (no allocation on this path).
    pub fn get<T>(
        &mut self,
        function: &str,
        kind: Kind,
        vrs: &[u32],
        mut read: impl FnMut(&Value<M>, &M) -> Option<T>,
        out: &mut [T],
    ) -> FmiResult<()> {
        self.require(function, allowed::GET)?;
        for &vr in vrs {
            let var = self.lookup(function, vr)?;
            if var.value.kind() != kind {
                return Err(wrong_type(function, vr, var, kind));
            }
        }
        self.refresh();
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            // Checked above: the reference exists and has this type.
            if let Some(v) = read(&M::variables()[vr as usize].value, &self.model) {
                *slot = v;
            }
        }
        Ok(())
    }

    /// fmi2GetReal: [`get`](Self::get) of Reals that refuses a value that is not finite
    /// (the model's equations overflowing for extreme parameters or inputs): an importer
    /// never receives NaN or infinity with fmi2OK.
    ///
    /// The hot path of every co-simulation step, so written out rather than through
    /// `get`: one pass checks the references, one reads; the errors (the same messages
    /// as `get`'s) are built out of line.
    pub fn get_real(&mut self, function: &str, vrs: &[u32], out: &mut [f64]) -> FmiResult<()> {
        self.require(function, allowed::GET)?;
        let vars = M::variables();
        for &vr in vrs {
            if !matches!(
                vars.get(vr as usize),
                Some(Variable {
                    value: Value::Real(_),
                    ..
                })
            ) {
                return Err(self.bad_reference(function, vr, Kind::Real));
            }
        }
        self.refresh();
        let mut finite = true;
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            if let Value::Real(a) = &vars[vr as usize].value {
                let x = (a.get)(&self.model);
                finite &= x.is_finite();
                *slot = x;
            }
        }
        if finite {
            Ok(())
        } else {
            Err(not_finite::<M>(function, vrs, out))
        }
    }

    /// The error for a reference that does not exist or is not of type `kind`.
    #[cold]
    #[inline(never)]
    fn bad_reference(&self, function: &str, vr: u32, kind: Kind) -> FmiError {
        match self.lookup(function, vr) {
            Err(e) => e,
            Ok(var) => wrong_type(function, vr, var, kind),
        }
    }

    /// fmi2SetReal: [`set`](Self::set) of Reals, the other hot path. Checks every
    /// reference and value first (the same checks and messages as `set`), then assigns;
    /// a tunable parameter changed while stepping takes the general path of `set`, which
    /// can roll back.
    pub fn set_real(&mut self, function: &str, vrs: &[u32], values: &[f64]) -> FmiResult<()> {
        self.require(function, allowed::SET)?;
        let vars = M::variables();
        let mut retune = false;
        for (&vr, &x) in vrs.iter().zip(values) {
            match vars
                .get(vr as usize)
                .and_then(|var| self.real_settable(var, x))
            {
                Some(r) => retune |= r,
                None => return Err(self.set_error(function, vr, &Typed::Real(x))),
            }
        }
        if retune {
            return self.set(function, vrs, values, |&x| Typed::Real(x));
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            if let Value::Real(Access { set: Some(set), .. }) = &vars[vr as usize].value {
                set(&mut self.model, x);
            }
        }
        self.dirty = true;
        Ok(())
    }

    /// [`check_set`](Self::check_set) for a Real, as a predicate: `Some(retune)` when `x`
    /// may be assigned to `var` now, `None` when `check_set` refuses it.
    #[inline]
    fn real_settable(&self, var: &Variable<M>, x: f64) -> Option<bool> {
        if !matches!(var.value, Value::Real(_)) {
            return None;
        }
        let retune = match (var.causality, self.phase) {
            (Causality::Input, _) => false,
            (Causality::Parameter, ContinuousTimeMode) => return None,
            (Causality::Parameter, StepComplete | EventMode) => {
                if var.variability != Variability::Tunable {
                    return None;
                }
                true
            }
            (Causality::Parameter, _) => false,
            (Causality::Output | Causality::Local, _) => return None,
        };
        let in_range = var.min.is_none_or(|min| x >= min) && var.max.is_none_or(|max| x <= max);
        (x.is_finite() && in_range).then_some(retune)
    }

    /// The error `set` gives for assigning `value` to reference `vr`.
    #[cold]
    #[inline(never)]
    fn set_error(&self, function: &str, vr: u32, value: &Typed) -> FmiError {
        match self
            .lookup(function, vr)
            .and_then(|var| self.check_set(function, vr, var, value))
        {
            Err(e) => e,
            Ok(_) => FmiError::error(format!(
                "{function}: internal error: value reference {vr} refused by the fast check only"
            )),
        }
    }

    /// Checks that `value` may be assigned to `var` now; returns whether it is a
    /// tunable parameter changed while stepping (the model must then accept it). The
    /// checks of every fmi2Set* (and of [`crate::parameters`]), as an error message.
    fn check_set(
        &self,
        function: &str,
        vr: u32,
        var: &Variable<M>,
        value: &Typed,
    ) -> FmiResult<bool> {
        self.check_value(var, value)
            .map_err(|r| refusal_error(function, vr, var, &r))
    }

    /// The checks of [`check_set`](Self::check_set), with the reason of a refusal as data.
    fn check_value(&self, var: &Variable<M>, value: &Typed) -> Result<bool, Refusal> {
        values::check_value(var, value, self.stage())
    }

    /// The stage of the parameter rules (`fmu_model::values::Stage`) in this phase.
    fn stage(&self) -> Stage {
        match self.phase {
            StepComplete | EventMode => Stage::Stepping,
            ContinuousTimeMode => Stage::ContinuousTime,
            _ => Stage::Setup,
        }
    }

    /// Sets variables: every reference and value is checked first; nothing is changed
    /// unless all are valid (and, while stepping, the model accepts the new tuning).
    /// `typed` wraps one C value; no allocation unless a tunable parameter changes.
    pub fn set<T>(
        &mut self,
        function: &str,
        vrs: &[u32],
        values: &[T],
        typed: impl Fn(&T) -> Typed,
    ) -> FmiResult<()> {
        self.require(function, allowed::SET)?;
        self.try_set(vrs, values, typed).map_err(|f| match f {
            SetFailure::UnknownReference(i) => unknown_reference::<M>(function, vrs[i]),
            SetFailure::Refused { index, refusal } => {
                let vr = vrs[index];
                refusal_error(function, vr, &M::variables()[vr as usize], &refusal)
            }
            SetFailure::Rejected(message) => {
                FmiError::error(format!("{function}: {message}; the old values are kept"))
            }
        })
    }

    /// fmi2SetInteger, fmi2SetBoolean, fmi2SetString: [`set`](Self::set) in the states
    /// where the standard allows them (not continuous-time mode, where even an empty call
    /// is out of sequence).
    pub fn set_discrete<T>(
        &mut self,
        function: &str,
        vrs: &[u32],
        values: &[T],
        typed: impl Fn(&T) -> Typed,
    ) -> FmiResult<()> {
        self.require(function, allowed::SET_DISCRETE)?;
        self.set(function, vrs, values, typed)
    }

    /// The body of [`set`](Self::set) once the call is legal in the current state, with
    /// the reason of a failure as data. All or nothing.
    pub(crate) fn try_set<T>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        typed: impl Fn(&T) -> Typed,
    ) -> Result<(), SetFailure> {
        let stage = self.stage();
        values::try_set(&mut self.model, stage, vrs, values, typed)?;
        self.dirty = true;
        Ok(())
    }
}
