//! One FMI 3.0 instance: the Co-Simulation (without event mode) and Model Exchange state
//! machines of FMI 3.0 sec. 3.2 and 4.2 around a [`Model`], in safe Rust. Every call of
//! the C layer maps to one method here; each checks the interface and the state first,
//! then every argument, and changes nothing when it returns an error (except a doStep or
//! an event update that fails inside the model: the error state, as the standard says).
//! The setting of variables is `fmu_model::values` (the instance's state mapped to a
//! [`Stage`](fmu_model::values::Stage)), the state format `fmu_model::state`.
//! Get/set are in `values.rs`, the Model Exchange calls in `model_exchange.rs`, the
//! directional and adjoint derivatives in `derivatives.rs`, the saved state in
//! `snapshot.rs`.

use fmu_model::model::{Events, LOG_CATEGORIES, Model, StepOutcome};
pub use fmu_model::status::{FmiError, FmiResult, Status};

mod derivatives;
mod model_exchange;
mod snapshot;
pub mod values;

pub use model_exchange::check_model_exchange;
pub use snapshot::Snapshot;

/// States of the FMI 3.0 state machine that this FMU reaches (no configuration modes,
/// no clocks; Co-Simulation has no event mode: `hasEventMode` is false).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    /// Model Exchange only.
    EventMode,
    /// Model Exchange only.
    ContinuousTimeMode,
    /// Co-Simulation only.
    StepMode,
    Terminated,
    Error,
}

use Phase::*;

impl Phase {
    /// After a successful fmi3ExitInitializationMode, before fmi3Terminate.
    pub fn initialized(self) -> bool {
        matches!(self, EventMode | ContinuousTimeMode | StepMode)
    }
}

/// The interface an instance was created for (fmi3InstantiateModelExchange or
/// fmi3InstantiateCoSimulation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }
}

/// Where each group of calls is legal (FMI 3.0 sec. 3.2 and 4.2; the phases of one
/// interface never occur in an instance of the other).
pub mod allowed {
    use super::Phase::{self, *};
    pub const ENTER_INIT: &[Phase] = &[Instantiated];
    pub const EXIT_INIT: &[Phase] = &[InitializationMode];
    pub const TERMINATE: &[Phase] = &[EventMode, ContinuousTimeMode, StepMode];
    pub const ANY: &[Phase] = &[
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        StepMode,
        Terminated,
        Error,
    ];
    pub const GET: &[Phase] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        StepMode,
        Terminated,
        Error,
    ];
    pub const SET: &[Phase] = &[
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        StepMode,
    ];
    /// fmi3SetInt32, fmi3SetBoolean: not in continuous-time mode (only continuous
    /// Float64 inputs change there).
    pub const SET_DISCRETE: &[Phase] = &[Instantiated, InitializationMode, EventMode, StepMode];
    pub const DO_STEP: &[Phase] = &[StepMode];
    pub const DERIVATIVES: &[Phase] = GET;
    pub const ENTER_EVENT_MODE: &[Phase] = &[ContinuousTimeMode];
    pub const UPDATE_DISCRETE_STATES: &[Phase] = &[EventMode];
    pub const ENTER_CONTINUOUS_TIME_MODE: &[Phase] = &[EventMode];
    pub const COMPLETED_INTEGRATOR_STEP: &[Phase] = &[ContinuousTimeMode];
    pub const SET_TIME: &[Phase] = &[EventMode, ContinuousTimeMode];
    pub const SET_CONTINUOUS_STATES: &[Phase] = &[ContinuousTimeMode];
    pub const GET_STATES: &[Phase] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    pub const GET_NOMINALS: &[Phase] = &[
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
}

const CAT_EVENTS: usize = 3;
const CAT_CALLS: usize = 4;

/// One instance of model `M`.
pub struct Instance<M: Model> {
    pub name: String,
    model: M,
    interface: Interface,
    phase: Phase,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// Model Exchange: the time of the last event or completed integrator step (the
    /// earliest time fmi3SetTime accepts).
    last_successful_time: f64,
    dirty: bool,
    log_on: [bool; LOG_CATEGORIES.len()],
    /// Messages produced by the last call (events, discards), drained by the C layer.
    pub pending_logs: Vec<(Status, &'static str, String)>,
}

impl<M: Model> Instance<M> {
    /// An instance for `interface` (the C layer has checked that the model provides it).
    pub fn new(name: &str, logging_on: bool, interface: Interface) -> Self {
        Self {
            name: name.to_owned(),
            model: M::new(),
            interface,
            phase: Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            dirty: true,
            log_on: [logging_on; LOG_CATEGORIES.len()],
            pending_logs: Vec::new(),
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    /// Whether messages of `category` reach the logger. Errors and discards always do.
    pub fn logs(&self, category: &str) -> bool {
        match category {
            "logStatusError" | "logStatusDiscard" => true,
            _ => LOG_CATEGORIES
                .iter()
                .position(|(c, _)| *c == category)
                .is_some_and(|i| self.log_on[i]),
        }
    }

    pub fn logs_calls(&self) -> bool {
        self.log_on[CAT_CALLS]
    }

    /// The error state (after a panic): only the calls that list `Error` remain legal.
    pub fn fail(&mut self) {
        self.phase = Error;
    }

    /// Checks that `function` may be called in the current state.
    #[inline]
    pub fn require(&self, function: &str, phases: &[Phase]) -> FmiResult<()> {
        if phases.contains(&self.phase) {
            Ok(())
        } else {
            Err(self.not_allowed(function, phases))
        }
    }

    /// Checks that the instance was created for `interface`, then the state.
    #[inline]
    pub fn require_for(
        &self,
        function: &str,
        interface: Interface,
        phases: &[Phase],
    ) -> FmiResult<()> {
        if self.interface != interface {
            return Err(FmiError::error(format!(
                "{function} is a {} function: this instance was instantiated for {}",
                interface.name(),
                self.interface.name()
            )));
        }
        self.require(function, phases)
    }

    #[cold]
    #[inline(never)]
    fn not_allowed(&self, function: &str, phases: &[Phase]) -> FmiError {
        let names: Vec<String> = phases.iter().map(|p| format!("{p:?}")).collect();
        FmiError::error(format!(
            "{function} is not allowed in state {:?} (allowed in: {})",
            self.phase,
            names.join(", ")
        ))
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> FmiResult<()> {
        self.require("fmi3SetDebugLogging", allowed::ANY)?;
        if categories.is_empty() {
            self.log_on = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        let mut indices = Vec::with_capacity(categories.len());
        for cat in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == cat) {
                Some(i) => indices.push(i),
                None => {
                    return Err(FmiError::error(format!(
                        "fmi3SetDebugLogging: unknown log category \"{cat}\" (known: {})",
                        LOG_CATEGORIES.map(|(c, _)| c).join(", ")
                    )));
                }
            }
        }
        for i in indices {
            self.log_on[i] = on;
        }
        Ok(())
    }

    /// fmi3EnterInitializationMode: the experiment's times (checked) and the mode.
    pub fn enter_initialization_mode(&mut self, start: f64, stop: Option<f64>) -> FmiResult<()> {
        const F: &str = "fmi3EnterInitializationMode";
        self.require(F, allowed::ENTER_INIT)?;
        if !start.is_finite() {
            return Err(FmiError::error(format!(
                "{F}: startTime = {start} is not finite"
            )));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return Err(FmiError::error(format!(
                "{F}: stopTime = {stop} must be finite and >= startTime = {start}"
            )));
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.last_successful_time = start;
        self.phase = InitializationMode;
        self.dirty = true;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> FmiResult<()> {
        const F: &str = "fmi3ExitInitializationMode";
        self.require(F, allowed::EXIT_INIT)?;
        self.model = self
            .initialized_model()
            .map_err(|m| FmiError::error(format!("{F}: {m}")))?;
        self.phase = match self.interface {
            Interface::CoSimulation => StepMode,
            Interface::ModelExchange => EventMode,
        };
        self.dirty = true;
        Ok(())
    }

    /// A copy of the model as fmi3ExitInitializationMode leaves it: [`Model::initialize`],
    /// and for Model Exchange [`Model::enter_model_exchange`].
    fn initialized_model(&self) -> Result<M, String> {
        self.initialized_from(self.model.clone())
    }

    /// `model` (a copy of this instance's, changed) as fmi3ExitInitializationMode would
    /// leave it.
    fn initialized_from(&self, mut model: M) -> Result<M, String> {
        model.initialize(self.start_time)?;
        if self.interface == Interface::ModelExchange {
            model.enter_model_exchange()?;
            model.update_outputs();
        }
        Ok(model)
    }

    pub fn terminate(&mut self) -> FmiResult<()> {
        self.require("fmi3Terminate", allowed::TERMINATE)?;
        self.phase = Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> FmiResult<()> {
        self.require("fmi3Reset", allowed::ANY)?;
        let log_on = self.log_on;
        *self = Self::new(&self.name, false, self.interface);
        self.log_on = log_on;
        Ok(())
    }

    /// fmi3DoStep: the status (OK, or Discard with the message logged) and
    /// lastSuccessfulTime. A step the model discards leaves the instance in step mode at
    /// the time it reached.
    pub fn do_step(&mut self, t: f64, h: f64) -> FmiResult<(Status, f64)> {
        const F: &str = "fmi3DoStep";
        self.require_for(F, Interface::CoSimulation, allowed::DO_STEP)?;
        let t_end = fmu_model::step::check_step(F, t, h, self.time, self.stop_time)?;
        let mut events = Events {
            messages: Vec::new(),
            enabled: self.log_on[CAT_EVENTS],
        };
        let outcome = self
            .model
            .do_step(self.time, t_end - self.time, &mut events);
        for m in events.messages {
            self.pending_logs.push((Status::Ok, "logEvents", m));
        }
        self.dirty = true;
        match outcome {
            Ok(StepOutcome::Done) => {
                self.time = t_end;
                Ok((Status::Ok, t_end))
            }
            Ok(StepOutcome::Discard { t_reached, message }) => {
                self.time = t_reached;
                self.pending_logs.push((
                    Status::Discard,
                    "logStatusDiscard",
                    format!("{F}: step discarded at t = {t_reached}: {message}"),
                ));
                Ok((Status::Discard, t_reached))
            }
            Err(message) => {
                self.phase = Error;
                Err(FmiError::error(format!(
                    "{F} at t = {}: {message}",
                    self.time
                )))
            }
        }
    }

    pub fn snapshot(&self) -> FmiResult<Snapshot<M>> {
        self.require("fmi3GetFMUState", allowed::ANY)?;
        Ok(Snapshot {
            interface: self.interface,
            phase: self.phase,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            model: self.model.clone(),
        })
    }

    /// Refuses a state saved by an instance of the other interface.
    pub fn check_interface_of(&self, function: &str, s: &Snapshot<M>) -> FmiResult<()> {
        if s.interface == self.interface {
            return Ok(());
        }
        Err(FmiError::error(format!(
            "{function}: the state was saved by a {} instance, this one is {}",
            s.interface.name(),
            self.interface.name()
        )))
    }

    pub fn restore(&mut self, s: &Snapshot<M>) -> FmiResult<()> {
        self.require("fmi3SetFMUState", allowed::ANY)?;
        self.check_interface_of("fmi3SetFMUState", s)?;
        self.phase = s.phase;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.last_successful_time = s.last_successful_time;
        self.model.clone_from(&s.model);
        self.dirty = true;
        Ok(())
    }
}
