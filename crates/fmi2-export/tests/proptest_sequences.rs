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
use fmi2_export::{Causality, Model, Value, Variability, Variable, abi};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use proptest::prelude::*;

mod proptest_common;

use proptest_common::take_logs;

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

#[derive(Clone, Copy, Debug, PartialEq)]
enum Val {
    R(f64),
    I(i32),
    B(bool),
}

/// The values of the settable variables, by value reference (None: an output).
#[derive(Clone, Debug)]
struct Shadow(Vec<Option<Val>>);

impl Shadow {
    fn start<M: Model>() -> Self {
        let m = M::new();
        Shadow(
            M::variables()
                .iter()
                .map(|v| match (&v.value, v.value.settable()) {
                    (_, false) => None,
                    (Value::Real(a), true) => Some(Val::R((a.get)(&m))),
                    (Value::Integer(a), true) => Some(Val::I((a.get)(&m))),
                    (Value::Boolean(a), true) => Some(Val::B((a.get)(&m))),
                    (Value::String(_), true) => None,
                })
                .collect(),
        )
    }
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
    /// The parameters that make fmi2ExitInitializationMode fail (README, MODEL.md).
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

/// A value chosen for a variable: `sel` picks a class (start value, moderate
/// perturbation, bounds, zero, negative, huge, out of range, NaN, inf...), `raw` in
/// [-1, 1] perturbs.
#[derive(Clone, Copy, Debug)]
struct Pick {
    sel: u8,
    raw: f64,
}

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

fn pick() -> impl Strategy<Value = Pick> {
    (any::<u8>(), -1.0f64..1.0).prop_map(|(sel, raw)| Pick { sel, raw })
}

/// Value references: mostly valid ones, sometimes one past the end or u32::MAX.
fn vrs(n: u32) -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(
        prop_oneof![10 => 0..n, 1 => Just(n), 1 => Just(u32::MAX)],
        0..4,
    )
}

fn assignments(n: u32) -> impl Strategy<Value = Vec<(u32, Pick)>> {
    prop::collection::vec(
        (
            prop_oneof![12 => 0..n, 1 => Just(n), 1 => Just(u32::MAX)],
            pick(),
        ),
        0..4,
    )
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

// ----------------------------------------------------------------------- harness

/// One instance driven through the C ABI, its reference state, its FMU state handles
/// and serialized blobs.
struct Harness<M: Spec> {
    c: sys::fmi2Component,
    name: String,
    _cb: Box<sys::fmi2CallbackFunctions>,
    r: RefState,
    states: [(sys::fmi2FMUstate, Option<RefState>); 3],
    blobs: [Option<(Vec<u8>, RefState)>; 3],
    _m: std::marker::PhantomData<M>,
}

/// What one call produced: its status and the values it returned, as bits.
type Obs = (u32, Vec<u64>);

type R<T> = Result<T, String>;

impl<M: Spec> Harness<M> {
    fn new(tag: &str) -> Self {
        let (c, name, cb) = proptest_common::instantiate::<M>(tag);
        Harness {
            c,
            name,
            _cb: cb,
            r: RefState::fresh::<M>(),
            states: Default::default(),
            blobs: Default::default(),
            _m: std::marker::PhantomData,
        }
    }

    fn var(vr: u32) -> Option<&'static Variable<M>> {
        M::variables().get(vr as usize)
    }

    /// The whole instance state, serialized (legal in every state).
    fn snapshot_bytes(&mut self) -> R<Vec<u8>> {
        let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0usize;
        unsafe {
            let s = abi::get_fmu_state::<M>(self.c, &mut st);
            if s != OK {
                return Err(format!("GetFMUstate in {:?}: {s}", self.r.s));
            }
            let s = abi::serialized_fmu_state_size::<M>(self.c, st, &mut size);
            let mut bytes = vec![0i8; size];
            let s2 = abi::serialize_fmu_state::<M>(self.c, st, bytes.as_mut_ptr(), size);
            let s3 = abi::free_fmu_state::<M>(self.c, &mut st);
            if (s, s2, s3) != (OK, OK, OK) {
                return Err(format!("serializing the state: {s} {s2} {s3}"));
            }
            take_logs(&self.name);
            Ok(bytes.into_iter().map(|b| b as u8).collect())
        }
    }

    /// Runs `call`; if `accept` is false it must be refused: fmi2Error, an error logged,
    /// nothing changed. Returns the status.
    fn checked(
        &mut self,
        what: &str,
        accept: bool,
        call: impl FnOnce(&mut Self) -> u32,
    ) -> R<(u32, Vec<(log::Level, String)>)> {
        let before = if accept {
            None
        } else {
            Some(self.snapshot_bytes()?)
        };
        take_logs(&self.name);
        let status = call(self);
        let logs = take_logs(&self.name);
        if let Some((_, m)) = logs.iter().find(|(_, m)| m.contains("panic")) {
            return Err(format!("{what}: a panic reached the ABI: {m}"));
        }
        let errors = logs.iter().filter(|(l, _)| *l == log::Level::Error).count();
        if accept {
            if status == OK && errors > 0 {
                return Err(format!("{what}: fmi2OK but an error was logged: {logs:?}"));
            }
        } else {
            if status != ERROR {
                return Err(format!(
                    "{what} in state {:?}: expected fmi2Error (refused), got {status}; logs {logs:?}",
                    self.r.s
                ));
            }
            if errors == 0 {
                return Err(format!("{what}: refused without an error message"));
            }
            let after = self.snapshot_bytes()?;
            if before.as_ref() != Some(&after) {
                return Err(format!("{what}: refused but the instance state changed"));
            }
        }
        Ok((status, logs))
    }

    /// A status query the FMU cannot answer, in a state that allows the query: fmi2Discard
    /// (FMI 2.0 sec. 4.2.3), one message saying so, and nothing changed.
    fn discarded(&mut self, what: &str, call: impl FnOnce(&mut Self) -> u32) -> R<Obs> {
        let before = self.snapshot_bytes()?;
        take_logs(&self.name);
        let status = call(self);
        let logs = take_logs(&self.name);
        if status != DISCARD {
            return Err(format!(
                "{what} in state {:?}: expected fmi2Discard (a status it cannot give), got \
                 {status}; logs {logs:?}",
                self.r.s
            ));
        }
        if !logs.iter().any(|(_, m)| m.contains("cannot be given")) {
            return Err(format!("{what}: discarded without saying why: {logs:?}"));
        }
        if self.snapshot_bytes()? != before {
            return Err(format!("{what}: discarded but the instance state changed"));
        }
        Ok((status, vec![]))
    }

    /// `checked` for calls whose only success is fmi2OK.
    fn simple(&mut self, what: &str, accept: bool, call: impl FnOnce(&mut Self) -> u32) -> R<Obs> {
        let (s, _) = self.checked(what, accept, call)?;
        if accept && s != OK {
            return Err(format!(
                "{what} in state {:?}: expected fmi2OK, got {s}",
                self.r.s
            ));
        }
        Ok((s, vec![]))
    }

    fn apply(&mut self, op: &Op) -> R<Obs> {
        let c = self.c;
        let s = self.r.s;
        match op {
            Op::SetDebugLogging { on, cats } => {
                let ptrs: Vec<*const c_char> = cats
                    .iter()
                    .map(|&i| CATEGORIES[i as usize].as_ptr())
                    .collect();
                let ok = legal(Call::SetDebugLogging, s) && cats.iter().all(|&i| i < 5);
                self.simple("fmi2SetDebugLogging", ok, |_| unsafe {
                    abi::set_debug_logging::<M>(c, i32::from(*on), ptrs.len(), ptrs.as_ptr())
                })
            }
            Op::Setup { start, stop } => {
                let start = start_value(*start);
                let stop = stop.map(|p| stop_value(start, p));
                let ok = legal(Call::SetupExperiment, s)
                    && start.is_finite()
                    && stop.is_none_or(|t| t.is_finite() && t >= start);
                let r = self.simple("fmi2SetupExperiment", ok, |_| unsafe {
                    abi::setup_experiment::<M>(
                        c,
                        0,
                        0.0,
                        start,
                        i32::from(stop.is_some()),
                        stop.unwrap_or(0.0),
                    )
                })?;
                if ok {
                    self.r.start = start;
                    self.r.time = start;
                    self.r.stop = stop;
                }
                Ok(r)
            }
            Op::EnterInit => {
                let ok = legal(Call::EnterInitializationMode, s);
                let r = self.simple("fmi2EnterInitializationMode", ok, |_| unsafe {
                    abi::enter_initialization_mode::<M>(c)
                })?;
                if ok {
                    self.r.s = InitializationMode;
                }
                Ok(r)
            }
            Op::ExitInit => {
                let invalid = M::invalid_at_init(&self.r.vals);
                let ok = legal(Call::ExitInitializationMode, s) && invalid.is_empty();
                take_logs(&self.name);
                let r = self.simple("fmi2ExitInitializationMode", ok, |_| unsafe {
                    abi::exit_initialization_mode::<M>(c)
                });
                if legal(Call::ExitInitializationMode, s) && !invalid.is_empty() {
                    // the refusal must name one of the invalid parameters: checked by
                    // re-running the call (it changes nothing) and reading its message
                    unsafe { abi::exit_initialization_mode::<M>(c) };
                    let logs = take_logs(&self.name);
                    if !logs
                        .iter()
                        .any(|(_, m)| invalid.iter().any(|n| m.contains(n)))
                    {
                        return Err(format!(
                            "fmi2ExitInitializationMode refused without naming one of {invalid:?}: {logs:?}"
                        ));
                    }
                }
                if ok && r.is_ok() {
                    self.r.s = StepComplete;
                }
                r
            }
            Op::Terminate => {
                let ok = legal(Call::Terminate, s);
                let r = self.simple("fmi2Terminate", ok, |_| unsafe { abi::terminate::<M>(c) })?;
                if ok {
                    self.r.s = Terminated;
                }
                Ok(r)
            }
            Op::Reset => {
                let r = self.simple("fmi2Reset", legal(Call::Reset, s), |_| unsafe {
                    abi::reset::<M>(c)
                })?;
                self.r = RefState::fresh::<M>();
                Ok(r)
            }
            Op::GetReal(vrs) => self.get(vrs, "Real"),
            Op::GetInteger(vrs) => self.get(vrs, "Integer"),
            Op::GetBoolean(vrs) => self.get(vrs, "Boolean"),
            Op::GetString(vrs) => self.get(vrs, "String"),
            Op::SetReal(a) => self.set(a, "Real"),
            Op::SetInteger(a) => self.set(a, "Integer"),
            Op::SetBoolean(a) => self.set(a, "Boolean"),
            Op::SetString(vrs) => {
                // No model has a String variable: every reference is unknown or of
                // another type; an empty call is fine where setting is legal.
                let ok = legal(Call::Set, s) && vrs.is_empty();
                let vals: Vec<*const c_char> = vrs.iter().map(|_| c"text".as_ptr()).collect();
                self.simple("fmi2SetString", ok, |_| unsafe {
                    abi::set_string::<M>(c, vrs.as_ptr(), vrs.len(), vals.as_ptr())
                })
            }
            Op::NullArray { which, null_vr } => {
                let vr = [0u32];
                let vrp = if *null_vr {
                    std::ptr::null()
                } else {
                    vr.as_ptr()
                };
                self.simple("a call with a NULL array", false, |_| unsafe {
                    match which % 4 {
                        0 => abi::get_real::<M>(c, vrp, 1, std::ptr::null_mut()),
                        1 => abi::set_real::<M>(c, vrp, 1, std::ptr::null()),
                        2 => abi::get_integer::<M>(c, vrp, 1, std::ptr::null_mut()),
                        _ => abi::set_integer::<M>(c, vrp, 1, std::ptr::null()),
                    }
                })
            }
            Op::DoStep { t, h } => self.do_step(time_value(self.r.time, *t), step_value(*h)),
            Op::GetState(k) => {
                let mut ptr = self.states[*k].0;
                let r = self.simple("fmi2GetFMUstate", legal(Call::FmuState, s), |_| unsafe {
                    abi::get_fmu_state::<M>(c, &mut ptr)
                })?;
                if ptr.is_null() || (!self.states[*k].0.is_null() && ptr != self.states[*k].0) {
                    return Err(
                        "fmi2GetFMUstate: no state, or a new one in place of the given".into(),
                    );
                }
                self.states[*k] = (ptr, Some(self.r.clone()));
                Ok(r)
            }
            Op::SetState(k) => {
                let (ptr, saved) = self.states[*k].clone();
                let r = self.simple(
                    "fmi2SetFMUstate",
                    legal(Call::FmuState, s) && saved.is_some(),
                    |_| unsafe { abi::set_fmu_state::<M>(c, ptr) },
                )?;
                if let Some(saved) = saved {
                    self.r = saved;
                }
                Ok(r)
            }
            Op::FreeState(k) => {
                let mut ptr = self.states[*k].0;
                let r = self.simple("fmi2FreeFMUstate", legal(Call::FmuState, s), |_| unsafe {
                    abi::free_fmu_state::<M>(c, &mut ptr)
                })?;
                if !ptr.is_null() {
                    return Err("fmi2FreeFMUstate did not clear the pointer".into());
                }
                self.states[*k] = (std::ptr::null_mut(), None);
                Ok(r)
            }
            Op::Serialize { slot, short_buffer } => {
                let (ptr, saved) = self.states[*slot].clone();
                let mut size = 0usize;
                self.simple("fmi2SerializedFMUstateSize", saved.is_some(), |_| unsafe {
                    abi::serialized_fmu_state_size::<M>(c, ptr, &mut size)
                })?;
                let Some(saved) = saved else {
                    return Ok((ERROR, vec![]));
                };
                let mut buf = vec![0i8; size];
                let n = if *short_buffer { size - 1 } else { size };
                let r = self.simple("fmi2SerializeFMUstate", !short_buffer, |_| unsafe {
                    abi::serialize_fmu_state::<M>(c, ptr, buf.as_mut_ptr(), n)
                })?;
                let bytes: Vec<u8> = buf.into_iter().map(|b| b as u8).collect();
                let digest = vec![fmi2_export::state::fnv1a64(&bytes), size as u64];
                if !short_buffer {
                    self.blobs[*slot] = Some((bytes, saved));
                }
                Ok((r.0, digest))
            }
            Op::Deserialize { blob, slot } => {
                let (bytes, saved) = match &self.blobs[*blob] {
                    Some((b, r)) => (b.clone(), Some(r.clone())),
                    None => (Vec::new(), None),
                };
                let mut ptr = self.states[*slot].0;
                let r = self.simple("fmi2DeSerializeFMUstate", saved.is_some(), |_| unsafe {
                    abi::deserialize_fmu_state::<M>(c, bytes.as_ptr().cast(), bytes.len(), &mut ptr)
                })?;
                if let Some(saved) = saved {
                    if ptr.is_null() {
                        return Err("fmi2DeSerializeFMUstate returned no state".into());
                    }
                    self.states[*slot] = (ptr, Some(saved));
                }
                Ok(r)
            }
            Op::ForeignState => {
                let mut junk = [0x5a5a_5a5a_5a5a_5a5au64; 16];
                self.simple("fmi2SetFMUstate (foreign pointer)", false, |_| unsafe {
                    abi::set_fmu_state::<M>(c, junk.as_mut_ptr().cast())
                })
            }
            Op::RealStatus(kind) => {
                if legal(Call::StatusQuery, s) && *kind <= 3 && *kind != LAST_SUCCESSFUL_TIME {
                    let mut v = f64::NAN;
                    return self.discarded("fmi2GetRealStatus", |_| unsafe {
                        abi::get_real_status::<M>(c, *kind, &mut v)
                    });
                }
                let ok = legal(Call::StatusQuery, s) && *kind == LAST_SUCCESSFUL_TIME;
                let mut v = f64::NAN;
                let r = self.simple("fmi2GetRealStatus", ok, |_| unsafe {
                    abi::get_real_status::<M>(c, *kind, &mut v)
                })?;
                if ok && v.to_bits() != self.r.time.to_bits() {
                    return Err(format!(
                        "fmi2LastSuccessfulTime = {v}, the reference says {}",
                        self.r.time
                    ));
                }
                Ok((r.0, if ok { vec![v.to_bits()] } else { vec![] }))
            }
            Op::BooleanStatus(kind) => {
                if legal(Call::StatusQuery, s) && *kind < TERMINATED {
                    let mut v = 7;
                    return self.discarded("fmi2GetBooleanStatus", |_| unsafe {
                        abi::get_boolean_status::<M>(c, *kind, &mut v)
                    });
                }
                let ok = legal(Call::StatusQuery, s) && *kind == TERMINATED;
                let mut v = 7;
                let r = self.simple("fmi2GetBooleanStatus", ok, |_| unsafe {
                    abi::get_boolean_status::<M>(c, *kind, &mut v)
                })?;
                if ok && v != 0 {
                    return Err(format!(
                        "fmi2Terminated = {v}: the slave never asks to stop"
                    ));
                }
                Ok(r)
            }
            Op::Unsupported(which) => {
                let (vr, order, dv) = ([0u32], [1i32], [0.5f64]);
                let mut out = [0.0f64];
                // the status getters (4..=6) discard in the states that allow them
                let which = which % 7;
                let call = |_: &mut Self| unsafe {
                    match which {
                        0 => abi::set_real_input_derivatives::<M>(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            dv.as_ptr(),
                        ),
                        1 => abi::get_real_output_derivatives::<M>(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        2 => abi::get_directional_derivative::<M>(
                            c,
                            vr.as_ptr(),
                            1,
                            vr.as_ptr(),
                            1,
                            dv.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        3 => abi::cancel_step::<M>(c),
                        4 => {
                            let mut st = 0;
                            abi::get_status::<M>(c, 0, &mut st)
                        }
                        5 => {
                            let mut i = 0;
                            abi::get_integer_status::<M>(c, 1, &mut i)
                        }
                        _ => {
                            let mut p: sys::fmi2String = std::ptr::null();
                            abi::get_string_status::<M>(c, 1, &mut p)
                        }
                    }
                };
                if which >= 4 && legal(Call::StatusQuery, s) {
                    self.discarded("a status getter", call)
                } else {
                    self.simple("an unsupported function", false, call)
                }
            }
        }
    }

    fn get(&mut self, vrs: &[u32], ty: &str) -> R<Obs> {
        let c = self.c;
        let types_ok = vrs
            .iter()
            .all(|&vr| Self::var(vr).is_some_and(|v| v.value.type_name() == ty));
        let ok = legal(Call::Get, self.r.s) && types_ok;
        let n = vrs.len();
        let what = format!("fmi2Get{ty}({vrs:?})");
        let mut reals = vec![f64::NAN; n];
        let mut ints = vec![-7i32; n];
        let mut strs: Vec<sys::fmi2String> = vec![std::ptr::null(); n];
        let before = if ty == "Real" && ok {
            Some(self.snapshot_bytes()?)
        } else {
            None
        };
        let (s, logs) = self.checked(&what, ok, |_| unsafe {
            match ty {
                "Real" => abi::get_real::<M>(c, vrs.as_ptr(), n, reals.as_mut_ptr()),
                "Integer" => abi::get_integer::<M>(c, vrs.as_ptr(), n, ints.as_mut_ptr()),
                "Boolean" => abi::get_boolean::<M>(c, vrs.as_ptr(), n, ints.as_mut_ptr()),
                _ => abi::get_string::<M>(c, vrs.as_ptr(), n, strs.as_mut_ptr()),
            }
        })?;
        if !ok {
            return Ok((s, vec![]));
        }
        // An output that overflows (extreme but finite inputs) is refused, not returned.
        if s == ERROR
            && logs.iter().any(|(_, m)| m.contains("is not finite"))
            && before.as_ref() == Some(&self.snapshot_bytes()?)
        {
            return Ok((s, vec![]));
        }
        if s != OK {
            return Err(format!(
                "{what} in state {:?}: expected fmi2OK, got {s}",
                self.r.s
            ));
        }
        let mut bits = Vec::new();
        for (i, &vr) in vrs.iter().enumerate() {
            let var = Self::var(vr).expect("checked");
            let shadow = self.r.vals.0[vr as usize];
            match ty {
                "Real" => {
                    let x = reals[i];
                    match shadow {
                        Some(Val::R(want)) if want.to_bits() != x.to_bits() => {
                            return Err(format!("{}: read {x}, was set to {want}", var.name));
                        }
                        None if !x.is_finite() => {
                            return Err(format!(
                                "{}: fmi2GetReal returned {x} with fmi2OK in state {:?}",
                                var.name, self.r.s
                            ));
                        }
                        _ => {}
                    }
                    bits.push(x.to_bits());
                }
                "Integer" => {
                    match shadow {
                        Some(Val::I(want)) if want != ints[i] => {
                            return Err(format!(
                                "{}: read {}, was set to {want}",
                                var.name, ints[i]
                            ));
                        }
                        None if ints[i] < 0 => {
                            return Err(format!("{}: a count of {}", var.name, ints[i]));
                        }
                        _ => {}
                    }
                    bits.push(ints[i] as u64);
                }
                "Boolean" => {
                    if let Some(Val::B(want)) = shadow
                        && ints[i] != i32::from(want)
                    {
                        return Err(format!("{}: read {}, was set to {want}", var.name, ints[i]));
                    }
                    bits.push(ints[i] as u64);
                }
                _ => unreachable!("no String variables"),
            }
        }
        Ok((s, bits))
    }

    fn set(&mut self, assignments: &[(u32, Pick)], ty: &str) -> R<Obs> {
        let c = self.c;
        let s = self.r.s;
        // resolve the values (deterministically: both instances get the same ones)
        let mut reals = Vec::new();
        let mut ints = Vec::new();
        let mut accepted = legal(Call::Set, s);
        let mut next = self.r.vals.clone();
        let mut retune = false;
        for &(vr, p) in assignments {
            let var = Self::var(vr);
            let start = var.and_then(|_| self.r.vals.0[vr as usize]);
            let val = match (ty, var, start) {
                ("Real", Some(v), Some(Val::R(x))) => Val::R(real_value(v, x, p)),
                ("Real", _, _) => Val::R(if p.sel % 2 == 0 { 1.0 } else { f64::NAN }),
                ("Integer", _, Some(Val::I(x))) => Val::I(int_value(x, p)),
                ("Integer", _, _) => Val::I(int_value(1, p)),
                (_, _, _) => Val::B(bool_value(p) != 0),
            };
            match val {
                Val::R(x) => reals.push(x),
                Val::I(x) => ints.push(x),
                Val::B(_) => ints.push(bool_value(p)),
            }
            let Some(v) = var else {
                accepted = false;
                continue;
            };
            if v.value.type_name() != ty || !settable_in(v, s) {
                accepted = false;
                continue;
            }
            let x = match val {
                Val::R(x) => Some(x),
                Val::I(i) => Some(f64::from(i)),
                Val::B(_) => None,
            };
            if let Some(x) = x
                && !(x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m))
            {
                accepted = false;
                continue;
            }
            if s == StepComplete && v.causality == Causality::Parameter {
                retune = true;
            }
            next.0[vr as usize] = Some(val);
        }
        let mut rejected_by_model = Vec::new();
        if accepted && retune {
            rejected_by_model = M::invalid_at_retune(&next);
            if !rejected_by_model.is_empty() {
                accepted = false;
            }
        }
        let vrs: Vec<u32> = assignments.iter().map(|a| a.0).collect();
        let n = vrs.len();
        let what = format!("fmi2Set{ty}({assignments:?})");
        take_logs(&self.name);
        let r = self.simple(&what, accepted, |_| unsafe {
            match ty {
                "Real" => abi::set_real::<M>(c, vrs.as_ptr(), n, reals.as_ptr()),
                "Integer" => abi::set_integer::<M>(c, vrs.as_ptr(), n, ints.as_ptr()),
                _ => abi::set_boolean::<M>(c, vrs.as_ptr(), n, ints.as_ptr()),
            }
        })?;
        if !rejected_by_model.is_empty() {
            // repeat the (refused, harmless) call to read its message
            unsafe {
                match ty {
                    "Real" => abi::set_real::<M>(c, vrs.as_ptr(), n, reals.as_ptr()),
                    _ => abi::set_integer::<M>(c, vrs.as_ptr(), n, ints.as_ptr()),
                };
            }
            let logs = take_logs(&self.name);
            if !logs
                .iter()
                .any(|(_, m)| rejected_by_model.iter().any(|p| m.contains(p)))
            {
                return Err(format!(
                    "retune refused without naming one of {rejected_by_model:?}: {logs:?}"
                ));
            }
        }
        if accepted {
            self.r.vals = next;
        }
        Ok(r)
    }

    fn do_step(&mut self, t: f64, h: f64) -> R<Obs> {
        let c = self.c;
        let now = self.r.time;
        let tol = 1e-9 * (1.0 + now.abs());
        let end = t + h;
        let args_ok = h.is_finite()
            && h > 0.0
            && t.is_finite()
            && (t - now).abs() <= tol
            && end > now
            && self
                .r
                .stop
                .is_none_or(|stop| end <= stop + 1e-9 * (1.0 + stop.abs()));
        let accept = legal(Call::DoStep, self.r.s) && args_ok;
        let what = format!("fmi2DoStep({t:e}, {h:e}) at time {now:e}");
        take_logs(&self.name);
        let (status, _) =
            self.checked(&what, accept, |_| unsafe { abi::do_step::<M>(c, t, h, 1) })?;
        if !accept {
            return Ok((status, vec![]));
        }
        match status {
            OK => {
                self.r.time = end;
                // the instance's time is exactly the end of the step
                let mut v = f64::NAN;
                let s = unsafe { abi::get_real_status::<M>(c, LAST_SUCCESSFUL_TIME, &mut v) };
                if s != OK || v.to_bits() != end.to_bits() {
                    return Err(format!(
                        "{what}: OK, but the time is then {v} ({s}), not {end}"
                    ));
                }
                Ok((OK, vec![]))
            }
            DISCARD if M::CAN_DISCARD => {
                let mut v = f64::NAN;
                let s = unsafe { abi::get_real_status::<M>(c, LAST_SUCCESSFUL_TIME, &mut v) };
                if s != OK || !(v >= now && v <= end) {
                    return Err(format!(
                        "{what}: discarded, lastSuccessfulTime {v} ({s}) outside [{now}, {end}]"
                    ));
                }
                self.r.s = StepFailed;
                self.r.time = v;
                Ok((DISCARD, vec![v.to_bits()]))
            }
            ERROR if M::CAN_FAIL => {
                self.r.s = Error;
                Ok((ERROR, vec![]))
            }
            other => Err(format!("{what}: unexpected status {other}")),
        }
    }
}

impl<M: Spec> Drop for Harness<M> {
    fn drop(&mut self) {
        unsafe {
            for (ptr, _) in &mut self.states {
                abi::free_fmu_state::<M>(self.c, ptr);
            }
            abi::free_instance::<M>(self.c);
        }
        take_logs(&self.name);
    }
}

/// Runs `ops` on two instances, interleaved, each against its reference; every
/// observation must agree bit for bit.
fn run<M: Spec>(ops: &[Op]) -> Result<(), TestCaseError> {
    let mut a = Harness::<M>::new("a");
    let mut b = Harness::<M>::new("b");
    for (i, op) in ops.iter().enumerate() {
        let oa = a
            .apply(op)
            .map_err(|e| TestCaseError::fail(format!("op {i} {op:?}: {e}")))?;
        let ob = b
            .apply(op)
            .map_err(|e| TestCaseError::fail(format!("op {i} {op:?} (2nd instance): {e}")))?;
        prop_assert_eq!(&oa, &ob, "op {} {:?}: the two instances disagree", i, op);
    }
    Ok(())
}

fn n_vars<M: Model>() -> u32 {
    M::variables().len() as u32
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(cases),
        max_shrink_iters: 2000,
        // failures are turned into the explicit regression tests below, not files
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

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
