//! fmi2GetDirectionalDerivative (FMI 2.0 sec. 2.1.9), both interfaces.
//!
//! The knowns of a request are the Real continuous states and inputs, whose partial
//! derivatives the model computes ([`Model::directional_derivative`]), and, in
//! Initialization Mode, the parameters: the `<InitialUnknowns>` list them among their
//! dependencies (FMI 2.0 sec. 2.2.8: in Initialization Mode the knowns are the inputs and
//! the variables with `initial="exact"`), and an importer may ask for their columns
//! (OMSimulator does, with the whole dependency list and a seed of 0 on the columns it
//! does not want). A state, input or parameter with seed 0 contributes nothing, whatever
//! its type and the mode. A Real
//! parameter with a non-zero seed is differentiated by central differences of the
//! initialized model ([`parameter_column`]); a non-Real known with a non-zero seed is
//! refused: FMI 2.0 defines derivatives with respect to Reals only.

use super::Phase::InitializationMode;
use super::model_exchange::{check_finite, check_len, state_layout};
use super::{FmiError, FmiResult, Instance, allowed};
use crate::model::{Causality, Model, Value, Variable};

/// The relative step of the central difference: the cube root of the machine epsilon,
/// which balances truncation (`step^2`) against rounding (`eps / step`): a relative error
/// of about 1e-10 on a smooth unknown.
pub const CENTRAL_STEP: f64 = 6.055_454_452_393_343e-6;
/// The relative step of a one-sided difference, where the parameter's range ends within
/// a central step: the square root of the machine epsilon (error about 1e-8).
pub const ONE_SIDED_STEP: f64 = 1.490_116_119_384_765_6e-8;

/// What a known of a request is.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    /// A Real state or input: the model's partial derivatives.
    Model,
    /// A Real parameter in Initialization Mode: by differences.
    Parameter,
    /// A state, input or parameter with seed 0 that is none of the above: nothing.
    Ignored,
}

impl<M: Model> Instance<M> {
    /// fmi2GetDirectionalDerivative (both interfaces): unknowns are Real derivatives or
    /// outputs (and in Initialization Mode the states, which are initial unknowns); the
    /// seed finite; knowns as the module says.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> FmiResult<()> {
        const F: &str = "fmi2GetDirectionalDerivative";
        if !M::model_exchange().is_some_and(|i| i.provides_directional_derivative) {
            return Err(FmiError::error(format!(
                "{F} is not supported by this FMU: providesDirectionalDerivative is false"
            )));
        }
        self.require(F, allowed::DIRECTIONAL)?;
        check_len(F, "dvKnown", dv_known.len(), knowns.len())?;
        check_len(F, "dvUnknown", dv_unknown.len(), unknowns.len())?;
        check_finite(F, "dvKnown", dv_known)?;
        let roles = self.known_roles(F, knowns, dv_known)?;
        for &vr in unknowns {
            self.check_unknown(F, vr)?;
        }
        // The model's columns: its knowns alone (no call when there are none).
        let (mk, ms): (Vec<u32>, Vec<f64>) = knowns
            .iter()
            .zip(dv_known)
            .zip(&roles)
            .filter(|(_, r)| **r == Role::Model)
            .map(|((&k, &s), _)| (k, s))
            .unzip();
        dv_unknown.fill(0.0);
        if !mk.is_empty() {
            self.on_current_model(F, |m| {
                m.directional_derivative(unknowns, &mk, &ms, dv_unknown)
            })?;
        }
        for ((&k, &s), _) in knowns
            .iter()
            .zip(dv_known)
            .zip(&roles)
            .filter(|(_, r)| **r == Role::Parameter)
        {
            let column = self.parameter_column(F, k, unknowns)?;
            for (out, d) in dv_unknown.iter_mut().zip(column) {
                *out += s * d;
            }
        }
        check_finite(F, "dvUnknown", dv_unknown)
    }

    /// The role of each known; an error names the first one that cannot be a known.
    fn known_roles(&self, f: &str, knowns: &[u32], seeds: &[f64]) -> FmiResult<Vec<Role>> {
        let layout = state_layout::<M>().map_err(|m| FmiError::error(format!("{f}: {m}")))?;
        let init = self.phase == InitializationMode;
        let mut roles = Vec::with_capacity(knowns.len());
        for (&vr, &seed) in knowns.iter().zip(seeds) {
            let var = self.lookup(f, vr)?;
            let real = matches!(var.value, Value::Real(_));
            let state_or_input =
                var.causality == Causality::Input || layout.iter().any(|&(s, _)| s == vr);
            let parameter = var.causality == Causality::Parameter;
            let role = if real && state_or_input {
                Role::Model
            } else if real && parameter && init {
                Role::Parameter
            } else if seed == 0.0 && (state_or_input || parameter) {
                Role::Ignored
            } else {
                return Err(FmiError::error(format!(
                    "{f}: \"{}\" (value reference {vr}) cannot be a known with a non-zero \
                     seed: knowns are Real states or inputs, and in Initialization Mode Real \
                     parameters",
                    var.name
                )));
            };
            roles.push(role);
        }
        Ok(roles)
    }

    fn check_unknown(&self, f: &str, vr: u32) -> FmiResult<()> {
        let var = self.lookup(f, vr)?;
        let is_state = || state_layout::<M>().is_ok_and(|l| l.iter().any(|&(s, _)| s == vr));
        let ok = matches!(var.value, Value::Real(_))
            && (var.causality == Causality::Output
                || var.derivative_of.is_some()
                || (self.phase == InitializationMode && is_state()));
        if ok {
            Ok(())
        } else {
            Err(FmiError::error(format!(
                "{f}: \"{}\" (value reference {vr}) cannot be an unknown: unknowns are Real \
                 derivatives or outputs, and in Initialization Mode also the states",
                var.name
            )))
        }
    }

    /// d unknowns / d parameter `vr` in Initialization Mode: the initialized model with the
    /// parameter moved by `+-CENTRAL_STEP max(|p|, 1)`, central difference; one-sided (by
    /// `ONE_SIDED_STEP`) where the declared range or the model's checks refuse a side.
    fn parameter_column(&self, f: &str, vr: u32, unknowns: &[u32]) -> FmiResult<Vec<f64>> {
        let var = &M::variables()[vr as usize];
        let Value::Real(access) = &var.value else {
            unreachable!("known_roles gives Role::Parameter to Reals only");
        };
        let p = (access.get)(&self.model);
        let scale = p.abs().max(1.0);
        let fail = |why: String| {
            FmiError::error(format!(
                "{f}: d/d \"{}\" (value reference {vr}) at {p}: {why}",
                var.name
            ))
        };
        let at = |x: f64| -> Result<Vec<f64>, String> {
            if var.min.is_some_and(|lo| x < lo) || var.max.is_some_and(|hi| x > hi) {
                return Err(format!("{x} is outside the declared range"));
            }
            self.unknowns_at(var, x, unknowns)
        };
        let h = CENTRAL_STEP * scale;
        match (at(p + h), at(p - h)) {
            (Ok(up), Ok(down)) => Ok(difference(&up, &down, 2.0 * h)),
            (up, down) => {
                let h = ONE_SIDED_STEP * scale;
                let centre = at(p).map_err(&fail)?;
                match (up.and(at(p + h)), down.and(at(p - h))) {
                    (Ok(up), _) => Ok(difference(&up, &centre, h)),
                    (_, Ok(down)) => Ok(difference(&centre, &down, h)),
                    (Err(e), _) => Err(fail(format!("no side can be evaluated: {e}"))),
                }
            }
        }
    }

    /// The unknowns of the model initialized with parameter `var` set to `x`.
    fn unknowns_at(&self, var: &Variable<M>, x: f64, unknowns: &[u32]) -> Result<Vec<f64>, String> {
        let Value::Real(access) = &var.value else {
            unreachable!("a Real parameter");
        };
        let set = access.set.ok_or("the parameter has no setter")?;
        let mut base = self.model.clone();
        set(&mut base, x);
        let mut m = self.initialized_from(base)?;
        m.update_outputs();
        let vars = M::variables();
        let mut out = Vec::with_capacity(unknowns.len());
        for &u in unknowns {
            let value = match &vars[u as usize].value {
                Value::Real(a) => (a.get)(&m),
                _ => unreachable!("check_unknown admits Reals only"),
            };
            out.push(value);
        }
        Ok(out)
    }
}

/// `(a - b) / width`, element by element.
fn difference(a: &[f64], b: &[f64], width: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| (x - y) / width).collect()
}
