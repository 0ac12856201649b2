//! The VSC FMU: one joint's variable structure controller (docs/model.md sec. 3).

use fmu_model::{Causality::*, Events, Model, ModelExchangeInfo, ModelInfo, StepOutcome, Variable};
use jointdf_physics::controllers::{ErrorSignals, SurfaceOrder, VscParams};
use serde::{Deserialize, Serialize};

/// Parameters and the six inputs; the outputs are functions of them (direct feedthrough).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Vsc {
    pub params: VscParams,
    /// q_ref, dq_ref, ddq_ref.
    pub reference: [f64; 3],
    /// q, dq, ddq (measured link side).
    pub measured: [f64; 3],
}

impl Vsc {
    fn errors(&self) -> ErrorSignals {
        ErrorSignals::new(self.reference, self.measured)
    }

    /// The checks of initialization and retuning.
    fn check(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        crate::check_magnitudes(self)
    }

    /// d unknown / d known for `tau` or `sigma` and an input: the surface's coefficient of
    /// the input (times K for tau, 0 where tau is saturated, `|K sigma| > tau_max`).
    fn partial(&self, unknown: &str, known: &str) -> f64 {
        let p = &self.params;
        let (c_e, c_de, c_dde) = match p.order {
            SurfaceOrder::First => (p.c, 1.0, 0.0),
            SurfaceOrder::Second => (p.omega_n * p.omega_n, 2.0 * p.xi * p.omega_n, 1.0),
        };
        let d_sigma = match known {
            "q_ref" => c_e,
            "q" => -c_e,
            "dq_ref" => c_de,
            "dq" => -c_de,
            "ddq_ref" => c_dde,
            "ddq" => -c_dde,
            _ => 0.0,
        };
        match unknown {
            "sigma" => d_sigma,
            "tau" if (p.k * p.sigma(self.errors())).abs() <= p.tau_max => p.k * d_sigma,
            _ => 0.0,
        }
    }
}

/// Model Exchange: no state, no event indicator; the outputs are functions of the inputs.
static MODEL_EXCHANGE: ModelExchangeInfo = ModelExchangeInfo {
    number_of_states: 0,
    number_of_event_indicators: 0,
    provides_directional_derivative: true,
    completed_integrator_step_not_needed: true,
};

const INPUTS: &[&str] = &["q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq"];

type V = Variable<Vsc>;

static VARIABLES: [V; 14] = [
    V::real("q_ref", Input, "Reference joint position", |m| m.reference[0], |m, v| m.reference[0] = v).unit("rad"),
    V::real("dq_ref", Input, "Reference joint velocity", |m| m.reference[1], |m, v| m.reference[1] = v).unit("rad/s"),
    V::real("ddq_ref", Input, "Reference joint acceleration (used by the second-order surface)", |m| m.reference[2], |m, v| m.reference[2] = v).unit("rad/s2"),
    V::real("q", Input, "Measured link position", |m| m.measured[0], |m, v| m.measured[0] = v).unit("rad"),
    V::real("dq", Input, "Measured link velocity", |m| m.measured[1], |m, v| m.measured[1] = v).unit("rad/s"),
    V::real("ddq", Input, "Measured link acceleration (used by the second-order surface)", |m| m.measured[2], |m, v| m.measured[2] = v).unit("rad/s2"),
    V::real_out("tau", "Joint torque sat(K sigma, tau_max)", |m| m.params.tau(m.errors())).unit("N.m").depends_on(INPUTS),
    V::real_out("sigma", "Sliding surface: e' + c e (order 1, rad/s) or e'' + 2 xi omega_n e' + omega_n^2 e (order 2, rad/s2)", |m| m.params.sigma(m.errors())).unit("rad/s^order").depends_on(INPUTS),
    V::integer("order", Parameter, "Order of the sliding surface: 1 first-order (FOM), 2 second-order (SOM)", |m| m.params.order.code(), |m, v| if let Some(o) = SurfaceOrder::from_code(v) { m.params.order = o }).range(Some(1.0), Some(2.0)),
    V::real("K", Parameter, "Gain on the sliding surface", |m| m.params.k, |m, v| m.params.k = v).unit("N.m/(rad/s^order)").range(Some(0.0), None).tunable(),
    V::real("tau_max", Parameter, "Torque saturation level", |m| m.params.tau_max, |m, v| m.params.tau_max = v).unit("N.m").range(Some(0.0), None).tunable(),
    V::real("c", Parameter, "Eigenvalue of the first-order surface", |m| m.params.c, |m, v| m.params.c = v).unit("1/s").tunable(),
    V::real("xi", Parameter, "Damping ratio of the second-order surface", |m| m.params.xi, |m, v| m.params.xi = v).unit("1").tunable(),
    V::real("omega_n", Parameter, "Natural frequency of the second-order surface", |m| m.params.omega_n, |m, v| m.params.omega_n = v).unit("rad/s").tunable(),
];

static INFO: ModelInfo = ModelInfo {
    model_identifier: "VSC",
    model_name: "VSC",
    description: "Variable structure controller of one robot joint, first- or second-order sliding surface (Machado 1995)",
    version: env!("CARGO_PKG_VERSION"),
    author: "jointdf",
    default_stop_time: 10.0,
    default_step_size: 1e-3,
    can_get_and_set_fmu_state: true,
    documentation_html: "<h2>Equations</h2>\n<p>Tracking error <code>e = q_ref - q</code>, \
        <code>e' = dq_ref - dq</code>, <code>e'' = ddq_ref - ddq</code>. Sliding surface</p>\n\
        <pre>order 1 (FOM):  sigma = e' + c e\norder 2 (SOM):  sigma = e'' + 2 xi omega_n e' + omega_n^2 e</pre>\n\
        <p>and torque <code>tau = clamp(K sigma, -tau_max, tau_max)</code>. The outputs depend \
        directly on the inputs (no internal state); the second-order surface needs the measured \
        acceleration, which closes an algebraic loop through the plant.</p>\n\
        <p>Model Exchange: no continuous state and no event indicator (the outputs are \
        functions of the inputs); directional derivatives of <code>tau</code> and \
        <code>sigma</code> (0 for <code>tau</code> where it is saturated).</p>\n\
        <p>Describing function for <code>e = a cos(w t)</code>: \
        <code>N(a, w) = K P(jw) n_sat(K |P(jw)| a / tau_max)</code>, <code>P(s) = s + c</code> or \
        <code>s^2 + 2 xi omega_n s + omega_n^2</code>, <code>n_sat(x) = 1</code> for <code>x &lt;= 1</code>, \
        else <code>(2/pi)(asin(1/x) + sqrt(1 - 1/x^2)/x)</code>.</p>",
};

impl Model for Vsc {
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
        self.check()
    }

    fn retune(&mut self) -> Result<(), String> {
        self.check()
    }

    fn validate_restored(&self, initialized: bool) -> Result<(), String> {
        if initialized { self.check() } else { Ok(()) }
    }

    fn do_step(&mut self, _t: f64, _h: f64, _events: &mut Events) -> Result<StepOutcome, String> {
        Ok(StepOutcome::Done)
    }

    fn model_exchange() -> Option<&'static ModelExchangeInfo> {
        Some(&MODEL_EXCHANGE)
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
