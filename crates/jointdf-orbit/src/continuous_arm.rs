//! The continuous-time loop of the whole arm ([`ContinuousArm`]): both joints, coupled
//! or decoupled (docs/model.md sec. 1-3), each rigid or flexible under its own controller,
//! the torques functions of the state at every instant. The free coordinates are
//! [`ArmState`](crate::arm::ArmState)'s (per joint `q, q'` and, flexible, `qm - q, qm'`),
//! so the co-simulation's last state seeds it as it seeds the
//! [`SampledLoop`](crate::arm::SampledLoop).
//!
//! **The second-order VSC's acceleration.** On a flexible joint the link acceleration
//! `H^-1 (b - c - g)` does not depend on that joint's torque (the link is driven by the
//! spring `K_m (qm - q)`); it depends on the other joint's torque when that joint is
//! rigid and the arm coupled, so the torques of the controllers that do not read `q''`
//! are computed first, then the accelerations, then the SOM torques: exact, no loop. A
//! SOM on a rigid joint of the coupled arm is an algebraic loop through `H^-1`: not
//! covered (an error), nor is a PID (its integral) or a friction or backlash joint.

use crate::arm::Controller;
use crate::ode_flow::OdeFlow;
use crate::shoot::{Flow, FlowError};
use jointdf_physics::controllers::{SurfaceOrder, sat};
use jointdf_physics::ode::{Direction, MAX_EVENTS, OdeSystem};
use jointdf_physics::{JointModel, RobotParams};

/// The arm's right-hand side on the full layout `[q1, q2, q1', q2', d1, d2, w1, w2]`
/// (`d = qm - q`, `w = qm'`; unused for a rigid joint), the controllers inside.
#[derive(Clone, Debug)]
pub struct ArmOde {
    /// Arm parameters (masses, lengths, inertias, `g`, joint models, `decoupled`).
    pub params: RobotParams,
    /// The controller of each joint.
    pub controllers: [Controller; 2],
    /// Constant references.
    pub reference: [f64; 2],
}

impl ArmOde {
    fn flexible(&self, j: usize) -> bool {
        self.params.joints[j].model == JointModel::Flexible
    }

    fn motor(&self, j: usize) -> f64 {
        let p = &self.params;
        if j == 0 { p.j1m + p.j1g } else { p.j2m + p.j2g }
    }

    /// The link accelerations for the torques `tau` (used only on rigid joints).
    fn accelerations(&self, x: &[f64; 8], tau: [f64; 2]) -> [f64; 2] {
        let p = &self.params;
        let (m1, m2, r1, r2) = (p.m1, p.m2, p.r1, p.r2);
        let a12 = if p.decoupled { 0.0 } else { m2 * r1 * r2 };
        let (s2, c2) = x[1].sin_cos();
        let mut h11 = (m1 + m2) * r1 * r1 + m2 * r2 * r2 + 2.0 * a12 * c2;
        let h12 = if p.decoupled {
            0.0
        } else {
            m2 * r2 * r2 + a12 * c2
        };
        let mut h22 = m2 * r2 * r2;
        let (dq1, dq2) = (x[2], x[3]);
        let mut b = [
            a12 * s2 * (dq2 * dq2 + 2.0 * dq1 * dq2),
            -a12 * s2 * dq1 * dq1,
        ];
        if !p.decoupled && p.g != 0.0 {
            let c1 = x[0].cos();
            let c12 = (x[0] + x[1]).cos();
            b[0] -= p.g * ((m1 + m2) * r1 * c1 + m2 * r2 * c12);
            b[1] -= p.g * m2 * r2 * c12;
        }
        for j in 0..2 {
            if self.flexible(j) {
                b[j] += self.params.joints[j].km * x[4 + j];
            } else {
                b[j] += tau[j];
                if j == 0 {
                    h11 += self.motor(0);
                } else {
                    h22 += self.motor(1);
                }
            }
        }
        let det = h11 * h22 - h12 * h12;
        [
            (h22 * b[0] - h12 * b[1]) / det,
            (h11 * b[1] - h12 * b[0]) / det,
        ]
    }

    /// Unsaturated outputs `u`, saturation levels, and the link accelerations (for the
    /// saturated torques).
    fn control(&self, x: &[f64; 8]) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let mut u = [0.0; 2];
        let mut lim = [f64::INFINITY; 2];
        let mut tau = [0.0; 2];
        let mut som = [false; 2];
        for j in 0..2 {
            let e = self.reference[j] - x[j];
            let de = -x[2 + j];
            match &self.controllers[j] {
                Controller::Vsc(p) if p.order == SurfaceOrder::Second => {
                    som[j] = true;
                    lim[j] = p.tau_max;
                    u[j] = p.k * (2.0 * p.xi * p.omega_n * de + p.omega_n * p.omega_n * e);
                }
                Controller::Vsc(p) => {
                    lim[j] = p.tau_max;
                    u[j] = p.k * (de + p.c * e);
                    tau[j] = sat(u[j], lim[j]);
                }
                Controller::None | Controller::Pid(_) => {}
            }
        }
        let ddq = self.accelerations(x, tau);
        for j in 0..2 {
            if let (true, Controller::Vsc(p)) = (som[j], &self.controllers[j]) {
                u[j] -= p.k * ddq[j];
            }
        }
        (u, lim, ddq)
    }

    /// The torques at the state `x` (full layout).
    pub fn torques(&self, x: &[f64; 8]) -> [f64; 2] {
        let (u, lim, _) = self.control(x);
        [sat(u[0], lim[0]), sat(u[1], lim[1])]
    }
}

impl OdeSystem<8> for ArmOde {
    fn rhs(&self, _t: f64, x: &[f64; 8], dx: &mut [f64; 8]) {
        let tau = self.torques(x);
        let ddq = self.accelerations(x, tau);
        for j in 0..2 {
            dx[j] = x[2 + j];
            dx[2 + j] = ddq[j];
            if self.flexible(j) {
                let jp = &self.params.joints[j];
                dx[4 + j] = x[6 + j] - x[2 + j];
                dx[6 + j] = (tau[j] - jp.bm * x[6 + j] - jp.km * x[4 + j]) / self.motor(j);
            } else {
                dx[4 + j] = 0.0;
                dx[6 + j] = 0.0;
            }
        }
    }

    fn n_events(&self) -> usize {
        4
    }

    fn events(&self, _t: f64, x: &[f64; 8], g: &mut [f64; MAX_EVENTS]) {
        let (u, lim, _) = self.control(x);
        for j in 0..2 {
            let l = if lim[j].is_finite() { lim[j] } else { f64::MAX };
            g[2 * j] = u[j] - l;
            g[2 * j + 1] = u[j] + l;
        }
    }

    fn direction(&self, _k: usize) -> Direction {
        Direction::Either
    }
}

/// The continuous-time loop of the arm as a [`Flow`] on the free coordinates (those of
/// [`ArmState`](crate::arm::ArmState)), integrated by [`OdeFlow`] on the full layout.
pub struct ContinuousArm {
    /// The integration on the full layout (its tolerances are public).
    pub flow: OdeFlow<ArmOde, 8>,
    /// Full-layout index of each free coordinate.
    index: Vec<usize>,
}

impl ContinuousArm {
    /// The loop of the arm `params` (rigid or flexible joints) with a controller per joint
    /// (a VSC or none), regulated at `reference`.
    pub fn new(
        params: &RobotParams,
        controllers: [Controller; 2],
        reference: [f64; 2],
    ) -> Result<Self, FlowError> {
        let mut index = Vec::new();
        for (j, jp) in params.joints.iter().enumerate() {
            match jp.model {
                JointModel::Rigid => index.extend([j, 2 + j]),
                JointModel::Flexible => index.extend([j, 2 + j, 4 + j, 6 + j]),
                m => {
                    return Err(FlowError(format!(
                        "joint {} is {m:?}: the continuous arm covers rigid and flexible joints",
                        j + 1
                    )));
                }
            }
            match &controllers[j] {
                Controller::Pid(_) => {
                    return Err(FlowError("PID: not covered by the continuous arm".into()));
                }
                Controller::Vsc(p)
                    if p.order == SurfaceOrder::Second && jp.model == JointModel::Rigid =>
                {
                    return Err(FlowError(format!(
                        "SOM-VSC on the rigid joint {}: an algebraic loop through the inertia, \
                         not covered (ContinuousJoint solves the decoupled one)",
                        j + 1
                    )));
                }
                _ => {}
            }
        }
        let ode = ArmOde {
            params: params.clone(),
            controllers,
            reference,
        };
        Ok(ContinuousArm {
            flow: OdeFlow::new(ode, true),
            index,
        })
    }

    fn full(&self, x: &[f64]) -> Vec<f64> {
        let mut f = vec![0.0; 8];
        for (i, &k) in self.index.iter().enumerate() {
            f[k] = x[i];
        }
        f
    }

    /// The torques at the free state `x`.
    pub fn torques(&self, x: &[f64]) -> [f64; 2] {
        let f: [f64; 8] = self.full(x).try_into().unwrap_or([0.0; 8]);
        self.flow.system.torques(&f)
    }
}

impl Flow for ContinuousArm {
    fn dim(&self) -> usize {
        self.index.len()
    }

    fn advance(&self, x: &[f64], t0: f64, duration: f64) -> Result<Vec<f64>, FlowError> {
        if x.len() != self.index.len() {
            return Err(FlowError(format!(
                "state of length {} for {} free coordinates",
                x.len(),
                self.index.len()
            )));
        }
        let y = self.flow.advance(&self.full(x), t0, duration)?;
        Ok(self.index.iter().map(|&k| y[k]).collect())
    }

    fn autonomous(&self) -> bool {
        true
    }
}
