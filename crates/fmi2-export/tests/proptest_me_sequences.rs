//! Random FMI 2.0 **Model Exchange** call sequences, legal and illegal, on the three
//! shipped models (Robot2R, VSC, PID) instantiated as fmi2ModelExchange, driven through
//! the generic `extern "C"` functions of `abi` in-process, against an independent
//! reference state machine. The Co-Simulation counterpart is tests/proptest_sequences.rs.
//!
//! The reference is written from the FMI 2.0 standard, sec. 3.2.3 (the Model Exchange
//! states instantiated, initializationMode, eventMode, continuousTimeMode, terminated,
//! error, and the table of which function may be called in which of them, with its
//! footnotes on what may be set where; the continuous states and their derivatives are
//! read from the variable table's `derivative_of`, as an importer reads `<Derivatives>`),
//! not from `instance.rs`, plus the project's documented contract (README "Model
//! Exchange", ARCHITECTURE "Decisions"):
//! - a refused call returns fmi2Error, logs an error and changes nothing (byte for byte
//!   on the serialized FMU state); the instance carries on in its state;
//! - fmi2SetTime refuses a time that is not finite or before the last event (entering
//!   event mode, the end of initialization) or completed integrator step; it may go back
//!   within a step;
//! - states must be finite and as many as the model has; a state an importer may not
//!   change (a slaved motor) is ignored, but the link positions and the PID's integral
//!   are taken as given; setting the states the FMU returned changes nothing;
//! - directional derivatives: knowns are Real states or inputs, unknowns Real derivatives
//!   or outputs, the seed finite; a saved state restores only into an instance of its own
//!   interface; the Co-Simulation functions are fmi2Error on a Model Exchange instance.
//!
//! What an accepted call must give, from the standard: values read with fmi2OK are
//! finite (nominals > 0), inputs and parameters read back as set, fmi2GetReal of a state
//! or derivative is what fmi2GetContinuousStates / fmi2GetDerivatives give; the mode
//! switches, fmi2ExitInitializationMode and fmi2CompletedIntegratorStep leave the states
//! as they were, fmi2NewDiscreteStates too unless it says it changed them (and the
//! nominals); fmi2SetFMUstate gives back the instance as saved and fmi2Reset a new one
//! (byte for byte), fmi2SerializeFMUstate the state as saved.
//!
//! Besides the single calls, an "integrator" move (explicit Euler steps: fmi2SetTime
//! forward, fmi2SetContinuousStates from fmi2GetDerivatives, a sign change of an event
//! indicator or fmi2CompletedIntegratorStep's enterEventMode handled by the event
//! iteration; sometimes a step rejected and gone back, where the model must give the
//! derivatives and indicators it gave there) takes the sequences through the models'
//! events (backlash impacts, friction stops and breakaways) instead of idling. A
//! "diverge" move (states at the largest finite double, then the event iteration) makes
//! Robot2R's event update fail: about a fifth of its sequences reach the error state
//! (regressions.rs measures it), where the table's error column decides again: the
//! calls that would continue the simulation are refused (fmi2Error, the serialized state
//! unchanged), the getters and FMU state functions are accepted, fmi2SetFMUstate gives
//! back a state saved before and fmi2Reset a new instance (FMI 2.0 sec. 2.1.3). Every
//! sequence runs on two instances at once, interleaved, each on a thread that must end
//! within 30 s: every status and every value read must be bit-identical; a third
//! instance beside them must be unchanged by their failures and work on as a new one.
#![allow(unsafe_code)]

use fmi_sys::fmi2 as sys;
use fmi2_export::{Causality, Model, Value, Variability, Variable, abi};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use proptest::prelude::*;

mod proptest_common;

use proptest_common::{
    Pick, Shadow, Val, assignments, config, in_declared_range, n_vars, pick, take_logs, vrs,
};

const OK: u32 = sys::fmi2Status_fmi2OK;
const ERROR: u32 = sys::fmi2Status_fmi2Error;

// ---------------------------------------------------------- the reference machine

/// The Model Exchange states of FMI 2.0 sec. 3.2.3 (startAndEnd and fatal are the
/// harness's: it instantiates and frees).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    /// After a model failure (fmi2Error of fmi2NewDiscreteStates, of
    /// fmi2CompletedIntegratorStep): reached by [`Op::Diverge`] (Robot2R's impact law
    /// overflowing). FMI 2.0 sec. 2.1.3: the simulation cannot be continued; the FMU
    /// state can be restored (fmi2SetFMUstate), fmi2Reset or fmi2FreeInstance called;
    /// other instances are not affected. The table's error column: the getters,
    /// fmi2Reset, fmi2FreeInstance, the FMU state functions, fmi2SetDebugLogging.
    Error,
}
use S::*;

/// The rows of the state table of FMI 2.0 sec. 3.2.3.
#[derive(Clone, Copy, Debug)]
enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    SetReal,
    /// fmi2SetInteger, fmi2SetBoolean, fmi2SetString (not in continuousTimeMode).
    SetDiscrete,
    FmuState,
    DirectionalDerivative,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetEventIndicators,
    GetContinuousStates,
    GetDerivatives,
    GetNominals,
}

/// The state table: may `call` be made in state `s`.
fn legal(call: Call, s: S) -> bool {
    use Call as C;
    match call {
        C::SetDebugLogging | C::Reset | C::FmuState => true,
        C::SetupExperiment | C::EnterInitializationMode => s == Instantiated,
        C::ExitInitializationMode => s == InitializationMode,
        C::Terminate | C::EnterEventMode | C::SetTime => {
            matches!(s, EventMode | ContinuousTimeMode)
        }
        C::Get | C::DirectionalDerivative | C::GetEventIndicators | C::GetContinuousStates => {
            s != Instantiated
        }
        C::SetReal => matches!(
            s,
            Instantiated | InitializationMode | EventMode | ContinuousTimeMode
        ),
        C::SetDiscrete => matches!(s, Instantiated | InitializationMode | EventMode),
        C::NewDiscreteStates | C::EnterContinuousTimeMode => s == EventMode,
        C::CompletedIntegratorStep | C::SetContinuousStates => s == ContinuousTimeMode,
        C::GetDerivatives => matches!(s, EventMode | ContinuousTimeMode | Terminated | Error),
        C::GetNominals => matches!(
            s,
            Instantiated | EventMode | ContinuousTimeMode | Terminated | Error
        ),
    }
}

/// May variable `v` be set in state `s` (the footnotes of fmi2SetXXX in sec. 3.2.3):
/// instantiated: initial exact or approx (parameters, inputs); initialization mode:
/// initial exact or inputs; event mode: inputs and tunable parameters; continuous-time
/// mode: continuous Real inputs only.
fn settable_in<M>(v: &Variable<M>, s: S) -> bool {
    let input = v.causality == Causality::Input;
    match s {
        Instantiated | InitializationMode => input || v.causality == Causality::Parameter,
        EventMode => {
            input || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        ContinuousTimeMode => {
            input && v.variability == Variability::Continuous && matches!(v.value, Value::Real(_))
        }
        Terminated | Error => false,
    }
}

/// What the reference knows of one model beyond its variable table.
trait Spec: Model {
    /// Real parameters that any value in [0.5, 1.5] times their start keeps valid
    /// (docs/model.md's checks: positive quantities; not the friction pair Fs >= Kc).
    fn perturbable(name: &str) -> bool;
    /// Indices of the continuous states that fmi2SetContinuousStates always takes as
    /// given (README "Model Exchange": only slaved motor states and a stuck velocity are
    /// ignored).
    const FREE_STATES: &'static [usize];
    /// A scenario set before initialization (joint models, torques, references), so
    /// that the sequences reach the model's events: (name, value) for `sel`, `raw`.
    fn scenario(sel: u8, raw: f64) -> Vec<(&'static str, Val)>;
}

impl Spec for Robot2R {
    fn perturbable(name: &str) -> bool {
        !matches!(name, "Kc1" | "Kc2" | "Fs1" | "Fs2" | "g" | "eps1" | "eps2")
    }
    const FREE_STATES: &'static [usize] = &[0, 1];
    fn scenario(sel: u8, raw: f64) -> Vec<(&'static str, Val)> {
        // mostly backlash (2) on one or both joints, else friction (1), flexible (3)
        let model = |k: u8| Val::I([2, 2, 2, 1, 3, 0][(k % 6) as usize]);
        let tau = 3.0 + 4.0 * raw.abs();
        vec![
            ("model1", model(sel)),
            ("model2", model(sel / 6)),
            ("tau1", Val::R(if sel & 64 == 0 { tau } else { -tau })),
            ("tau2", Val::R(-0.5 * tau)),
            (
                "eps1",
                Val::R([0.0, 0.8, 1.0, 0.5][(sel as usize / 32) % 4]),
            ),
            ("decoupled", Val::B(sel & 128 != 0)),
        ]
    }
}

impl Spec for PidFmu {
    fn perturbable(_: &str) -> bool {
        true
    }
    const FREE_STATES: &'static [usize] = &[0];
    fn scenario(_: u8, raw: f64) -> Vec<(&'static str, Val)> {
        vec![("q_ref", Val::R(raw)), ("dq", Val::R(0.5 * raw))]
    }
}

impl Spec for Vsc {
    fn perturbable(_: &str) -> bool {
        true
    }
    const FREE_STATES: &'static [usize] = &[];
    fn scenario(sel: u8, raw: f64) -> Vec<(&'static str, Val)> {
        vec![
            ("q_ref", Val::R(raw)),
            ("order", Val::I(1 + i32::from(sel % 2))),
        ]
    }
}

/// The continuous states of `M` as (state, derivative) value references, in the order of
/// the derivatives in the table (`<Derivatives>`).
fn layout<M: Model>() -> Vec<(u32, u32)> {
    let vars = M::variables();
    vars.iter()
        .enumerate()
        .filter_map(|(d, v)| {
            let s = vars.iter().position(|x| Some(x.name) == v.derivative_of)?;
            Some((s as u32, d as u32))
        })
        .collect()
}

/// The reference state of one instance: its state, time, the earliest time fmi2SetTime
/// accepts (the last event or completed integrator step), and the settable values.
#[derive(Clone, Debug)]
struct RefState {
    s: S,
    start: f64,
    time: f64,
    floor: f64,
    vals: Shadow,
}

impl RefState {
    fn fresh<M: Model>() -> Self {
        RefState {
            s: Instantiated,
            start: 0.0,
            time: 0.0,
            floor: 0.0,
            vals: Shadow::start::<M>(),
        }
    }
}

// --------------------------------------------------------------------- operations

#[derive(Clone, Debug)]
enum Op {
    SetDebugLogging(bool),
    Setup(Pick),
    Scenario(Pick),
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    SetTime(Pick),
    /// fmi2SetContinuousStates: the current states, perturbed ones, a NaN or infinity,
    /// a wrong size.
    SetStates(Pick),
    /// An importer's integrator diverging: the current states with some of them at plus
    /// or minus the largest finite double (legal: finite), then the event iteration.
    /// Robot2R's impact law overflows on a relative motor velocity that large (a backlash
    /// joint in free play): fmi2NewDiscreteStates fails and the instance is in its error
    /// state (the other models take such states, or refuse what they compute from them).
    Diverge(Pick),
    /// The four getters of a state-sized (or indicator-sized) array; `size` picks the
    /// right size or a wrong one.
    GetStates(u8),
    GetDerivatives(u8),
    GetIndicators(u8),
    GetNominals(u8),
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    /// `steps` explicit Euler steps of size `h` with the event handling of a master.
    Integrate {
        steps: u8,
        h: Pick,
    },
    /// Indices into the candidates (valid ones first, then an invalid reference).
    Directional {
        unknowns: Vec<u8>,
        knowns: Vec<u8>,
        seed: Pick,
    },
    /// fmi2GetReal of every state and derivative against the ME getters.
    Consistency,
    GetReal(Vec<u32>),
    GetInteger(Vec<u32>),
    GetBoolean(Vec<u32>),
    SetReal(Vec<(u32, Pick)>),
    SetInteger(Vec<(u32, Pick)>),
    SetBoolean(Vec<(u32, Pick)>),
    /// An empty fmi2SetInteger/Boolean/String (`which`): legal where the table allows it.
    SetEmpty(u8),
    GetState(usize),
    SetState(usize),
    FreeState(usize),
    Serialize(usize),
    Deserialize {
        blob: usize,
        slot: usize,
    },
    /// A state of a Co-Simulation instance of the same model: deserialized (true) or
    /// passed as a pointer to fmi2SetFMUstate.
    ForeignInterface(bool),
    /// One of the Co-Simulation functions.
    CsOnly(u8),
    /// A NULL array or result pointer on one of the Model Exchange calls.
    NullArray(u8),
}

fn op(n: u32) -> impl Strategy<Value = Op> {
    let slot = 0usize..3;
    let refs = || prop::collection::vec(any::<u8>(), 0..4);
    prop_oneof![
        1 => any::<bool>().prop_map(Op::SetDebugLogging),
        1 => pick().prop_map(Op::Setup),
        1 => pick().prop_map(Op::Scenario),
        1 => Just(Op::EnterInit),
        2 => Just(Op::ExitInit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        5 => pick().prop_map(Op::SetTime),
        5 => pick().prop_map(Op::SetStates),
        6 => pick().prop_map(Op::Diverge),
        2 => any::<u8>().prop_map(Op::GetStates),
        2 => any::<u8>().prop_map(Op::GetDerivatives),
        2 => any::<u8>().prop_map(Op::GetIndicators),
        1 => any::<u8>().prop_map(Op::GetNominals),
        3 => Just(Op::EnterEventMode),
        3 => Just(Op::NewDiscreteStates),
        3 => Just(Op::EnterContinuousTimeMode),
        3 => Just(Op::CompletedIntegratorStep),
        16 => (1u8..20, pick()).prop_map(|(steps, h)| Op::Integrate { steps, h }),
        3 => (refs(), refs(), pick())
            .prop_map(|(unknowns, knowns, seed)| Op::Directional { unknowns, knowns, seed }),
        2 => Just(Op::Consistency),
        3 => vrs(n).prop_map(Op::GetReal),
        1 => vrs(n).prop_map(Op::GetInteger),
        1 => vrs(n).prop_map(Op::GetBoolean),
        4 => assignments(n).prop_map(Op::SetReal),
        1 => assignments(n).prop_map(Op::SetInteger),
        1 => assignments(n).prop_map(Op::SetBoolean),
        1 => any::<u8>().prop_map(Op::SetEmpty),
        2 => slot.clone().prop_map(Op::GetState),
        2 => slot.clone().prop_map(Op::SetState),
        1 => slot.clone().prop_map(Op::FreeState),
        1 => slot.clone().prop_map(Op::Serialize),
        1 => (slot.clone(), slot).prop_map(|(blob, slot)| Op::Deserialize { blob, slot }),
        1 => any::<bool>().prop_map(Op::ForeignInterface),
        2 => any::<u8>().prop_map(Op::CsOnly),
        1 => any::<u8>().prop_map(Op::NullArray),
    ]
}

/// A sequence that usually gets the instance into continuous-time mode with a scenario
/// set: then random calls.
fn sequence(n: u32, len: usize) -> impl Strategy<Value = Vec<Op>> {
    (
        0u8..4,
        pick(),
        pick(),
        prop::collection::vec(op(n), 0..3),
        prop::collection::vec(op(n), 1..len),
    )
        .prop_map(|(how, scenario, start, pre, rest)| {
            let mut ops = pre;
            if how > 0 {
                ops.extend([Op::Scenario(scenario), Op::Setup(start), Op::EnterInit]);
                ops.extend([Op::ExitInit, Op::EnterContinuousTimeMode]);
            }
            ops.extend(rest);
            ops
        })
}

/// A Real for variable `v` whose current value is `x`: valid ones (the value itself, a
/// moderate change for inputs and perturbable parameters) and invalid ones (NaN,
/// infinities, outside the declared range).
fn real_value<M: Spec>(v: &Variable<M>, x: f64, p: Pick) -> f64 {
    let (min, max) = (v.min, v.max);
    let free = v.causality == Causality::Input || (M::perturbable(v.name) && x > 0.0);
    match p.sel % 24 {
        0..=5 => x,
        6..=15 if v.causality == Causality::Input => x + 5.0 * p.raw,
        6..=15 if free => x * (1.0 + 0.5 * p.raw),
        6..=15 => x,
        16 => f64::NAN,
        17 => f64::INFINITY,
        18 => f64::NEG_INFINITY,
        19 => min.map_or(f64::NAN, |m| m - 1.0),
        20 => max.map_or(f64::NAN, |m| m + 1.0),
        _ => x,
    }
}

/// An Integer for `v` (current value `x`): inside the declared range or just outside.
fn int_value<M>(v: Option<&Variable<M>>, x: i32, p: Pick) -> i32 {
    let (min, max) = v.map_or((None, None), |v| (v.min, v.max));
    match p.sel % 8 {
        0..=2 => x,
        3 => min.map_or(x, |m| m as i32),
        4 => max.map_or(x, |m| m as i32),
        5 => min.map_or(x, |m| m as i32 - 1),
        6 => max.map_or(x, |m| m as i32 + 1),
        _ => match (min, max) {
            (Some(a), Some(b)) => a as i32 + ((b - a + 1.0) * p.raw.abs()) as i32,
            _ => x,
        },
    }
}

fn bool_value(p: Pick) -> i32 {
    [0, 1, 2, -1][(p.sel % 4) as usize] // any non-zero fmi2Boolean is true
}

/// The largest double below `t`.
fn before(t: f64) -> f64 {
    if t > 0.0 {
        f64::from_bits(t.to_bits() - 1)
    } else if t == 0.0 {
        -f64::from_bits(1)
    } else {
        f64::from_bits(t.to_bits() + 1)
    }
}

/// A time for fmi2SetTime at time `now`, with the last event or step at `floor`.
fn time_value(now: f64, floor: f64, p: Pick) -> f64 {
    match p.sel % 16 {
        0..=4 => now + 1e-3 * (1.0 + p.raw.abs()),
        5 => now,
        6 => floor,
        7 => floor + (now - floor) * p.raw.abs(),
        8 => before(floor),
        9 => floor - 1.0,
        10 => f64::NAN,
        11 => f64::INFINITY,
        12 => f64::NEG_INFINITY,
        13 => now + 1e6,
        14 => before(now),
        _ => now + 1e-9,
    }
}

fn start_value(p: Pick) -> f64 {
    match p.sel % 10 {
        0..=5 => 0.0,
        6 => 0.5 + p.raw,
        7 => -3.0,
        8 => f64::NAN,
        _ => f64::INFINITY,
    }
}

/// No stopTime, one shortly after `start`, or an invalid one (before it, NaN).
fn stop_value(start: f64, p: Pick) -> Option<f64> {
    match (p.sel / 16) % 8 {
        0..=3 => None,
        4..=5 => Some(start + 0.01),
        6 => Some(start - 1.0),
        _ => Some(f64::NAN),
    }
}

/// An array length for a call that expects `n`: right, one more, one fewer.
fn size(n: usize, sel: u8) -> usize {
    match sel % 6 {
        0..=3 => n,
        4 => n + 1,
        _ if n == 0 => 1,
        _ => n - 1,
    }
}

#[path = "proptest_me_sequences/harness.rs"]
mod harness;

#[path = "proptest_me_sequences/calls.rs"]
mod calls;

#[path = "proptest_me_sequences/other_interface.rs"]
mod other_interface;

#[path = "proptest_me_sequences/regressions.rs"]
mod regressions;

use harness::run;

proptest! {
    #![proptest_config(config(512))]
    #[test]
    fn robot2r_random_model_exchange_sequences(ops in sequence(n_vars::<Robot2R>(), 70)) {
        run::<Robot2R>(ops)?;
    }
}

proptest! {
    #![proptest_config(config(512))]
    #[test]
    fn pid_random_model_exchange_sequences(ops in sequence(n_vars::<PidFmu>(), 60)) {
        run::<PidFmu>(ops)?;
    }
}

proptest! {
    #![proptest_config(config(512))]
    #[test]
    fn vsc_random_model_exchange_sequences(ops in sequence(n_vars::<Vsc>(), 60)) {
        run::<Vsc>(ops)?;
    }
}
