//! Shared by the `proptest_*` tests (included with `mod proptest_common;`; built on its
//! own it has no tests): one instance of a model driven through the generic `extern "C"`
//! functions of `abi`, in-process, with the logger of `fmi-sys`, which forwards each
//! message to the `log` crate with the instance name as target; the messages are
//! recorded per instance.
#![allow(dead_code, unsafe_code)]

use std::collections::HashMap;
use std::ffi::CString;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

pub use fmi_sys::fmi2 as sys;
use fmi2_export::{Model, Value, Variable, abi};
use proptest::prelude::*;

pub const OK: u32 = sys::fmi2Status_fmi2OK;
pub const DISCARD: u32 = sys::fmi2Status_fmi2Discard;
pub const ERROR: u32 = sys::fmi2Status_fmi2Error;

type Logs = HashMap<String, Vec<(log::Level, String)>>;
static LOGS: Mutex<Option<Logs>> = Mutex::new(None);
static COUNTER: AtomicUsize = AtomicUsize::new(0);

struct Capture;
impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        let mut logs = LOGS.lock().unwrap_or_else(|e| e.into_inner());
        logs.get_or_insert_with(HashMap::new)
            .entry(r.target().to_owned())
            .or_default()
            .push((r.level(), r.args().to_string()));
    }
    fn flush(&self) {}
}
static CAPTURE: Capture = Capture;

/// Removes and returns the messages logged so far by instance `name`.
pub fn take_logs(name: &str) -> Vec<(log::Level, String)> {
    LOGS.lock()
        .unwrap_or_else(|e| e.into_inner())
        .as_mut()
        .and_then(|l| l.remove(name))
        .unwrap_or_default()
}

pub fn vr<M: Model>(name: &str) -> u32 {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{} has no variable {name}", M::info().model_identifier))
        as u32
}

/// One instance; every call goes through the C ABI. Freed on drop.
pub struct Fmu<M: Model> {
    pub c: sys::fmi2Component,
    pub name: String,
    _cb: Box<sys::fmi2CallbackFunctions>,
    _m: std::marker::PhantomData<M>,
}

/// Callbacks with the recording logger.
pub fn callbacks() -> Box<sys::fmi2CallbackFunctions> {
    let _ = log::set_logger(&CAPTURE);
    log::set_max_level(log::LevelFilter::Trace);
    Box::new(sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    })
}

/// A new Co-Simulation instance of `M` with a unique name (`<model>-<tag>-<n>`), and
/// the callbacks it was given (which must outlive it).
pub fn instantiate<M: Model>(
    tag: &str,
) -> (sys::fmi2Component, String, Box<sys::fmi2CallbackFunctions>) {
    instantiate_as::<M>(tag, sys::fmi2Type_fmi2CoSimulation)
}

/// [`instantiate`] for the interface `fmu_type` (fmi2ModelExchange or fmi2CoSimulation).
pub fn instantiate_as<M: Model>(
    tag: &str,
    fmu_type: sys::fmi2Type,
) -> (sys::fmi2Component, String, Box<sys::fmi2CallbackFunctions>) {
    let cb = callbacks();
    let name = format!(
        "{}-{tag}-{}",
        M::info().model_identifier,
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let n = CString::new(name.clone()).unwrap();
    let guid = CString::new(fmi2_export::description::guid::<M>()).unwrap();
    let c = unsafe {
        abi::instantiate::<M>(
            n.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            0,
        )
    };
    assert!(!c.is_null(), "instantiate failed: {:?}", take_logs(&name));
    (c, name, cb)
}

impl<M: Model> Fmu<M> {
    pub fn new(tag: &str) -> Self {
        let (c, name, cb) = instantiate::<M>(tag);
        Fmu {
            c,
            name,
            _cb: cb,
            _m: std::marker::PhantomData,
        }
    }

    /// The messages logged since the last call of `logs`.
    pub fn logs(&self) -> Vec<(log::Level, String)> {
        take_logs(&self.name)
    }

    /// Whether a panic was reported (a panic never unwinds into the importer: the ABI
    /// turns it into fmi2Error with this message).
    pub fn panicked(logs: &[(log::Level, String)]) -> bool {
        logs.iter().any(|(_, m)| m.contains("panic"))
    }

    pub fn setup(&self, start: f64) -> u32 {
        unsafe { abi::setup_experiment::<M>(self.c, 0, 0.0, start, 0, 0.0) }
    }
    pub fn enter_init(&self) -> u32 {
        unsafe { abi::enter_initialization_mode::<M>(self.c) }
    }
    pub fn exit_init(&self) -> u32 {
        unsafe { abi::exit_initialization_mode::<M>(self.c) }
    }
    /// setup at `start`, enter and exit initialization mode; the status of the exit.
    pub fn init(&self, start: f64) -> u32 {
        assert_eq!(self.setup(start), OK, "{:?}", self.logs());
        assert_eq!(self.enter_init(), OK, "{:?}", self.logs());
        self.exit_init()
    }
    pub fn terminate(&self) -> u32 {
        unsafe { abi::terminate::<M>(self.c) }
    }
    pub fn reset(&self) -> u32 {
        unsafe { abi::reset::<M>(self.c) }
    }

    pub fn set_real(&self, name: &str, v: f64) -> u32 {
        let r = vr::<M>(name);
        unsafe { abi::set_real::<M>(self.c, &r, 1, &v) }
    }
    pub fn set_reals(&self, vrs: &[u32], vs: &[f64]) -> u32 {
        assert_eq!(vrs.len(), vs.len());
        unsafe { abi::set_real::<M>(self.c, vrs.as_ptr(), vrs.len(), vs.as_ptr()) }
    }
    pub fn set_integer(&self, name: &str, v: i32) -> u32 {
        let r = vr::<M>(name);
        unsafe { abi::set_integer::<M>(self.c, &r, 1, &v) }
    }
    pub fn set_boolean(&self, name: &str, v: bool) -> u32 {
        let r = vr::<M>(name);
        let v = i32::from(v);
        unsafe { abi::set_boolean::<M>(self.c, &r, 1, &v) }
    }
    pub fn set_string(&self, name: &str, v: &str) -> u32 {
        let r = vr::<M>(name);
        let v = CString::new(v).unwrap();
        let p = v.as_ptr();
        unsafe { abi::set_string::<M>(self.c, &r, 1, &p) }
    }
    pub fn get_real(&self, name: &str) -> Result<f64, u32> {
        let r = vr::<M>(name);
        let mut v = f64::NAN;
        match unsafe { abi::get_real::<M>(self.c, &r, 1, &mut v) } {
            OK => Ok(v),
            s => Err(s),
        }
    }
    pub fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        unsafe { abi::get_real::<M>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn get_integers(&self, vrs: &[u32], out: &mut [i32]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        unsafe { abi::get_integer::<M>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn get_booleans(&self, vrs: &[u32], out: &mut [i32]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        unsafe { abi::get_boolean::<M>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn step(&self, t: f64, h: f64) -> u32 {
        unsafe { abi::do_step::<M>(self.c, t, h, 1) }
    }
    /// fmi2LastSuccessfulTime.
    pub fn time(&self) -> Result<f64, u32> {
        let mut v = f64::NAN;
        match unsafe {
            abi::get_real_status::<M>(self.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut v)
        } {
            OK => Ok(v),
            s => Err(s),
        }
    }

    /// The instance's state, serialized.
    pub fn state_bytes(&self) -> Vec<u8> {
        let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0;
        unsafe {
            assert_eq!(abi::get_fmu_state::<M>(self.c, &mut st), OK);
            assert_eq!(
                abi::serialized_fmu_state_size::<M>(self.c, st, &mut size),
                OK
            );
            let mut buf = vec![0u8; size];
            assert_eq!(
                abi::serialize_fmu_state::<M>(self.c, st, buf.as_mut_ptr().cast(), size),
                OK
            );
            assert_eq!(abi::free_fmu_state::<M>(self.c, &mut st), OK);
            buf
        }
    }

    /// fmi2DeSerializeFMUstate into a new state, then fmi2SetFMUstate and fmi2FreeFMUstate;
    /// the status of the deserialization (the state is only set when it is OK).
    pub fn load_bytes(&self, bytes: &[u8]) -> u32 {
        let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
        unsafe {
            let s = abi::deserialize_fmu_state::<M>(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut st,
            );
            if s != OK {
                assert!(st.is_null(), "a refused state was allocated");
                return s;
            }
            assert_eq!(abi::set_fmu_state::<M>(self.c, st), OK, "{:?}", self.logs());
            assert_eq!(abi::free_fmu_state::<M>(self.c, &mut st), OK);
            OK
        }
    }
}

impl<M: Model> Drop for Fmu<M> {
    fn drop(&mut self) {
        unsafe { abi::free_instance::<M>(self.c) };
        take_logs(&self.name);
    }
}

/// Runs `f` on its own thread and fails if it does not return within `secs` seconds
/// (a hang fails the test instead of stalling the suite).
pub fn within<T: Send + 'static>(
    secs: u64,
    what: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(std::time::Duration::from_secs(secs)) {
        Ok(v) => {
            let _ = handle.join();
            v
        }
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match handle.join() {
            Err(p) => std::panic::resume_unwind(p),
            Ok(()) => panic!("{what}: the thread ended without a result"),
        },
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            panic!("{what}: did not return within {secs} s")
        }
    }
}

/// A value chosen for a variable: `sel` picks a class (start value, moderate
/// perturbation, bounds, zero, negative, huge, out of range, NaN, inf...), `raw` in
/// [-1, 1] perturbs.
#[derive(Clone, Copy, Debug)]
pub struct Pick {
    pub sel: u8,
    pub raw: f64,
}

pub fn pick() -> impl Strategy<Value = Pick> {
    (any::<u8>(), -1.0f64..1.0).prop_map(|(sel, raw)| Pick { sel, raw })
}

/// Value references: mostly valid ones, sometimes one past the end or u32::MAX.
pub fn vrs(n: u32) -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(
        prop_oneof![10 => 0..n, 1 => Just(n), 1 => Just(u32::MAX)],
        0..4,
    )
}

/// Value references (as [`vrs`]) with a value pick each.
pub fn assignments(n: u32) -> impl Strategy<Value = Vec<(u32, Pick)>> {
    prop::collection::vec(
        (
            prop_oneof![12 => 0..n, 1 => Just(n), 1 => Just(u32::MAX)],
            pick(),
        ),
        0..4,
    )
}

/// The number of variables of `M` (value references `0..n`).
pub fn n_vars<M: Model>() -> u32 {
    M::variables().len() as u32
}

/// `cases` random sequences (`PROPTEST_CASES` overrides), shrinking bounded; failures
/// are turned into explicit regression tests, not files.
pub fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(cases),
        max_shrink_iters: 2000,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A value of a settable variable in the reference's shadow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Val {
    R(f64),
    I(i32),
    B(bool),
}

/// The values of the settable variables (inputs, parameters), by value reference (None:
/// an output, or a String).
#[derive(Clone, Debug)]
pub struct Shadow(pub Vec<Option<Val>>);

impl Shadow {
    /// The start values, read from `M::new()` as an importer reads the XML.
    pub fn start<M: Model>() -> Self {
        let m = M::new();
        Shadow(
            M::variables()
                .iter()
                .map(|v| match (&v.value, v.value.settable()) {
                    (Value::Real(a), true) => Some(Val::R((a.get)(&m))),
                    (Value::Integer(a), true) => Some(Val::I((a.get)(&m))),
                    (Value::Boolean(a), true) => Some(Val::B((a.get)(&m))),
                    _ => None,
                })
                .collect(),
        )
    }
}

/// Whether `val` is a value the standard lets variable `v` take: a number finite and
/// within the declared `min`/`max` (a Boolean always).
pub fn in_declared_range<M>(v: &Variable<M>, val: Val) -> bool {
    let x = match val {
        Val::R(x) => x,
        Val::I(i) => f64::from(i),
        Val::B(_) => return true,
    };
    x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m)
}
