//! The C ABI driven through its real `extern "C"` entry points with a test model:
//! signatures against the official headers, the state machine, misuse, panics, FMU
//! state. (The shipped FMUs are also tested through fmpy and the `fmi` crate.)
#![allow(unsafe_code)]

use std::collections::HashMap;
use std::ffi::{CStr, CString};
use std::sync::Mutex;

use fmi_sys::fmi2 as sys;
use fmi2_export::abi;
use fmi2_export::{Causality::*, Events, Model, ModelInfo, StepOutcome, Variable};
use serde::{Deserialize, Serialize};

/// A test model: `x' = u` integrated exactly; setting `boom` makes doStep panic, `gain`
/// must stay positive (checked on retune).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct TestModel {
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
struct OtherModel {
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

type M = TestModel;

#[test]
fn exported_signatures_match_the_official_fmi2_headers() {
    // Each line fails to compile if the function's type differs from the typedef that
    // bindgen produced from fmi2FunctionTypes.h.
    let _: sys::fmi2GetTypesPlatformTYPE = Some(abi::get_types_platform);
    let _: sys::fmi2GetVersionTYPE = Some(abi::get_version);
    let _: sys::fmi2SetDebugLoggingTYPE = Some(abi::set_debug_logging::<M>);
    let _: sys::fmi2InstantiateTYPE = Some(abi::instantiate::<M>);
    let _: sys::fmi2FreeInstanceTYPE = Some(abi::free_instance::<M>);
    let _: sys::fmi2SetupExperimentTYPE = Some(abi::setup_experiment::<M>);
    let _: sys::fmi2EnterInitializationModeTYPE = Some(abi::enter_initialization_mode::<M>);
    let _: sys::fmi2ExitInitializationModeTYPE = Some(abi::exit_initialization_mode::<M>);
    let _: sys::fmi2TerminateTYPE = Some(abi::terminate::<M>);
    let _: sys::fmi2ResetTYPE = Some(abi::reset::<M>);
    let _: sys::fmi2GetRealTYPE = Some(abi::get_real::<M>);
    let _: sys::fmi2GetIntegerTYPE = Some(abi::get_integer::<M>);
    let _: sys::fmi2GetBooleanTYPE = Some(abi::get_boolean::<M>);
    let _: sys::fmi2GetStringTYPE = Some(abi::get_string::<M>);
    let _: sys::fmi2SetRealTYPE = Some(abi::set_real::<M>);
    let _: sys::fmi2SetIntegerTYPE = Some(abi::set_integer::<M>);
    let _: sys::fmi2SetBooleanTYPE = Some(abi::set_boolean::<M>);
    let _: sys::fmi2SetStringTYPE = Some(abi::set_string::<M>);
    let _: sys::fmi2GetFMUstateTYPE = Some(abi::get_fmu_state::<M>);
    let _: sys::fmi2SetFMUstateTYPE = Some(abi::set_fmu_state::<M>);
    let _: sys::fmi2FreeFMUstateTYPE = Some(abi::free_fmu_state::<M>);
    let _: sys::fmi2SerializedFMUstateSizeTYPE = Some(abi::serialized_fmu_state_size::<M>);
    let _: sys::fmi2SerializeFMUstateTYPE = Some(abi::serialize_fmu_state::<M>);
    let _: sys::fmi2DeSerializeFMUstateTYPE = Some(abi::deserialize_fmu_state::<M>);
    let _: sys::fmi2GetDirectionalDerivativeTYPE = Some(abi::get_directional_derivative::<M>);
    let _: sys::fmi2SetRealInputDerivativesTYPE = Some(abi::set_real_input_derivatives::<M>);
    let _: sys::fmi2GetRealOutputDerivativesTYPE = Some(abi::get_real_output_derivatives::<M>);
    let _: sys::fmi2DoStepTYPE = Some(abi::do_step::<M>);
    let _: sys::fmi2CancelStepTYPE = Some(abi::cancel_step::<M>);
    let _: sys::fmi2GetStatusTYPE = Some(abi::get_status::<M>);
    let _: sys::fmi2GetRealStatusTYPE = Some(abi::get_real_status::<M>);
    let _: sys::fmi2GetIntegerStatusTYPE = Some(abi::get_integer_status::<M>);
    let _: sys::fmi2GetBooleanStatusTYPE = Some(abi::get_boolean_status::<M>);
    let _: sys::fmi2GetStringStatusTYPE = Some(abi::get_string_status::<M>);
}

#[test]
fn own_c_types_match_the_official_headers() {
    use fmi2_export::ctypes::own;
    use std::any::TypeId;
    use std::mem::{align_of, offset_of, size_of};
    macro_rules! same {
        ($($t:ident),*) => {$(
            assert_eq!(TypeId::of::<own::$t>(), TypeId::of::<sys::$t>(), stringify!($t));
        )*};
    }
    same!(
        fmi2Component,
        fmi2ComponentEnvironment,
        fmi2FMUstate,
        fmi2ValueReference,
        fmi2Real,
        fmi2Integer,
        fmi2Boolean,
        fmi2Char,
        fmi2String,
        fmi2Byte,
        fmi2Status,
        fmi2Type,
        fmi2StatusKind,
        fmi2CallbackAllocateMemory,
        fmi2CallbackFreeMemory,
        fmi2StepFinished,
        fmi2CallbackLogger
    );
    assert_eq!(
        size_of::<own::fmi2CallbackFunctions>(),
        size_of::<sys::fmi2CallbackFunctions>()
    );
    assert_eq!(
        align_of::<own::fmi2CallbackFunctions>(),
        align_of::<sys::fmi2CallbackFunctions>()
    );
    macro_rules! field {
        ($($f:ident),*) => {$(
            assert_eq!(
                offset_of!(own::fmi2CallbackFunctions, $f),
                offset_of!(sys::fmi2CallbackFunctions, $f),
                stringify!($f)
            );
        )*};
    }
    field!(
        logger,
        allocateMemory,
        freeMemory,
        stepFinished,
        componentEnvironment
    );
    assert_eq!(own::fmi2Status_fmi2Error, sys::fmi2Status_fmi2Error);
    assert_eq!(own::fmi2Status_fmi2Discard, sys::fmi2Status_fmi2Discard);
    assert_eq!(
        own::fmi2Type_fmi2CoSimulation,
        sys::fmi2Type_fmi2CoSimulation
    );
    assert_eq!(
        own::fmi2StatusKind_fmi2LastSuccessfulTime,
        sys::fmi2StatusKind_fmi2LastSuccessfulTime
    );
    assert_eq!(
        own::fmi2StatusKind_fmi2Terminated,
        sys::fmi2StatusKind_fmi2Terminated
    );
}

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

fn messages(name: &str) -> Vec<String> {
    LOGS.lock()
        .unwrap()
        .as_ref()
        .and_then(|l| l.get(name).cloned())
        .unwrap_or_default()
}

fn callbacks() -> sys::fmi2CallbackFunctions {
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

const OK: u32 = sys::fmi2Status_fmi2OK;
const ERROR: u32 = sys::fmi2Status_fmi2Error;
const DISCARD: u32 = sys::fmi2Status_fmi2Discard;

/// One instance of model T with a unique name; every call goes through the C ABI.
struct Fmu<T: Model = M> {
    c: sys::fmi2Component,
    name: String,
    cb: Box<sys::fmi2CallbackFunctions>,
    _m: std::marker::PhantomData<T>,
}

impl<T: Model> Fmu<T> {
    fn new(name: &str) -> Self {
        let cb = Box::new(callbacks());
        let n = CString::new(name).unwrap();
        let guid = CString::new(fmi2_export::description::guid::<T>()).unwrap();
        let c = unsafe {
            abi::instantiate::<T>(n.as_ptr(), 1, guid.as_ptr(), std::ptr::null(), &*cb, 0, 0)
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", messages(name));
        Self {
            c,
            name: name.into(),
            cb,
            _m: std::marker::PhantomData,
        }
    }
    fn init(&self) {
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
    fn logs(&self) -> Vec<String> {
        messages(&self.name)
    }
    fn set_real(&self, vr: u32, v: f64) -> u32 {
        unsafe { abi::set_real::<T>(self.c, &vr, 1, &v) }
    }
    fn get_real(&self, vr: u32) -> Result<f64, u32> {
        let mut v = f64::NAN;
        let s = unsafe { abi::get_real::<T>(self.c, &vr, 1, &mut v) };
        if s == OK { Ok(v) } else { Err(s) }
    }
    fn step(&self, t: f64, h: f64) -> u32 {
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
fn assert_error(fmu: &Fmu<impl Model>, status: u32, needle: &str) {
    assert_eq!(status, ERROR, "expected fmi2Error; logs: {:?}", fmu.logs());
    assert!(
        fmu.logs().iter().any(|m| m.contains(needle)),
        "no log message containing {needle:?}: {:?}",
        fmu.logs()
    );
}

#[test]
fn misuse_table() {
    // (case, what to do, expected text in the log)
    type Case = (&'static str, fn(&Fmu) -> u32, &'static str);
    let before_init: &[Case] = &[
        (
            "doStep before initialization",
            |f| f.step(0.0, 0.1),
            "fmi2DoStep is not allowed in state Instantiated",
        ),
        (
            "get before initialization",
            |f| f.get_real(0).err().unwrap_or(OK),
            "fmi2GetReal is not allowed",
        ),
        (
            "exit init without enter",
            |f| unsafe { abi::exit_initialization_mode::<M>(f.c) },
            "not allowed in state Instantiated",
        ),
        (
            "unknown value reference",
            |f| f.set_real(99, 1.0),
            "unknown value reference 99",
        ),
        ("NaN input", |f| f.set_real(0, f64::NAN), "must be finite"),
        (
            "infinite parameter",
            |f| f.set_real(2, f64::INFINITY),
            "must be finite",
        ),
        (
            "set an output",
            |f| f.set_real(1, 1.0),
            "\"y\" is an output",
        ),
        (
            "Real setter on a Boolean",
            |f| f.set_real(3, 1.0),
            "a Boolean variable, not Real",
        ),
        (
            "Integer out of range",
            |f| unsafe { abi::set_integer::<M>(f.c, &4, 1, &7) },
            "outside its range",
        ),
        (
            "bad stop time",
            |f| unsafe { abi::setup_experiment::<M>(f.c, 0, 0.0, 1.0, 1, 0.5) },
            "stopTime",
        ),
        (
            "null value array",
            |f| unsafe { abi::set_real::<M>(f.c, &0, 1, std::ptr::null()) },
            "value is NULL",
        ),
        (
            "unknown log category",
            |f| {
                let cat = c"logNothing".as_ptr();
                unsafe { abi::set_debug_logging::<M>(f.c, 1, 1, &cat) }
            },
            "unknown log category",
        ),
    ];
    for (i, (case, act, needle)) in before_init.iter().enumerate() {
        let f = Fmu::<M>::new(&format!("pre{i}"));
        assert_error(&f, act(&f), needle);
        // Nothing was lost: the instance still initialises and steps.
        f.init();
        assert_eq!(f.step(0.0, 0.1), OK, "{case}: {:?}", f.logs());
    }
    let after_init: &[Case] = &[
        ("zero step", |f| f.step(0.0, 0.0), "must be finite and > 0"),
        (
            "negative step",
            |f| f.step(0.0, -0.1),
            "must be finite and > 0",
        ),
        (
            "NaN step",
            |f| f.step(0.0, f64::NAN),
            "must be finite and > 0",
        ),
        (
            "wrong communication point",
            |f| f.step(0.5, 0.1),
            "differs from the instance's time",
        ),
        (
            "fixed parameter after init",
            |f| unsafe { abi::set_integer::<M>(f.c, &4, 1, &1) },
            "fixed parameter",
        ),
        (
            "tunable parameter rejected by the model",
            |f| f.set_real(2, -1.0),
            "gain = -1 must be > 0",
        ),
        (
            "second initialization",
            |f| unsafe { abi::enter_initialization_mode::<M>(f.c) },
            "not allowed in state StepComplete",
        ),
        (
            "set input derivatives",
            |f| unsafe { abi::set_real_input_derivatives::<M>(f.c, &0, 1, &1, &1.0) },
            "not supported",
        ),
        (
            "get output derivatives",
            |f| unsafe {
                let mut v = 0.0;
                abi::get_real_output_derivatives::<M>(f.c, &1, 1, &1, &mut v)
            },
            "not supported",
        ),
        (
            "cancel step",
            |f| unsafe { abi::cancel_step::<M>(f.c) },
            "not supported",
        ),
        (
            "a status kind that is no fmi2StatusKind",
            |f| unsafe {
                let mut s = 0;
                abi::get_status::<M>(f.c, 7, &mut s)
            },
            "no fmi2StatusKind",
        ),
        (
            "deserialize garbage",
            |f| unsafe {
                let junk = [7i8; 64];
                let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
                abi::deserialize_fmu_state::<M>(f.c, junk.as_ptr(), junk.len(), &mut st)
            },
            "bad magic number",
        ),
        (
            "set a foreign FMU state pointer",
            |f| unsafe {
                let mut junk = [0u64; 8];
                abi::set_fmu_state::<M>(f.c, junk.as_mut_ptr().cast())
            },
            "not a state of this FMU",
        ),
    ];
    for (i, (case, act, needle)) in after_init.iter().enumerate() {
        let f = Fmu::<M>::new(&format!("post{i}"));
        f.init();
        assert_eq!(f.set_real(0, 2.0), OK);
        assert_error(&f, act(&f), needle);
        // Nothing was lost: same state, still steps.
        assert_eq!(f.get_real(2), Ok(1.0), "{case}");
        assert_eq!(f.step(0.0, 0.5), OK, "{case}: {:?}", f.logs());
        assert_eq!(f.get_real(5), Ok(1.0), "{case}");
    }
}

/// FMI 2.0 sec. 4.2.3: "If a status is required which cannot be retrieved by the slave,
/// it returns fmi2Discard": every status kind the FMU cannot give, by every status getter,
/// once stepping; fmi2Error before (out of sequence). Nothing changes either way.
#[test]
fn unavailable_status_kinds_are_discarded() {
    type Query = fn(&Fmu, u32) -> u32;
    let queries: [(&str, Query, &[u32]); 5] = [
        (
            "fmi2GetStatus",
            |f, k| unsafe {
                let mut s = 0;
                abi::get_status::<M>(f.c, k, &mut s)
            },
            &[0, 1, 2, 3],
        ),
        (
            "fmi2GetRealStatus",
            |f, k| unsafe {
                let mut v = 0.0;
                abi::get_real_status::<M>(f.c, k, &mut v)
            },
            &[0, 1, 3],
        ),
        (
            "fmi2GetIntegerStatus",
            |f, k| unsafe {
                let mut v = 0;
                abi::get_integer_status::<M>(f.c, k, &mut v)
            },
            &[0, 1, 2, 3],
        ),
        (
            "fmi2GetBooleanStatus",
            |f, k| unsafe {
                let mut v = 0;
                abi::get_boolean_status::<M>(f.c, k, &mut v)
            },
            &[0, 1, 2],
        ),
        (
            "fmi2GetStringStatus",
            |f, k| unsafe {
                let mut v: sys::fmi2String = std::ptr::null();
                abi::get_string_status::<M>(f.c, k, &mut v)
            },
            &[0, 1, 2, 3],
        ),
    ];
    for (name, query, kinds) in queries {
        for &kind in kinds {
            let f = Fmu::<M>::new(&format!("{name}-{kind}"));
            assert_error(&f, query(&f, kind), "not allowed in state");
            f.init();
            assert_eq!(f.step(0.0, 0.5), OK);
            let before = f.logs().len();
            let outputs = (f.get_real(2), f.get_real(5));
            assert_eq!(query(&f, kind), DISCARD, "{name}({kind}): {:?}", f.logs());
            let logged = &f.logs()[before..];
            assert!(
                logged.len() == 1
                    && logged[0].contains(name)
                    && logged[0].contains("cannot be given"),
                "{name}({kind}): {logged:?}"
            );
            // nothing lost: the same time and outputs, and it steps on
            assert_eq!((f.get_real(2), f.get_real(5)), outputs, "{name}({kind})");
            assert_eq!(f.step(0.5, 0.5), OK, "{name}({kind}): {:?}", f.logs());
        }
        // and a kind that is none: an error, not a discard
        let f = Fmu::<M>::new(&format!("{name}-bad"));
        f.init();
        assert_error(&f, query(&f, 4), "no fmi2StatusKind");
    }
    // the statuses it can give still come
    let f = Fmu::<M>::new("givable");
    f.init();
    assert_eq!(f.step(0.0, 0.5), OK);
    let (mut t, mut done) = (f64::NAN, 7);
    unsafe {
        assert_eq!(abi::get_real_status::<M>(f.c, 2, &mut t), OK);
        assert_eq!(abi::get_boolean_status::<M>(f.c, 3, &mut done), OK);
    }
    assert_eq!((t, done), (0.5, 0));
}

#[test]
fn null_and_foreign_components_are_refused() {
    unsafe {
        assert_eq!(abi::do_step::<M>(std::ptr::null_mut(), 0.0, 1.0, 1), ERROR);
        let mut junk = [0u64; 64];
        assert_eq!(abi::terminate::<M>(junk.as_mut_ptr().cast()), ERROR);
        abi::free_instance::<M>(std::ptr::null_mut());
    }
}

#[test]
fn instantiate_checks_guid_type_and_name() {
    let cb = callbacks();
    let guid = CString::new(fmi2_export::description::guid::<M>()).unwrap();
    unsafe {
        let c = abi::instantiate::<M>(
            c"g1".as_ptr(),
            1,
            c"{wrong}".as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(
            messages("g1").iter().any(|m| m.contains("does not match")),
            "{:?}",
            messages("g1")
        );
        let c = abi::instantiate::<M>(
            c"g2".as_ptr(),
            0,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(
            messages("g2")
                .iter()
                .any(|m| m.contains("Co-Simulation only"))
        );
        let c = abi::instantiate::<M>(c"".as_ptr(), 1, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(c.is_null());
        let c = abi::instantiate::<M>(
            c"g3".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        assert_eq!(CStr::from_ptr(abi::get_version()).to_str(), Ok("2.0"));
        assert_eq!(
            CStr::from_ptr(abi::get_types_platform()).to_str(),
            Ok("default")
        );
    }
}

#[test]
fn a_panic_becomes_an_error_and_reset_recovers() {
    let f = Fmu::<M>::new("panicky");
    f.init();
    let on = 1;
    unsafe { assert_eq!(abi::set_boolean::<M>(f.c, &3, 1, &on), OK) };
    assert_error(
        &f,
        f.step(0.0, 0.1),
        "internal error (panic: injected panic at t = 0)",
    );
    // Error state: stepping is refused, reading is allowed, reset recovers.
    assert_error(&f, f.step(0.0, 0.1), "not allowed in state Error");
    assert!(f.get_real(5).is_ok());
    unsafe { assert_eq!(abi::reset::<M>(f.c), OK) };
    f.init();
    assert_eq!(f.set_real(0, 3.0), OK);
    assert_eq!(f.step(0.0, 1.0), OK);
    assert_eq!(f.get_real(5), Ok(3.0));
}

#[test]
fn discard_reports_the_last_successful_time() {
    let f = Fmu::<M>::new("discard");
    f.init();
    assert_eq!(f.set_real(0, 1e7), OK);
    assert_eq!(f.step(0.0, 0.2), DISCARD);
    assert!(f.logs().iter().any(|m| m.contains("too fast")));
    let mut t = f64::NAN;
    unsafe { assert_eq!(abi::get_real_status::<M>(f.c, 2, &mut t), OK) };
    assert_eq!(t, 0.1);
    assert_error(&f, f.step(0.1, 0.1), "not allowed in state StepFailed");
    unsafe { assert_eq!(abi::terminate::<M>(f.c), OK) };
}

#[test]
fn feedthrough_and_tunable_parameters() {
    let f = Fmu::<M>::new("feed");
    f.init();
    assert_eq!(f.set_real(0, 2.0), OK);
    assert_eq!(f.get_real(1), Ok(2.0));
    assert_eq!(f.step(0.0, 1.0), OK);
    assert_eq!(f.get_real(1), Ok(4.0)); // x = 2, y = x + u
    assert_eq!(f.set_real(0, 5.0), OK);
    assert_eq!(f.get_real(1), Ok(7.0)); // new input, same time
    assert_eq!(f.set_real(2, 3.0), OK);
    assert_eq!(f.get_real(1), Ok(11.0));
}

#[test]
fn fmu_state_round_trips_in_memory_and_serialized() {
    let f = Fmu::<M>::new("state");
    f.init();
    assert_eq!(f.set_real(0, 1.5), OK);
    assert_eq!(f.step(0.0, 0.25), OK);
    let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe { assert_eq!(abi::get_fmu_state::<M>(f.c, &mut st), OK) };
    assert_eq!(f.step(0.25, 0.25), OK);
    let x1 = f.get_real(5).unwrap();
    unsafe { assert_eq!(abi::set_fmu_state::<M>(f.c, st), OK) };
    assert_eq!(f.get_real(5), Ok(0.375));
    assert_eq!(f.step(0.25, 0.25), OK);
    assert_eq!(f.get_real(5).unwrap().to_bits(), x1.to_bits());

    let mut size = 0usize;
    unsafe { assert_eq!(abi::serialized_fmu_state_size::<M>(f.c, st, &mut size), OK) };
    let mut buf = vec![0i8; size];
    unsafe {
        assert_eq!(
            abi::serialize_fmu_state::<M>(f.c, st, buf.as_mut_ptr(), size),
            OK
        )
    };
    let g = Fmu::<M>::new("state2");
    let mut st2: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            abi::deserialize_fmu_state::<M>(g.c, buf.as_ptr(), size, &mut st2),
            OK,
            "{:?}",
            g.logs()
        );
        assert_eq!(abi::set_fmu_state::<M>(g.c, st2), OK);
    }
    assert_eq!(g.get_real(5), Ok(0.375));
    assert_eq!(g.step(0.25, 0.25), OK);
    assert_eq!(g.get_real(5).unwrap().to_bits(), x1.to_bits());

    // Every truncation and every single-byte corruption is refused.
    for n in 0..size {
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        let r = unsafe { abi::deserialize_fmu_state::<M>(g.c, buf.as_ptr(), n, &mut s) };
        assert_eq!(r, ERROR, "truncated to {n} bytes");
    }
    for i in 0..size {
        let mut bad = buf.clone();
        bad[i] ^= 0x10;
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        let r = unsafe { abi::deserialize_fmu_state::<M>(g.c, bad.as_ptr(), size, &mut s) };
        assert_eq!(r, ERROR, "byte {i} flipped");
    }
    // A buffer too small for serialization is an error, not an overflow.
    let mut small = vec![0i8; size - 1];
    assert_error(
        &f,
        unsafe { abi::serialize_fmu_state::<M>(f.c, st, small.as_mut_ptr(), size - 1) },
        "too small",
    );
    // Another model's blob is refused.
    let o = Fmu::<OtherModel>::new("other");
    let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
    let r = unsafe { abi::deserialize_fmu_state::<OtherModel>(o.c, buf.as_ptr(), size, &mut s) };
    assert_error(&o, r, "belongs to model \"TestModel\"");
    // Another model's in-memory state is refused.
    let r = unsafe { abi::set_fmu_state::<OtherModel>(o.c, st) };
    assert_error(&o, r, "not a state of this FMU");
    unsafe {
        assert_eq!(abi::free_fmu_state::<M>(f.c, &mut st), OK);
        assert!(st.is_null());
        assert_eq!(abi::free_fmu_state::<M>(g.c, &mut st2), OK);
    }
}

#[test]
fn event_logging_follows_set_debug_logging() {
    let f = Fmu::<M>::new("events");
    f.init();
    assert_eq!(f.step(0.0, 0.5), OK);
    assert!(!f.logs().iter().any(|m| m.contains("stepped")));
    let cat = c"logEvents".as_ptr();
    unsafe { assert_eq!(abi::set_debug_logging::<M>(f.c, 1, 1, &cat), OK) };
    assert_eq!(f.step(0.5, 0.5), OK);
    assert!(
        f.logs().iter().any(|m| m.contains("stepped to 1")),
        "{:?}",
        f.logs()
    );
}

#[test]
fn a_message_with_percent_signs_is_not_a_format_string() {
    let f = Fmu::<M>::new("pct%s%n");
    assert_error(&f, f.set_real(42, 0.0), "unknown value reference 42");
}
