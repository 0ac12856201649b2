//! `export_fmu3!` expanded for a test model, and every `fmi3*` function it emits (all 75
//! of `fmi3Functions.h`) assigned to the function type of the official FMI 3.0 headers
//! (`fmi-sys`'s bindgen of `fmi3FunctionTypes.h`; its headers are the same files as
//! fmpy's `c-code/fmi3*.h`, which tests/test_fmi3_abi.py compiles against): a symbol with
//! a wrong signature fails the build of this test. Then the calls through the symbols:
//! a Co-Simulation run, and misuse that must return fmi3Error and change nothing.
#![allow(unsafe_code)]

use std::ffi::CStr;

use fmi_sys::fmi3 as sys;
use fmu_model::{Causality::*, Events, Model, ModelInfo, StepOutcome, Variable};
use serde::{Deserialize, Serialize};

/// `y = k u`, `n` counts the steps.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Probe {
    u: f64,
    k: f64,
    n: i32,
    on: bool,
}

type V = Variable<Probe>;

static VARS: [V; 5] = [
    V::real("u", Input, "input", |m| m.u, |m, v| m.u = v),
    V::real_out("y", "k u", |m| m.k * m.u).depends_on(&["u"]),
    V::real("k", Parameter, "gain", |m| m.k, |m, v| m.k = v).range(Some(0.0), None),
    V::integer_out("n", "steps", |m| m.n),
    V::boolean("on", Parameter, "switch", |m| m.on, |m, v| m.on = v),
];

static INFO: ModelInfo = ModelInfo {
    model_identifier: "Probe",
    model_name: "Probe",
    description: "export_fmu3! type check",
    version: "1",
    author: "t",
    default_stop_time: 1.0,
    default_step_size: 0.1,
    can_get_and_set_fmu_state: true,
    documentation_html: "",
};

impl Model for Probe {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        &VARS
    }
    fn new() -> Self {
        Self {
            u: 0.0,
            k: 2.0,
            n: 0,
            on: false,
        }
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _e: &mut Events) -> Result<StepOutcome, String> {
        self.n += 1;
        Ok(StepOutcome::Done)
    }
}

/// The expansion, as in a `fmus/*-fmi3` crate (there at the crate root).
mod exported {
    fmi3_export::export_fmu3!(super::Probe);
}

use exported::*;

#[test]
fn every_exported_symbol_has_the_type_of_the_official_headers() {
    let _: sys::fmi3GetVersionTYPE = Some(fmi3GetVersion);
    let _: sys::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
    let _: sys::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
    let _: sys::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
    let _: sys::fmi3InstantiateScheduledExecutionTYPE = Some(fmi3InstantiateScheduledExecution);
    let _: sys::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
    let _: sys::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
    let _: sys::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
    let _: sys::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
    let _: sys::fmi3TerminateTYPE = Some(fmi3Terminate);
    let _: sys::fmi3ResetTYPE = Some(fmi3Reset);
    let _: sys::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
    let _: sys::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
    let _: sys::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
    let _: sys::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
    let _: sys::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
    let _: sys::fmi3GetInt8TYPE = Some(fmi3GetInt8);
    let _: sys::fmi3SetInt8TYPE = Some(fmi3SetInt8);
    let _: sys::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
    let _: sys::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
    let _: sys::fmi3GetInt16TYPE = Some(fmi3GetInt16);
    let _: sys::fmi3SetInt16TYPE = Some(fmi3SetInt16);
    let _: sys::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
    let _: sys::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
    let _: sys::fmi3GetInt32TYPE = Some(fmi3GetInt32);
    let _: sys::fmi3SetInt32TYPE = Some(fmi3SetInt32);
    let _: sys::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
    let _: sys::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
    let _: sys::fmi3GetInt64TYPE = Some(fmi3GetInt64);
    let _: sys::fmi3SetInt64TYPE = Some(fmi3SetInt64);
    let _: sys::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
    let _: sys::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
    let _: sys::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
    let _: sys::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
    let _: sys::fmi3GetStringTYPE = Some(fmi3GetString);
    let _: sys::fmi3SetStringTYPE = Some(fmi3SetString);
    let _: sys::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
    let _: sys::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
    let _: sys::fmi3GetClockTYPE = Some(fmi3GetClock);
    let _: sys::fmi3SetClockTYPE = Some(fmi3SetClock);
    let _: sys::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmi3GetNumberOfVariableDependencies);
    let _: sys::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
    let _: sys::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
    let _: sys::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
    let _: sys::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
    let _: sys::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
    let _: sys::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
    let _: sys::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
    let _: sys::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
    let _: sys::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
    let _: sys::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
    let _: sys::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
    let _: sys::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
    let _: sys::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
    let _: sys::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
    let _: sys::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
    let _: sys::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
    let _: sys::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
    let _: sys::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
    let _: sys::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
    let _: sys::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
    let _: sys::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
    let _: sys::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
    let _: sys::fmi3SetTimeTYPE = Some(fmi3SetTime);
    let _: sys::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
    let _: sys::fmi3GetContinuousStateDerivativesTYPE = Some(fmi3GetContinuousStateDerivatives);
    let _: sys::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
    let _: sys::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
    let _: sys::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmi3GetNominalsOfContinuousStates);
    let _: sys::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
    let _: sys::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
    let _: sys::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
    let _: sys::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
    let _: sys::fmi3DoStepTYPE = Some(fmi3DoStep);
    let _: sys::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
}

const OK: u32 = sys::fmi3Status_fmi3OK;
const ERROR: u32 = sys::fmi3Status_fmi3Error;

unsafe fn instantiate() -> sys::fmi3Instance {
    let token =
        std::ffi::CString::new(fmi3_export::description::instantiation_token::<Probe>()).unwrap();
    unsafe {
        fmi3InstantiateCoSimulation(
            c"p".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    }
}

unsafe fn step(c: sys::fmi3Instance, t: f64, h: f64) -> (u32, f64) {
    let (mut ev, mut term, mut early, mut last) = (true, true, true, -1.0);
    let s = unsafe { fmi3DoStep(c, t, h, true, &mut ev, &mut term, &mut early, &mut last) };
    if s == OK {
        assert!(!ev && !term && !early, "no event mode, no early return");
    }
    (s, last)
}

#[test]
fn the_symbols_reach_the_model() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi3GetVersion()).to_str(), Ok("3.0"));
        let c = instantiate();
        assert!(!c.is_null());
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, 1.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(c), OK);
        assert_eq!(fmi3SetFloat64(c, &0, 1, &3.0, 1), OK);
        let mut y = [0.0; 2];
        assert_eq!(fmi3GetFloat64(c, [1, 5].as_ptr(), 2, y.as_mut_ptr(), 2), OK);
        assert_eq!(y, [6.0, 0.0], "y, and time (value reference 5)");
        assert_eq!(step(c, 0.0, 0.1), (OK, 0.1));
        let mut n = 0;
        assert_eq!(fmi3GetInt32(c, &3, 1, &mut n, 1), OK);
        assert_eq!(n, 1);
        // No variable has these types: nothing to do is fine, a reference is an error.
        assert_eq!(
            fmi3GetFloat32(c, std::ptr::null(), 0, std::ptr::null_mut(), 0),
            OK
        );
        let mut f = 0.0f32;
        assert_eq!(fmi3GetFloat32(c, &0, 1, &mut f, 1), ERROR);
        // Model Exchange calls on a Co-Simulation instance, and no Model Exchange at all.
        assert_eq!(fmi3EnterEventMode(c), ERROR);
        assert_eq!(fmi3EnterStepMode(c), ERROR);
        assert_eq!(fmi3Terminate(c), OK);
        fmi3FreeInstance(c);
        let token =
            std::ffi::CString::new(fmi3_export::description::instantiation_token::<Probe>())
                .unwrap();
        let me = fmi3InstantiateModelExchange(
            c"p".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            std::ptr::null_mut(),
            None,
        );
        assert!(me.is_null());
    }
}

/// The observable state of the probe: y, k, n, time.
unsafe fn observe(c: sys::fmi3Instance) -> (f64, f64, i32, f64) {
    let mut v = [0.0; 3];
    let mut n = 0;
    unsafe {
        assert_eq!(
            fmi3GetFloat64(c, [1, 2, 5].as_ptr(), 3, v.as_mut_ptr(), 3),
            OK
        );
        assert_eq!(fmi3GetInt32(c, &3, 1, &mut n, 1), OK);
    }
    (v[0], v[1], n, v[2])
}

#[test]
fn misuse_is_an_error_and_changes_nothing() {
    unsafe {
        let c = instantiate();
        // Out of sequence before initialization.
        assert_eq!(step(c, 0.0, 0.1).0, ERROR);
        assert_eq!(fmi3ExitInitializationMode(c), ERROR);
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, f64::NAN, false, 0.0),
            ERROR
        );
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, -1.0),
            ERROR
        );
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(c), OK);
        assert_eq!(fmi3SetFloat64(c, &0, 1, &1.5, 1), OK);
        assert_eq!(step(c, 0.0, 0.1).0, OK);
        let before = observe(c);
        // NaN, out of range, a fixed parameter, an output, unknown references, time.
        assert_eq!(fmi3SetFloat64(c, &0, 1, &f64::NAN, 1), ERROR);
        assert_eq!(
            fmi3SetFloat64(c, [0, 99].as_ptr(), 2, [7.0, 1.0].as_ptr(), 2),
            ERROR
        );
        assert_eq!(fmi3SetFloat64(c, &2, 1, &5.0, 1), ERROR, "k is fixed");
        assert_eq!(fmi3SetFloat64(c, &1, 1, &5.0, 1), ERROR, "y is an output");
        assert_eq!(fmi3SetFloat64(c, &5, 1, &5.0, 1), ERROR, "time");
        assert_eq!(fmi3SetFloat64(c, &0, 1, &5.0, 2), ERROR, "nValues");
        assert_eq!(fmi3SetBoolean(c, &4, 1, &true, 1), ERROR, "on is fixed");
        let mut y = 0.0;
        assert_eq!(fmi3GetFloat64(c, &99, 1, &mut y, 1), ERROR);
        assert_eq!(fmi3GetFloat64(c, &3, 1, &mut y, 1), ERROR, "n is an Int32");
        assert_eq!(fmi3GetFloat64(c, &0, 1, std::ptr::null_mut(), 1), ERROR);
        // Steps: negative, zero, NaN, from the wrong time, NULL outputs.
        assert_eq!(step(c, 0.1, -0.1).0, ERROR);
        assert_eq!(step(c, 0.1, 0.0).0, ERROR);
        assert_eq!(step(c, 0.1, f64::NAN).0, ERROR);
        assert_eq!(step(c, 0.5, 0.1).0, ERROR);
        let mut last = 0.0;
        assert_eq!(
            fmi3DoStep(
                c,
                0.1,
                0.1,
                true,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                &mut last
            ),
            ERROR
        );
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            ERROR
        );
        assert_eq!(
            fmi3UpdateDiscreteStates(
                c,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert_eq!(observe(c), before);
        assert_eq!(step(c, 0.1, 0.1), (OK, 0.2), "the instance still steps");
        // A foreign pointer is refused without being written.
        let mut junk = [0u64; 8];
        assert_eq!(fmi3Terminate(junk.as_mut_ptr() as sys::fmi3Instance), ERROR);
        fmi3FreeInstance(c);
    }
}

#[test]
fn a_serialized_state_restores_exactly() {
    unsafe {
        let c = instantiate();
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(c), OK);
        assert_eq!(fmi3SetFloat64(c, &0, 1, &2.0, 1), OK);
        assert_eq!(step(c, 0.0, 0.1).0, OK);
        let saved = observe(c);
        let mut s: sys::fmi3FMUState = std::ptr::null_mut();
        assert_eq!(fmi3GetFMUState(c, &mut s), OK);
        let mut size = 0;
        assert_eq!(fmi3SerializedFMUStateSize(c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(c, s, bytes.as_mut_ptr(), size), OK);
        assert_eq!(step(c, 0.1, 0.1).0, OK);
        assert_ne!(observe(c), saved);
        let mut s2: sys::fmi3FMUState = std::ptr::null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut s2),
            OK
        );
        assert_eq!(fmi3SetFMUState(c, s2), OK);
        assert_eq!(observe(c), saved);
        // A damaged blob is refused.
        bytes[size / 2] ^= 1;
        let mut s3: sys::fmi3FMUState = std::ptr::null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut s3),
            ERROR
        );
        assert!(s3.is_null());
        assert_eq!(fmi3FreeFMUState(c, &mut s), OK);
        assert_eq!(fmi3FreeFMUState(c, &mut s2), OK);
        fmi3FreeInstance(c);
    }
}
