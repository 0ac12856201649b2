//! The Model Exchange calls of an [`Instance`] (FMI 2.0 sec. 3.2): modes, time and
//! states set by the importer, derivatives, event indicators and the event update
//! (fmi2GetDirectionalDerivative is in `directional.rs`). The same rules as the
//! Co-Simulation calls: the interface and the phase are checked first, then every argument, and a
//! refused call changes nothing.

use super::Phase::*;
use super::{CAT_EVENTS, FmiError, FmiResult, Instance, Interface, Phase, Status, allowed};
use crate::model::{EventUpdate, Events, Model, ModelExchangeInfo};
pub use fmu_model::layout::state_layout;

/// `M`'s Model Exchange declaration checked against its table (fmu-model's).
pub use fmu_model::layout::check_model_exchange;

/// The Model Exchange declaration of an instance that exists (fmi2Instantiate checked it).
fn info<M: Model>() -> &'static ModelExchangeInfo {
    const NONE: ModelExchangeInfo = ModelExchangeInfo {
        number_of_states: 0,
        number_of_event_indicators: 0,
        provides_directional_derivative: false,
        completed_integrator_step_not_needed: true,
    };
    M::model_exchange().unwrap_or(&NONE)
}

pub(super) fn check_len(function: &str, what: &str, n: usize, expected: usize) -> FmiResult<()> {
    if n == expected {
        Ok(())
    } else {
        Err(FmiError::error(format!(
            "{function}: {what} has {n} elements, this FMU has {expected}"
        )))
    }
}

/// Refuses a value the model computed that is not finite (as fmi2GetReal does).
pub(super) fn check_finite(function: &str, what: &str, x: &[f64]) -> FmiResult<()> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(FmiError::error(format!(
            "{function}: {what}[{i}] = {} is not finite",
            x[i]
        ))),
    }
}

impl<M: Model> Instance<M> {
    /// [`require`](Self::require) for a Model Exchange function.
    #[inline]
    fn require_me(&self, function: &str, phases: &[Phase]) -> FmiResult<()> {
        self.require_interface(function, Interface::ModelExchange)?;
        self.require(function, phases)
    }

    /// Runs `f` on the model as it stands now; in initialization mode on a copy initialized
    /// as fmi2ExitInitializationMode would (the values of the initialization), which is
    /// dropped afterwards. The outputs are brought up to date first.
    pub(super) fn on_current_model<R>(
        &mut self,
        function: &str,
        f: impl FnOnce(&mut M) -> Result<R, String>,
    ) -> FmiResult<R> {
        let result = if self.phase == InitializationMode {
            self.initialized_model().and_then(|mut m| f(&mut m))
        } else {
            self.refresh();
            f(&mut self.model)
        };
        result.map_err(|m| FmiError::error(format!("{function}: {m}")))
    }

    /// A model failure in a call that changes the model: the instance is in error.
    fn failed(&mut self, function: &str, message: String) -> FmiError {
        self.phase = Error;
        FmiError::error(format!("{function} at t = {}: {message}", self.time))
    }

    pub fn enter_event_mode(&mut self) -> FmiResult<()> {
        self.require_me("fmi2EnterEventMode", allowed::ENTER_EVENT_MODE)?;
        self.phase = EventMode;
        self.last_successful_time = self.time;
        Ok(())
    }

    pub fn enter_continuous_time_mode(&mut self) -> FmiResult<()> {
        self.require_me(
            "fmi2EnterContinuousTimeMode",
            allowed::ENTER_CONTINUOUS_TIME_MODE,
        )?;
        self.phase = ContinuousTimeMode;
        Ok(())
    }

    /// fmi2NewDiscreteStates: [`Model::event_update`] at the current time and states.
    /// A time event the model announces must lie at or after the current time, and the
    /// continuous states it leaves must be finite (the resets of extreme but finite
    /// states can overflow). A failure is final (the error state, FMI 2.0 sec. 2.1.3);
    /// the model is then kept as it was before the call, a state that can be read,
    /// saved and restored.
    pub fn new_discrete_states(&mut self) -> FmiResult<EventUpdate> {
        const F: &str = "fmi2NewDiscreteStates";
        self.require_me(F, allowed::NEW_DISCRETE_STATES)?;
        let mut events = Events {
            messages: Vec::new(),
            enabled: self.log_on[CAT_EVENTS],
        };
        self.refresh();
        let before = self.model.clone();
        let update = self.model.event_update(&mut events);
        for m in events.messages {
            self.pending_logs.push((Status::Ok, "logEvents", m));
        }
        self.dirty = true;
        match update.and_then(|u| self.check_event_update(u)) {
            Ok(update) => Ok(update),
            Err(message) => {
                self.model = before;
                Err(self.failed(F, message))
            }
        }
    }

    /// What an event update must leave: a time event not before now, finite states.
    fn check_event_update(&self, update: EventUpdate) -> Result<EventUpdate, String> {
        if let Some(te) = update.next_time_event
            && !(te.is_finite() && te >= self.time)
        {
            return Err(format!(
                "the next time event {te} is not a finite time >= now"
            ));
        }
        let mut x = vec![0.0; info::<M>().number_of_states];
        self.model.continuous_states(&mut x);
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(update),
            Some(i) => Err(format!(
                "the event update left continuous state {i} = {}: the equations overflow \
                 for these states",
                x[i]
            )),
        }
    }

    /// fmi2CompletedIntegratorStep: (enterEventMode, terminateSimulation). The time
    /// reached becomes the earliest time fmi2SetTime accepts.
    pub fn completed_integrator_step(&mut self) -> FmiResult<(bool, bool)> {
        const F: &str = "fmi2CompletedIntegratorStep";
        self.require_me(F, allowed::COMPLETED_INTEGRATOR_STEP)?;
        self.refresh();
        let enter = self
            .model
            .completed_integrator_step()
            .map_err(|m| self.failed(F, m))?;
        self.dirty = true;
        self.last_successful_time = self.time;
        Ok((enter, false))
    }

    /// fmi2SetTime: a finite time, not before the last event or completed integrator step
    /// (an integrator may go back within its step, not behind it). Not checked against
    /// stopTime: integrators evaluate the derivatives past the end of the interval they
    /// are asked for (CVode steps beyond and interpolates back, as fmpy runs it).
    pub fn set_time(&mut self, t: f64) -> FmiResult<()> {
        const F: &str = "fmi2SetTime";
        self.require_me(F, allowed::SET_TIME)?;
        let floor = self.last_successful_time;
        if !(t.is_finite() && t >= floor) {
            return Err(FmiError::error(format!(
                "{F}: time = {t} must be finite and not before {floor}, the time of the last \
                 event or completed integrator step"
            )));
        }
        self.time = t;
        self.model.set_time(t);
        self.dirty = true;
        Ok(())
    }

    /// fmi2SetContinuousStates: all finite, as many as the model has; the model may refuse
    /// them (then its previous states are kept), and so does the layer when the states
    /// the model then holds are not all finite (extreme values whose sums overflow:
    /// a state the instance could neither report nor restore from its own saved form).
    pub fn set_continuous_states(&mut self, x: &[f64]) -> FmiResult<()> {
        const F: &str = "fmi2SetContinuousStates";
        self.require_me(F, allowed::SET_CONTINUOUS_STATES)?;
        check_len(F, "x", x.len(), info::<M>().number_of_states)?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(FmiError::error(format!(
                "{F}: x[{i}] = {} rejected: states must be finite",
                x[i]
            )));
        }
        let mut model = self.model.clone();
        model
            .set_continuous_states(x)
            .map_err(|m| FmiError::error(format!("{F}: {m}; the old states are kept")))?;
        let mut held = vec![0.0; x.len()];
        model.continuous_states(&mut held);
        if let Some(i) = held.iter().position(|v| !v.is_finite()) {
            return Err(FmiError::error(format!(
                "{F}: x[{i}] = {} is held as {}, which is not finite (the values overflow \
                 the model); the old states are kept",
                x[i], held[i]
            )));
        }
        self.model = model;
        self.dirty = true;
        Ok(())
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi2GetDerivatives";
        self.require_me(F, allowed::GET_DERIVATIVES)?;
        check_len(F, "derivatives", dx.len(), info::<M>().number_of_states)?;
        self.on_current_model(F, |m| m.derivatives(dx))?;
        check_finite(F, "derivatives", dx)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi2GetEventIndicators";
        self.require_me(F, allowed::GET_EVENT_INDICATORS)?;
        let n = info::<M>().number_of_event_indicators;
        check_len(F, "eventIndicators", z.len(), n)?;
        self.on_current_model(F, |m| m.event_indicators(z))?;
        check_finite(F, "eventIndicators", z)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi2GetContinuousStates";
        self.require_me(F, allowed::GET_STATES)?;
        check_len(F, "x", x.len(), info::<M>().number_of_states)?;
        self.on_current_model(F, |m| {
            m.continuous_states(x);
            Ok(())
        })?;
        check_finite(F, "x", x)
    }

    pub fn get_nominals(&mut self, n: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        self.require_me(F, allowed::GET_NOMINALS)?;
        check_len(F, "x_nominal", n.len(), info::<M>().number_of_states)?;
        n.fill(1.0);
        self.model.nominals(n);
        match n.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            None => Ok(()),
            Some(i) => Err(FmiError::error(format!(
                "{F}: internal error: nominal {i} = {} is not finite and > 0",
                n[i]
            ))),
        }
    }
}
