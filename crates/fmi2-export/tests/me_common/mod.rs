//! Shared by the Model Exchange tests: a bouncing ball (the facts of modelica/Reference-
//! FMUs' BouncingBall: h' = v, v' = -g, a state event at h = 0 where v becomes -e v) and
//! the calls of a Model Exchange master through the C ABI.
#![allow(dead_code, unsafe_code)]

use fmi_sys::fmi2 as sys;
use fmi2_export::abi;
use fmi2_export::{
    Causality::*, EventUpdate, Events, Model, ModelExchangeInfo, ModelInfo, StepOutcome, Variable,
};
use serde::{Deserialize, Serialize};

use crate::abi_common::{Fmu, OK};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Ball {
    pub h: f64,
    pub v: f64,
    pub g: f64,
    pub e: f64,
    pub bounces: u32,
}

type V = Variable<Ball>;

pub static BALL_VARS: [V; 7] = [
    V::real_out("h", "height", |m| m.h)
        .unit("m")
        .depends_on_states(&["h"]),
    V::real_local("der(h)", "velocity", |m| m.v)
        .unit("m/s")
        .derivative_of("h")
        .depends_on_states(&["v"]),
    V::real_out("v", "velocity", |m| m.v)
        .unit("m/s")
        .depends_on_states(&["v"]),
    V::real_local("der(v)", "acceleration", |m| -m.g)
        .unit("m/s2")
        .derivative_of("v"),
    V::real("g", Parameter, "gravity", |m| m.g, |m, x| m.g = x).unit("m/s2"),
    V::real("e", Parameter, "restitution", |m| m.e, |m, x| m.e = x)
        .unit("1")
        .range(Some(0.0), Some(1.0))
        .tunable(),
    V::integer_out("bounces", "bounces so far", |m| m.bounces as i32),
];

static BALL_INFO: ModelInfo = ModelInfo {
    model_identifier: "Ball",
    model_name: "Ball",
    description: "bouncing ball",
    version: "1",
    author: "t",
    default_stop_time: 3.0,
    default_step_size: 0.01,
    can_get_and_set_fmu_state: true,
    documentation_html: "",
};

static BALL_ME: ModelExchangeInfo = ModelExchangeInfo {
    number_of_states: 2,
    number_of_event_indicators: 1,
    provides_directional_derivative: false,
    completed_integrator_step_not_needed: false,
};

impl Model for Ball {
    fn info() -> &'static ModelInfo {
        &BALL_INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        &BALL_VARS
    }
    fn new() -> Self {
        Self {
            h: 1.0,
            v: 0.0,
            g: 9.81,
            e: 0.7,
            bounces: 0,
        }
    }
    fn initialize(&mut self, _t: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _e: &mut Events) -> Result<StepOutcome, String> {
        Err("the ball is a Model Exchange test model".into())
    }
    fn model_exchange() -> Option<&'static ModelExchangeInfo> {
        Some(&BALL_ME)
    }
    fn continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&[self.h, self.v]);
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        (self.h, self.v) = (x[0], x[1]);
        Ok(())
    }
    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        dx.copy_from_slice(&[self.v, -self.g]);
        Ok(())
    }
    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), String> {
        z[0] = self.h;
        Ok(())
    }
    fn event_update(&mut self, events: &mut Events) -> Result<EventUpdate, String> {
        let mut update = EventUpdate::default();
        if self.h <= 0.0 && self.v < 0.0 {
            (self.h, self.v) = (0.0, -self.e * self.v);
            self.bounces += 1;
            update.states_changed = true;
            events.log(|| format!("bounce {}", self.bounces));
        }
        Ok(update)
    }
    fn completed_integrator_step(&mut self) -> Result<bool, String> {
        Ok(false)
    }
}

pub const ME: sys::fmi2Type = sys::fmi2Type_fmi2ModelExchange;

/// The calls of a Model Exchange master, each asserting fmi2OK.
impl<T: Model> Fmu<T> {
    pub fn me(name: &str) -> Self {
        Self::new_as(name, ME)
    }
    /// Initialization and the event iteration after it: the instance in continuous-time mode.
    pub fn me_start(&self) {
        self.init();
        self.event_iteration();
        assert_eq!(
            unsafe { abi::enter_continuous_time_mode::<T>(self.c) },
            OK,
            "{:?}",
            self.logs()
        );
    }
    /// fmi2NewDiscreteStates until no more are needed.
    pub fn event_iteration(&self) -> sys::fmi2EventInfo {
        loop {
            let mut info = sys::fmi2EventInfo::default();
            assert_eq!(
                unsafe { abi::new_discrete_states::<T>(self.c, &mut info) },
                OK
            );
            if info.newDiscreteStatesNeeded == 0 {
                return info;
            }
        }
    }
    pub fn set_time(&self, t: f64) {
        assert_eq!(
            unsafe { abi::set_time::<T>(self.c, t) },
            OK,
            "{:?}",
            self.logs()
        );
    }
    pub fn set_states(&self, x: &[f64]) {
        let s = unsafe { abi::set_continuous_states::<T>(self.c, x.as_ptr(), x.len()) };
        assert_eq!(s, OK, "{:?}", self.logs());
    }
    pub fn states(&self, n: usize) -> Vec<f64> {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { abi::get_continuous_states::<T>(self.c, x.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{:?}", self.logs());
        x
    }
    pub fn derivatives(&self, n: usize) -> Vec<f64> {
        let mut dx = vec![f64::NAN; n];
        let s = unsafe { abi::get_derivatives::<T>(self.c, dx.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{:?}", self.logs());
        dx
    }
    pub fn indicators(&self, n: usize) -> Vec<f64> {
        let mut z = vec![f64::NAN; n];
        let s = unsafe { abi::get_event_indicators::<T>(self.c, z.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{:?}", self.logs());
        z
    }
    /// fmi2CompletedIntegratorStep: whether the FMU asks for event mode.
    pub fn completed_step(&self) -> bool {
        let (mut enter, mut terminate) = (0, 0);
        let s =
            unsafe { abi::completed_integrator_step::<T>(self.c, 1, &mut enter, &mut terminate) };
        assert_eq!(s, OK, "{:?}", self.logs());
        enter != 0
    }
    /// The state after one classical RK4 step of length `h` from (t, x), evaluated through
    /// fmi2SetTime / fmi2SetContinuousStates / fmi2GetDerivatives.
    pub fn rk4(&self, t: f64, x: &[f64], h: f64) -> Vec<f64> {
        let n = x.len();
        let f = |tt: f64, xx: &[f64]| {
            self.set_time(tt);
            self.set_states(xx);
            self.derivatives(n)
        };
        let axpy =
            |a: f64, k: &[f64]| -> Vec<f64> { x.iter().zip(k).map(|(x, k)| x + a * k).collect() };
        let k1 = f(t, x);
        let k2 = f(t + h / 2.0, &axpy(h / 2.0, &k1));
        let k3 = f(t + h / 2.0, &axpy(h / 2.0, &k2));
        let k4 = f(t + h, &axpy(h, &k3));
        (0..n)
            .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect()
    }
    /// Every Real variable's value (all get_real-able ones), or the status of the refusal.
    pub fn all_reals(&self) -> Vec<Result<f64, u32>> {
        (0..T::variables().len() as u32)
            .filter(|&vr| {
                matches!(
                    T::variables()[vr as usize].value,
                    fmi2_export::Value::Real(_)
                )
            })
            .map(|vr| self.get_real(vr))
            .collect()
    }
    /// The serialized FMU state: everything the instance is (phase, time, model).
    pub fn state_bytes(&self) -> Vec<u8> {
        unsafe {
            let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(abi::get_fmu_state::<T>(self.c, &mut st), OK);
            let mut size = 0;
            assert_eq!(
                abi::serialized_fmu_state_size::<T>(self.c, st, &mut size),
                OK
            );
            let mut bytes = vec![0u8; size];
            let s = abi::serialize_fmu_state::<T>(self.c, st, bytes.as_mut_ptr().cast(), size);
            assert_eq!(s, OK);
            assert_eq!(abi::free_fmu_state::<T>(self.c, &mut st), OK);
            bytes
        }
    }
}
