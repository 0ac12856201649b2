//! The Model Exchange calls of an [`Instance`] (FMI 3.0 sec. 3.2): modes, time and
//! states set by the importer, derivatives, event indicators, nominals and
//! fmi3UpdateDiscreteStates (the impacts, the sticking and the mode switches of the
//! model's `event_update`). Interface and state first, then every argument; a refused
//! call changes nothing.

use super::Phase::*;
use super::{CAT_EVENTS, FmiError, FmiResult, Instance, Interface, Phase, Status, allowed};
use fmu_model::model::{EventUpdate, Events, Model};

/// `M`'s Model Exchange declaration checked against its table (fmu-model's).
pub use fmu_model::layout::check_model_exchange;

/// The number of continuous states of `M` (0 without Model Exchange).
pub fn states<M: Model>() -> usize {
    M::model_exchange().map_or(0, |i| i.number_of_states)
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

/// Refuses a value the model computed that is not finite.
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
    fn require_me(&self, function: &str, phases: &[Phase]) -> FmiResult<()> {
        self.require_for(function, Interface::ModelExchange, phases)
    }

    /// Runs `f` on the model as it stands; in initialization mode on a copy initialized
    /// as fmi3ExitInitializationMode would, dropped afterwards.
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

    fn failed(&mut self, function: &str, message: String) -> FmiError {
        self.phase = Error;
        FmiError::error(format!("{function} at t = {}: {message}", self.time))
    }

    /// fmi3EnterEventMode: Model Exchange from continuous-time mode (Co-Simulation has no
    /// event mode here: `hasEventMode` is false).
    pub fn enter_event_mode(&mut self) -> FmiResult<()> {
        self.require_me("fmi3EnterEventMode", allowed::ENTER_EVENT_MODE)?;
        self.phase = EventMode;
        self.last_successful_time = self.time;
        Ok(())
    }

    pub fn enter_continuous_time_mode(&mut self) -> FmiResult<()> {
        self.require_me(
            "fmi3EnterContinuousTimeMode",
            allowed::ENTER_CONTINUOUS_TIME_MODE,
        )?;
        self.phase = ContinuousTimeMode;
        Ok(())
    }

    /// fmi3UpdateDiscreteStates: [`Model::event_update`] at the current time and states;
    /// a failure is final (the error state), the model kept as before the call.
    pub fn update_discrete_states(&mut self) -> FmiResult<EventUpdate> {
        const F: &str = "fmi3UpdateDiscreteStates";
        self.require_me(F, allowed::UPDATE_DISCRETE_STATES)?;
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

    fn check_event_update(&self, update: EventUpdate) -> Result<EventUpdate, String> {
        if let Some(te) = update.next_time_event
            && !(te.is_finite() && te >= self.time)
        {
            return Err(format!(
                "the next time event {te} is not a finite time >= now"
            ));
        }
        let mut x = vec![0.0; states::<M>()];
        self.model.continuous_states(&mut x);
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(update),
            Some(i) => Err(format!(
                "the event update left continuous state {i} = {}",
                x[i]
            )),
        }
    }

    /// fmi3CompletedIntegratorStep: (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&mut self) -> FmiResult<(bool, bool)> {
        const F: &str = "fmi3CompletedIntegratorStep";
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

    /// fmi3SetTime: finite, not before the last event or completed integrator step.
    pub fn set_time(&mut self, t: f64) -> FmiResult<()> {
        const F: &str = "fmi3SetTime";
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

    /// fmi3SetContinuousStates: all finite, as many as the model has, held finite.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> FmiResult<()> {
        const F: &str = "fmi3SetContinuousStates";
        self.require_me(F, allowed::SET_CONTINUOUS_STATES)?;
        check_len(F, "continuousStates", x.len(), states::<M>())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(FmiError::error(format!(
                "{F}: continuousStates[{i}] = {} rejected: states must be finite",
                x[i]
            )));
        }
        let mut model = self.model.clone();
        model
            .set_continuous_states(x)
            .map_err(|m| FmiError::error(format!("{F}: {m}; the old states are kept")))?;
        let mut held = vec![0.0; x.len()];
        model.continuous_states(&mut held);
        check_finite(F, "the states held", &held)?;
        self.model = model;
        self.dirty = true;
        Ok(())
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi3GetContinuousStateDerivatives";
        self.require_me(F, allowed::GET_STATES)?;
        check_len(F, "derivatives", dx.len(), states::<M>())?;
        self.on_current_model(F, |m| m.derivatives(dx))?;
        check_finite(F, "derivatives", dx)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi3GetEventIndicators";
        self.require_me(F, allowed::GET_STATES)?;
        let n = M::model_exchange().map_or(0, |i| i.number_of_event_indicators);
        check_len(F, "eventIndicators", z.len(), n)?;
        self.on_current_model(F, |m| m.event_indicators(z))?;
        check_finite(F, "eventIndicators", z)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi3GetContinuousStates";
        self.require_me(F, allowed::GET_STATES)?;
        check_len(F, "continuousStates", x.len(), states::<M>())?;
        self.on_current_model(F, |m| {
            m.continuous_states(x);
            Ok(())
        })?;
        check_finite(F, "continuousStates", x)
    }

    pub fn get_nominals(&mut self, n: &mut [f64]) -> FmiResult<()> {
        const F: &str = "fmi3GetNominalsOfContinuousStates";
        self.require_me(F, allowed::GET_NOMINALS)?;
        check_len(F, "nominals", n.len(), states::<M>())?;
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

    /// fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators (any state).
    pub fn counts(&self, function: &str) -> FmiResult<(usize, usize)> {
        self.require_me(function, super::allowed::ANY)?;
        let info = M::model_exchange();
        Ok((
            info.map_or(0, |i| i.number_of_states),
            info.map_or(0, |i| i.number_of_event_indicators),
        ))
    }
}
