//! Random FMI 2.0 call sequences, legal and illegal, on the three shipped models (VSC,
//! PID, Robot2R), driven through the generic `extern "C"` functions of `abi` in-process
//! (the code the `.so` exports), against an independent reference state machine.
//!
//! The reference is written from the FMI 2.0 standard (sec. 4.2.4, the table of which
//! function may be called in which Co-Simulation state; sec. 2.1.7 footnotes on what may
//! be set where), not from `instance.rs`, plus the project's documented contract
//! (README "What the FMUs guarantee", ARCHITECTURE "Decisions"):
//! - a refused call returns fmi2Error, logs an error and changes nothing (checked
//!   byte for byte on the serialized FMU state), the instance carries on in its state
//!   (stricter than the standard, which lets the FMU enter its error state);
//! - doStep accepts a communication point within `1e-9 (1 + |t|)` of the instance's time,
//!   must end after the instance's time and not after stopTime (same tolerance);
//! - values must be finite and inside the declared range; parameters the model rejects
//!   at fmi2ExitInitializationMode or on a retune are named in the message;
//! - functions the FMUs do not support (derivatives, asynchronous steps and their status
//!   kinds) return fmi2Error.
//!
//! Every sequence runs on two instances at once, interleaved: every status and every
//! value read must be bit-identical (determinism, and independence of instances).
#![allow(unsafe_code)]

use std::ffi::c_char;

use fmi_sys::fmi2 as sys;
use fmi2_export::{Causality, Model, Variability, Variable, abi};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use proptest::prelude::*;

mod proptest_common;

use proptest_common::{
    Pick, Shadow, Val, assignments, config, in_declared_range, n_vars, pick, take_logs, vrs,
};

const OK: u32 = sys::fmi2Status_fmi2OK;
const DISCARD: u32 = sys::fmi2Status_fmi2Discard;
const ERROR: u32 = sys::fmi2Status_fmi2Error;
const LAST_SUCCESSFUL_TIME: u32 = sys::fmi2StatusKind_fmi2LastSuccessfulTime;
const TERMINATED: u32 = sys::fmi2StatusKind_fmi2Terminated;

// ---------------------------------------------------------- the reference machine

/// The Co-Simulation states of FMI 2.0 that a synchronous slave can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}
use S::*;

/// The calls of the state table of FMI 2.0 sec. 4.2.4 (Co-Simulation).
#[derive(Clone, Copy, Debug)]
enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    DoStep,
    StatusQuery,
}

/// The state table: may `call` be made in state `s`. (fmi2Instantiate/FreeInstance are
/// made by the harness; stepInProgress/stepCanceled never occur in a synchronous slave.)
fn legal(call: Call, s: S) -> bool {
    match call {
        // every state but startAndEnd/fatal
        Call::SetDebugLogging | Call::Reset | Call::FmuState => true,
        Call::SetupExperiment | Call::EnterInitializationMode => s == Instantiated,
        Call::ExitInitializationMode => s == InitializationMode,
        Call::Terminate => matches!(s, StepComplete | StepFailed),
        Call::Get => s != Instantiated,
        Call::Set => matches!(s, Instantiated | InitializationMode | StepComplete),
        Call::DoStep => s == StepComplete,
        Call::StatusQuery => matches!(s, StepComplete | StepFailed | Terminated),
    }
}

/// May variable `v` be set in state `s` (FMI 2.0 sec. 4.2.4, footnotes of fmi2SetXXX):
/// instantiated: initial exact/approx (our parameters and inputs); initialization mode:
/// initial exact or inputs; stepComplete: inputs and tunable parameters.
fn settable_in<M>(v: &Variable<M>, s: S) -> bool {
    let param_or_input = matches!(v.causality, Causality::Parameter | Causality::Input);
    match s {
        Instantiated | InitializationMode => param_or_input,
        StepComplete => {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        _ => false,
    }
}

impl Shadow {
    fn vr<M: Model>(name: &str) -> usize {
        M::variables()
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
    }
    fn r<M: Model>(&self, name: &str) -> f64 {
        match self.0[Self::vr::<M>(name)] {
            Some(Val::R(x)) => x,
            other => panic!("{name} is {other:?}"),
        }
    }
    fn i<M: Model>(&self, name: &str) -> i32 {
        match self.0[Self::vr::<M>(name)] {
            Some(Val::I(x)) => x,
            other => panic!("{name} is {other:?}"),
        }
    }
    /// Real parameters of magnitude above the FMUs' bound.
    fn too_large<M: Model>(&self) -> Vec<&'static str> {
        M::variables()
            .iter()
            .zip(&self.0)
            .filter(|(v, x)| {
                v.causality == Causality::Parameter
                    && matches!(x, Some(Val::R(x)) if x.abs() > MAX_PARAMETER)
            })
            .map(|(v, _)| v.name)
            .collect()
    }
}

/// Largest magnitude of a Real parameter the FMUs accept at initialisation (their
/// documented contract).
const MAX_PARAMETER: f64 = jointdf_fmus::MAX_PARAMETER;

/// What the reference knows of one model beyond its variable table (its declared ranges,
/// causalities and variabilities are read from the table, as an importer reads the XML).
trait Spec: Model {
    /// The parameters that make fmi2ExitInitializationMode fail (docs/model.md).
    fn invalid_at_init(v: &Shadow) -> Vec<&'static str>;
    /// The tunable parameters a retune refuses (while stepping).
    fn invalid_at_retune(v: &Shadow) -> Vec<&'static str> {
        Self::invalid_at_init(v)
    }
    /// doStep may end in fmi2Discard (step budget) or fail inside the model (fmi2Error).
    const CAN_DISCARD: bool;
    const CAN_FAIL: bool;
}

impl Spec for Vsc {
    fn invalid_at_init(v: &Shadow) -> Vec<&'static str> {
        let mut bad = v.too_large::<Self>();
        if v.r::<Self>("tau_max") <= 0.0 {
            bad.push("tau_max");
        }
        bad
    }
    const CAN_DISCARD: bool = false;
    const CAN_FAIL: bool = false;
}

impl Spec for PidFmu {
    fn invalid_at_init(v: &Shadow) -> Vec<&'static str> {
        let mut bad = v.too_large::<Self>();
        if v.r::<Self>("tau_max") <= 0.0 {
            bad.push("tau_max");
        }
        bad
    }
    const CAN_DISCARD: bool = false;
    // The integral of the error can overflow for absurd (finite) inputs.
    const CAN_FAIL: bool = true;
}

impl Spec for Robot2R {
    fn invalid_at_init(v: &Shadow) -> Vec<&'static str> {
        let mut bad = v.too_large::<Self>();
        let r = |n| v.r::<Self>(n);
        for n in [
            "m1", "m2", "r1", "r2", "J1m", "J2m", "J1g", "J2g", "Km1", "Km2", "atol", "h_max",
        ] {
            if r(n) <= 0.0 {
                bad.push(n);
            }
        }
        for (fs, kc) in [("Fs1", "Kc1"), ("Fs2", "Kc2")] {
            if r(fs) < r(kc) {
                bad.push(fs);
            }
        }
        if !(r("rtol") > 0.0 && r("rtol") < 0.1) {
            bad.push("rtol");
        }
        if v.i::<Self>("max_steps") < 1 {
            bad.push("max_steps");
        }
        bad
    }
    const CAN_DISCARD: bool = true;
    const CAN_FAIL: bool = true;
}

/// The reference state of one instance.
#[derive(Clone, Debug)]
struct RefState {
    s: S,
    time: f64,
    start: f64,
    stop: Option<f64>,
    vals: Shadow,
}

impl RefState {
    fn fresh<M: Model>() -> Self {
        RefState {
            s: Instantiated,
            time: 0.0,
            start: 0.0,
            stop: None,
            vals: Shadow::start::<M>(),
        }
    }
}

// --------------------------------------------------------------------- operations

#[derive(Clone, Debug)]
enum Op {
    SetDebugLogging {
        on: bool,
        cats: Vec<u8>,
    },
    Setup {
        start: Pick,
        stop: Option<Pick>,
    },
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    GetReal(Vec<u32>),
    GetInteger(Vec<u32>),
    GetBoolean(Vec<u32>),
    GetString(Vec<u32>),
    SetReal(Vec<(u32, Pick)>),
    SetInteger(Vec<(u32, Pick)>),
    SetBoolean(Vec<(u32, Pick)>),
    SetString(Vec<u32>),
    /// Non-zero length with a NULL array (0: vr, 1: value) on one of the get/set calls.
    NullArray {
        which: u8,
        null_vr: bool,
    },
    DoStep {
        t: Pick,
        h: Pick,
    },
    GetState(usize),
    SetState(usize),
    FreeState(usize),
    Serialize {
        slot: usize,
        short_buffer: bool,
    },
    Deserialize {
        blob: usize,
        slot: usize,
    },
    ForeignState,
    RealStatus(u32),
    BooleanStatus(u32),
    Unsupported(u8),
}

fn op(n: u32) -> impl Strategy<Value = Op> {
    let slot = 0usize..3;
    prop_oneof![
        2 => (any::<bool>(), prop::collection::vec(0u8..6, 0..3))
            .prop_map(|(on, cats)| Op::SetDebugLogging { on, cats }),
        3 => (pick(), prop::option::of(pick())).prop_map(|(start, stop)| Op::Setup { start, stop }),
        4 => Just(Op::EnterInit),
        5 => Just(Op::ExitInit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        6 => vrs(n).prop_map(Op::GetReal),
        2 => vrs(n).prop_map(Op::GetInteger),
        1 => vrs(n).prop_map(Op::GetBoolean),
        1 => vrs(n).prop_map(Op::GetString),
        8 => assignments(n).prop_map(Op::SetReal),
        2 => assignments(n).prop_map(Op::SetInteger),
        1 => assignments(n).prop_map(Op::SetBoolean),
        1 => vrs(n).prop_map(Op::SetString),
        1 => (any::<u8>(), any::<bool>()).prop_map(|(which, null_vr)| Op::NullArray { which, null_vr }),
        14 => (pick(), pick()).prop_map(|(t, h)| Op::DoStep { t, h }),
        2 => slot.clone().prop_map(Op::GetState),
        2 => slot.clone().prop_map(Op::SetState),
        1 => slot.clone().prop_map(Op::FreeState),
        2 => (slot.clone(), any::<bool>())
            .prop_map(|(slot, short_buffer)| Op::Serialize { slot, short_buffer }),
        2 => (slot.clone(), slot).prop_map(|(blob, slot)| Op::Deserialize { blob, slot }),
        1 => Just(Op::ForeignState),
        2 => prop_oneof![4 => Just(LAST_SUCCESSFUL_TIME), 1 => 0u32..6].prop_map(Op::RealStatus),
        1 => prop_oneof![4 => Just(TERMINATED), 1 => 0u32..6].prop_map(Op::BooleanStatus),
        1 => any::<u8>().prop_map(Op::Unsupported),
    ]
}

/// A sequence that usually gets the instance stepping: setup, init, then random calls.
fn sequence(n: u32, len: usize) -> impl Strategy<Value = Vec<Op>> {
    (
        any::<bool>(),
        prop::collection::vec(op(n), 0..4),
        prop::collection::vec(op(n), 1..len),
    )
        .prop_map(|(straight, pre, rest)| {
            let mut ops = pre;
            if straight {
                ops.extend([Op::EnterInit, Op::ExitInit]);
            }
            ops.extend(rest);
            ops
        })
}

const CATEGORIES: [&std::ffi::CStr; 6] = [
    c"logStatusError",
    c"logStatusWarning",
    c"logStatusDiscard",
    c"logEvents",
    c"logCalls",
    c"logNoSuchCategory",
];

fn real_value<M>(v: &Variable<M>, start: f64, p: Pick) -> f64 {
    let (min, max) = (v.min, v.max);
    match p.sel % 40 {
        0..=13 => start,
        14..=25 => start * (1.0 + 0.5 * p.raw) + 0.05 * p.raw,
        26 => min.unwrap_or(-1.0),
        27 => max.unwrap_or(1e6),
        28 => 0.0,
        29 => -0.0,
        30 => -1.0 - p.raw.abs(),
        31 => 1e300,
        32 => -1e300,
        33 => min.map_or(-1e20, |m| m - 1.0),
        34 => max.map_or(1e20, |m| m + 1.0),
        35 => f64::NAN,
        36 => f64::INFINITY,
        37 => f64::NEG_INFINITY,
        38 => 1e-300,
        _ => 1e15 * (1.0 + p.raw.abs()),
    }
}

fn int_value(start: i32, p: Pick) -> i32 {
    match p.sel % 16 {
        0..=5 => start,
        6..=8 => (4.0 * p.raw.abs()) as i32, // 0..3
        9 => 1,
        10 => 20,
        11 => -1,
        12 => i32::MAX,
        13 => i32::MIN,
        14 => 4,
        _ => 1000,
    }
}

fn bool_value(p: Pick) -> i32 {
    match p.sel % 4 {
        0 => 0,
        1 => 1,
        2 => 2, // any non-zero fmi2Boolean is true
        _ => -1,
    }
}

fn time_value(now: f64, p: Pick) -> f64 {
    let tol = 1e-9 * (1.0 + now.abs());
    match p.sel % 16 {
        0..=9 => now,
        10 => now + 0.4 * tol * p.raw,
        11 => now + 3.0 * tol,
        12 => now - 3.0 * tol,
        13 => now + 1.0,
        14 => f64::NAN,
        _ => f64::NEG_INFINITY,
    }
}

fn step_value(p: Pick) -> f64 {
    match p.sel % 24 {
        0..=11 => 1e-3,
        12..=13 => 1e-2,
        14 => 0.1 * p.raw.abs(),
        15 => 0.5,
        16 => 1e-12,
        17 => 1e-300,
        18 => 0.0,
        19 => -1e-3,
        20 => f64::NAN,
        21 => f64::INFINITY,
        22 => 1e300,
        _ => 5e-4,
    }
}

fn start_value(p: Pick) -> f64 {
    match p.sel % 12 {
        0..=5 => 0.0,
        6 => 0.5,
        7 => -3.0,
        8 => 1e300,
        9 => f64::NAN,
        10 => f64::INFINITY,
        _ => 1e6 * p.raw,
    }
}

fn stop_value(start: f64, p: Pick) -> f64 {
    match p.sel % 8 {
        0..=2 => start + 100.0,
        3 => start + 0.01,
        4 => start,
        5 => start - 1.0,
        6 => f64::NAN,
        _ => f64::INFINITY,
    }
}

#[path = "proptest_sequences/harness.rs"]
mod harness;

use harness::run;

proptest! {
    #![proptest_config(config(1024))]
    #[test]
    fn vsc_random_call_sequences(ops in sequence(n_vars::<Vsc>(), 60)) {
        run::<Vsc>(&ops)?;
    }
}

proptest! {
    #![proptest_config(config(1024))]
    #[test]
    fn pid_random_call_sequences(ops in sequence(n_vars::<PidFmu>(), 60)) {
        run::<PidFmu>(&ops)?;
    }
}

proptest! {
    #![proptest_config(config(512))]
    #[test]
    fn robot2r_random_call_sequences(ops in sequence(n_vars::<Robot2R>(), 50)) {
        run::<Robot2R>(&ops)?;
    }
}

// ----------------------------------------------------------- regression tests

use proptest_common::Fmu;

/// Found by the sequences above: a doStep whose end t + h is not after the instance's
/// time returned fmi2OK. With t + h == t (a step below the resolution of the time) the
/// instance did not move; with t accepted just before the instance's time (within the
/// tolerance) and a tiny h, the time went backwards and the PID integrated a negative
/// step. Both are now refused and change nothing.
#[test]
fn regression_a_step_that_does_not_end_after_the_instance_time_is_refused() {
    let f = Fmu::<PidFmu>::new("regression");
    assert_eq!(f.set_real("q_ref", 1.0), OK);
    assert_eq!(f.init(0.0), OK);
    assert_eq!(f.step(0.0, 1e-3), OK);
    let tau = f.get_real("tau").unwrap();
    f.logs();
    // t + h == t
    assert_eq!(f.step(1e-3, 1e-300), ERROR);
    assert!(
        f.logs()
            .iter()
            .any(|(_, m)| m.contains("below the resolution"))
    );
    // t within the tolerance before the time, t + h still before it
    assert_eq!(f.step(1e-3 - 5e-10, 1e-10), ERROR);
    assert_eq!(f.time(), Ok(1e-3));
    assert_eq!(f.get_real("tau").unwrap().to_bits(), tau.to_bits());
    // far from t = 0: a step smaller than the spacing of doubles at 1e300
    let g = Fmu::<Vsc>::new("regression");
    assert_eq!(g.init(1e300), OK);
    assert_eq!(g.step(1e300, 1e-3), ERROR);
    // the instance carries on
    assert_eq!(f.step(1e-3, 1e-3), OK);
    assert_eq!(f.time(), Ok(2e-3));
}

/// Found by the hostile-parameter probe (and the reason for the read check): a Real that
/// overflows for extreme but finite inputs was returned as NaN or inf with fmi2OK. Now
/// fmi2GetReal refuses it, naming the variable, and changes nothing.
#[test]
fn regression_get_real_never_returns_a_non_finite_value_with_ok() {
    let f = Fmu::<Vsc>::new("regression");
    // K = 0 times an infinite surface (c e overflows): NaN
    assert_eq!(f.set_real("K", 0.0), OK);
    assert_eq!(f.set_real("c", 1e15), OK);
    assert_eq!(f.set_real("q_ref", 1e300), OK);
    assert_eq!(f.set_real("q", -1e300), OK);
    assert_eq!(f.init(0.0), OK);
    f.logs();
    assert_eq!(f.get_real("tau"), Err(ERROR));
    assert!(
        f.logs()
            .iter()
            .any(|(_, m)| m.contains("\"tau\" = NaN is not finite")),
        "no message"
    );
    // the inputs can be read (they are finite) and changed back
    assert_eq!(f.get_real("q_ref"), Ok(1e300));
    assert_eq!(f.set_real("q_ref", 0.1), OK);
    assert_eq!(f.set_real("q", 0.0), OK);
    assert_eq!(f.get_real("tau"), Ok(0.0));
}

/// Found by the hostile-parameter probe: the PID integral overflowed to infinity for
/// extreme inputs and steps and the step still returned fmi2OK (tau then became NaN or
/// stuck at the limit). Now the step fails with a message (the error state), and the
/// integral is not changed.
#[test]
fn regression_an_overflowing_pid_integral_fails_the_step() {
    let f = Fmu::<PidFmu>::new("regression");
    assert_eq!(f.set_real("q_ref", 1e300), OK);
    assert_eq!(f.set_real("q", -1e300), OK);
    assert_eq!(f.init(0.0), OK);
    f.logs();
    assert_eq!(f.step(0.0, 1e10), ERROR);
    assert!(
        f.logs()
            .iter()
            .any(|(_, m)| m.contains("integral of the error overflows"))
    );
    assert_eq!(f.reset(), OK);
}
