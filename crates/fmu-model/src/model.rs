//! What a model provides: its variable table, its metadata and four behaviours.
//!
//! Everything here is safe Rust. The variable table is the single source of truth of a
//! model's interface: it drives get/set dispatch, value-reference lookup, the checks
//! on what may be set when, the generated `modelDescription.xml` and the GUID.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// FMI 2.0 causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
        }
    }
}

/// FMI 2.0 variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

/// Typed accessors of one variable of model `M`: a getter and, for variables that may be
/// set (parameters and inputs), a setter.
pub struct Access<M, T> {
    pub get: fn(&M) -> T,
    pub set: Option<fn(&mut M, T)>,
}

/// The value of a variable, by FMI base type.
pub enum Value<M> {
    Real(Access<M, f64>),
    Integer(Access<M, i32>),
    Boolean(Access<M, bool>),
    String(Access<M, String>),
}

/// The FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    /// The FMI type name (`Real`, `Integer`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
}

impl<M> Value<M> {
    /// The FMI base type of the variable.
    pub fn kind(&self) -> Kind {
        match self {
            Self::Real(_) => Kind::Real,
            Self::Integer(_) => Kind::Integer,
            Self::Boolean(_) => Kind::Boolean,
            Self::String(_) => Kind::String,
        }
    }

    /// The FMI type name of the variable (`Real`, `Integer`, ...).
    pub fn type_name(&self) -> &'static str {
        self.kind().name()
    }

    /// Whether the variable has a setter.
    pub fn settable(&self) -> bool {
        match self {
            Self::Real(a) => a.set.is_some(),
            Self::Integer(a) => a.set.is_some(),
            Self::Boolean(a) => a.set.is_some(),
            Self::String(a) => a.set.is_some(),
        }
    }
}

/// One row of a model's variable table. The value reference of a variable is its
/// position in the table (unique across all types).
pub struct Variable<M> {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    /// Unit of a Real (declared in `UnitDefinitions`); `None` for dimensionless.
    pub unit: Option<&'static str>,
    /// Declared range (Real and Integer), written to the modelDescription and enforced
    /// when the value is set.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The inputs (by name) this output or derivative depends on directly: the input
    /// part of its `dependencies` in `<Outputs>`, `<Derivatives>` and `<InitialUnknowns>`
    /// (what a Co-Simulation master reads to find algebraic loops). Inputs only (the
    /// table rules of `jointdf-fmus` check it): the states go to
    /// [`depends_on_states`](Self::depends_on_states).
    pub depends_on: &'static [&'static str],
    /// The continuous states (by the name of the state variable, the one a derivative is
    /// [`derivative_of`](Self::derivative_of)) this output or derivative depends on, the
    /// modes held: the Model Exchange knowns beside the inputs (FMI 2.0 sec. 2.2.8 / 3.3.1).
    /// Written, with [`depends_on`](Self::depends_on), in `<Outputs>` and `<Derivatives>`;
    /// not in `<InitialUnknowns>`, where the states (`initial="calculated"`) are unknowns,
    /// not knowns. An output that *is* a state depends on that state (itself). A superset
    /// is correct (a solver's sparsity is then only less sparse), a missing state is
    /// not: for a model whose structure depends on parameters or modes, list the union.
    pub depends_on_states: &'static [&'static str],
    /// For a derivative: the name of the state variable it is the time derivative of
    /// (`derivative="<index>"` in the modelDescription). The continuous-state vector is
    /// the list of these states, in the order of the derivative variables in the table.
    pub derivative_of: Option<&'static str>,
    pub value: Value<M>,
}

impl<M> Variable<M> {
    /// A variable with the usual defaults for its causality: parameters fixed, inputs
    /// and outputs continuous, no unit, no range, no dependencies.
    pub const fn new(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        value: Value<M>,
    ) -> Self {
        let variability = match (causality, &value) {
            (Causality::Parameter, _) => Variability::Fixed,
            (_, Value::Real(_)) => Variability::Continuous,
            _ => Variability::Discrete,
        };
        Self {
            name,
            description,
            causality,
            variability,
            unit: None,
            min: None,
            max: None,
            depends_on: &[],
            depends_on_states: &[],
            derivative_of: None,
            value,
        }
    }

    /// A settable Real (parameter or input).
    pub const fn real(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        get: fn(&M) -> f64,
        set: fn(&mut M, f64),
    ) -> Self {
        Self::new(
            name,
            causality,
            description,
            Value::Real(Access {
                get,
                set: Some(set),
            }),
        )
    }

    /// A Real output.
    pub const fn real_out(
        name: &'static str,
        description: &'static str,
        get: fn(&M) -> f64,
    ) -> Self {
        Self::new(
            name,
            Causality::Output,
            description,
            Value::Real(Access { get, set: None }),
        )
    }

    /// A Real local (a state or a derivative that is no output): read-only, like an
    /// output.
    pub const fn real_local(name: &'static str, about: &'static str, get: fn(&M) -> f64) -> Self {
        let mut v = Self::real_out(name, about, get);
        v.causality = Causality::Local;
        v
    }

    /// A settable Integer (parameter or input).
    pub const fn integer(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
    ) -> Self {
        Self::new(
            name,
            causality,
            description,
            Value::Integer(Access {
                get,
                set: Some(set),
            }),
        )
    }

    /// An Integer output.
    pub const fn integer_out(
        name: &'static str,
        description: &'static str,
        get: fn(&M) -> i32,
    ) -> Self {
        Self::new(
            name,
            Causality::Output,
            description,
            Value::Integer(Access { get, set: None }),
        )
    }

    /// A settable Boolean (parameter or input).
    pub const fn boolean(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        get: fn(&M) -> bool,
        set: fn(&mut M, bool),
    ) -> Self {
        Self::new(
            name,
            causality,
            description,
            Value::Boolean(Access {
                get,
                set: Some(set),
            }),
        )
    }

    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    pub const fn range(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }

    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// The inputs this output or derivative depends on directly (see the field).
    pub const fn depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.depends_on = inputs;
        self
    }

    /// The continuous states this output or derivative depends on (see the field).
    pub const fn depends_on_states(mut self, states: &'static [&'static str]) -> Self {
        self.depends_on_states = states;
        self
    }

    /// This variable is the time derivative of the state variable named `state`.
    pub const fn derivative_of(mut self, state: &'static str) -> Self {
        self.derivative_of = Some(state);
        self
    }

    /// The `initial` attribute this variable gets: `exact` for parameters and inputs,
    /// `calculated` for outputs and locals.
    pub fn initial(&self) -> &'static str {
        match self.causality {
            Causality::Parameter | Causality::Input => "exact",
            Causality::Output | Causality::Local => "calculated",
        }
    }

    /// Whether a start value is written (parameters and inputs).
    pub fn has_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }
}

/// Static metadata of a model.
pub struct ModelInfo {
    pub model_identifier: &'static str,
    pub model_name: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub author: &'static str,
    pub default_stop_time: f64,
    pub default_step_size: f64,
    /// Whether the model saves and restores its state (fmi2Get/SetFMUstate, serialization).
    pub can_get_and_set_fmu_state: bool,
    /// HTML fragment with the model's equations, placed in documentation/index.html
    /// before the generated variable table.
    pub documentation_html: &'static str,
}

/// Log categories every FMU declares (in this order in the modelDescription).
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    (
        "logStatusError",
        "Errors: calls that fail and why (always logged)",
    ),
    ("logStatusWarning", "Warnings"),
    (
        "logStatusDiscard",
        "Steps that could not be completed (always logged)",
    ),
    (
        "logEvents",
        "Model events: impacts, stick/slip, mode switches",
    ),
    ("logCalls", "Every FMI call with its arguments"),
];

/// What a doStep achieved.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step was completed.
    Done,
    /// Only part of the step was done: the model stands consistently at `t_reached`
    /// (reported as fmi2LastSuccessfulTime) and says why.
    Discard { t_reached: f64, message: String },
}

/// Messages a model wants logged under the `logEvents` category.
#[derive(Default)]
pub struct Events {
    pub messages: Vec<String>,
    pub enabled: bool,
}

impl Events {
    /// Log an event message (formatted only when the category is on).
    pub fn log(&mut self, message: impl FnOnce() -> String) {
        if self.enabled {
            self.messages.push(message());
        }
    }
}

/// What a model declares for Model Exchange.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelExchangeInfo {
    pub number_of_states: usize,
    pub number_of_event_indicators: usize,
    pub provides_directional_derivative: bool,
    pub completed_integrator_step_not_needed: bool,
}

/// What fmi2NewDiscreteStates reports (fmi2EventInfo).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// The continuous states were reset (an impact, a stop): valuesOfContinuousStatesChanged.
    pub states_changed: bool,
    /// newDiscreteStatesNeeded: call event_update again (the layer loops on fmi2NewDiscreteStates).
    pub again: bool,
    pub terminate: bool,
    pub next_time_event: Option<f64>,
    /// nominalsOfContinuousStatesChanged
    pub nominals_changed: bool,
}

/// A model exported as an FMI 2.0 Co-Simulation FMU, and optionally Model Exchange
/// (the `model_exchange` .. `directional_derivative` methods, whose defaults are those of
/// a Co-Simulation-only model).
///
/// The model's struct holds its parameters, inputs and internal state; `Clone` gives
/// fmi2GetFMUstate, serde gives the serialized FMU state (validated on the way in).
pub trait Model: Clone + Serialize + DeserializeOwned + 'static {
    /// Static metadata.
    fn info() -> &'static ModelInfo;

    /// The variable table; the value reference of a variable is its index.
    fn variables() -> &'static [Variable<Self>];

    /// A fresh instance with every variable at its start value.
    fn new() -> Self;

    /// Called by fmi2ExitInitializationMode at `start_time`: validate the parameters
    /// (an error names the offending parameter) and set up the initial state.
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;

    /// Called after a tunable parameter changed while stepping: validate it.
    fn retune(&mut self) -> Result<(), String> {
        Ok(())
    }

    /// Checks a model decoded from a serialized FMU state (fmi2DeSerializeFMUstate) before
    /// it is accepted: what `new`, `set`, `initialize` and `do_step` never produce must be
    /// refused here (the checksum only proves the bytes were not damaged by accident).
    /// `initialized`: the state was saved after fmi2ExitInitializationMode succeeded, so
    /// the checks of `initialize` hold. The export layer has already checked the times and
    /// that every settable variable is finite and in its declared range. The default
    /// accepts: override it for internal state (an integral, a simulated arm) the variable
    /// table does not show.
    fn validate_restored(&self, initialized: bool) -> Result<(), String> {
        let _ = initialized;
        Ok(())
    }

    /// Recompute outputs after inputs changed (called lazily before a get).
    fn update_outputs(&mut self) {}

    /// Advance from `t` to `t + h` with the inputs held constant.
    fn do_step(&mut self, t: f64, h: f64, events: &mut Events) -> Result<StepOutcome, String>;

    /// Some(..) when the FMU also provides Model Exchange.
    fn model_exchange() -> Option<&'static ModelExchangeInfo> {
        None
    }

    /// Called by fmi2ExitInitializationMode instead of nothing when instantiated as ME,
    /// after `initialize` (default: nothing).
    fn enter_model_exchange(&mut self) -> Result<(), String> {
        Ok(())
    }

    /// fmi2SetTime.
    fn set_time(&mut self, t: f64) {
        let _ = t;
    }

    /// fmi2GetContinuousStates (x.len() == number_of_states, checked by the layer).
    fn continuous_states(&self, x: &mut [f64]) {
        let _ = x;
    }

    /// fmi2SetContinuousStates (finite values, checked by the layer). An Err is fmi2Error
    /// and the layer keeps the previous states (it restores a clone).
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        let _ = x;
        Ok(())
    }

    /// fmi2GetDerivatives at the current time, states and inputs, modes held.
    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        let _ = dx;
        Ok(())
    }

    /// fmi2GetEventIndicators, modes held (a sign change = a state event).
    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), String> {
        let _ = z;
        Ok(())
    }

    /// fmi2GetNominalsOfContinuousStates (default 1.0 each, filled by the layer if not
    /// overridden).
    fn nominals(&self, n: &mut [f64]) {
        n.fill(1.0)
    }

    /// fmi2NewDiscreteStates: apply the resets and mode switches of the events whose
    /// indicators crossed (or of time events), at the current time and state.
    fn event_update(&mut self, events: &mut Events) -> Result<EventUpdate, String> {
        let _ = events;
        Ok(EventUpdate::default())
    }

    /// fmi2CompletedIntegratorStep: Ok(true) asks for event mode (enterEventMode).
    fn completed_integrator_step(&mut self) -> Result<bool, String> {
        Ok(false)
    }

    /// fmi2GetDirectionalDerivative: for each `unknown` value reference, the sum over
    /// `known` value references of d unknown / d known * dv_known\[j\]. Knowns are states or
    /// inputs; unknowns are derivatives or outputs (the layer checks that the references
    /// exist and are Reals, and the lengths).
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        let _ = (unknowns, knowns, dv_known, dv_unknown);
        Err("fmi2GetDirectionalDerivative is not provided by this model".into())
    }
}
