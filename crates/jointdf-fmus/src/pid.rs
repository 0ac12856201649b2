//! The PID FMU: one joint's saturated PID, for comparison with the VSCs.

use fmu_model::{Causality::*, Events, Model, ModelExchangeInfo, ModelInfo, StepOutcome, Variable};
use jointdf_physics::controllers::{ErrorSignals, Pid, PidParams};
use serde::{Deserialize, Serialize};

/// Parameters, the four inputs and the integral of the error.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PidFmu {
    pub params: PidParams,
    /// q_ref, dq_ref.
    pub reference: [f64; 2],
    /// q, dq.
    pub measured: [f64; 2],
    pub pid: Pid,
}

impl PidFmu {
    /// The checks of initialization and retuning.
    fn check(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        crate::check_magnitudes(self)
    }

    fn errors(&self) -> ErrorSignals {
        ErrorSignals::new(
            [self.reference[0], self.reference[1], 0.0],
            [self.measured[0], self.measured[1], 0.0],
        )
    }
}

/// The inputs tau depends on directly (all four: e = q_ref - q, e' = dq_ref - dq), and,
/// in Model Exchange, the state `integral` (the `Ki int(e)` term).
const TAU_INPUTS: &[&str] = &["q_ref", "dq_ref", "q", "dq"];

type V = Variable<PidFmu>;

static VARIABLES: [V; 11] = [
    V::real(
        "q_ref",
        Input,
        "Reference joint position",
        |m| m.reference[0],
        |m, v| m.reference[0] = v,
    )
    .unit("rad"),
    V::real(
        "dq_ref",
        Input,
        "Reference joint velocity",
        |m| m.reference[1],
        |m, v| m.reference[1] = v,
    )
    .unit("rad/s"),
    V::real(
        "q",
        Input,
        "Measured link position",
        |m| m.measured[0],
        |m, v| m.measured[0] = v,
    )
    .unit("rad"),
    V::real(
        "dq",
        Input,
        "Measured link velocity",
        |m| m.measured[1],
        |m, v| m.measured[1] = v,
    )
    .unit("rad/s"),
    V::real_out(
        "tau",
        "Joint torque sat(Kp e + Ki int(e) + Kd e', tau_max)",
        |m| m.pid.tau(&m.params, m.errors()),
    )
    .unit("N.m")
    .depends_on(TAU_INPUTS)
    .depends_on_states(&["integral"]),
    V::real(
        "Kp",
        Parameter,
        "Proportional gain",
        |m| m.params.kp,
        |m, v| m.params.kp = v,
    )
    .unit("N.m/rad")
    .tunable(),
    V::real(
        "Ki",
        Parameter,
        "Integral gain",
        |m| m.params.ki,
        |m, v| m.params.ki = v,
    )
    .unit("N.m/(rad.s)")
    .tunable(),
    V::real(
        "Kd",
        Parameter,
        "Derivative gain",
        |m| m.params.kd,
        |m, v| m.params.kd = v,
    )
    .unit("N.m.s/rad")
    .tunable(),
    V::real(
        "tau_max",
        Parameter,
        "Torque saturation level",
        |m| m.params.tau_max,
        |m, v| m.params.tau_max = v,
    )
    .unit("N.m")
    .range(Some(0.0), None)
    .tunable(),
    // Model Exchange: the state and its derivative (after the table of Co-Simulation, whose
    // value references they leave as they were).
    V::real_local(
        "integral",
        "Integral of the error e; the continuous state in Model Exchange (0 at the start)",
        |m| m.pid.integral,
    )
    .unit("rad.s"),
    V::real_local(
        "der(integral)",
        "Derivative of the integral: e = q_ref - q",
        |m| m.errors().e,
    )
    .unit("rad")
    .derivative_of("integral")
    // e = q_ref - q: the inputs, no state (the integral does not feed back on itself).
    .depends_on(&["q_ref", "q"]),
];

static MODEL_EXCHANGE: ModelExchangeInfo = ModelExchangeInfo {
    number_of_states: 1,
    number_of_event_indicators: 0,
    provides_directional_derivative: true,
    completed_integrator_step_not_needed: true,
};

impl PidFmu {
    /// d unknown / d known for the value references of `tau` or `der(integral)` (unknowns)
    /// and of an input or `integral` (knowns): the gains where the torque is not saturated,
    /// 0 where it is (`|u| > tau_max`).
    fn partial(&self, unknown: &str, known: &str) -> f64 {
        let p = &self.params;
        let u = p.kp * self.errors().e + p.ki * self.pid.integral + p.kd * self.errors().de;
        let linear = if u.abs() > p.tau_max { 0.0 } else { 1.0 };
        match (unknown, known) {
            ("tau", "q_ref") => linear * p.kp,
            ("tau", "q") => -linear * p.kp,
            ("tau", "dq_ref") => linear * p.kd,
            ("tau", "dq") => -linear * p.kd,
            ("tau", "integral") => linear * p.ki,
            ("der(integral)", "q_ref") => 1.0,
            ("der(integral)", "q") => -1.0,
            _ => 0.0,
        }
    }
}

static INFO: ModelInfo = ModelInfo {
    model_identifier: "PID",
    model_name: "PID",
    description: "Saturated PID controller of one robot joint",
    version: env!("CARGO_PKG_VERSION"),
    author: "jointdf",
    default_stop_time: 10.0,
    default_step_size: 1e-3,
    can_get_and_set_fmu_state: true,
    documentation_html: "<h2>Equations</h2>\n<p>Tracking error <code>e = q_ref - q</code>, \
        <code>e' = dq_ref - dq</code>; torque</p>\n\
        <pre>tau = clamp(Kp e + Ki I + Kd e', -tau_max, tau_max),   I = integral of e</pre>\n\
        <p>The inputs are held constant over a communication step, so each doStep of length h \
        advances <code>I</code> by exactly <code>e h</code>; <code>I(start) = 0</code>. No \
        anti-windup. Describing function in the linear range: <code>N(w) = Kp + j (Kd w - Ki / w)</code>.</p>\n\
        <p>Model Exchange: one continuous state, <code>integral</code>, with derivative \
        <code>der(integral) = e</code>; directional derivatives of <code>tau</code> and \
        <code>der(integral)</code> (0 for <code>tau</code> where it is saturated).</p>",
};

impl Model for PidFmu {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn new() -> Self {
        Self::default()
    }

    fn initialize(&mut self, _start_time: f64) -> Result<(), String> {
        self.check()?;
        self.pid = Pid::default();
        Ok(())
    }

    fn retune(&mut self) -> Result<(), String> {
        self.check()
    }

    fn validate_restored(&self, initialized: bool) -> Result<(), String> {
        if !self.pid.integral.is_finite() {
            return Err(format!(
                "the integral of the error is {}",
                self.pid.integral
            ));
        }
        if initialized { self.check() } else { Ok(()) }
    }

    fn do_step(&mut self, _t: f64, h: f64, _events: &mut Events) -> Result<StepOutcome, String> {
        let e = self.errors().e;
        let integral = self.pid.integral + e * h;
        if !integral.is_finite() {
            return Err(format!(
                "the integral of the error overflows: {:e} + ({e:e}) * {h:e} is not finite",
                self.pid.integral
            ));
        }
        self.pid.advance(e, h);
        Ok(StepOutcome::Done)
    }

    fn model_exchange() -> Option<&'static ModelExchangeInfo> {
        Some(&MODEL_EXCHANGE)
    }

    fn continuous_states(&self, x: &mut [f64]) {
        x[0] = self.pid.integral;
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.pid.integral = x[0];
        Ok(())
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        dx[0] = self.errors().e;
        Ok(())
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        crate::directional_from_partials::<Self>(unknowns, knowns, dv_known, dv_unknown, |u, k| {
            self.partial(u, k)
        });
        Ok(())
    }
}
