//! fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative (FMI 3.0 sec. 2.2.11), both
//! interfaces, from the model's partial derivatives ([`Model::directional_derivative`]).
//! Knowns: the Float64 continuous states and inputs (a parameter, or any other
//! variable, with seed 0 contributes nothing and is accepted; with another seed it is
//! refused: FMI 3.0 lets an FMU offer fewer knowns than the dependencies list only in
//! initialization, and these FMUs compute no parameter sensitivities). Unknowns: the
//! Float64 outputs and derivatives, and in initialization mode the states. The adjoint
//! is the transposed product, one directional derivative per known.

use super::Phase::InitializationMode;
use super::model_exchange::{check_finite, check_len};
use super::{FmiError, FmiResult, Instance, allowed};
use fmu_model::layout::state_layout;
use fmu_model::model::{Causality, Model, Value};

impl<M: Model> Instance<M> {
    /// The checks of both calls; the knowns whose seed the model must see (`true`).
    fn check_derivative_call(
        &self,
        f: &str,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        known_seeds: bool,
    ) -> FmiResult<Vec<bool>> {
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
        let mut active = Vec::with_capacity(knowns.len());
        for (j, &vr) in knowns.iter().enumerate() {
            let Some(var) = vars.get(vr as usize) else {
                return Err(self.bad_reference(f, vr, "Float64"));
            };
            let real = matches!(var.value, Value::Real(_));
            let model_known = real && (var.causality == Causality::Input || is_state(vr));
            // A zero seed of a directional derivative: the column is not wanted.
            let zero = known_seeds && seed[j] == 0.0;
            if !model_known && !zero {
                return Err(FmiError::error(format!(
                    "{f}: \"{}\" (value reference {vr}) cannot be a known: knowns are Float64 \
                     continuous states or inputs",
                    var.name
                )));
            }
            active.push(model_known);
        }
        let init = self.phase == InitializationMode;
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
        Ok(active)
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
        let active = self.check_derivative_call(F, unknowns, knowns, seed, true)?;
        let (mk, ms): (Vec<u32>, Vec<f64>) = knowns
            .iter()
            .zip(seed)
            .zip(&active)
            .filter(|(_, a)| **a)
            .map(|((&k, &s), _)| (k, s))
            .unzip();
        sensitivity.fill(0.0);
        if !mk.is_empty() {
            self.on_current_model(F, |m| {
                m.directional_derivative(unknowns, &mk, &ms, sensitivity)
            })?;
        }
        check_finite(F, "sensitivity", sensitivity)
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
        self.check_derivative_call(F, unknowns, knowns, seed, false)?;
        let mut column = vec![0.0; unknowns.len()];
        let mut out = vec![0.0; knowns.len()];
        for (j, &k) in knowns.iter().enumerate() {
            column.fill(0.0);
            self.on_current_model(F, |m| {
                m.directional_derivative(unknowns, &[k], &[1.0], &mut column)
            })?;
            out[j] = column.iter().zip(seed).map(|(c, s)| c * s).sum();
        }
        check_finite(F, "sensitivity", &out)?;
        sensitivity.copy_from_slice(&out);
        Ok(())
    }
}
