//! The arm of the physics crate as flows: its state set and read through its serde form,
//! the free arm under constant torques ([`RobotFlow`]), the sampled loop as the
//! co-simulation runs it ([`SampledLoop`]) and the continuous-time loop of one decoupled
//! joint ([`ContinuousJoint`]).
//!
//! **State of the arm.** [`Robot`] has no public state setter (only the initial `q`,
//! `q'` with the motor aligned). Its serde form is the FMU state's (fmi2SetFMUstate
//! restores it), so a state is set by writing `hy.x` and the modes into a
//! `serde_json::Value` of a freshly built arm (fresh solver memory, time `t0`) and
//! deserializing it, then [`Robot::validate`]. A backlash joint at a side of its play is
//! in free play if it has a relative velocity (right after an impact, or right before one,
//! which the arm then handles at once), else in contact. The orbit state holds the free
//! coordinates only, per joint `q_j, q_j'` and, for a separate motor (backlash,
//! flexible), `qm_j - q_j, qm_j'`.

// Joint loops index the per-joint arrays (controllers, PID states) together.
#![allow(clippy::needless_range_loop)]

use crate::shoot::{Flow, FlowError};
use jointdf_physics::controllers::{ErrorSignals, Pid, PidParams, SurfaceOrder, VscParams, sat};
use jointdf_physics::ode::{Direction, MAX_EVENTS, OdeSystem};
use jointdf_physics::robot::Outputs;
use jointdf_physics::{JointModel, Robot, RobotParams};
use serde_json::{Value, json};

fn err(e: impl std::fmt::Display) -> FlowError {
    FlowError(e.to_string())
}

/// Free coordinates of the arm <-> the Robot's state.
#[derive(Clone, Debug)]
pub struct ArmState {
    params: RobotParams,
    template: Value,
}

impl ArmState {
    /// For arms with these parameters (validated).
    pub fn new(params: RobotParams) -> Result<Self, FlowError> {
        let robot = Robot::new(params.clone()).map_err(err)?;
        let template = serde_json::to_value(&robot).map_err(err)?;
        Ok(ArmState { params, template })
    }

    /// The parameters.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Number of free coordinates: 2 per joint, 4 for a separate motor.
    pub fn dim(&self) -> usize {
        self.params
            .joints
            .iter()
            .map(|j| if j.model.has_separate_motor() { 4 } else { 2 })
            .sum()
    }

    /// The arm at time `t0` in the state `x` (free coordinates).
    pub fn robot(&self, x: &[f64], t0: f64) -> Result<Robot, FlowError> {
        let mut full = [0.0; 8];
        let mut modes = Vec::new();
        let mut k = 0;
        for (j, jp) in self.params.joints.iter().enumerate() {
            full[j] = x[k];
            full[2 + j] = x[k + 1];
            let mode = if jp.model.has_separate_motor() {
                full[4 + j] = x[k + 2];
                full[6 + j] = x[k + 3];
                k += 4;
                if jp.model == JointModel::Flexible {
                    "Flexible"
                } else if x[k - 2].abs() < 0.5 * jp.h || x[k - 1] != x[k - 3] {
                    // inside the play, or at a side with a relative velocity (right
                    // after an impact, or right before one, which the arm then locates
                    // at once): free play
                    full[4 + j] = x[k - 2].clamp(-0.5 * jp.h, 0.5 * jp.h);
                    "Free"
                } else if x[k - 2] > 0.0 {
                    full[4 + j] = 0.5 * jp.h;
                    full[6 + j] = x[k - 3];
                    "ContactPos"
                } else {
                    full[4 + j] = -0.5 * jp.h;
                    full[6 + j] = x[k - 3];
                    "ContactNeg"
                }
            } else {
                full[6 + j] = x[k + 1];
                k += 2;
                match jp.model {
                    JointModel::Friction if x[k - 1] > 0.0 => "SlidingPos",
                    JointModel::Friction if x[k - 1] < 0.0 => "SlidingNeg",
                    JointModel::Friction => "Stuck",
                    _ => "Rigid",
                }
            };
            modes.push(mode);
        }
        let mut v = self.template.clone();
        v["t"] = json!(t0);
        v["hy"]["x"] = json!(full.to_vec());
        v["hy"]["modes"] = json!(modes);
        let robot: Robot = serde_json::from_value(v).map_err(err)?;
        robot.validate().map_err(FlowError)?;
        Ok(robot)
    }

    /// The free coordinates of `robot`.
    pub fn state(&self, robot: &Robot) -> Result<Vec<f64>, FlowError> {
        let v = serde_json::to_value(robot).map_err(err)?;
        let full: Vec<f64> = serde_json::from_value(v["hy"]["x"].clone()).map_err(err)?;
        let mut x = Vec::with_capacity(8);
        for (j, jp) in self.params.joints.iter().enumerate() {
            x.push(full[j]);
            x.push(full[2 + j]);
            if jp.model.has_separate_motor() {
                x.push(full[4 + j]);
                x.push(full[6 + j]);
            }
        }
        Ok(x)
    }

    /// Index of `q_j` in the free coordinates.
    pub fn q_index(&self, joint: usize) -> usize {
        if joint == 0 {
            0
        } else if self.params.joints[0].model.has_separate_motor() {
            4
        } else {
            2
        }
    }
}

/// The arm under constant torques (the physics crate's own dynamics and impacts): an
/// autonomous flow on the free coordinates.
#[derive(Clone, Debug)]
pub struct RobotFlow {
    /// State mapping.
    pub arm: ArmState,
    /// The held torques.
    pub tau: [f64; 2],
}

impl Flow for RobotFlow {
    fn dim(&self) -> usize {
        self.arm.dim()
    }

    fn advance(&self, x: &[f64], t0: f64, duration: f64) -> Result<Vec<f64>, FlowError> {
        let mut r = self.arm.robot(x, t0)?;
        r.advance(t0 + duration, self.tau).map_err(err)?;
        self.arm.state(&r)
    }

    fn autonomous(&self) -> bool {
        true
    }
}

/// The controller of one joint in a loop (regulation to a constant reference).
#[derive(Clone, Debug, PartialEq)]
pub enum Controller {
    /// No controller: zero torque.
    None,
    /// A VSC (first- or second-order surface).
    Vsc(VscParams),
    /// A PID (its integral is part of the loop's state).
    Pid(PidParams),
}

/// The sampled loop exactly as the co-simulation master runs it (Gauss-Seidel, algebraic
/// loop resolved): at each communication point `t_k = t0 + k h` the controllers see the
/// arm's `q`, `q'` and (second-order VSC) `ddq`, where the torques `tau` and the `ddq`
/// they produce are solved together (`tau = C(ddq(tau))`, the harness's loop solver, to
/// `1e-12`); the torques are held over `[t_k, t_k + h]` while the arm advances; a PID's
/// integral advances by exactly `e(t_k) h`. The state: the arm's free coordinates, then
/// the integral of each PID joint. A map of `N` steps is `advance(x, t0, N h)`.
#[derive(Clone, Debug)]
pub struct SampledLoop {
    /// State mapping (parameters of the arm).
    pub arm: ArmState,
    /// The controller of each joint.
    pub controllers: [Controller; 2],
    /// The constant reference `q_ref` of each joint (`dq_ref = ddq_ref = 0`).
    pub reference: [f64; 2],
    /// Communication step (s).
    pub h: f64,
}

impl SampledLoop {
    fn n_pid(&self) -> usize {
        self.controllers
            .iter()
            .filter(|c| matches!(c, Controller::Pid(_)))
            .count()
    }

    fn tau_of(&self, j: usize, e: ErrorSignals, pid: &[Pid; 2]) -> f64 {
        match &self.controllers[j] {
            Controller::None => 0.0,
            Controller::Vsc(p) => p.tau(e),
            Controller::Pid(p) => pid[j].tau(p, e),
        }
    }

    fn som(&self, j: usize) -> bool {
        matches!(&self.controllers[j], Controller::Vsc(p) if p.order == SurfaceOrder::Second)
    }

    /// The torques at a communication point (the algebraic loop solved when a
    /// second-order VSC is on it) and the errors.
    fn torques(&self, robot: &Robot, pid: &[Pid; 2]) -> ([f64; 2], [f64; 2]) {
        let y = robot.outputs([0.0; 2]);
        let errs = |ddq: [f64; 2]| {
            [0, 1].map(|j| {
                ErrorSignals::new([self.reference[j], 0.0, 0.0], [y.q[j], y.dq[j], ddq[j]])
            })
        };
        let c = |tau: [f64; 2]| {
            let e = errs(robot.outputs(tau).ddq);
            [self.tau_of(0, e[0], pid), self.tau_of(1, e[1], pid)]
        };
        let mut tau = c([0.0; 2]);
        if self.som(0) || self.som(1) {
            // Newton on r(x) = x - C(ddq(x)) (piecewise affine: exact in few steps),
            // then fixed-point polish; as the harness, to 1e-12.
            let r = |x: [f64; 2]| {
                let f = c(x);
                [x[0] - f[0], x[1] - f[1]]
            };
            let mut x = tau;
            for _ in 0..50 {
                let rx = r(x);
                if rx[0].abs().max(rx[1].abs()) <= 1e-13 {
                    break;
                }
                let d = 1e-6;
                let mut jac = [[1.0, 0.0], [0.0, 1.0]];
                for k in 0..2 {
                    let mut xp = x;
                    xp[k] += d;
                    let rp = r(xp);
                    jac[0][k] = (rp[0] - rx[0]) / d;
                    jac[1][k] = (rp[1] - rx[1]) / d;
                }
                let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
                if det.abs() < 1e-12 || !det.is_finite() {
                    x = c(x);
                    continue;
                }
                x = [
                    x[0] - (jac[1][1] * rx[0] - jac[0][1] * rx[1]) / det,
                    x[1] - (-jac[1][0] * rx[0] + jac[0][0] * rx[1]) / det,
                ];
            }
            tau = c(x);
        }
        let e = errs([0.0; 2]);
        (tau, [e[0].e, e[1].e])
    }

    /// Steps the loop `n` communication steps from `x` at `t0`, calling `each` with the
    /// time, the state's arm outputs `q` and the torques at every communication point.
    pub fn run(
        &self,
        x: &[f64],
        t0: f64,
        n: usize,
        mut each: impl FnMut(f64, [f64; 2], [f64; 2]),
    ) -> Result<Vec<f64>, FlowError> {
        self.run_outputs(x, t0, n, |t, y, tau| each(t, y.q, tau))
    }

    /// [`run`](Self::run) with the arm's whole [`Outputs`] at every communication point.
    pub fn run_outputs(
        &self,
        x: &[f64],
        t0: f64,
        n: usize,
        mut each: impl FnMut(f64, &Outputs, [f64; 2]),
    ) -> Result<Vec<f64>, FlowError> {
        let na = self.arm.dim();
        let mut robot = self.arm.robot(&x[..na], t0)?;
        let mut pid = [Pid::default(), Pid::default()];
        let mut k = na;
        for j in 0..2 {
            if matches!(self.controllers[j], Controller::Pid(_)) {
                pid[j].integral = x[k];
                k += 1;
            }
        }
        for s in 0..n {
            let t = t0 + s as f64 * self.h;
            let (tau, e) = self.torques(&robot, &pid);
            each(t, &robot.outputs(tau), tau);
            robot
                .advance(t0 + (s + 1) as f64 * self.h, tau)
                .map_err(err)?;
            for j in 0..2 {
                pid[j].advance(e[j], self.h);
            }
        }
        let mut out = self.arm.state(&robot)?;
        for j in 0..2 {
            if matches!(self.controllers[j], Controller::Pid(_)) {
                out.push(pid[j].integral);
            }
        }
        Ok(out)
    }

    /// Number of communication steps in `duration` (which must be a whole number of
    /// steps within `1e-9`).
    pub fn steps(&self, duration: f64) -> Result<usize, FlowError> {
        let n = (duration / self.h).round();
        if (n * self.h - duration).abs() > 1e-9 * (1.0 + duration) || n < 0.0 {
            return Err(FlowError(format!(
                "duration {duration} is not a whole number of steps h = {}",
                self.h
            )));
        }
        Ok(n as usize)
    }
}

impl Flow for SampledLoop {
    fn dim(&self) -> usize {
        self.arm.dim() + self.n_pid()
    }

    fn advance(&self, x: &[f64], t0: f64, duration: f64) -> Result<Vec<f64>, FlowError> {
        let n = self.steps(duration)?;
        self.run(x, t0, n, |_, _, _| {})
    }

    fn autonomous(&self) -> bool {
        false
    }
}

/// The continuous-time loop of one decoupled joint (docs/model.md sec. 1-3, no `c`, no `g`),
/// controller inside the integration: the torque a function of the state at every
/// instant. The physics [`Robot`] takes torques held over an `advance`, not a function of
/// the state, so this is its own right-hand side on the physics crate's parameter types,
/// tested against the Robot under constant torque. Rigid or flexible joint.
///
/// State: `(q, q')` (rigid) or `(q, q', qm - q, qm')` (flexible), then the PID's
/// integral. For the second-order VSC on a rigid joint the algebraic loop
/// `tau = sat(K (s0 - tau / J))`, `s0 = 2 xi w_n e' + w_n^2 e`, has the exact solution
/// `tau = sat(K s0 / (1 + K / J), tau_max)` (the right-hand side of the equation
/// decreases in `tau`); on a flexible joint `q'' = Km (qm - q) / L` does not depend on
/// `tau` (no loop). The saturation's corners are events (the integrator restarts there).
#[derive(Clone, Debug)]
pub struct ContinuousJoint {
    /// Rigid or flexible.
    pub model: JointModel,
    /// Link inertia `L` (decoupled, joint side).
    pub link: f64,
    /// Motor + gear inertia `J_M`.
    pub motor: f64,
    /// Stiffness and motor damping (flexible).
    pub km: f64,
    /// Motor damping.
    pub bm: f64,
    /// The controller.
    pub controller: Controller,
    /// Constant reference.
    pub reference: f64,
    /// A constant torque used when `controller` is [`Controller::None`].
    pub tau_const: f64,
}

impl ContinuousJoint {
    /// Joint `joint` (0 or 1) of the decoupled arm with `params` (rigid or flexible).
    pub fn of(
        params: &RobotParams,
        joint: usize,
        controller: Controller,
    ) -> Result<Self, FlowError> {
        let jp = &params.joints[joint];
        if !matches!(jp.model, JointModel::Rigid | JointModel::Flexible) {
            return Err(FlowError(format!(
                "joint model {:?}: only rigid and flexible",
                jp.model
            )));
        }
        let link = if joint == 0 {
            (params.m1 + params.m2) * params.r1 * params.r1 + params.m2 * params.r2 * params.r2
        } else {
            params.m2 * params.r2 * params.r2
        };
        let motor = if joint == 0 {
            params.j1m + params.j1g
        } else {
            params.j2m + params.j2g
        };
        Ok(ContinuousJoint {
            model: jp.model,
            link,
            motor,
            km: jp.km,
            bm: jp.bm,
            controller,
            reference: 0.0,
            tau_const: 0.0,
        })
    }

    fn flexible(&self) -> bool {
        self.model == JointModel::Flexible
    }

    /// Dimension of the state.
    pub fn dim(&self) -> usize {
        (if self.flexible() { 4 } else { 2 })
            + usize::from(matches!(self.controller, Controller::Pid(_)))
    }

    /// Unsaturated controller output and the saturation level, and `ddq`.
    fn control(&self, x: &[f64]) -> (f64, f64, f64) {
        let (q, dq) = (x[0], x[1]);
        let e = self.reference - q;
        let de = -dq;
        match &self.controller {
            Controller::None => (self.tau_const, f64::INFINITY, 0.0),
            Controller::Pid(p) => {
                let i = x[if self.flexible() { 4 } else { 2 }];
                (p.kp * e + p.ki * i + p.kd * de, p.tau_max, 0.0)
            }
            Controller::Vsc(p) => match p.order {
                SurfaceOrder::First => (p.k * (de + p.c * e), p.tau_max, 0.0),
                SurfaceOrder::Second => {
                    let s0 = 2.0 * p.xi * p.omega_n * de + p.omega_n * p.omega_n * e;
                    if self.flexible() {
                        let ddq = self.km * x[2] / self.link;
                        (p.k * (s0 - ddq), p.tau_max, ddq)
                    } else {
                        let j = self.link + self.motor;
                        (p.k * s0 / (1.0 + p.k / j), p.tau_max, 0.0)
                    }
                }
            },
        }
    }

    /// The torque at state `x`.
    pub fn torque(&self, x: &[f64]) -> f64 {
        let (u, lim, _) = self.control(x);
        sat(u, lim)
    }

    fn rhs_slice(&self, x: &[f64], dx: &mut [f64]) {
        let tau = self.torque(x);
        if self.flexible() {
            let spring = self.km * x[2];
            let ddq = spring / self.link;
            let ddqm = (tau - self.bm * x[3] - spring) / self.motor;
            dx[0] = x[1];
            dx[1] = ddq;
            dx[2] = x[3] - x[1];
            dx[3] = ddqm;
        } else {
            dx[0] = x[1];
            dx[1] = tau / (self.link + self.motor);
        }
        if let Controller::Pid(_) = self.controller {
            let k = if self.flexible() { 4 } else { 2 };
            dx[k] = self.reference - x[0];
        }
    }
}

/// [`ContinuousJoint`] as an [`OdeSystem`] of fixed size `N` (its [`dim`]
/// (ContinuousJoint::dim) must be `N`).
#[derive(Clone, Debug)]
pub struct JointOde<const N: usize>(pub ContinuousJoint);

impl<const N: usize> OdeSystem<N> for JointOde<N> {
    fn rhs(&self, _t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        self.0.rhs_slice(x, dx);
    }

    fn n_events(&self) -> usize {
        2
    }

    fn events(&self, _t: f64, x: &[f64; N], g: &mut [f64; MAX_EVENTS]) {
        let (u, lim, _) = self.0.control(x);
        let lim = if lim.is_finite() { lim } else { f64::MAX };
        g[0] = u - lim;
        g[1] = u + lim;
    }

    fn direction(&self, _k: usize) -> Direction {
        Direction::Either
    }
}
