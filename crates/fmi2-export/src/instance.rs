//! One FMU instance: the FMI 2.0 Co-Simulation and Model Exchange state machines around
//! a [`Model`], in safe Rust. Every FMI call of the C layer maps to one method here; each
//! checks that the call is legal for the instance's interface and in its current state
//! and that its arguments are valid, and changes nothing when it returns an error (except
//! a failed doStep or event update, which the standard makes final: the error state). The
//! Model Exchange calls are in `model_exchange.rs`, the get/set of variables in
//! `values.rs`, the saved state in `snapshot.rs`.

use crate::model::{Events, LOG_CATEGORIES, Model, StepOutcome};

/// Status of a call (`fmi2Status` without `fmi2Pending`: no asynchronous steps) and the
/// error of a refused call: fmu-model's, the same in every FMI version.
pub use fmu_model::status::{FmiError, FmiResult, Status};

/// States of the FMI 2.0 Co-Simulation state machine (sec. 4.2.4 of the standard) and of
/// the Model Exchange one (sec. 3.2.3: `EventMode`, `ContinuousTimeMode`). `stepInProgress`
/// and `stepCanceled` never occur: doStep is synchronous.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
}

impl Phase {
    /// After a successful fmi2ExitInitializationMode, before fmi2Terminate.
    pub fn initialized(self) -> bool {
        matches!(
            self,
            StepComplete | StepFailed | EventMode | ContinuousTimeMode
        )
    }
}

/// The interface an instance was created for (fmi2Instantiate's fmuType).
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

use Phase::*;

mod directional;
mod errors;
mod model_exchange;
mod snapshot;
mod values;

pub use model_exchange::{check_model_exchange, state_layout};
pub use snapshot::Snapshot;
pub use values::Typed;

/// Where each group of calls is legal (the tables of sec. 4.2.4 and 3.2.3; the phases of
/// one interface never occur in an instance of the other).
pub mod allowed {
    use super::Phase::{self, *};
    pub const SETUP: &[Phase] = &[Instantiated];
    pub const EXIT_INIT: &[Phase] = &[InitializationMode];
    pub const TERMINATE: &[Phase] = &[StepComplete, StepFailed, EventMode, ContinuousTimeMode];
    pub const RESET: &[Phase] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    pub const GET: &[Phase] = &[
        InitializationMode,
        StepComplete,
        StepFailed,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    pub const SET: &[Phase] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
    ];
    /// fmi2SetInteger, fmi2SetBoolean, fmi2SetString: as fmi2SetReal, but not in
    /// continuous-time mode (sec. 3.2.3: only Reals, continuous inputs, change there).
    pub const SET_DISCRETE: &[Phase] = &[Instantiated, InitializationMode, StepComplete, EventMode];
    pub const FMU_STATE: &[Phase] = RESET;
    pub const DO_STEP: &[Phase] = &[StepComplete];
    pub const STATUS: &[Phase] = &[StepComplete, StepFailed, Terminated];
    pub const INPUT_DERIVATIVES: &[Phase] = SET;
    pub const OUTPUT_DERIVATIVES: &[Phase] = &[StepComplete, StepFailed, Terminated, Error];
    pub const DEBUG_LOGGING: &[Phase] = RESET;
    /// fmi2GetDirectionalDerivative, both interfaces: where the values can be read.
    pub const DIRECTIONAL: &[Phase] = GET;
    // Model Exchange only (sec. 3.2.3).
    pub const ENTER_EVENT_MODE: &[Phase] = &[EventMode, ContinuousTimeMode];
    pub const NEW_DISCRETE_STATES: &[Phase] = &[EventMode];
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
    pub const GET_EVENT_INDICATORS: &[Phase] = GET_STATES;
    pub const GET_DERIVATIVES: &[Phase] = &[EventMode, ContinuousTimeMode, Terminated, Error];
    pub const GET_NOMINALS: &[Phase] = &[
        Instantiated,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
}

/// One instance of model `M`.
pub struct Instance<M: Model> {
    pub name: String,
    model: M,
    interface: Interface,
    phase: Phase,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    dirty: bool,
    log_on: [bool; LOG_CATEGORIES.len()],
    /// Messages produced by the last call (events, discards), drained by the C layer.
    pub pending_logs: Vec<(Status, &'static str, String)>,
}

const CAT_EVENTS: usize = 3;
const CAT_CALLS: usize = 4;

impl<M: Model> Instance<M> {
    /// A Co-Simulation instance.
    pub fn new(name: &str, logging_on: bool) -> Self {
        Self::new_for(name, logging_on, Interface::CoSimulation)
    }

    /// An instance for `interface` (the C layer has checked that the model provides it).
    pub fn new_for(name: &str, logging_on: bool, interface: Interface) -> Self {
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

    /// Marks the instance failed: after an internal error only the calls of the error
    /// state of FMI 2.0 remain legal (the getters, fmi2Reset, fmi2FreeInstance, the FMU
    /// state functions, fmi2SetDebugLogging: the tables of [`allowed`] that list `Error`).
    pub fn fail(&mut self) {
        self.phase = Error;
    }

    /// Checks that `function` may be called in the current state. Inlined: with the
    /// constant tables of [`allowed`] the check folds into a few compares.
    #[inline]
    pub fn require(&self, function: &str, phases: &[Phase]) -> FmiResult<()> {
        if phases.contains(&self.phase) {
            Ok(())
        } else {
            Err(self.not_allowed(function, phases))
        }
    }

    /// [`require`](Self::require) for a Co-Simulation function: an error on a Model
    /// Exchange instance.
    #[inline]
    pub fn require_cs(&self, function: &str, phases: &[Phase]) -> FmiResult<()> {
        self.require_interface(function, Interface::CoSimulation)?;
        self.require(function, phases)
    }

    /// Checks that the instance was created for `interface`, the only one `function`
    /// belongs to.
    #[inline]
    pub fn require_interface(&self, function: &str, interface: Interface) -> FmiResult<()> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(self.wrong_interface(function, interface))
        }
    }

    #[cold]
    #[inline(never)]
    fn wrong_interface(&self, function: &str, interface: Interface) -> FmiError {
        FmiError::error(format!(
            "{function} is a {} function: this instance was instantiated for {}",
            interface.name(),
            self.interface.name()
        ))
    }

    #[cold]
    #[inline(never)]
    fn not_allowed(&self, function: &str, phases: &[Phase]) -> FmiError {
        FmiError::error(format!(
            "{function} is not allowed in state {:?} (allowed in: {})",
            self.phase,
            phases
                .iter()
                .map(|p| format!("{p:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> FmiResult<()> {
        self.require("fmi2SetDebugLogging", allowed::DEBUG_LOGGING)?;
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
                        "fmi2SetDebugLogging: unknown log category \"{cat}\" (known: {})",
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

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> FmiResult<()> {
        self.require("fmi2SetupExperiment", allowed::SETUP)?;
        if !start_time.is_finite() {
            return Err(FmiError::error(format!(
                "fmi2SetupExperiment: startTime = {start_time} is not finite"
            )));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return Err(FmiError::error(format!(
                "fmi2SetupExperiment: stopTime = {stop} must be finite and >= startTime = {start_time}"
            )));
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        self.time = start_time;
        self.last_successful_time = start_time;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> FmiResult<()> {
        self.require("fmi2EnterInitializationMode", allowed::SETUP)?;
        self.phase = InitializationMode;
        self.dirty = true;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> FmiResult<()> {
        self.require("fmi2ExitInitializationMode", allowed::EXIT_INIT)?;
        self.initialize_model()
            .map_err(|m| FmiError::error(format!("fmi2ExitInitializationMode: {m}")))
    }

    /// The work of fmi2ExitInitializationMode once the call is legal: [`Model::initialize`]
    /// on a copy, kept only if it succeeds; the model's message otherwise.
    pub(crate) fn initialize_model(&mut self) -> Result<(), String> {
        self.model = self.initialized_model()?;
        self.phase = match self.interface {
            Interface::CoSimulation => StepComplete,
            Interface::ModelExchange => EventMode,
        };
        self.dirty = true;
        Ok(())
    }

    /// A copy of the model as fmi2ExitInitializationMode leaves it:
    /// [`Model::initialize`], and for Model Exchange [`Model::enter_model_exchange`].
    fn initialized_model(&self) -> Result<M, String> {
        self.initialized_from(self.model.clone())
    }

    /// `model` (a copy of this instance's, changed) as fmi2ExitInitializationMode would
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
        self.require("fmi2Terminate", allowed::TERMINATE)?;
        self.phase = Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> FmiResult<()> {
        self.require("fmi2Reset", allowed::RESET)?;
        let log_on = self.log_on;
        *self = Self::new_for(&self.name, false, self.interface);
        self.log_on = log_on;
        Ok(())
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> FmiResult<Status> {
        self.require_cs("fmi2DoStep", allowed::DO_STEP)?;
        let t_end = fmu_model::step::check_step("fmi2DoStep", t, h, self.time, self.stop_time)?;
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
                self.last_successful_time = t_end;
                Ok(Status::Ok)
            }
            Ok(StepOutcome::Discard { t_reached, message }) => {
                self.time = t_reached;
                self.last_successful_time = t_reached;
                self.phase = StepFailed;
                Err(FmiError {
                    status: Status::Discard,
                    message: format!("fmi2DoStep: step discarded at t = {t_reached}: {message}"),
                })
            }
            Err(message) => {
                self.phase = Error;
                Err(FmiError::error(format!(
                    "fmi2DoStep at t = {}: {message}",
                    self.time
                )))
            }
        }
    }

    pub fn last_successful_time(&self) -> FmiResult<f64> {
        self.require_cs("fmi2GetRealStatus", allowed::STATUS)?;
        Ok(self.last_successful_time)
    }

    /// A status query that this FMU cannot answer: fmi2Discard, as FMI 2.0 prescribes
    /// (sec. 4.2.3: "If a status is required which cannot be retrieved by the slave, it
    /// returns fmi2Discard"), once the call is allowed in the state; fmi2Error for a call
    /// out of sequence or a `kind` that is no fmi2StatusKind.
    pub fn unavailable_status(&self, function: &str, kind: u32, why: &str) -> FmiError {
        const KINDS: [&str; 4] = [
            "fmi2DoStepStatus",
            "fmi2PendingStatus",
            "fmi2LastSuccessfulTime",
            "fmi2Terminated",
        ];
        if let Err(e) = self.require_cs(function, allowed::STATUS) {
            return e;
        }
        match KINDS.get(kind as usize) {
            None => FmiError::error(format!(
                "{function}: status kind {kind} is no fmi2StatusKind (0 = fmi2DoStepStatus .. \
                 3 = fmi2Terminated)"
            )),
            Some(name) => FmiError {
                status: Status::Discard,
                message: format!("{function}: {name} (status kind {kind}) cannot be given: {why}"),
            },
        }
    }

    pub fn terminated_status(&self) -> FmiResult<bool> {
        self.require_cs("fmi2GetBooleanStatus", allowed::STATUS)?;
        Ok(false)
    }

    pub fn snapshot(&self) -> FmiResult<Snapshot<M>> {
        self.require("fmi2GetFMUstate", allowed::FMU_STATE)?;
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
        self.require("fmi2SetFMUstate", allowed::FMU_STATE)?;
        self.check_interface_of("fmi2SetFMUstate", s)?;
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
