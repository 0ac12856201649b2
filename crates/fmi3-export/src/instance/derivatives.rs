//! fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative (FMI 3.0 sec. 2.2.11), both
//! interfaces, from the model's partial derivatives ([`Model::directional_derivative`]).
//! Knowns: the Float64 continuous states and inputs, and in initialization mode the
//! Float64 parameters (the initial unknowns depend on them), differentiated by central
//! differences of the initialized model (fmu-model's `sensitivity`, as FMI 2.0's layer);
//! a state, input or parameter with seed 0 in a directional derivative contributes
//! nothing, whatever its type and the mode. Unknowns: the Float64 outputs and
//! derivatives, and in initialization mode the states. The adjoint is the transposed
//! product, one column per known.

use super::Phase::InitializationMode;
use super::model_exchange::{check_finite, check_len};
use super::{FmiError, FmiResult, Instance, allowed};
use fmu_model::layout::state_layout;
use fmu_model::model::{Causality, Model, Value};

/// What a known of a request is.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    /// A Float64 state or input: the model's partial derivatives.
    Model,
    /// A Float64 parameter in initialization mode: by differences.
    Parameter,
    /// A state, input or parameter with seed 0 that is none of the above: nothing.
    Ignored,
}

impl<M: Model> Instance<M> {
    /// The checks of both calls; the role of each known.
    fn check_derivative_call(
        &self,
        f: &str,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        known_seeds: bool,
    ) -> FmiResult<Vec<Role>> {
        if !M::model_exchange().is_some_and(|i| i.provides_directional_derivative) {
            return Err(FmiError::error(format!(
                "{f} is not supported by this FMU: providesDirectionalDerivatives is false"
            )));
        }
        self.require(f, allowed::DERIVATIVES)?;
        check_finite(f, "seed", seed)?;
        let layout = state_layout::<M>().map_err(|m| FmiError::error(format!("{f}: {m}")))?;
        let is_state = |vr: u32| layout.iter().any(|&(s, _)| s == vr);
        let vars = M::variables();
        let init = self.phase == InitializationMode;
        let mut roles = Vec::with_capacity(knowns.len());
        for (j, &vr) in knowns.iter().enumerate() {
            let Some(var) = vars.get(vr as usize) else {
                return Err(self.bad_reference(f, vr, "Float64"));
            };
            let real = matches!(var.value, Value::Real(_));
            let state_or_input = var.causality == Causality::Input || is_state(vr);
            let parameter = var.causality == Causality::Parameter;
            // A zero seed of a directional derivative: the column is not wanted.
            let zero = known_seeds && seed[j] == 0.0;
            let role = if real && state_or_input {
                Role::Model
            } else if real && parameter && init {
                Role::Parameter
            } else if zero && (state_or_input || parameter) {
                Role::Ignored
            } else {
                return Err(FmiError::error(format!(
                    "{f}: \"{}\" (value reference {vr}) cannot be a known: knowns are Float64 \
                     continuous states or inputs, and in initialization mode Float64 parameters",
                    var.name
                )));
            };
            roles.push(role);
        }
        for &vr in unknowns {
            let var = vars
                .get(vr as usize)
                .ok_or_else(|| self.bad_reference(f, vr, "Float64"))?;
            let ok = matches!(var.value, Value::Real(_))
                && (var.causality == Causality::Output
                    || var.derivative_of.is_some()
                    || (init && is_state(vr)));
            if !ok {
                return Err(FmiError::error(format!(
                    "{f}: \"{}\" (value reference {vr}) cannot be an unknown: unknowns are \
                     Float64 derivatives or outputs, and in initialization mode the states",
                    var.name
                )));
            }
        }
        Ok(roles)
    }

    /// d unknowns / d parameter `vr` in initialization mode.
    fn parameter_column(&self, f: &str, vr: u32, unknowns: &[u32]) -> FmiResult<Vec<f64>> {
        fmu_model::sensitivity::parameter_column(&self.model, vr, unknowns, |m| {
            self.initialized_from(m)
        })
        .map_err(|m| FmiError::error(format!("{f}: {m}")))
    }

    /// fmi3GetDirectionalDerivative: `sensitivity[i] = sum_j d unknown_i / d known_j
    /// seed[j]`.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> FmiResult<()> {
        const F: &str = "fmi3GetDirectionalDerivative";
        check_len(F, "seed", seed.len(), knowns.len())?;
        check_len(F, "sensitivity", sensitivity.len(), unknowns.len())?;
        let roles = self.check_derivative_call(F, unknowns, knowns, seed, true)?;
        let (mk, ms): (Vec<u32>, Vec<f64>) = knowns
            .iter()
            .zip(seed)
            .zip(&roles)
            .filter(|(_, r)| **r == Role::Model)
            .map(|((&k, &s), _)| (k, s))
            .unzip();
        let mut out = vec![0.0; unknowns.len()];
        if !mk.is_empty() {
            self.on_current_model(F, |m| {
                m.directional_derivative(unknowns, &mk, &ms, &mut out)
            })?;
        }
        for (j, _) in roles
            .iter()
            .enumerate()
            .filter(|(_, r)| **r == Role::Parameter)
        {
            let column = self.parameter_column(F, knowns[j], unknowns)?;
            for (o, d) in out.iter_mut().zip(column) {
                *o += seed[j] * d;
            }
        }
        check_finite(F, "sensitivity", &out)?;
        sensitivity.copy_from_slice(&out);
        Ok(())
    }

    /// fmi3GetAdjointDerivative: `sensitivity[j] = sum_i seed[i] d unknown_i / d
    /// known_j`, one column of the model's partials per known.
    pub fn adjoint_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> FmiResult<()> {
        const F: &str = "fmi3GetAdjointDerivative";
        check_len(F, "seed", seed.len(), unknowns.len())?;
        check_len(F, "sensitivity", sensitivity.len(), knowns.len())?;
        let roles = self.check_derivative_call(F, unknowns, knowns, seed, false)?;
        let mut out = vec![0.0; knowns.len()];
        for (j, &k) in knowns.iter().enumerate() {
            let column = if roles[j] == Role::Parameter {
                self.parameter_column(F, k, unknowns)?
            } else {
                let mut column = vec![0.0; unknowns.len()];
                self.on_current_model(F, |m| {
                    m.directional_derivative(unknowns, &[k], &[1.0], &mut column)
                })?;
                column
            };
            out[j] = column.iter().zip(seed).map(|(c, s)| c * s).sum();
        }
        check_finite(F, "sensitivity", &out)?;
        sensitivity.copy_from_slice(&out);
        Ok(())
    }
}
