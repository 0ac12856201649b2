//! The coupled 2R arm with a phenomenon per joint (MODEL.md sec. 1-2).
//!
//! # Equations
//!
//! Coordinates: link angles `q = (q1, q2)` (`q2` relative to link 1) and, for a joint
//! whose motor is a separate body (backlash, flexible), the motor angle `qm_i`. With
//! `L(q)` the links' inertia matrix (MODEL.md's symmetric `H` without the `J` terms),
//! the link inertia used here is
//!
//! ```text
//! M(q) = L(q) + diag(J_i for each rigid or friction joint),   J_i = J_im + J_ig
//! M(q) q'' + c(q, q') + g(q) = u
//! ```
//!
//! where the joint torque `u_i` is
//!
//! * rigid: `tau_i`;
//! * friction: `tau_i - (K_i sgn(q_i') + B_i q_i')` while sliding; while stuck,
//!   `q_i' = q_i'' = 0` exactly and the friction torque is the constraint torque of the
//!   constrained dynamics (the other joint keeps moving), the joint sticks while that
//!   torque stays within `Fs_i`;
//! * backlash: 0 in free play (`|qm_i - q_i| < h_i/2`, motor `J_i qm_i'' = tau_i`); in
//!   contact the two sides move together (`J_i` joins `M_ii`) and the contact torque
//!   `lambda_i = tau_i - J_i q_i''` passes to the link;
//! * flexible: `Km_i (qm_i - q_i)`, with `J_i qm_i'' + Bm_i qm_i' + Km_i (qm_i - q_i) = tau_i`.
//!
//! `decoupled = true` drops `c` and `g` and keeps the constant part of the diagonal of
//! `M`: link inertias `(m1+m2) r1^2 + m2 r2^2` and `m2 r2^2` (plus `J_i` for rigid and
//! friction joints), as the describing-function analysis assumes.
//!
//! # Hybrid modes and events
//!
//! Each joint has a [`JointMode`]. Mode changes happen at events located by the
//! integrator on its dense output (see [`crate::ode`]): a sliding joint reaching zero
//! velocity (then it sticks or reverses), a stuck joint's holding torque reaching `Fs`
//! (breakaway), the motor reaching a side of the play (impact), a contact torque
//! reaching zero (separation). At every event and at the start of every
//! [`Robot::advance`] (new torques) the modes are made consistent with the state and the
//! torques.
//!
//! **Impacts** (generalised eq. 4): an impulse `p` on motor `i` and on link coordinate
//! `i`, velocity jumps `-p / J_i` and `A^-1 e_i p` (`A` = `M` plus the motor inertia of a
//! joint in contact), with `p` such that the relative velocity reverses by the factor
//! `eps_i`. For the decoupled joint this is exactly eq. (4a, 4b). A stuck friction joint
//! does not resist an impulse (friction torque is bounded).
//!
//! **Accumulation**: after an impact, if the pushing torque drives the motor back into
//! the wall with relative acceleration `a > 0`, the rebound of speed `v` returns after
//! `2 v / a`. When that return time is below [`ACCUMULATION_TIME`] (a thousandth of a
//! 1 ms communication step) and the contact torque has the pushing sign, the impact
//! sequence is taken as accumulated: a last inelastic impulse and contact mode. The
//! contact ends when its torque changes sign. With `h = 0` the joint is in permanent
//! contact (the side changes without an impact when the torque reverses).
//!
//! # Energy
//!
//! `energy = 1/2 q'^T M q' + sum over separate motors 1/2 J_i qm_i'^2
//! + sum over flexible joints 1/2 Km_i (qm_i - q_i)^2 + V(q)`, with the gravity potential
//! `V = g ((m1+m2) r1 sin q1 + m2 r2 sin(q1+q2))`, zero at `q = 0` (`V = 0` for the
//! decoupled plant, which has no gravity). Without input power it never increases;
//! frictionless rigid joints and elastic backlash (`eps = 1`) conserve it.

mod params;

pub use params::{JointModel, JointParams, ParamError, RobotParams, SolverParams};

use crate::ode::{Dopri5, MAX_EVENTS, OdeSystem, Stats, StopReason};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Return time of a rebound below which a backlash impact sequence counts as
/// accumulated and the joint switches to contact mode [s].
pub const ACCUMULATION_TIME: f64 = 1e-6;

/// The hybrid mode of one joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointMode {
    /// Rigid joint (no modes).
    Rigid,
    /// Friction joint sliding with positive velocity.
    SlidingPos,
    /// Friction joint sliding with negative velocity.
    SlidingNeg,
    /// Friction joint at rest, held by static friction.
    Stuck,
    /// Backlash joint in free play: no torque passes.
    Free,
    /// Backlash joint in contact at `qm - q = +h/2` (the motor pushes the link forward).
    ContactPos,
    /// Backlash joint in contact at `qm - q = -h/2`.
    ContactNeg,
    /// Flexible joint (no modes).
    Flexible,
}

impl JointMode {
    fn contact_side(self) -> Option<f64> {
        match self {
            JointMode::ContactPos => Some(1.0),
            JointMode::ContactNeg => Some(-1.0),
            _ => None,
        }
    }

    fn contact(side: f64) -> Self {
        if side > 0.0 { JointMode::ContactPos } else { JointMode::ContactNeg }
    }

    fn sliding(sign: f64) -> Self {
        if sign > 0.0 { JointMode::SlidingPos } else { JointMode::SlidingNeg }
    }

    /// Whether the motor state is integrated separately (free play, flexible).
    fn separate(self) -> bool {
        matches!(self, JointMode::Free | JointMode::Flexible)
    }
}

/// What happened at a joint event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointEventKind {
    /// Backlash impact (counted in `impacts`).
    Impact,
    /// Backlash contact mode entered (accumulated impacts or a push from rest).
    ContactStart,
    /// Backlash contact ended (contact torque changed sign).
    ContactEnd,
    /// A sliding friction joint reached zero velocity.
    Stop,
    /// A stuck friction joint broke away (holding torque above `Fs`).
    Breakaway,
}

/// The most recent joint event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointEvent {
    /// Time of the event [s].
    pub t: f64,
    /// Joint index (0 or 1).
    pub joint: usize,
    /// What happened.
    pub kind: JointEventKind,
}

/// Outputs of the arm at one time (INTERFACE.md's Robot2R outputs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Link angles [rad] (`q1`, `q2`).
    pub q: [f64; 2],
    /// Link velocities [rad/s] (`dq1`, `dq2`).
    pub dq: [f64; 2],
    /// Link accelerations [rad/s^2] (`ddq1`, `ddq2`) for the given torques (direct
    /// feedthrough); the constrained ones in stick and contact modes.
    pub ddq: [f64; 2],
    /// Motor angles [rad] (`qm1`, `qm2`); equal to `q` for rigid and friction joints.
    pub qm: [f64; 2],
    /// Motor velocities [rad/s] (`dqm1`, `dqm2`).
    pub dqm: [f64; 2],
    /// Kinetic + spring + gravity potential energy [J] (see the module docs).
    pub energy: f64,
    /// Backlash impacts so far (`impacts1`, `impacts2`).
    pub impacts: [i32; 2],
}

/// Why [`Robot::advance`] could not reach its end time. In every case the robot is left
/// at a consistent, finite state at the time reached ([`Robot::time`]), from which it can
/// be advanced again.
#[derive(Clone, Debug, PartialEq)]
pub enum AdvanceError {
    /// The internal step budget (`max_steps`) ran out at `t_reached`.
    Budget {
        /// Time reached [s].
        t_reached: f64,
        /// The budget that was used up.
        steps: u32,
    },
    /// The step size fell below the floating-point floor at `t`: the tolerance cannot be
    /// met.
    StepTooSmall {
        /// Time reached [s].
        t: f64,
    },
    /// A torque or the end time is not finite, or the state would become non-finite
    /// after `t`.
    NonFinite {
        /// Time reached [s].
        t: f64,
    },
}

impl fmt::Display for AdvanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AdvanceError::Budget { t_reached, steps } => write!(
                f,
                "the internal step budget of {steps} steps ran out at t = {t_reached} s"
            ),
            AdvanceError::StepTooSmall { t } => write!(
                f,
                "the internal step size became too small to meet the tolerance at t = {t} s"
            ),
            AdvanceError::NonFinite { t } => write!(
                f,
                "a non-finite torque, end time or state was met at t = {t} s"
            ),
        }
    }
}

impl std::error::Error for AdvanceError {}

/// Per-joint constants.
#[derive(Clone, Copy, Debug)]
struct JointConsts {
    model: JointModel,
    kc: f64,
    bv: f64,
    fs: f64,
    half_h: f64,
    eps: f64,
    km: f64,
    bm: f64,
    /// Motor side inertia `J_im + J_ig`.
    jm: f64,
}

/// Constants derived from the parameters.
#[derive(Clone, Copy, Debug)]
struct Consts {
    /// `(m1+m2) r1^2 + m2 r2^2`.
    a1: f64,
    /// `m2 r1 r2` (0 when decoupled).
    a2: f64,
    /// `m2 r2^2`.
    a3: f64,
    /// Motor inertia locked to the link diagonal (rigid, friction), else 0.
    lock: [f64; 2],
    /// `g (m1+m2) r1` (0 when decoupled).
    gc1: f64,
    /// `g m2 r2` (0 when decoupled).
    gc2: f64,
    j: [JointConsts; 2],
}

impl Consts {
    fn new(p: &RobotParams) -> Self {
        let jm = [p.j1m + p.j1g, p.j2m + p.j2g];
        let j = [0, 1].map(|i| {
            let jp = &p.joints[i];
            JointConsts {
                model: jp.model,
                kc: jp.kc,
                bv: jp.bv,
                fs: jp.fs,
                half_h: 0.5 * jp.h,
                eps: jp.eps,
                km: jp.km,
                bm: jp.bm,
                jm: jm[i],
            }
        });
        let lock = [0, 1].map(|i| if j[i].model.has_separate_motor() { 0.0 } else { jm[i] });
        let coupled = if p.decoupled { 0.0 } else { 1.0 };
        Consts {
            a1: (p.m1 + p.m2) * p.r1 * p.r1 + p.m2 * p.r2 * p.r2,
            a2: coupled * p.m2 * p.r1 * p.r2,
            a3: p.m2 * p.r2 * p.r2,
            lock,
            gc1: coupled * p.g * (p.m1 + p.m2) * p.r1,
            gc2: coupled * p.g * p.m2 * p.r2,
            j,
        }
    }

    /// `M(q)` as `[M11, M12, M22]` and `c + g`.
    #[inline]
    fn mass_bias(&self, q: [f64; 2], dq: [f64; 2]) -> ([f64; 3], [f64; 2]) {
        let (s2, c2) = if self.a2 != 0.0 { q[1].sin_cos() } else { (0.0, 0.0) };
        let m = [
            self.a1 + 2.0 * self.a2 * c2 + self.lock[0],
            self.a3 + self.a2 * c2,
            self.a3 + self.lock[1],
        ];
        let mut bias = [
            -self.a2 * s2 * (dq[1] * dq[1] + 2.0 * dq[0] * dq[1]),
            self.a2 * s2 * dq[0] * dq[0],
        ];
        if self.gc1 != 0.0 || self.gc2 != 0.0 {
            let c1 = q[0].cos();
            let c12 = (q[0] + q[1]).cos();
            bias[0] += self.gc1 * c1 + self.gc2 * c12;
            bias[1] += self.gc2 * c12;
        }
        (m, bias)
    }

    #[inline]
    fn mass(&self, q2: f64) -> [f64; 3] {
        let c2 = if self.a2 != 0.0 { q2.cos() } else { 0.0 };
        [
            self.a1 + 2.0 * self.a2 * c2 + self.lock[0],
            self.a3 + self.a2 * c2,
            self.a3 + self.lock[1],
        ]
    }

    fn potential(&self, q: [f64; 2]) -> f64 {
        if self.gc1 == 0.0 && self.gc2 == 0.0 {
            0.0
        } else {
            self.gc1 * q[0].sin() + self.gc2 * (q[0] + q[1]).sin()
        }
    }
}

/// Accelerations and constraint torques at one state.
#[derive(Clone, Copy, Debug, Default)]
struct Dyn {
    ddq: [f64; 2],
    /// Motor accelerations (equal to `ddq` for locked motors).
    ddqm: [f64; 2],
    /// Stuck friction joint: the friction torque needed to hold it. Backlash contact:
    /// the contact torque passed to the link. Otherwise 0.
    hold: [f64; 2],
}

// State layout: [q1, q2, dq1, dq2, d1, d2, w1, w2], d = qm - q, w = qm'.
const IQ: usize = 0;
const IDQ: usize = 2;
const ID: usize = 4;
const IW: usize = 6;

#[inline]
fn dynamics(c: &Consts, modes: &[JointMode; 2], x: &[f64; 8], tau: [f64; 2]) -> Dyn {
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let (mut a, bias) = c.mass_bias(q, dq);
    let mut b = [-bias[0], -bias[1]];
    for i in 0..2 {
        let jc = &c.j[i];
        b[i] += match modes[i] {
            JointMode::Rigid | JointMode::Stuck => tau[i],
            JointMode::SlidingPos => tau[i] - (jc.kc + jc.bv * dq[i]),
            JointMode::SlidingNeg => tau[i] - (-jc.kc + jc.bv * dq[i]),
            JointMode::Free => 0.0,
            JointMode::ContactPos | JointMode::ContactNeg => {
                a[2 * i] += jc.jm;
                tau[i]
            }
            JointMode::Flexible => jc.km * x[ID + i],
        };
    }
    let mut ddq = [0.0; 2];
    let mut hold = [0.0; 2];
    match (modes[0] == JointMode::Stuck, modes[1] == JointMode::Stuck) {
        (false, false) => {
            let det = a[0] * a[2] - a[1] * a[1];
            ddq[0] = (a[2] * b[0] - a[1] * b[1]) / det;
            ddq[1] = (a[0] * b[1] - a[1] * b[0]) / det;
        }
        (true, false) => {
            ddq[1] = b[1] / a[2];
            hold[0] = b[0] - a[1] * ddq[1];
        }
        (false, true) => {
            ddq[0] = b[0] / a[0];
            hold[1] = b[1] - a[1] * ddq[0];
        }
        (true, true) => hold = b,
    }
    let mut ddqm = ddq;
    for i in 0..2 {
        let jc = &c.j[i];
        match modes[i] {
            JointMode::Free => ddqm[i] = tau[i] / jc.jm,
            JointMode::Flexible => {
                ddqm[i] = (tau[i] - jc.bm * x[IW + i] - jc.km * x[ID + i]) / jc.jm;
            }
            JointMode::ContactPos | JointMode::ContactNeg => hold[i] = tau[i] - jc.jm * ddq[i],
            _ => {}
        }
    }
    Dyn { ddq, ddqm, hold }
}

/// The ODE seen by the integrator for fixed modes and torques.
struct Sys<'a> {
    c: &'a Consts,
    modes: [JointMode; 2],
    tau: [f64; 2],
    nev: usize,
    norm_dim: usize,
    dyn_events: bool,
}

impl<'a> Sys<'a> {
    fn new(c: &'a Consts, modes: [JointMode; 2], tau: [f64; 2]) -> Self {
        let has_events = modes
            .iter()
            .any(|m| !matches!(m, JointMode::Rigid | JointMode::Flexible));
        let dyn_events = modes.iter().any(|m| {
            matches!(m, JointMode::Stuck | JointMode::ContactPos | JointMode::ContactNeg)
        });
        let norm_dim = 4 + 2 * modes.iter().filter(|m| m.separate()).count();
        Sys {
            c,
            modes,
            tau,
            nev: if has_events { 4 } else { 0 },
            norm_dim,
            dyn_events,
        }
    }
}

impl OdeSystem<8> for Sys<'_> {
    #[inline]
    fn rhs(&self, _t: f64, x: &[f64; 8], dx: &mut [f64; 8]) {
        let d = dynamics(self.c, &self.modes, x, self.tau);
        dx[IQ] = x[IDQ];
        dx[IQ + 1] = x[IDQ + 1];
        dx[IDQ] = d.ddq[0];
        dx[IDQ + 1] = d.ddq[1];
        for i in 0..2 {
            if self.modes[i].separate() {
                dx[ID + i] = x[IW + i] - x[IDQ + i];
                dx[IW + i] = d.ddqm[i];
            } else {
                // Locked motor: its state is slaved to the link (set at mode changes).
                dx[ID + i] = 0.0;
                dx[IW + i] = 0.0;
            }
        }
    }

    fn n_events(&self) -> usize {
        self.nev
    }

    fn events(&self, _t: f64, x: &[f64; 8], g: &mut [f64; MAX_EVENTS]) {
        let d = if self.dyn_events {
            dynamics(self.c, &self.modes, x, self.tau)
        } else {
            Dyn::default()
        };
        for i in 0..2 {
            let jc = &self.c.j[i];
            let (g0, g1) = match self.modes[i] {
                JointMode::SlidingPos => (x[IDQ + i], 1.0),
                JointMode::SlidingNeg => (-x[IDQ + i], 1.0),
                JointMode::Stuck => (jc.fs - d.hold[i].abs(), 1.0),
                JointMode::Free => (jc.half_h - x[ID + i], jc.half_h + x[ID + i]),
                JointMode::ContactPos => (d.hold[i], 1.0),
                JointMode::ContactNeg => (-d.hold[i], 1.0),
                JointMode::Rigid | JointMode::Flexible => (1.0, 1.0),
            };
            g[2 * i] = g0;
            g[2 * i + 1] = g1;
        }
    }

    fn norm_dim(&self) -> usize {
        self.norm_dim
    }
}

/// The hybrid state: continuous state, modes, counters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Hybrid {
    /// `[q1, q2, dq1, dq2, qm1 - q1, qm2 - q2, dqm1, dqm2]`; for locked motors the last
    /// four are slaved to the link (offset 0 or `±h/2`, velocity `dq`).
    x: [f64; 8],
    modes: [JointMode; 2],
    impacts: [u32; 2],
    last_event: Option<JointEvent>,
    /// Step cap requested by the last handler (consumed by `advance`).
    cap: Option<f64>,
}

impl Hybrid {
    fn record(&mut self, t: f64, joint: usize, kind: JointEventKind) {
        self.last_event = Some(JointEvent { t, joint, kind });
    }

    fn set_cap(&mut self, h: f64) {
        if h.is_finite() && h > 0.0 {
            self.cap = Some(self.cap.map_or(h, |c| c.min(h)));
        }
    }

    /// Makes the modes consistent with the state and the torques; returns whether
    /// anything (modes or state) changed.
    fn settle(&mut self, c: &Consts, tau: [f64; 2], t: f64) -> bool {
        let mut any = false;
        for _ in 0..8 {
            let mut changed = false;
            for i in 0..2 {
                match self.modes[i] {
                    JointMode::Stuck => {
                        let d = dynamics(c, &self.modes, &self.x, tau);
                        let f = d.hold[i];
                        if f.abs() > c.j[i].fs {
                            self.modes[i] = JointMode::sliding(f);
                            self.record(t, i, JointEventKind::Breakaway);
                            changed = true;
                        }
                    }
                    JointMode::SlidingPos if self.x[IDQ + i] < 0.0 => {
                        self.modes[i] = JointMode::SlidingNeg;
                        changed = true;
                    }
                    JointMode::SlidingNeg if self.x[IDQ + i] > 0.0 => {
                        self.modes[i] = JointMode::SlidingPos;
                        changed = true;
                    }
                    JointMode::Free => {
                        let hh = c.j[i].half_h;
                        for s in [1.0, -1.0] {
                            if s * self.x[ID + i] >= hh {
                                changed |= self.handle_wall(c, i, s, tau, t);
                                if self.modes[i] != JointMode::Free {
                                    break;
                                }
                            }
                        }
                    }
                    JointMode::ContactPos | JointMode::ContactNeg => {
                        let s = self.modes[i].contact_side().unwrap_or(1.0);
                        let d = dynamics(c, &self.modes, &self.x, tau);
                        if s * d.hold[i] < 0.0 {
                            self.release(i, t);
                            changed = true;
                        }
                    }
                    _ => {}
                }
            }
            if !changed {
                break;
            }
            any = true;
        }
        any
    }

    fn release(&mut self, i: usize, t: f64) {
        self.modes[i] = JointMode::Free;
        self.x[IW + i] = self.x[IDQ + i];
        self.record(t, i, JointEventKind::ContactEnd);
    }

    /// Applies the reset of event `index` located at time `t`.
    fn handle_event(&mut self, c: &Consts, index: usize, tau: [f64; 2], t: f64) {
        let i = (index / 2).min(1);
        match self.modes[i] {
            JointMode::SlidingPos | JointMode::SlidingNeg => {
                self.x[IDQ + i] = 0.0;
                self.modes[i] = JointMode::Stuck;
                self.record(t, i, JointEventKind::Stop);
            }
            JointMode::Stuck => {
                let f = dynamics(c, &self.modes, &self.x, tau).hold[i];
                // Only if the (re-stepped) state confirms it; otherwise the next step
                // locates the crossing again a little later.
                if f.abs() > c.j[i].fs {
                    self.modes[i] = JointMode::sliding(f);
                    self.record(t, i, JointEventKind::Breakaway);
                }
            }
            JointMode::Free => {
                let s = if index % 2 == 0 { 1.0 } else { -1.0 };
                self.handle_wall(c, i, s, tau, t);
            }
            JointMode::ContactPos | JointMode::ContactNeg => {
                let s = self.modes[i].contact_side().unwrap_or(1.0);
                let lam = dynamics(c, &self.modes, &self.x, tau).hold[i];
                if s * lam < 0.0 {
                    self.release(i, t);
                }
            }
            JointMode::Rigid | JointMode::Flexible => {}
        }
    }

    /// Backlash joint `i` (free play) at its wall `s` (`qm - q = s h/2`): projects the
    /// gap, applies an impact if the sides approach, then decides between free play and
    /// contact. Returns whether the state or the mode changed.
    fn handle_wall(&mut self, c: &Consts, i: usize, s: f64, tau: [f64; 2], t: f64) -> bool {
        let jc = c.j[i];
        let mut changed = false;
        let target = s * jc.half_h;
        if self.x[ID + i] != target {
            self.x[ID + i] = target;
            changed = true;
        }
        let approach = s * (self.x[IW + i] - self.x[IDQ + i]);
        if approach > 0.0 {
            self.apply_impulse(c, i, jc.eps, t);
            self.impacts[i] = self.impacts[i].saturating_add(1);
            self.record(t, i, JointEventKind::Impact);
            changed = true;
        }
        // Rebound speed versus what the pushing torque restores.
        let v_sep = -s * (self.x[IW + i] - self.x[IDQ + i]);
        let saved = self.modes[i];
        self.modes[i] = JointMode::Free;
        let df = dynamics(c, &self.modes, &self.x, tau);
        let a_push = s * (df.ddqm[i] - df.ddq[i]);
        self.modes[i] = JointMode::contact(s);
        let lam = s * dynamics(c, &self.modes, &self.x, tau).hold[i];
        self.modes[i] = saved;
        if lam > 0.0 && a_push > 0.0 && v_sep <= 0.5 * a_push * ACCUMULATION_TIME {
            if self.x[IW + i] != self.x[IDQ + i] {
                self.apply_impulse(c, i, 0.0, t);
            }
            self.x[IW + i] = self.x[IDQ + i];
            self.modes[i] = JointMode::contact(s);
            self.record(t, i, JointEventKind::ContactStart);
            changed = true;
        } else if a_push > 0.0 && v_sep > 0.0 {
            // The bounce returns after 2 v / a: the next step must not jump over it.
            self.set_cap(v_sep / a_push);
        }
        changed
    }

    /// Impulse at backlash joint `i` reversing the relative velocity by `eps`.
    fn apply_impulse(&mut self, c: &Consts, i: usize, eps: f64, t: f64) {
        let j = 1 - i;
        let m = c.mass(self.x[IQ + 1]);
        let v_rel = self.x[IW + i] - self.x[IDQ + i];
        let jm_i = c.j[i].jm;
        let jm_j = c.j[j].jm;
        let mut lock_j = self.modes[j].contact_side().is_some();
        let (mut dqi, mut dqj) = (0.0, 0.0);
        for _ in 0..2 {
            let mut a = m;
            if lock_j {
                a[2 * j] += jm_j;
            }
            let det = a[0] * a[2] - a[1] * a[1];
            let inv_ii = a[2 * j] / det;
            let inv_ji = -a[1] / det;
            let w = 1.0 / jm_i + inv_ii;
            let p = (1.0 + eps) * v_rel / w;
            dqi = inv_ii * p;
            dqj = inv_ji * p;
            if lock_j {
                let sj = self.modes[j].contact_side().unwrap_or(1.0);
                // The contact at j passes the impulse -jm_j dqj to its link; it cannot
                // pull: then joint j separates and takes no part.
                if sj * (-jm_j * dqj) < 0.0 {
                    lock_j = false;
                    continue;
                }
            }
            break;
        }
        self.x[IDQ + i] += dqi;
        self.x[IDQ + j] += dqj;
        // Motor: -p / jm_i; written as Newton's law exactly (momentum holds to rounding).
        self.x[IW + i] = self.x[IDQ + i] - eps * v_rel;
        if self.modes[j].contact_side().is_some() {
            if lock_j {
                self.x[IW + j] = self.x[IDQ + j];
            } else {
                self.modes[j] = JointMode::Free;
                self.record(t, j, JointEventKind::ContactEnd);
            }
        }
        // A friction joint hit by the impulse follows its new velocity.
        let v = self.x[IDQ + j];
        match self.modes[j] {
            JointMode::Stuck if v != 0.0 => self.modes[j] = JointMode::sliding(v),
            JointMode::SlidingPos | JointMode::SlidingNeg => {
                if v == 0.0 {
                    self.modes[j] = JointMode::Stuck;
                } else {
                    self.modes[j] = JointMode::sliding(v);
                }
            }
            _ => {}
        }
    }
}

/// The Robot2R model: parameters, time, continuous and hybrid state, solver memory.
///
/// Deterministic: a clone (or a serde round trip) advanced with the same calls gives
/// bit-identical outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Robot {
    params: RobotParams,
    t: f64,
    hy: Hybrid,
    solver: Dopri5<8>,
    /// Torques of the last `advance` (the FSAL derivative belongs to them).
    last_tau: Option<[f64; 2]>,
}

impl Robot {
    /// Validates `params` and builds the arm at `t = 0` with `q = q0`, `q' = dq0`, the
    /// motor side aligned (`qm = q`, `qm' = q'`; for backlash the motor sits at the centre
    /// of the play, for flexible joints the spring is relaxed). A friction joint starting
    /// at rest starts stuck; whether it breaks away is decided with the first torques.
    pub fn new(params: RobotParams) -> Result<Robot, ParamError> {
        Self::new_at(params, 0.0)
    }

    /// As [`new`](Self::new), starting at time `start_time` (FMI `startTime`).
    pub fn new_at(params: RobotParams, start_time: f64) -> Result<Robot, ParamError> {
        params.validate()?;
        if !start_time.is_finite() {
            return Err(ParamError {
                name: "startTime",
                message: format!("startTime = {start_time} is not finite"),
            });
        }
        let [q1, q2] = params.q0;
        let [v1, v2] = params.dq0;
        let modes = [0, 1].map(|i| match params.joints[i].model {
            JointModel::Rigid => JointMode::Rigid,
            JointModel::Friction => {
                let v = params.dq0[i];
                if v > 0.0 {
                    JointMode::SlidingPos
                } else if v < 0.0 {
                    JointMode::SlidingNeg
                } else {
                    JointMode::Stuck
                }
            }
            JointModel::Backlash => JointMode::Free,
            JointModel::Flexible => JointMode::Flexible,
        });
        let s = &params.solver;
        let mut solver = Dopri5::new(s.rtol, s.atol, s.h_max);
        solver.max_steps = s.max_steps;
        Ok(Robot {
            hy: Hybrid {
                x: [q1, q2, v1, v2, 0.0, 0.0, v1, v2],
                modes,
                impacts: [0; 2],
                last_event: None,
                cap: None,
            },
            params,
            t: start_time,
            solver,
            last_tau: None,
        })
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The parameters the robot was built with.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Current hybrid mode of each joint.
    pub fn modes(&self) -> [JointMode; 2] {
        self.hy.modes
    }

    /// The most recent joint event (impact, contact change, stop, breakaway), if any.
    pub fn last_event(&self) -> Option<JointEvent> {
        self.hy.last_event
    }

    /// The integrator's work counters since construction.
    pub fn solver_stats(&self) -> Stats {
        self.solver.stats()
    }

    /// Integrates from [`time`](Self::time) to `t_end` with the torques `tau` held
    /// constant (zero-order hold). `t_end <= time()` does nothing.
    ///
    /// At most `max_steps` internal steps (trial steps and located events) are taken. On
    /// error the robot is left at a consistent state at the time reached (for
    /// `fmi2Discard` / `lastSuccessfulTime`), never with NaN.
    pub fn advance(&mut self, t_end: f64, tau: [f64; 2]) -> Result<(), AdvanceError> {
        if !t_end.is_finite() || !tau.iter().all(|v| v.is_finite()) {
            return Err(AdvanceError::NonFinite { t: self.t });
        }
        if t_end <= self.t {
            return Ok(());
        }
        let c = Consts::new(&self.params);
        if self.last_tau != Some(tau) {
            self.solver.invalidate();
            self.last_tau = Some(tau);
        }
        let max_steps = self.params.solver.max_steps;
        let mut budget = max_steps;
        if self.hy.settle(&c, tau, self.t) {
            self.solver.invalidate();
        }
        if let Some(cap) = self.hy.cap.take() {
            self.solver.limit_next_step(cap);
        }
        loop {
            let sys = Sys::new(&c, self.hy.modes, tau);
            let stop = self
                .solver
                .integrate(&sys, &mut self.t, &mut self.hy.x, t_end, &mut budget);
            match stop {
                StopReason::Reached => return Ok(()),
                StopReason::Event { index, .. } => {
                    self.hy.handle_event(&c, index, tau, self.t);
                    self.hy.settle(&c, tau, self.t);
                    self.solver.invalidate();
                    if let Some(cap) = self.hy.cap.take() {
                        self.solver.limit_next_step(cap);
                    }
                    if budget == 0 {
                        return Err(AdvanceError::Budget {
                            t_reached: self.t,
                            steps: max_steps,
                        });
                    }
                    budget -= 1;
                }
                StopReason::Budget => {
                    return Err(AdvanceError::Budget {
                        t_reached: self.t,
                        steps: max_steps,
                    });
                }
                StopReason::StepTooSmall { .. } => {
                    return Err(AdvanceError::StepTooSmall { t: self.t });
                }
                StopReason::NonFinite => return Err(AdvanceError::NonFinite { t: self.t }),
            }
        }
    }

    /// Outputs at the current time for the torques `tau`. `ddq` depends directly on `tau`
    /// (direct feedthrough): the modes are first made consistent with these torques
    /// (a stuck joint that `tau` would break away reports its sliding acceleration), as
    /// the next [`advance`](Self::advance) with the same torques will do. Non-finite
    /// torques give non-finite accelerations and leave the rest valid.
    pub fn outputs(&self, tau: [f64; 2]) -> Outputs {
        let c = Consts::new(&self.params);
        let mut hy = self.hy.clone();
        if tau.iter().all(|v| v.is_finite()) {
            hy.settle(&c, tau, self.t);
        }
        let d = dynamics(&c, &hy.modes, &hy.x, tau);
        let x = &hy.x;
        let q = [x[IQ], x[IQ + 1]];
        let dq = [x[IDQ], x[IDQ + 1]];
        let mut qm = q;
        let mut dqm = dq;
        for i in 0..2 {
            if c.j[i].model.has_separate_motor() {
                qm[i] = q[i] + x[ID + i];
                if hy.modes[i].separate() {
                    dqm[i] = x[IW + i];
                }
            }
        }
        Outputs {
            q,
            dq,
            ddq: d.ddq,
            qm,
            dqm,
            energy: energy(&c, &hy),
            impacts: hy.impacts.map(|n| i32::try_from(n).unwrap_or(i32::MAX)),
        }
    }
}

fn energy(c: &Consts, hy: &Hybrid) -> f64 {
    let x = &hy.x;
    let dq = [x[IDQ], x[IDQ + 1]];
    let m = c.mass(x[IQ + 1]);
    let mut e = 0.5 * (m[0] * dq[0] * dq[0] + 2.0 * m[1] * dq[0] * dq[1] + m[2] * dq[1] * dq[1]);
    for i in 0..2 {
        let jc = &c.j[i];
        if jc.model.has_separate_motor() {
            let w = if hy.modes[i].separate() { x[IW + i] } else { dq[i] };
            e += 0.5 * jc.jm * w * w;
        }
        if jc.model == JointModel::Flexible {
            e += 0.5 * jc.km * x[ID + i] * x[ID + i];
        }
    }
    e + c.potential([x[IQ], x[IQ + 1]])
}
