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
//! **Impacts** (generalised eq. 4): the impulse `p` of backlash joint `i` acts on motor
//! `i` and on link coordinate `i`, velocity jumps `-p / J_i` and `M^-1 e_i p`, with `p`
//! such that the relative velocity reverses by the factor `eps_i`. For the decoupled
//! joint this is exactly eq. (4a, 4b). When both backlash joints are at a side of their
//! play at once (one in contact while the other hits, or both hitting), the two impulses
//! are solved together as a 2x2 linear complementarity problem on the Delassus matrix
//! `W = diag(1/J) + S M^-1 S`: Newton's law at the approaching sides, and a contact may
//! open but never pulls. A stuck friction joint does not resist an impulse (its friction
//! torque is bounded) and starts sliding.
//!
//! **Accumulation**: after an impact, if the pushing torque drives the motor back into
//! the wall with relative acceleration `a > 0`, the rebound of speed `v` returns after
//! `2 v / a`. When that return time is below [`ACCUMULATION_TIME`] (a thousandth of a
//! 1 ms communication step) and the contact torque has the pushing sign, the impact
//! sequence is taken as accumulated: a last inelastic impulse and contact mode. Which
//! contacts close is the solution of the complementarity problem on the contact torques
//! (closed contacts push, open sides do not close). A contact ends when its torque
//! changes sign. With `h = 0` the joint is in permanent
//! contact (the side changes without an impact when the torque reverses).
//!
//! # Energy
//!
//! `energy = 1/2 q'^T M q' + sum over separate motors 1/2 J_i qm_i'^2
//! + sum over flexible joints 1/2 Km_i (qm_i - q_i)^2 + V(q)`, with the gravity potential
//! `V = g ((m1+m2) r1 sin q1 + m2 r2 sin(q1+q2))`, zero at `q = 0` (`V = 0` for the
//! decoupled plant, which has no gravity). Without input power it never increases;
//! frictionless rigid joints and elastic backlash (`eps = 1`) conserve it.

// Joint loops index several per-joint arrays (state slots, modes, constants) at once.
#![allow(clippy::needless_range_loop)]

mod params;

pub use params::{JointModel, JointParams, ParamError, RobotParams, SolverParams};

use crate::memo::LastCall;
use crate::ode::{Dopri5, MAX_EVENTS, OdeSystem, Stats, StopReason};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Return time of a rebound below which a backlash impact sequence counts as
/// accumulated and the joint switches to contact mode (s).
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
        if side > 0.0 {
            JointMode::ContactPos
        } else {
            JointMode::ContactNeg
        }
    }

    fn sliding(sign: f64) -> Self {
        if sign > 0.0 {
            JointMode::SlidingPos
        } else {
            JointMode::SlidingNeg
        }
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
    /// Time of the event (s).
    pub t: f64,
    /// Joint index (0 or 1).
    pub joint: usize,
    /// What happened.
    pub kind: JointEventKind,
}

/// Outputs of the arm at one time (INTERFACE.md's Robot2R outputs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Link angles (rad) (`q1`, `q2`).
    pub q: [f64; 2],
    /// Link velocities (rad/s) (`dq1`, `dq2`).
    pub dq: [f64; 2],
    /// Link accelerations (rad/s^2) (`ddq1`, `ddq2`) for the given torques (direct
    /// feedthrough); the constrained ones in stick and contact modes.
    pub ddq: [f64; 2],
    /// Motor angles (rad) (`qm1`, `qm2`); equal to `q` for rigid and friction joints.
    pub qm: [f64; 2],
    /// Motor velocities (rad/s) (`dqm1`, `dqm2`).
    pub dqm: [f64; 2],
    /// Kinetic + spring + gravity potential energy (J) (see the module docs).
    pub energy: f64,
    /// Backlash impacts so far (`impacts1`, `impacts2`).
    pub impacts: [i32; 2],
}

impl Outputs {
    /// Every value as its bit pattern (the floats by `to_bits`, so `-0.0 != 0.0` and a
    /// NaN equals itself): for exact comparisons, "the same outputs bit for bit".
    pub fn bit_pattern(&self) -> Vec<u64> {
        let mut v: Vec<u64> = [self.q, self.dq, self.ddq, self.qm, self.dqm]
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect();
        v.push(self.energy.to_bits());
        v.extend(self.impacts.map(|n| u64::from(n as u32)));
        v
    }
}

/// Why [`Robot::advance`] could not reach its end time. In every case the robot is left
/// at a consistent, finite state at the time reached ([`Robot::time`]), from which it can
/// be advanced again.
#[derive(Clone, Debug, PartialEq)]
pub enum AdvanceError {
    /// The internal step budget (`max_steps`) ran out at `t_reached`.
    Budget {
        /// Time reached (s).
        t_reached: f64,
        /// The budget that was used up.
        steps: u32,
    },
    /// The step size fell below the floating-point floor at `t`: the tolerance cannot be
    /// met.
    StepTooSmall {
        /// Time reached (s).
        t: f64,
    },
    /// A torque or the end time is not finite, or the state would become non-finite
    /// after `t`.
    NonFinite {
        /// Time reached (s).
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

/// Constants derived from the parameters (and the memo of the last `sin_cos(q2)`).
#[derive(Clone, Debug)]
struct Consts {
    sin_cos_q2: LastCall<(f64, f64)>,
    /// `(m1+m2) r1^2 + m2 r2^2`.
    a1: f64,
    /// `m2 r1 r2` (0 when decoupled).
    a2: f64,
    /// `m2 r2^2`.
    a3: f64,
    /// `m2 r2^2` in `M12` (0 when decoupled).
    a3_off: f64,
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
        let lock = [0, 1].map(|i| {
            if j[i].model.has_separate_motor() {
                0.0
            } else {
                jm[i]
            }
        });
        let coupled = if p.decoupled { 0.0 } else { 1.0 };
        Consts {
            sin_cos_q2: LastCall::default(),
            a1: (p.m1 + p.m2) * p.r1 * p.r1 + p.m2 * p.r2 * p.r2,
            a2: coupled * p.m2 * p.r1 * p.r2,
            a3: p.m2 * p.r2 * p.r2,
            a3_off: coupled * p.m2 * p.r2 * p.r2,
            lock,
            gc1: coupled * p.g * (p.m1 + p.m2) * p.r1,
            gc2: coupled * p.g * p.m2 * p.r2,
            j,
        }
    }

    /// `M(q)` as `[M11, M12, M22]` and `c + g`.
    #[inline]
    fn mass_bias(&self, q: [f64; 2], dq: [f64; 2]) -> ([f64; 3], [f64; 2]) {
        let (s2, c2) = if self.a2 != 0.0 {
            self.sin_cos_q2.get(q[1], f64::sin_cos)
        } else {
            (0.0, 0.0)
        };
        let m = [
            self.a1 + 2.0 * self.a2 * c2 + self.lock[0],
            self.a3_off + self.a2 * c2,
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
        // the memo's cosine: the outputs after a step (energy) come where its last stage was
        let c2 = if self.a2 != 0.0 {
            self.sin_cos_q2.get(q2, f64::sin_cos).1
        } else {
            0.0
        };
        [
            self.a1 + 2.0 * self.a2 * c2 + self.lock[0],
            self.a3_off + self.a2 * c2,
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

/// The right-hand side for joints without modes (each rigid, `F = false`, or flexible,
/// `F = true`): [`dynamics`] and the generic `Sys::rhs` with the mode dispatch
/// resolved at compile time. The same floating-point operations in the same order, so
/// bit-identical to the generic path (tested); it is the integrator's hot path for these
/// joints, where the generic code spends more on dispatching the modes than on the
/// arithmetic. (Joints with modes keep the generic path: specialising it for every pair
/// of modes cut the instructions of the DF map by 3% but cost 3% of its time.)
#[inline(always)]
fn smooth_rhs<const F0: bool, const F1: bool>(
    c: &Consts,
    x: &[f64; 8],
    tau: [f64; 2],
    dx: &mut [f64; 8],
) {
    let flex = [F0, F1];
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let (a, bias) = c.mass_bias(q, dq);
    let mut b = [-bias[0], -bias[1]];
    for i in 0..2 {
        b[i] += if flex[i] {
            c.j[i].km * x[ID + i]
        } else {
            tau[i]
        };
    }
    let det = a[0] * a[2] - a[1] * a[1];
    dx[IQ] = x[IDQ];
    dx[IQ + 1] = x[IDQ + 1];
    dx[IDQ] = (a[2] * b[0] - a[1] * b[1]) / det;
    dx[IDQ + 1] = (a[0] * b[1] - a[1] * b[0]) / det;
    for i in 0..2 {
        if flex[i] {
            let jc = &c.j[i];
            dx[ID + i] = x[IW + i] - x[IDQ + i];
            dx[IW + i] = (tau[i] - jc.bm * x[IW + i] - jc.km * x[ID + i]) / jc.jm;
        } else {
            dx[ID + i] = 0.0;
            dx[IW + i] = 0.0;
        }
    }
}

/// The ODE seen by the integrator for fixed modes and torques.
struct Sys<'a> {
    c: &'a Consts,
    modes: [JointMode; 2],
    tau: [f64; 2],
    nev: usize,
    norm_dim: usize,
    dyn_events: bool,
    /// Both joints without modes: which are flexible (`Robot::advance` then integrates
    /// the [`Smooth`] system).
    smooth: Option<[bool; 2]>,
}

impl<'a> Sys<'a> {
    fn new(c: &'a Consts, modes: [JointMode; 2], tau: [f64; 2]) -> Self {
        let has_events = modes
            .iter()
            .any(|m| !matches!(m, JointMode::Rigid | JointMode::Flexible));
        let dyn_events = modes.iter().any(|m| {
            matches!(
                m,
                JointMode::Stuck | JointMode::ContactPos | JointMode::ContactNeg
            )
        });
        let norm_dim = 4 + 2 * modes.iter().filter(|m| m.separate()).count();
        let smooth = match modes {
            [
                JointMode::Rigid | JointMode::Flexible,
                JointMode::Rigid | JointMode::Flexible,
            ] => Some(modes.map(|m| m == JointMode::Flexible)),
            _ => None,
        };
        Sys {
            c,
            modes,
            tau,
            nev: if has_events { 4 } else { 0 },
            norm_dim,
            dyn_events,
            smooth,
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
            } else if self.modes[i].contact_side().is_some() {
                // Contact: the gap is fixed, the motor velocity follows the link's
                // (bit-identically: same increments from the same value).
                dx[ID + i] = 0.0;
                dx[IW + i] = d.ddq[i];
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

/// A [`Sys`] whose joints have no modes, with the right-hand side [`smooth_rhs`] (rigid
/// or flexible joint `i` as `Fi`): `Robot::advance` integrates it instead of the `Sys`,
/// so that the integrator is compiled for it, without a dispatch per evaluation, and the
/// generic path stays as it is. No events (joints without modes have none).
struct Smooth<'s, 'a, const F0: bool, const F1: bool>(&'s Sys<'a>);

impl<const F0: bool, const F1: bool> OdeSystem<8> for Smooth<'_, '_, F0, F1> {
    #[inline]
    fn rhs(&self, _t: f64, x: &[f64; 8], dx: &mut [f64; 8]) {
        smooth_rhs::<F0, F1>(self.0.c, x, self.0.tau, dx);
    }

    fn n_events(&self) -> usize {
        self.0.nev
    }

    fn events(&self, t: f64, x: &[f64; 8], g: &mut [f64; MAX_EVENTS]) {
        self.0.events(t, x, g);
    }

    fn norm_dim(&self) -> usize {
        self.0.norm_dim
    }

    /// Two rigid joints: the motor components (`ID..`, `IW..`) have the derivative
    /// `+0.0` and `smooth_rhs` does not read them, so the integrator works on
    /// `[q, dq]` only (bit-identical: it skips sums of zeros).
    const ACTIVE: usize = if F0 || F1 { 8 } else { ID };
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
    /// Whether no joint has modes (all rigid or flexible): nothing to settle.
    fn smooth_modes(&self) -> bool {
        self.modes
            .iter()
            .all(|m| matches!(m, JointMode::Rigid | JointMode::Flexible))
    }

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
                        let f = dynamics(c, &self.modes, &self.x, tau).hold[i];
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
                    _ => {}
                }
            }
            changed |= self.resolve_backlash(c, tau, t, None);
            if !changed {
                break;
            }
            any = true;
        }
        any
    }

    /// Applies the reset of event `index` located at time `t`; returns whether anything
    /// changed (a reset is refused when the re-stepped state does not confirm the event).
    fn handle_event(&mut self, c: &Consts, index: usize, tau: [f64; 2], t: f64) -> bool {
        let i = (index / 2).min(1);
        match self.modes[i] {
            JointMode::SlidingPos | JointMode::SlidingNeg => {
                self.x[IDQ + i] = 0.0;
                self.modes[i] = JointMode::Stuck;
                self.record(t, i, JointEventKind::Stop);
                true
            }
            JointMode::Stuck => {
                let f = dynamics(c, &self.modes, &self.x, tau).hold[i];
                if f.abs() > c.j[i].fs {
                    self.modes[i] = JointMode::sliding(f);
                    self.record(t, i, JointEventKind::Breakaway);
                    true
                } else {
                    false
                }
            }
            JointMode::Free => {
                let s = if index.is_multiple_of(2) { 1.0 } else { -1.0 };
                self.resolve_backlash(c, tau, t, Some((i, s)))
            }
            JointMode::ContactPos | JointMode::ContactNeg => self.resolve_backlash(c, tau, t, None),
            JointMode::Rigid | JointMode::Flexible => false,
        }
    }

    /// Side (`+1`, `-1`) of each backlash joint that is at a side of its play (in
    /// contact, or in free play at or beyond a wall), 0 for the others. `forced` is a
    /// wall the integrator located.
    fn active_sides(&self, c: &Consts, tau: [f64; 2], forced: Option<(usize, f64)>) -> [f64; 2] {
        let mut side = [0.0; 2];
        for k in 0..2 {
            if c.j[k].model != JointModel::Backlash {
                continue;
            }
            if let Some((fk, fs)) = forced
                && fk == k
            {
                side[k] = fs;
                continue;
            }
            side[k] = match self.modes[k] {
                JointMode::ContactPos => 1.0,
                JointMode::ContactNeg => -1.0,
                JointMode::Free => {
                    let hh = c.j[k].half_h;
                    let d = self.x[ID + k];
                    if hh > 0.0 {
                        if d >= hh {
                            1.0
                        } else if d <= -hh {
                            -1.0
                        } else {
                            0.0
                        }
                    } else {
                        // No play: the side is where the motor is heading.
                        let v = self.x[IW + k] - self.x[IDQ + k];
                        let v = if v != 0.0 {
                            v
                        } else {
                            let dy = dynamics(c, &self.modes, &self.x, tau);
                            dy.ddqm[k] - dy.ddq[k]
                        };
                        if v > 0.0 {
                            1.0
                        } else if v < 0.0 {
                            -1.0
                        } else {
                            0.0
                        }
                    }
                }
                _ => 0.0,
            };
        }
        side
    }

    /// Impacts and contacts of the backlash joints at a side of their play, solved
    /// jointly (both joints may be at a wall at once):
    ///
    /// 1. approaching sides get the impulse of Newton's restitution law, from the 2x2
    ///    linear complementarity problem on the Delassus matrix (an existing contact
    ///    takes part with restitution 0 and may open);
    /// 2. the set of closed contacts is the solution of the complementarity problem on
    ///    accelerations (contact torques push, open sides do not close), restricted to
    ///    the sides whose rebound returns within [`ACCUMULATION_TIME`]: a rebound of
    ///    speed `v` against a closing relative acceleration `a` returns after `2 v / a`;
    /// 3. the residual rebound of the closed contacts is removed (the end of the
    ///    accumulated impact sequence) and the modes are set.
    ///
    /// Returns whether the state or the modes changed.
    fn resolve_backlash(
        &mut self,
        c: &Consts,
        tau: [f64; 2],
        t: f64,
        forced: Option<(usize, f64)>,
    ) -> bool {
        let side = self.active_sides(c, tau, forced);
        let act = [side[0] != 0.0, side[1] != 0.0];
        if !act[0] && !act[1] {
            return false;
        }
        let (x_before, modes_before) = (self.x, self.modes);
        for k in 0..2 {
            if act[k] {
                self.x[ID + k] = side[k] * c.j[k].half_h;
            }
        }
        // 1. Impact.
        let closing = |x: &[f64; 8], k: usize| side[k] * (x[IW + k] - x[IDQ + k]);
        let u = [0, 1].map(|k| if act[k] { closing(&self.x, k) } else { 0.0 });
        if (0..2).any(|k| act[k] && u[k] > 0.0) {
            let w = delassus(c, self.x[IQ + 1], side);
            let b = [0, 1].map(|k| c.j[k].eps * u[k].max(0.0));
            let pi = lcp2(&w, [-(u[0] + b[0]), -(u[1] + b[1])], act);
            self.apply_impulses(c, side, pi);
            for k in 0..2 {
                if act[k] && pi[k] > 0.0 {
                    // Newton's law exactly (momentum holds to rounding).
                    self.x[IW + k] = self.x[IDQ + k] - side[k] * b[k];
                }
                if act[k] && u[k] > 0.0 {
                    self.impacts[k] = self.impacts[k].saturating_add(1);
                    self.record(t, k, JointEventKind::Impact);
                }
            }
        }
        // 2. Closed contacts. Active sides that are not candidates are open.
        let mut base = self.modes;
        for k in 0..2 {
            if act[k] {
                base[k] = JointMode::Free;
            }
        }
        let mut cand = act;
        let closed = loop {
            let set = contact_set(c, &self.x, tau, base, cand, side);
            let mut removed = false;
            for k in 0..2 {
                if !set[k] {
                    continue;
                }
                let rebound = -closing(&self.x, k);
                if rebound > 0.0 {
                    let mut m = base;
                    for l in 0..2 {
                        if cand[l] {
                            m[l] = if set[l] && l != k {
                                JointMode::contact(side[l])
                            } else {
                                JointMode::Free
                            };
                        }
                    }
                    let dy = dynamics(c, &m, &self.x, tau);
                    let a = side[k] * (dy.ddqm[k] - dy.ddq[k]);
                    if !(a > 0.0 && rebound <= 0.5 * a * ACCUMULATION_TIME) {
                        cand[k] = false;
                        removed = true;
                    }
                }
            }
            if !removed {
                break set;
            }
        };
        // 3. End of the accumulated sequence: no relative velocity at closed contacts.
        if (0..2).any(|k| closed[k] && closing(&self.x, k) != 0.0) {
            let w = delassus(c, self.x[IQ + 1], side);
            let u = [0, 1].map(|k| if closed[k] { closing(&self.x, k) } else { 0.0 });
            let pi = solve_bilateral(&w, u, closed);
            self.apply_impulses(c, side, pi);
        }
        for k in 0..2 {
            if !act[k] {
                continue;
            }
            if closed[k] {
                self.x[IW + k] = self.x[IDQ + k];
                if self.modes[k] != JointMode::contact(side[k]) {
                    self.modes[k] = JointMode::contact(side[k]);
                    self.record(t, k, JointEventKind::ContactStart);
                }
            } else if self.modes[k] != JointMode::Free {
                self.modes[k] = JointMode::Free;
                self.record(t, k, JointEventKind::ContactEnd);
            }
        }
        // A rebound returns after 2 v / a: the next step must not jump over it.
        if (0..2).any(|k| act[k] && !closed[k]) {
            let dy = dynamics(c, &self.modes, &self.x, tau);
            for k in 0..2 {
                if act[k] && !closed[k] {
                    let rebound = -closing(&self.x, k);
                    let a = side[k] * (dy.ddqm[k] - dy.ddq[k]);
                    if rebound > 0.0 && a > 0.0 {
                        self.set_cap(rebound / a);
                    }
                }
            }
        }
        self.x != x_before || self.modes != modes_before
    }

    /// Applies impulses `pi[k]` (along `side[k]`) at the backlash joints: the link gets
    /// `M^-1 e_k side_k pi_k`, the motor `-side_k pi_k / J_k`.
    fn apply_impulses(&mut self, c: &Consts, side: [f64; 2], pi: [f64; 2]) {
        let inv = inverse(c.mass(self.x[IQ + 1]));
        let f = [side[0] * pi[0], side[1] * pi[1]];
        self.x[IDQ] += inv[0] * f[0] + inv[1] * f[1];
        self.x[IDQ + 1] += inv[1] * f[0] + inv[2] * f[1];
        for k in 0..2 {
            if pi[k] != 0.0 {
                self.x[IW + k] -= f[k] / c.j[k].jm;
            }
        }
        // A friction joint hit by the impulse follows its new velocity (friction torque
        // is bounded: it cannot hold against an impulse).
        for k in 0..2 {
            let v = self.x[IDQ + k];
            match self.modes[k] {
                JointMode::Stuck if v != 0.0 => self.modes[k] = JointMode::sliding(v),
                JointMode::SlidingPos | JointMode::SlidingNeg => {
                    self.modes[k] = if v == 0.0 {
                        JointMode::Stuck
                    } else {
                        JointMode::sliding(v)
                    };
                }
                _ => {}
            }
        }
    }
}

/// Solution of the contact complementarity problem over the candidate sides: the
/// set of closed contacts such that closed ones push (`side * lambda >= 0`) and open
/// ones do not close (`side * (qm'' - q'') <= 0`); `base` holds the modes of the other
/// joints (non-candidate sides open).
fn contact_set(
    c: &Consts,
    x: &[f64; 8],
    tau: [f64; 2],
    base: [JointMode; 2],
    cand: [bool; 2],
    side: [f64; 2],
) -> [bool; 2] {
    const ORDER: [[bool; 2]; 4] = [[true, true], [true, false], [false, true], [false, false]];
    for sub in ORDER {
        if (sub[0] && !cand[0]) || (sub[1] && !cand[1]) {
            continue;
        }
        let mut m = base;
        for k in 0..2 {
            if cand[k] {
                m[k] = if sub[k] {
                    JointMode::contact(side[k])
                } else {
                    JointMode::Free
                };
            }
        }
        let dy = dynamics(c, &m, x, tau);
        let ok = (0..2).all(|k| {
            !cand[k]
                || if sub[k] {
                    side[k] * dy.hold[k] >= 0.0
                } else {
                    side[k] * (dy.ddqm[k] - dy.ddq[k]) <= 0.0
                }
        });
        if ok {
            return sub;
        }
    }
    [false; 2]
}

/// Inverse of the symmetric 2x2 matrix `[m11, m12, m22]`, same layout.
#[inline]
fn inverse(m: [f64; 3]) -> [f64; 3] {
    let det = m[0] * m[2] - m[1] * m[1];
    [m[2] / det, -m[1] / det, m[0] / det]
}

/// Delassus matrix of the backlash sides: `W_kl = delta_kl / J_k + s_k s_l (M^-1)_kl`,
/// mapping impulses to changes of the closing velocities.
fn delassus(c: &Consts, q2: f64, side: [f64; 2]) -> [[f64; 2]; 2] {
    let inv = inverse(c.mass(q2));
    let s = [
        if side[0] == 0.0 { 1.0 } else { side[0] },
        if side[1] == 0.0 { 1.0 } else { side[1] },
    ];
    [
        [1.0 / c.j[0].jm + inv[0], s[0] * s[1] * inv[1]],
        [s[0] * s[1] * inv[1], 1.0 / c.j[1].jm + inv[2]],
    ]
}

/// The linear complementarity problem `y = W pi + q >= 0, pi >= 0, pi . y = 0` for a
/// symmetric positive definite `W` over the active components (others get 0), by
/// enumeration.
fn lcp2(w: &[[f64; 2]; 2], q: [f64; 2], act: [bool; 2]) -> [f64; 2] {
    let single = |k: usize| if q[k] < 0.0 { -q[k] / w[k][k] } else { 0.0 };
    match act {
        [false, false] => [0.0; 2],
        [true, false] => [single(0), 0.0],
        [false, true] => [0.0, single(1)],
        [true, true] => {
            let det = w[0][0] * w[1][1] - w[0][1] * w[1][0];
            let both = [
                (-q[0] * w[1][1] + q[1] * w[0][1]) / det,
                (-q[1] * w[0][0] + q[0] * w[1][0]) / det,
            ];
            if both[0] >= 0.0 && both[1] >= 0.0 {
                return both;
            }
            let p0 = single(0);
            if w[1][0] * p0 + q[1] >= 0.0 {
                return [p0, 0.0];
            }
            let p1 = single(1);
            if w[0][1] * p1 + q[0] >= 0.0 {
                return [0.0, p1];
            }
            [0.0; 2]
        }
    }
}

/// Impulses (any sign) that bring the closing velocities `u` of the `closed` sides to
/// zero: `W pi = u` on those sides.
fn solve_bilateral(w: &[[f64; 2]; 2], u: [f64; 2], closed: [bool; 2]) -> [f64; 2] {
    match closed {
        [false, false] => [0.0; 2],
        [true, false] => [u[0] / w[0][0], 0.0],
        [false, true] => [0.0, u[1] / w[1][1]],
        [true, true] => {
            let det = w[0][0] * w[1][1] - w[0][1] * w[1][0];
            [
                (u[0] * w[1][1] - u[1] * w[0][1]) / det,
                (u[1] * w[0][0] - u[0] * w[1][0]) / det,
            ]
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
    /// The last `sin_cos(q2)` of the mass matrix, kept from one call to the next.
    #[serde(skip)]
    sin_cos_q2: LastCall<(f64, f64)>,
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
            sin_cos_q2: LastCall::default(),
        })
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Checks an arm that was not built by [`new_at`](Self::new_at) and advanced here
    /// (one restored from bytes) for what those never give: invalid parameters, a time
    /// or state component that is not finite, a mode impossible for its joint model, a
    /// pending step cap or last torque that is not finite, a solver whose settings are not
    /// the parameters' or whose memory no integration leaves.
    pub fn validate(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        if !self.t.is_finite() {
            return Err(format!("the arm's time is {}", self.t));
        }
        const NAMES: [&str; 8] = [
            "q1", "q2", "dq1", "dq2", "qm1 - q1", "qm2 - q2", "dqm1", "dqm2",
        ];
        if let Some(i) = self.hy.x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "the arm's state {} = {} is not finite",
                NAMES[i], self.hy.x[i]
            ));
        }
        for (j, (joint, &mode)) in self.params.joints.iter().zip(&self.hy.modes).enumerate() {
            use JointMode::*;
            let possible = match joint.model {
                JointModel::Rigid => mode == Rigid,
                JointModel::Friction => matches!(mode, SlidingPos | SlidingNeg | Stuck),
                JointModel::Backlash => matches!(mode, Free | ContactPos | ContactNeg),
                JointModel::Flexible => mode == Flexible,
            };
            if !possible {
                return Err(format!(
                    "joint {}: mode {mode:?} is impossible for a {:?} joint",
                    j + 1,
                    joint.model
                ));
            }
        }
        if let Some(cap) = self.hy.cap
            && !(cap.is_finite() && cap > 0.0)
        {
            return Err(format!("the pending step cap {cap} is not finite and > 0"));
        }
        if let Some(tau) = self.last_tau
            && !tau.iter().all(|v| v.is_finite())
        {
            return Err(format!("the last torques {tau:?} are not finite"));
        }
        let s = &self.params.solver;
        self.solver.validate(s.rtol, s.atol, s.h_max, s.max_steps)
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
        let c = self.consts();
        let result = self.advance_with(&c, t_end, tau);
        self.sin_cos_q2 = c.sin_cos_q2;
        result
    }

    /// [`Consts`] of the parameters, with the memo of the last evaluation.
    fn consts(&self) -> Consts {
        Consts {
            sin_cos_q2: self.sin_cos_q2.clone(),
            ..Consts::new(&self.params)
        }
    }

    fn advance_with(&mut self, c: &Consts, t_end: f64, tau: [f64; 2]) -> Result<(), AdvanceError> {
        if self.last_tau != Some(tau) {
            self.solver.invalidate();
            self.last_tau = Some(tau);
        }
        let max_steps = self.params.solver.max_steps;
        let mut budget = max_steps;
        if self.hy.settle(c, tau, self.t) {
            self.solver.invalidate();
        }
        if let Some(cap) = self.hy.cap.take() {
            self.solver.limit_next_step(cap);
        }
        loop {
            let sys = Sys::new(c, self.hy.modes, tau);
            let (t, x, b) = (&mut self.t, &mut self.hy.x, &mut budget);
            let stop = match sys.smooth {
                Some([false, false]) => {
                    self.solver
                        .integrate(&Smooth::<false, false>(&sys), t, x, t_end, b)
                }
                Some([false, true]) => {
                    self.solver
                        .integrate(&Smooth::<false, true>(&sys), t, x, t_end, b)
                }
                Some([true, false]) => {
                    self.solver
                        .integrate(&Smooth::<true, false>(&sys), t, x, t_end, b)
                }
                Some([true, true]) => {
                    self.solver
                        .integrate(&Smooth::<true, true>(&sys), t, x, t_end, b)
                }
                None => self.solver.integrate(&sys, t, x, t_end, b),
            };
            match stop {
                StopReason::Reached => return Ok(()),
                StopReason::Event { index, .. } => {
                    let changed = self.hy.handle_event(c, index, tau, self.t);
                    let settled = self.hy.settle(c, tau, self.t);
                    if !changed && !settled {
                        // The exact state does not confirm the interpolant's event: a
                        // much shorter step makes the interpolant accurate near the root.
                        self.solver.limit_next_step(0.01 * self.solver.next_step());
                    }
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
        let c = self.consts();
        // Joints without modes (rigid, flexible) have nothing to settle: no copy then.
        if self.hy.smooth_modes() {
            return outputs_of(&c, &self.hy, tau);
        }
        let mut hy = self.hy.clone();
        if tau.iter().all(|v| v.is_finite()) {
            hy.settle(&c, tau, self.t);
        }
        outputs_of(&c, &hy, tau)
    }

    /// The torque-independent part of [`outputs`](Self::outputs) at the current state,
    /// when no joint has modes (each rigid or flexible): then only `ddq` depends on the
    /// torques, and [`PreparedOutputs::with_tau`] gives `outputs(tau)` bit for bit for
    /// any `tau` at a fraction of the cost. `None` when a joint has modes (friction,
    /// backlash): which mode the joint settles in depends on the torques.
    pub fn prepare_outputs(&self) -> Option<PreparedOutputs> {
        prepare(&self.consts(), &self.hy)
    }

    /// [`outputs`](Self::outputs)`(tau)`, bit for bit, reusing `cache` when it holds the
    /// prepared outputs of exactly this state (see [`OutputsCache`]) and refilling it
    /// otherwise: for joints without modes, a second call at the same state with other
    /// torques only solves for `ddq`. Joints with modes take the full path (and leave
    /// the cache empty).
    pub fn outputs_cached(&self, cache: &mut OutputsCache, tau: [f64; 2]) -> Outputs {
        if let Some((key, prepared)) = &cache.entry
            && key.is_of(self)
        {
            return prepared.with_tau(tau);
        }
        match self.prepare_outputs() {
            Some(prepared) => cache
                .entry
                .insert((Key::of(self), prepared))
                .1
                .with_tau(tau),
            None => {
                cache.entry = None;
                self.outputs(tau)
            }
        }
    }
}

/// The outputs of the arm in the settled hybrid state `hy` for the torques `tau`.
#[inline]
fn outputs_of(c: &Consts, hy: &Hybrid, tau: [f64; 2]) -> Outputs {
    let d = dynamics(c, &hy.modes, &hy.x, tau);
    Outputs {
        ddq: d.ddq,
        ..state_outputs(c, hy)
    }
}

/// The outputs that depend on the state only (all but `ddq`, which is 0 here).
#[inline]
fn state_outputs(c: &Consts, hy: &Hybrid) -> Outputs {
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
        ddq: [0.0; 2],
        qm,
        dqm,
        energy: energy(c, hy),
        impacts: hy.impacts.map(|n| i32::try_from(n).unwrap_or(i32::MAX)),
    }
}

/// The part of [`Robot::outputs`] that does not depend on the torques, for joints
/// without modes (each rigid or flexible), from [`Robot::prepare_outputs`]: every output
/// but `ddq`, and what [`dynamics`] computes for `ddq` before the torques enter, i.e. the
/// link inertia `M(q)`, its determinant, and `-(c + g)` (plus `Km_i (qm_i - q_i)` at a
/// flexible joint, where the motor torque does not reach the link directly).
/// [`with_tau`](Self::with_tau) adds the torques of the rigid joints and solves for
/// `ddq` with the same floating-point operations in the same order as `outputs`: its
/// outputs are bit-identical to `outputs(tau)` of the robot it was prepared from (tested).
///
/// It belongs to the state it was prepared from; advancing the robot makes it stale.
/// [`Robot::outputs_cached`] keeps one keyed by that state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedOutputs {
    /// The outputs, `ddq` 0.
    rest: Outputs,
    /// `M(q)` as `[M11, M12, M22]`.
    m: [f64; 3],
    /// `M11 M22 - M12^2`.
    det: f64,
    /// The right-hand side of `M q'' = b` without the motor torques of rigid joints.
    b: [f64; 2],
    /// Which joints are rigid (their motor torque adds to `b`).
    rigid: [bool; 2],
}

impl PreparedOutputs {
    /// The outputs for the torques `tau`: bit-identical to [`Robot::outputs`]`(tau)` of
    /// the robot in the state this was prepared from.
    #[inline]
    pub fn with_tau(&self, tau: [f64; 2]) -> Outputs {
        // As `dynamics` for these modes: `b_i = -bias_i + tau_i` (rigid) or
        // `-bias_i + Km_i d_i` (flexible, in `self.b`), then the 2x2 solve.
        let a = &self.m;
        let mut b = self.b;
        for i in 0..2 {
            if self.rigid[i] {
                b[i] += tau[i];
            }
        }
        let det = self.det;
        Outputs {
            ddq: [
                (a[2] * b[0] - a[1] * b[1]) / det,
                (a[0] * b[1] - a[1] * b[0]) / det,
            ],
            ..self.rest
        }
    }
}

/// [`PreparedOutputs`] of the hybrid state `hy`; `None` if a joint has modes.
fn prepare(c: &Consts, hy: &Hybrid) -> Option<PreparedOutputs> {
    let x = &hy.x;
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let mut rigid = [false; 2];
    let (m, bias) = c.mass_bias(q, dq);
    let mut b = [-bias[0], -bias[1]];
    for i in 0..2 {
        match hy.modes[i] {
            JointMode::Rigid => rigid[i] = true,
            JointMode::Flexible => b[i] += c.j[i].km * x[ID + i],
            _ => return None,
        }
    }
    Some(PreparedOutputs {
        rest: state_outputs(c, hy),
        m,
        det: m[0] * m[2] - m[1] * m[1],
        b,
        rigid,
    })
}

/// A memo of [`Robot::prepare_outputs`] for [`Robot::outputs_cached`]: the prepared
/// outputs of one robot state, with the bits of everything they were computed from
/// (the continuous state, the modes, the impact counts and the parameters that enter
/// the outputs). It answers only for a robot that matches these bits, so it cannot be
/// stale, whatever robot it is used with (a clone, a restored or deserialized one, one
/// with other parameters). Empty by default; not serialized (rebuilt on first use).
#[derive(Clone, Debug, Default)]
pub struct OutputsCache {
    entry: Option<(Key, PreparedOutputs)>,
}

impl OutputsCache {
    /// Whether it holds prepared outputs (of some state).
    pub fn is_filled(&self) -> bool {
        self.entry.is_some()
    }

    /// Forgets the prepared outputs.
    pub fn clear(&mut self) {
        self.entry = None;
    }
}

/// What the outputs of a robot whose joints have no modes are a function of, as bits
/// (`==` on `f64` would take `-0.0` for `0.0`): not the time, the last event, the
/// solver's memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Key {
    x: [u64; 8],
    modes: [JointMode; 2],
    impacts: [u32; 2],
    params: ParamsKey,
}

/// The parameters that enter the outputs of joints without modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ParamsKey {
    /// `m1, m2, r1, r2, J1m, J2m, J1g, J2g, g, Km1, Km2`.
    values: [u64; 11],
    models: [JointModel; 2],
    decoupled: bool,
}

impl ParamsKey {
    #[inline]
    fn of(p: &RobotParams) -> Self {
        // Every field is named: a new parameter must be put in the key or said not to
        // enter the outputs (`outputs_cache_key_holds_every_parameter_of_the_outputs`
        // checks both).
        let RobotParams {
            m1,
            m2,
            r1,
            r2,
            j1m,
            j2m,
            j1g,
            j2g,
            g,
            joints: [j0, j1],
            decoupled,
            // The initial state and the solver settings.
            q0: _,
            dq0: _,
            solver: _,
        } = p;
        let joint = |j: &JointParams| {
            // Friction and backlash constants (no joint of a key has these models) and
            // the motor damping (it enters the motor acceleration only).
            let JointParams {
                model,
                km,
                kc: _,
                bv: _,
                fs: _,
                h: _,
                eps: _,
                bm: _,
            } = j;
            (*model, *km)
        };
        let ((model0, km0), (model1, km1)) = (joint(j0), joint(j1));
        ParamsKey {
            values: [*m1, *m2, *r1, *r2, *j1m, *j2m, *j1g, *j2g, *g, km0, km1].map(f64::to_bits),
            models: [model0, model1],
            decoupled: *decoupled,
        }
    }
}

impl Key {
    fn of(robot: &Robot) -> Self {
        Key {
            x: robot.hy.x.map(f64::to_bits),
            modes: robot.hy.modes,
            impacts: robot.hy.impacts,
            params: ParamsKey::of(&robot.params),
        }
    }

    /// `*self == Key::of(robot)`, the state first (after a step the first angle
    /// differs), without building the key.
    #[inline]
    fn is_of(&self, robot: &Robot) -> bool {
        let hy = &robot.hy;
        self.x.iter().zip(&hy.x).all(|(k, x)| *k == x.to_bits())
            && self.modes == hy.modes
            && self.impacts == hy.impacts
            && self.params == ParamsKey::of(&robot.params)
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
            let w = if hy.modes[i].separate() {
                x[IW + i]
            } else {
                dq[i]
            };
            e += 0.5 * jc.jm * w * w;
        }
        if jc.model == JointModel::Flexible {
            e += 0.5 * jc.km * x[ID + i] * x[ID + i];
        }
    }
    e + c.potential([x[IQ], x[IQ + 1]])
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODELS: [JointModel; 4] = [
        JointModel::Rigid,
        JointModel::Friction,
        JointModel::Backlash,
        JointModel::Flexible,
    ];

    /// The modes a joint of model `m` can be in.
    fn modes_of(m: JointModel) -> Vec<JointMode> {
        use JointMode::*;
        match m {
            JointModel::Rigid => vec![Rigid],
            JointModel::Friction => vec![SlidingPos, SlidingNeg, Stuck],
            JointModel::Backlash => vec![Free, ContactPos, ContactNeg],
            JointModel::Flexible => vec![Flexible],
        }
    }

    /// Uniform numbers in [-1, 1) (xorshift64): reproducible test data.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// `Robot::validate` accepts every state the arm reaches (every pair of joint models,
    /// torques that make friction joints stick and slip and backlash joints hit), and
    /// refuses each kind of corruption, naming it.
    #[test]
    fn validate_accepts_reached_states_and_refuses_corrupt_ones() {
        let mut next = uniform(0x1234_5678_9abc_def1);
        let mut reached = 0;
        for m0 in MODELS {
            for m1 in MODELS {
                let mut p = RobotParams::default();
                p.joints[0].model = m0;
                p.joints[1].model = m1;
                let mut r = Robot::new(p).unwrap();
                assert_eq!(r.validate(), Ok(()), "{m0:?}/{m1:?} at start");
                let mut tau = [0.0; 2];
                for k in 1..=400 {
                    if k % 40 == 0 {
                        tau = [3.0 * next(), 3.0 * next()];
                    }
                    r.advance(k as f64 * 1e-3, tau).unwrap();
                    assert_eq!(r.validate(), Ok(()), "{m0:?}/{m1:?} at step {k}");
                    reached += 1;
                }
                if m0 == JointModel::Backlash && m1 == JointModel::Friction {
                    let good = r.clone();
                    let refused = |r: &Robot, needle: &str| {
                        let e = r.validate().unwrap_err();
                        assert!(e.contains(needle), "{needle}: {e}");
                    };
                    let mut bad = good.clone();
                    bad.hy.x[3] = f64::NAN;
                    refused(&bad, "dq2");
                    let mut bad = good.clone();
                    bad.hy.x[4] = f64::INFINITY;
                    refused(&bad, "qm1 - q1");
                    let mut bad = good.clone();
                    bad.t = f64::NAN;
                    refused(&bad, "time");
                    let mut bad = good.clone();
                    bad.hy.modes[0] = JointMode::Stuck;
                    refused(
                        &bad,
                        "joint 1: mode Stuck is impossible for a Backlash joint",
                    );
                    let mut bad = good.clone();
                    bad.hy.modes[1] = JointMode::Flexible;
                    refused(&bad, "joint 2");
                    let mut bad = good.clone();
                    bad.hy.cap = Some(-1.0);
                    refused(&bad, "step cap");
                    let mut bad = good.clone();
                    bad.last_tau = Some([0.0, f64::NAN]);
                    refused(&bad, "last torques");
                    let mut bad = good.clone();
                    bad.params.m1 = -1.0;
                    refused(&bad, "m1");
                    let mut bad = good.clone();
                    bad.solver.event_samples = 1_000_000_000;
                    refused(&bad, "event_samples 1000000000");
                    let mut bad = good.clone();
                    bad.solver.max_steps += 1;
                    refused(&bad, "settings");
                    let mut bad = good.clone();
                    bad.params.solver.rtol *= 0.5;
                    refused(&bad, "settings");
                    // the unchanged state still is fine
                    assert_eq!(good.validate(), Ok(()));
                }
            }
        }
        assert_eq!(reached, 16 * 400);
    }

    /// The fast path of `Sys::rhs` (joints without modes) is bit-identical to the generic
    /// one, for every pair of rigid and flexible joints, coupled and decoupled, with and
    /// without gravity, over many states (zeros and signed zeros included); joints with
    /// modes take the generic path.
    #[test]
    fn smooth_rhs_is_bit_identical_to_the_generic_rhs() {
        use JointMode::*;
        let models = MODELS;
        let mut next = uniform(0x2545_f491_4f6c_dd1du64);
        let mut fast_pairs = 0;
        for m0 in models {
            for m1 in models {
                for (decoupled, g) in [(false, 0.0), (true, 0.0), (false, 9.81)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    let c = Consts::new(&p);
                    for &mode0 in &modes_of(m0) {
                        for &mode1 in &modes_of(m1) {
                            let probe = Sys::new(&c, [mode0, mode1], [0.0; 2]);
                            let smooth = |m| matches!(m, Rigid | Flexible);
                            assert_eq!(probe.smooth.is_some(), smooth(mode0) && smooth(mode1));
                            if probe.smooth.is_none() {
                                continue;
                            }
                            fast_pairs += 1;
                            for n in 0..500 {
                                let tau = if n % 50 == 0 {
                                    [0.0, -0.0]
                                } else {
                                    [10.0 * next(), 10.0 * next()]
                                };
                                let sys = Sys::new(&c, [mode0, mode1], tau);
                                let x: [f64; 8] = std::array::from_fn(|i| {
                                    if n % 50 == 1 {
                                        -0.0
                                    } else if i < 2 {
                                        3.0 * next()
                                    } else {
                                        20.0 * next() * next()
                                    }
                                });
                                let (mut fast, mut generic) = ([0.0; 8], [0.0; 8]);
                                match sys.smooth {
                                    Some([false, false]) => {
                                        Smooth::<false, false>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    Some([false, true]) => {
                                        Smooth::<false, true>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    Some([true, false]) => {
                                        Smooth::<true, false>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    Some([true, true]) => {
                                        Smooth::<true, true>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    None => unreachable!(),
                                }
                                sys.rhs(0.0, &x, &mut generic);
                                assert_eq!(
                                    fast.map(f64::to_bits),
                                    generic.map(f64::to_bits),
                                    "{mode0:?}/{mode1:?} decoupled {decoupled} g {g} at {x:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
        assert_eq!(fast_pairs, 4 * 3, "rigid/flexible pairs x 3 plants");
    }

    /// `prepare_outputs` + `with_tau` (and `outputs_cached`) give `outputs(tau)` bit for
    /// bit, for every pair of rigid and flexible joints, coupled and decoupled, with and
    /// without gravity, over many states (signed zeros, angles where `sin`/`cos` vanish)
    /// and torques (signed zeros, huge, infinite and NaN ones, several per state as a
    /// master sets them); joints with modes (friction, backlash) get no prepared outputs
    /// and `outputs_cached` takes the full path with the settling (a stuck joint the
    /// torque breaks away reports its sliding acceleration), leaving the cache empty.
    #[test]
    fn prepared_outputs_are_bit_identical_to_outputs() {
        use JointMode::*;
        let models = MODELS;
        let mut next = uniform(0x9e37_79b9_7f4a_7c15u64);
        let special = [
            0.0,
            -0.0,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
        ];
        let (mut checked, mut full_path) = (0usize, 0usize);
        for m0 in models {
            for m1 in models {
                for (decoupled, g) in [(false, 0.0), (true, 0.0), (false, 9.81), (true, 9.81)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    p.m2 = 6.25 * (1.0 + 0.5 * next());
                    p.joints[1].km = 2e4 * (1.0 + 0.5 * next());
                    let mut robot = Robot::new(p).unwrap();
                    let mut cache = OutputsCache::default();
                    for &mode0 in &modes_of(m0) {
                        for &mode1 in &modes_of(m1) {
                            let smooth = matches!(mode0, Rigid | Flexible)
                                && matches!(mode1, Rigid | Flexible);
                            for n in 0..300 {
                                robot.hy.modes = [mode0, mode1];
                                robot.hy.impacts = [n % 3, n % 5];
                                robot.hy.x = std::array::from_fn(|i| match n % 40 {
                                    0 => -0.0,
                                    1 => 0.0,
                                    2 if i < 2 => special[(i + n as usize / 40) % 5],
                                    _ if i < 2 => 3.0 * next(),
                                    _ => 20.0 * next() * next(),
                                });
                                let prepared = robot.prepare_outputs();
                                assert_eq!(prepared.is_some(), smooth, "{mode0:?}/{mode1:?}");
                                for k in 0..4 {
                                    let tau = match (n + k) % 37 {
                                        0 => [0.0, -0.0],
                                        1 => [-0.0, 0.0],
                                        2 => [f64::INFINITY, 1.0],
                                        3 => [f64::NAN, f64::NEG_INFINITY],
                                        4 => [1e300, -1e300],
                                        _ => [10.0 * next(), 10.0 * next()],
                                    };
                                    let want = Outputs::bit_pattern(&robot.outputs(tau));
                                    let what = format!(
                                        "{mode0:?}/{mode1:?} decoupled {decoupled} g {g} \
                                         x {:?} tau {tau:?}",
                                        robot.hy.x
                                    );
                                    if let Some(p) = &prepared {
                                        assert_eq!(
                                            Outputs::bit_pattern(&p.with_tau(tau)),
                                            want,
                                            "{what}"
                                        );
                                    }
                                    let got = robot.outputs_cached(&mut cache, tau);
                                    assert_eq!(Outputs::bit_pattern(&got), want, "cached: {what}");
                                    assert_eq!(cache.is_filled(), smooth, "{what}");
                                    if smooth {
                                        checked += 1;
                                    } else {
                                        full_path += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        // 4 smooth pairs x 4 plants x 300 states x 4 torques.
        assert_eq!(checked, 4 * 4 * 300 * 4);
        assert!(full_path > 0);
    }

    /// The key of `OutputsCache` holds every parameter the outputs of joints without
    /// modes depend on: perturbing a parameter of the key changes the key (and the
    /// cached outputs stay those of the perturbed robot); perturbing any other leaves
    /// the outputs bit-identical, over many states and torques.
    #[test]
    fn outputs_cache_key_holds_every_parameter_of_the_outputs() {
        type Perturb = fn(&mut RobotParams);
        #[rustfmt::skip]
        let fields: [(&str, bool, Perturb); 37] = [
            ("m1", true, |p| p.m1 = p.m1 * 1.37 + 0.1),
            ("m2", true, |p| p.m2 = p.m2 * 1.37 + 0.1),
            ("r1", true, |p| p.r1 = p.r1 * 1.37 + 0.1),
            ("r2", true, |p| p.r2 = p.r2 * 1.37 + 0.1),
            ("j1m", true, |p| p.j1m = p.j1m * 1.37 + 0.1),
            ("j2m", true, |p| p.j2m = p.j2m * 1.37 + 0.1),
            ("j1g", true, |p| p.j1g = p.j1g * 1.37 + 0.1),
            ("j2g", true, |p| p.j2g = p.j2g * 1.37 + 0.1),
            ("g", true, |p| p.g = p.g * 1.37 + 0.1),
            ("g sign of zero", true, |p| p.g = -p.g),
            ("decoupled", true, |p| p.decoupled = !p.decoupled),
            ("model1", true, |p| p.joints[0].model = swap(p.joints[0].model)),
            ("model2", true, |p| p.joints[1].model = swap(p.joints[1].model)),
            ("km1", true, |p| p.joints[0].km = p.joints[0].km * 1.37 + 0.1),
            ("km2", true, |p| p.joints[1].km = p.joints[1].km * 1.37 + 0.1),
            ("kc1", false, |p| p.joints[0].kc = p.joints[0].kc * 1.37 + 0.1),
            ("kc2", false, |p| p.joints[1].kc = p.joints[1].kc * 1.37 + 0.1),
            ("bv1", false, |p| p.joints[0].bv = p.joints[0].bv * 1.37 + 0.1),
            ("bv2", false, |p| p.joints[1].bv = p.joints[1].bv * 1.37 + 0.1),
            ("fs1", false, |p| p.joints[0].fs = p.joints[0].fs * 1.37 + 0.1),
            ("fs2", false, |p| p.joints[1].fs = p.joints[1].fs * 1.37 + 0.1),
            ("h1", false, |p| p.joints[0].h = p.joints[0].h * 1.37 + 0.1),
            ("h2", false, |p| p.joints[1].h = p.joints[1].h * 1.37 + 0.1),
            ("eps1", false, |p| p.joints[0].eps *= 0.5),
            ("eps2", false, |p| p.joints[1].eps *= 0.5),
            ("bm1", false, |p| p.joints[0].bm = p.joints[0].bm * 1.37 + 0.1),
            ("bm2", false, |p| p.joints[1].bm = p.joints[1].bm * 1.37 + 0.1),
            ("q1_0", false, |p| p.q0[0] = p.q0[0] * 1.37 + 0.1),
            ("q2_0", false, |p| p.q0[1] = p.q0[1] * 1.37 + 0.1),
            ("dq1_0", false, |p| p.dq0[0] = p.dq0[0] * 1.37 + 0.1),
            ("dq2_0", false, |p| p.dq0[1] = p.dq0[1] * 1.37 + 0.1),
            ("rtol", false, |p| p.solver.rtol *= 0.5),
            ("atol", false, |p| p.solver.atol *= 0.5),
            ("h_max", false, |p| p.solver.h_max *= 0.5),
            ("max_steps", false, |p| p.solver.max_steps += 1),
            ("kc1 to -0", false, |p| p.joints[0].kc = -0.0),
            ("bm2 to -0", false, |p| p.joints[1].bm = -0.0),
        ];
        fn swap(m: JointModel) -> JointModel {
            match m {
                JointModel::Rigid => JointModel::Flexible,
                _ => JointModel::Rigid,
            }
        }
        let mut seed = 0x5851_f42d_4c95_7f2du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let smooth = [JointModel::Rigid, JointModel::Flexible];
        let mut sensitive = vec![false; fields.len()];
        for m0 in smooth {
            for m1 in smooth {
                for (decoupled, g) in [(false, 0.0), (true, 0.0), (false, 9.81), (true, -0.0)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    let mut base = Robot::new(p).unwrap();
                    for _ in 0..40 {
                        base.hy.x = std::array::from_fn(|i| {
                            if i < 2 {
                                3.0 * next()
                            } else {
                                20.0 * next() * next()
                            }
                        });
                        let tau = [10.0 * next(), 10.0 * next()];
                        for (k, (name, in_key, perturb)) in fields.iter().enumerate() {
                            let mut other = base.clone();
                            perturb(&mut other.params);
                            // The modes follow the models (as a new robot's would).
                            other.hy.modes =
                                other.params.joints.each_ref().map(|j| match j.model {
                                    JointModel::Flexible => JointMode::Flexible,
                                    _ => JointMode::Rigid,
                                });
                            let want = Outputs::bit_pattern(&other.outputs(tau));
                            let mut cache = OutputsCache::default();
                            base.outputs_cached(&mut cache, tau);
                            let got = Outputs::bit_pattern(&other.outputs_cached(&mut cache, tau));
                            assert_eq!(got, want, "{name}");
                            let same_key = Key::of(&other) == Key::of(&base);
                            assert_eq!(Key::of(&base).is_of(&other), same_key, "{name}");
                            assert!(Key::of(&other).is_of(&other), "{name}");
                            if *in_key {
                                assert!(!same_key, "{name} is not in the key");
                                sensitive[k] |= want != Outputs::bit_pattern(&base.outputs(tau));
                            } else {
                                assert!(same_key, "{name}");
                                assert_eq!(
                                    want,
                                    Outputs::bit_pattern(&base.outputs(tau)),
                                    "{name} is not in the key but changes the outputs"
                                );
                            }
                        }
                    }
                }
            }
        }
        // Each parameter of the key does change the outputs somewhere (but the sign of
        // a zero gravity, which only has to change the key).
        for (k, (name, in_key, _)) in fields.iter().enumerate() {
            if *in_key && *name != "g sign of zero" {
                assert!(sensitive[k], "{name} never changed the outputs");
            }
        }
    }

    /// A stuck friction joint that the torque breaks away: `outputs_cached` reports the
    /// sliding acceleration of the settled mode (the full path), as `outputs` does, and
    /// it differs from the stuck one.
    #[test]
    fn outputs_cached_settles_joints_with_modes() {
        let mut p = RobotParams::default();
        p.joints[0].model = JointModel::Friction;
        let robot = Robot::new(p).unwrap();
        assert_eq!(robot.modes()[0], JointMode::Stuck);
        let mut cache = OutputsCache::default();
        for tau in [[1.0, 0.0], [50.0, 0.0], [-50.0, 3.0], [2.0, 0.0]] {
            let want = robot.outputs(tau);
            let got = robot.outputs_cached(&mut cache, tau);
            assert_eq!(Outputs::bit_pattern(&got), Outputs::bit_pattern(&want));
            assert!(!cache.is_filled());
            let breaks_away = tau[0].abs() > robot.params().joints[0].fs;
            assert_eq!(got.ddq[0] != 0.0, breaks_away, "{tau:?}: {got:?}");
        }
    }
}
