//! A saved FMU state ([`Snapshot`]) and the checks of one decoded from bytes.

use super::Phase::{self, *};
use super::{Interface, Model};

/// A saved FMU state: everything that determines the future of the instance.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Snapshot<M> {
    pub interface: Interface,
    pub phase: Phase,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub model: M,
}

impl<M: Model> Snapshot<M> {
    /// Checks a snapshot decoded from bytes for what an instance can never be in: times
    /// that are not finite or out of order, a settable variable that is not finite or
    /// outside its declared range (what `set` refuses), and whatever the model refuses
    /// ([`Model::validate_restored`]), a phase of the other interface. (Outputs are not checked: fmi2GetReal refuses a
    /// non-finite one anyway, and a valid state can have one for extreme inputs.)
    pub fn validate(&self) -> Result<(), String> {
        let foreign = match self.interface {
            Interface::CoSimulation => matches!(self.phase, EventMode | ContinuousTimeMode),
            Interface::ModelExchange => matches!(self.phase, StepComplete | StepFailed),
        };
        if self.interface == Interface::ModelExchange && M::model_exchange().is_none() {
            return Err("a Model Exchange state of a Co-Simulation-only FMU".into());
        }
        if foreign {
            return Err(format!(
                "phase {:?} does not exist in {}",
                self.phase,
                self.interface.name()
            ));
        }
        let times = fmu_model::state::SavedTimes {
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
        };
        // (Model Exchange: an integrator may evaluate past stopTime, see set_time.)
        fmu_model::state::check_restored(
            &self.model,
            &times,
            matches!(self.phase, Instantiated | InitializationMode),
            self.interface == Interface::CoSimulation,
            self.phase.initialized() || self.phase == Terminated,
        )
    }
}
