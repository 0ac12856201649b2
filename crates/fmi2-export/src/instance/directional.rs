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
use crate::model::{Causality, Model, Value};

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

    /// d unknowns / d parameter `vr` in Initialization Mode (fmu-model's central
    /// differences of the initialized model).
    fn parameter_column(&self, f: &str, vr: u32, unknowns: &[u32]) -> FmiResult<Vec<f64>> {
        fmu_model::sensitivity::parameter_column(&self.model, vr, unknowns, |m| {
            self.initialized_from(m)
        })
        .map_err(|m| FmiError::error(format!("{f}: {m}")))
    }
}
