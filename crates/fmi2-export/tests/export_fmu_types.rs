//! `export_fmu!` expanded for a test model, and every `fmi2*` function it emits assigned
//! to the function-pointer type of the official FMI 2.0 headers (`fmi-sys`'s bindgen of
//! `fmi2FunctionTypes.h`): a symbol with a wrong signature fails the build of this test.
//! (tests/abi.rs checks the generic functions of `abi` the same way; this checks the
//! symbols a shipped `.so` exports.) Then a few calls through the symbols.
#![allow(unsafe_code)]

use std::ffi::CStr;

use fmi_sys::fmi2 as sys;
use fmi2_export::{Causality::*, Events, Model, ModelInfo, StepOutcome, Variable};
use serde::{Deserialize, Serialize};

/// `y = k u`, no state.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Probe {
    u: f64,
    k: f64,
}

type V = Variable<Probe>;

static VARS: [V; 3] = [
    V::real("u", Input, "input", |m| m.u, |m, v| m.u = v),
    V::real_out("y", "k u", |m| m.k * m.u).depends_on(&["u"]),
    V::real("k", Parameter, "gain", |m| m.k, |m, v| m.k = v),
];

static INFO: ModelInfo = ModelInfo {
    model_identifier: "Probe",
    model_name: "Probe",
    description: "export_fmu! type check",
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
        Self { u: 0.0, k: 2.0 }
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _e: &mut Events) -> Result<StepOutcome, String> {
        Ok(StepOutcome::Done)
    }
}

/// The expansion, as in a `fmus/*` crate (there at the crate root).
mod exported {
    fmi2_export::export_fmu!(super::Probe);
}

use exported::*;

#[test]
fn every_exported_symbol_has_the_type_of_the_official_headers() {
    let _: sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
    let _: sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);
    let _: sys::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
    let _: sys::fmi2InstantiateTYPE = Some(fmi2Instantiate);
    let _: sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
    let _: sys::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
    let _: sys::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
    let _: sys::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
    let _: sys::fmi2TerminateTYPE = Some(fmi2Terminate);
    let _: sys::fmi2ResetTYPE = Some(fmi2Reset);
    let _: sys::fmi2GetRealTYPE = Some(fmi2GetReal);
    let _: sys::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
    let _: sys::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
    let _: sys::fmi2GetStringTYPE = Some(fmi2GetString);
    let _: sys::fmi2SetRealTYPE = Some(fmi2SetReal);
    let _: sys::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
    let _: sys::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
    let _: sys::fmi2SetStringTYPE = Some(fmi2SetString);
    let _: sys::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
    let _: sys::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
    let _: sys::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
    let _: sys::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
    let _: sys::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
    let _: sys::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
    let _: sys::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
    let _: sys::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
    let _: sys::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
    let _: sys::fmi2DoStepTYPE = Some(fmi2DoStep);
    let _: sys::fmi2CancelStepTYPE = Some(fmi2CancelStep);
    let _: sys::fmi2GetStatusTYPE = Some(fmi2GetStatus);
    let _: sys::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
    let _: sys::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
    let _: sys::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
    let _: sys::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
    let _: sys::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
    let _: sys::fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
    let _: sys::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
    let _: sys::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
    let _: sys::fmi2SetTimeTYPE = Some(fmi2SetTime);
    let _: sys::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
    let _: sys::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
    let _: sys::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
    let _: sys::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
    let _: sys::fmi2GetNominalsOfContinuousStatesTYPE = Some(fmi2GetNominalsOfContinuousStates);
}

#[test]
fn the_symbols_reach_the_model() {
    let cb = sys::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = std::ffi::CString::new(fmi2_export::description::guid::<Probe>()).unwrap();
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str(), Ok("2.0"));
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str(),
            Ok("default")
        );
        let c = fmi2Instantiate(c"p".as_ptr(), 1, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        let ok = sys::fmi2Status_fmi2OK;
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ok);
        assert_eq!(fmi2EnterInitializationMode(c), ok);
        assert_eq!(fmi2ExitInitializationMode(c), ok);
        assert_eq!(fmi2SetReal(c, &0, 1, &3.0), ok);
        let mut y = 0.0;
        assert_eq!(fmi2GetReal(c, &1, 1, &mut y), ok);
        assert_eq!(y, 6.0);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), ok);
        assert_eq!(fmi2CancelStep(c), sys::fmi2Status_fmi2Error);
        // Co-Simulation only: Model Exchange is refused at instantiation, its calls on a
        // Co-Simulation instance are errors.
        assert_eq!(fmi2EnterEventMode(c), sys::fmi2Status_fmi2Error);
        fmi2FreeInstance(c);
        let me = fmi2Instantiate(c"p".as_ptr(), 0, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(me.is_null());
    }
}
