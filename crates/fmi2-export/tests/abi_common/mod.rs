//! Shared by tests/abi.rs and tests/abi_behaviour.rs (`mod abi_common;`): a test model
//! and a second model, a logger that records the messages of each instance, and one
//! instance driven through the C ABI.
#![allow(dead_code, unsafe_code)]

use std::collections::HashMap;
use std::ffi::CString;
use std::sync::Mutex;

use fmi_sys::fmi2 as sys;
use fmi2_export::abi;
use fmi2_export::{Causality::*, Events, Model, ModelInfo, StepOutcome, Variable};
use serde::{Deserialize, Serialize};

/// A test model: `x' = u` integrated exactly; setting `boom` makes doStep panic, `gain`
/// must stay positive (checked on retune).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TestModel {
    u: f64,
    x: f64,
    gain: f64,
    boom: bool,
    mode: i32,
}

type V = Variable<TestModel>;
static VARS: [V; 6] = [
    V::real("u", Input, "input", |m| m.u, |m, v| m.u = v).unit("rad/s"),
    V::real_out("y", "gain * x + u", |m| m.gain * m.x + m.u)
        .unit("rad")
        .depends_on(&["u"]),
    V::real("gain", Parameter, "gain", |m| m.gain, |m, v| m.gain = v)
        .unit("1")
        .tunable(),
    V::boolean(
        "boom",
        Input,
        "panic in the next doStep",
        |m| m.boom,
        |m, v| m.boom = v,
    ),
    V::integer("mode", Parameter, "fixed", |m| m.mode, |m, v| m.mode = v)
        .range(Some(0.0), Some(3.0)),
    V::real_out("x", "state", |m| m.x).unit("rad"),
];
const INFO_C: ModelInfo = ModelInfo {
    model_identifier: "TestModel",
    model_name: "TestModel",
    description: "test",
    version: "1",
    author: "t",
    default_stop_time: 1.0,
    default_step_size: 0.1,
    can_get_and_set_fmu_state: true,
    documentation_html: "",
};
static INFO: ModelInfo = INFO_C;

impl Model for TestModel {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        &VARS
    }
    fn new() -> Self {
        Self {
            gain: 1.0,
            ..Self::default()
        }
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        self.retune()
    }
    fn retune(&mut self) -> Result<(), String> {
        if self.gain > 0.0 {
            Ok(())
        } else {
            Err(format!("gain = {} must be > 0", self.gain))
        }
    }
    fn do_step(&mut self, t: f64, h: f64, events: &mut Events) -> Result<StepOutcome, String> {
        assert!(!self.boom, "injected panic at t = {t}");
        if self.u > 1e6 {
            return Ok(StepOutcome::Discard {
                t_reached: t + h / 2.0,
                message: "too fast".into(),
            });
        }
        self.x += self.u * h;
        events.log(|| format!("stepped to {}", t + h));
        Ok(StepOutcome::Done)
    }
}

/// A second model, to check that states of one model are refused by another.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct OtherModel {
    a: f64,
}
static OTHER_VARS: [Variable<OtherModel>; 1] =
    [Variable::<OtherModel>::real("a", Parameter, "a", |m| m.a, |m, v| m.a = v).unit("1")];
static OTHER_INFO: ModelInfo = ModelInfo {
    model_identifier: "OtherModel",
    ..INFO_C
};
impl Model for OtherModel {
    fn info() -> &'static ModelInfo {
        &OTHER_INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        &OTHER_VARS
    }
    fn new() -> Self {
        Self::default()
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _e: &mut Events) -> Result<StepOutcome, String> {
        Ok(StepOutcome::Done)
    }
}

pub type M = TestModel;

// --- a logger that records messages per instance name -----------------------------------

static LOGS: Mutex<Option<HashMap<String, Vec<String>>>> = Mutex::new(None);

struct Capture;
impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        let mut logs = LOGS.lock().unwrap();
        logs.get_or_insert_with(HashMap::new)
            .entry(r.target().to_owned())
            .or_default()
            .push(r.args().to_string());
    }
    fn flush(&self) {}
}
static CAPTURE: Capture = Capture;

pub fn messages(name: &str) -> Vec<String> {
    LOGS.lock()
        .unwrap()
        .as_ref()
        .and_then(|l| l.get(name).cloned())
        .unwrap_or_default()
}

pub fn callbacks() -> sys::fmi2CallbackFunctions {
    let _ = log::set_logger(&CAPTURE);
    log::set_max_level(log::LevelFilter::Trace);
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

pub const OK: u32 = sys::fmi2Status_fmi2OK;
pub const ERROR: u32 = sys::fmi2Status_fmi2Error;
pub const DISCARD: u32 = sys::fmi2Status_fmi2Discard;

/// One instance of model T with a unique name; every call goes through the C ABI.
pub struct Fmu<T: Model = M> {
    pub c: sys::fmi2Component,
    pub name: String,
    pub cb: Box<sys::fmi2CallbackFunctions>,
    pub _m: std::marker::PhantomData<T>,
}

impl<T: Model> Fmu<T> {
    pub fn new(name: &str) -> Self {
        Self::new_as(name, sys::fmi2Type_fmi2CoSimulation)
    }
    /// An instance of interface `fmu_type` (fmi2ModelExchange or fmi2CoSimulation).
    pub fn new_as(name: &str, fmu_type: sys::fmi2Type) -> Self {
        let cb = Box::new(callbacks());
        let n = CString::new(name).unwrap();
        let guid = CString::new(fmi2_export::description::guid::<T>()).unwrap();
        let c = unsafe {
            abi::instantiate::<T>(
                n.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", messages(name));
        Self {
            c,
            name: name.into(),
            cb,
            _m: std::marker::PhantomData,
        }
    }
    pub fn init(&self) {
        unsafe {
            assert_eq!(abi::setup_experiment::<T>(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(abi::enter_initialization_mode::<T>(self.c), OK);
            assert_eq!(
                abi::exit_initialization_mode::<T>(self.c),
                OK,
                "{:?}",
                self.logs()
            );
        }
    }
    pub fn logs(&self) -> Vec<String> {
        messages(&self.name)
    }
    pub fn set_real(&self, vr: u32, v: f64) -> u32 {
        unsafe { abi::set_real::<T>(self.c, &vr, 1, &v) }
    }
    pub fn get_real(&self, vr: u32) -> Result<f64, u32> {
        let mut v = f64::NAN;
        let s = unsafe { abi::get_real::<T>(self.c, &vr, 1, &mut v) };
        if s == OK { Ok(v) } else { Err(s) }
    }
    pub fn step(&self, t: f64, h: f64) -> u32 {
        unsafe { abi::do_step::<T>(self.c, t, h, 1) }
    }
}

impl<T: Model> Drop for Fmu<T> {
    fn drop(&mut self) {
        let _ = &self.cb;
        unsafe { abi::free_instance::<T>(self.c) };
    }
}

/// Asserts an error status and that a log message containing `needle` was emitted.
pub fn assert_error(fmu: &Fmu<impl Model>, status: u32, needle: &str) {
    assert_eq!(status, ERROR, "expected fmi2Error; logs: {:?}", fmu.logs());
    assert!(
        fmu.logs().iter().any(|m| m.contains(needle)),
        "no log message containing {needle:?}: {:?}",
        fmu.logs()
    );
}
