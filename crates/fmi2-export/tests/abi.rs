//! The C ABI driven through its real `extern "C"` entry points with a test model:
//! signatures against the official headers, the state machine, misuse. (Panics,
//! discards, FMU state and logging: tests/abi_behaviour.rs; the shipped FMUs are also
//! tested through fmpy and the `fmi` crate.)
#![allow(unsafe_code)]

mod abi_common;

use std::ffi::{CStr, CString};

use abi_common::*;
use fmi_sys::fmi2 as sys;
use fmi2_export::abi;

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
        ($s:ident: $($f:ident),*) => {$(
            assert_eq!(offset_of!(own::$s, $f), offset_of!(sys::$s, $f), stringify!($f));
        )*};
    }
    field!(fmi2CallbackFunctions: logger, allocateMemory, freeMemory, stepFinished, componentEnvironment);
    assert_eq!(
        size_of::<own::fmi2EventInfo>(),
        size_of::<sys::fmi2EventInfo>()
    );
    assert_eq!(
        align_of::<own::fmi2EventInfo>(),
        align_of::<sys::fmi2EventInfo>()
    );
    field!(fmi2EventInfo: newDiscreteStatesNeeded, terminateSimulation,
        nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
        nextEventTimeDefined, nextEventTime);
    assert_eq!(
        own::fmi2Type_fmi2ModelExchange,
        sys::fmi2Type_fmi2ModelExchange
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
