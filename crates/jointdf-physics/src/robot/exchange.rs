//! The arm for an FMI 2.0 Model Exchange importer: its continuous state in the layout
//! of the FMU ([`ME_STATES`] values), the derivatives and the [`ME_EVENT_INDICATORS`]
//! event indicators with the modes held, the event update (the resets of the crossed
//! indicators and the settling of the modes), and the directional derivatives.
//!
//! # State layout
//!
//! `[q1, dq1, qrel1, dqrel1, q2, ...]`: per joint the link angle and velocity, and the
//! motor **relative to the link**, `qrel = qm - q` and `dqrel = dqm - dq` (the position in
//! the play, the spring's deflection), the derivatives `[dq1, ddq1, dqrel1, ddqrel1, q2,
//! ...]`. Relative, because an importer's integrator controls the error of each state
//! relative to its own size (and its nominal, [`Robot::me_nominals`]): a rebound off a
//! wall is an excursion of `qm - q` far below `|q|`, which an importer that integrates `qm`
//! and `q` separately cannot resolve (its error in the difference is ~rtol `|q|`), as the
//! Co-Simulation integrator, which carries the offset itself, does. For a joint whose
//! motor is locked to its link (rigid, friction, backlash in contact) the relative states
//! are **slaved**: `qrel = 0` (`side h/2` in contact), `dqrel = 0`, their derivatives 0,
//! and a value an importer sets for them is ignored (replaced by the slaved value). A
//! stuck friction joint's velocity is slaved to 0 in the same way (the stick constraint).
//!
//! # Events
//!
//! The indicators are the integrator's event functions (`Sys::event_functions`): a
//! sliding joint's velocity along its direction, a stuck joint's margin `Fs - |hold|`,
//! the distances to both sides of the play in free play, the contact torque along its
//! side in contact, 1 otherwise. In a settled state they are all `>= 0`; an event is one
//! going below 0. [`Robot::me_event_update`] takes the indicators that are `<= 0` at the
//! current state as the crossed ones (the importer has located the root and stands on
//! its far side or on it), and a backlash side's indicator that is `> 0` but falls to 0
//! within the importer's root resolution ([`ME_ROOT_TIME`]: it stands on the near
//! side, as fmpy's CVode may, counting the root as passed), applies their resets in index order (re-evaluating the
//! indicators after each, as a reset may move the other joint), then settles the modes
//! for the current torques with the accumulation rule of Co-Simulation, so an importer
//! never grinds on a Zeno impact sequence. A reset the state does not confirm (an
//! indicator at exactly 0 moving away) changes nothing. Impacts are counted as in
//! [`Robot::advance`].
//!
//! # Rebounds: the apex event (Model Exchange only)
//!
//! An impact that rebounds leaves the joint exactly at its side of the play: its
//! distance indicator would sit at exactly 0 after the event. Importers do not see a
//! clean crossing from there: fmpy's CVode reports a spurious root 1e-12 s later (a
//! second event per impact) and misses a rebound that returns within its first step
//! after the restart (the link then passes through the wall: the indicator stays < 0,
//! no crossing, and the next event of the other joint applies a late impact that
//! injects energy), and a fixed-step master with fmpy's rule ("from > 0 to <= 0") never
//! counts "0 -> < 0". So after an impact that rebounds, the indicator of that side is
//! the **separating relative velocity** `-s (dqm - dq)` (the derivative of the distance,
//! positive) until it crosses 0, the **apex** of the rebound (an event that changes no state),
//! and the distance again from there (> 0: the excursion), whose crossing is the next
//! impact. Two events per rebound, each a crossing from > 0 (`Robot::me_rebound` holds
//! the side; [`Robot::advance`] never sets it, Co-Simulation is unchanged). An impulse
//! at the other joint of the coupled arm that turns a rebounding joint back is its
//! apex too (settled at that event update); an apex whose excursion the importer's
//! state does not resolve (the distance `<= 0` there) is an impact at once, under the
//! accumulation rule. A contact that opens leaves the joint at its side at relative
//! velocity 0 with a separating acceleration: its distance indicator starts at 0 and
//! grows, no rebound (nothing returns within a step).
//!
//! An importer resolves a rebound if its excursion `v^2 / (2 a)` is above its error in
//! `qrel` (CVode at rtol 1e-10 with the nominal `h/2`: ~1e-12 rad); a sequence is merged
//! into contact, in both interfaces, once a rebound's return time falls below
//! [`ACCUMULATION_TIME`](super::impact::ACCUMULATION_TIME), where its excursion is still
//! far above that error, so an importer counts the impacts Co-Simulation counts.

use super::arm::Robot;
use super::dynamics::{Sys, dynamics};
use super::model::{Consts, ID, IDQ, IQ, IW, JointConsts, rows};
use super::modes::JointMode;
use super::outputs::{Outputs, outputs_of};
use super::params::JointModel;
use crate::ode::MAX_EVENTS;
use jointdf_util::solve2;

/// Number of continuous states of the Model Exchange view of the arm.
pub const ME_STATES: usize = 8;
/// Number of event indicators of the Model Exchange view (two per joint).
pub const ME_EVENT_INDICATORS: usize = 4;

/// Time resolution (s, relative to `1 + |t|`) of an importer's root location: an
/// indicator of a backlash side that is `> 0` at an event update but would reach 0
/// within it counts as crossed (see [`Robot::me_event_update`]). CVode locates roots to
/// `100 eps (|t| + |h|)`, about 2e-14 (1 + |t|); rebounds shorter than
/// [`ACCUMULATION_TIME`](super::impact::ACCUMULATION_TIME) are merged anyway.
pub const ME_ROOT_TIME: f64 = 1e-12;

/// What [`Robot::me_event_update`] (or [`Robot::me_settle`]) did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeEventUpdate {
    /// The continuous state was reset (an impact, a stop, a contact closing).
    pub states_changed: bool,
    /// A joint changed its mode (the derivatives changed discontinuously).
    pub modes_changed: bool,
    /// A rebounding side's indicator switched between the separating velocity and the
    /// distance (an impact that rebounds, an apex; see the module docs).
    pub indicators_switched: bool,
}

/// Partial derivatives of the Model Exchange derivatives at one state, modes held.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeJacobian {
    /// `dx[i][j] = d der(x_i) / d x_j` (the state layout of [`Robot::me_state`]).
    pub dx: [[f64; ME_STATES]; ME_STATES],
    /// `dtau[i][k] = d der(x_i) / d tau_k` (the derivatives are affine in the torques).
    pub dtau: [[f64; 2]; ME_STATES],
}

/// ME index of the event indicator of joint `i`'s side `s` (`+1`, `-1`) of the play.
fn rebound_index(i: usize, s: f64) -> usize {
    if s > 0.0 { 2 * i } else { 2 * i + 1 }
}

/// ME index of joint `i`'s link angle, link velocity, relative motor angle `qm - q`,
/// relative motor velocity `dqm - dq`.
const fn me(i: usize) -> [usize; 4] {
    [4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3]
}

impl Robot {
    /// The continuous state in the Model Exchange layout (see the module docs).
    pub fn me_state(&self) -> [f64; ME_STATES] {
        let x = &self.hy.x;
        let mut s = [0.0; ME_STATES];
        for i in 0..2 {
            let [q, dq, qr, dqr] = me(i);
            s[q] = x[IQ + i];
            s[dq] = x[IDQ + i];
            // As `Robot::outputs`: the motor angle is offset only for a separate body.
            if self.params.joints[i].model.has_separate_motor() {
                s[qr] = x[ID + i];
            }
            if self.hy.modes[i].separate() {
                s[dqr] = x[IW + i] - x[IDQ + i];
            }
        }
        s
    }

    /// The nominal values of [`me_state`](Self::me_state) (FMI
    /// `fmi2GetNominalsOfContinuousStates`; an importer scales its absolute tolerance by
    /// them): 1, except the relative motor angle: half the play of a backlash joint, the
    /// deflection under 1 N m (`1 / Km`) of a flexible one, each within `[1e-6, 1]`.
    pub fn me_nominals(&self) -> [f64; ME_STATES] {
        let mut n = [1.0; ME_STATES];
        for i in 0..2 {
            let jp = &self.params.joints[i];
            let scale = match jp.model {
                JointModel::Backlash if jp.h > 0.0 => 0.5 * jp.h,
                JointModel::Flexible if jp.km > 0.0 => 1.0 / jp.km,
                _ => 1.0,
            };
            n[me(i)[2]] = scale.clamp(1e-6, 1.0);
        }
        n
    }

    /// Sets the continuous state from the Model Exchange layout, the modes held. Slaved
    /// values are ignored (see the module docs). A separate motor's velocity is carried
    /// as `dq + dqrel` (rounded once), so the derivatives are a function of the values
    /// set (an integrator that goes back to a state gets the derivatives it had there);
    /// the event update leaves the motor velocities in that form, so `set(get())` changes
    /// nothing. Refused, changing nothing, when a value is not finite.
    pub fn set_me_state(&mut self, s: &[f64; ME_STATES]) -> Result<(), String> {
        if let Some(k) = s.iter().position(|v| !v.is_finite()) {
            return Err(format!("continuous state {k} = {} is not finite", s[k]));
        }
        let x = &mut self.hy.x;
        for i in 0..2 {
            let [q, dq, qr, dqr] = me(i);
            let mode = self.hy.modes[i];
            x[IQ + i] = s[q];
            x[IDQ + i] = if mode == JointMode::Stuck { 0.0 } else { s[dq] };
            if mode.separate() {
                x[ID + i] = s[qr];
                x[IW + i] = x[IDQ + i] + s[dqr];
            } else if mode.contact_side().is_some() {
                // The gap stays at its side, the motor velocity follows the link's.
                x[IW + i] = x[IDQ + i];
            }
        }
        Ok(())
    }

    /// Sets the time (FMI `fmi2SetTime`); refused when not finite.
    pub fn set_time(&mut self, t: f64) -> Result<(), String> {
        if !t.is_finite() {
            return Err(format!("time {t} is not finite"));
        }
        self.t = t;
        Ok(())
    }

    /// The derivatives of [`me_state`](Self::me_state) at the current state for the
    /// torques `tau`, the modes held: the same [`dynamics`] as the integrator's right-hand
    /// side, bit for bit (tested).
    pub fn me_derivatives(&self, tau: [f64; 2]) -> [f64; ME_STATES] {
        let c = self.consts();
        let x = &self.hy.x;
        let d = dynamics(&c, &self.hy.modes, x, tau);
        let mut ds = [0.0; ME_STATES];
        for i in 0..2 {
            let [q, dq, qr, dqr] = me(i);
            ds[q] = x[IDQ + i];
            ds[dq] = d.ddq[i];
            // A locked motor's relative states are constant (0, or the side in contact).
            if self.hy.modes[i].separate() {
                ds[qr] = x[IW + i] - x[IDQ + i];
                ds[dqr] = d.ddqm[i] - d.ddq[i];
            }
        }
        ds
    }

    /// The event indicators at the current state for the torques `tau`, the modes held
    /// (see the module docs).
    pub fn me_event_indicators(&self, tau: [f64; 2]) -> [f64; ME_EVENT_INDICATORS] {
        self.me_indicators(&self.consts(), tau)
    }

    /// The integrator's event functions, except that the side a joint rebounds from
    /// (before the apex) has the separating relative velocity.
    fn me_indicators(&self, c: &Consts, tau: [f64; 2]) -> [f64; ME_EVENT_INDICATORS] {
        let mut g = [0.0; MAX_EVENTS];
        Sys::new(c, self.hy.modes, tau).event_functions(&self.hy.x, &mut g);
        let mut z = [g[0], g[1], g[2], g[3]];
        for i in 0..2 {
            let s = self.me_rebound[i];
            if s != 0.0 {
                // d/dt of the distance `h/2 - s (qm - q)` to the side `s`.
                z[rebound_index(i, s)] = -s * (self.hy.x[IW + i] - self.hy.x[IDQ + i]);
            }
        }
        z
    }

    /// Whether indicator `k` counts as crossed at an event update: `<= 0`, or, for a
    /// side of a backlash joint in free play (its distance, or its separating velocity
    /// before the apex) falling to 0, `> 0` by less than it falls in
    /// [`ME_ROOT_TIME`]` (1 + |t|)` plus the rounding of the state (the importer located the root and stands on its near side: fmpy's CVode reports
    /// such a state and then counts the root as passed, so refusing the reset there let
    /// the motor through the wall without another event).
    fn me_crossed(&self, c: &Consts, tau: [f64; 2], k: usize) -> bool {
        let z = self.me_indicators(c, tau)[k];
        if z <= 0.0 {
            return true;
        }
        let i = k / 2;
        if c.j[i].model != JointModel::Backlash || self.hy.modes[i] != JointMode::Free {
            return false;
        }
        let s = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        let x = &self.hy.x;
        // The rate of the indicator (d/dt of the separating velocity `-s (dqm - dq)`
        // before the apex, of the distance `h/2 - s (qm - q)` after it) and its rounding
        // (the relative velocity is carried as two absolute ones).
        let (rate, rounding) = if self.me_rebound[i] == s {
            let d = dynamics(c, &self.hy.modes, x, tau);
            let v = x[IW + i].abs() + x[IDQ + i].abs();
            (-s * (d.ddqm[i] - d.ddq[i]), v)
        } else {
            (-s * (x[IW + i] - x[IDQ + i]), x[ID + i].abs())
        };
        rate < 0.0
            && z <= -rate * ME_ROOT_TIME * (1.0 + self.t.abs()) + 4.0 * f64::EPSILON * rounding
    }

    /// After an event update: a backlash joint in free play at a side of its play (just
    /// off an impact) moving away from it rebounds from that side; one at a side not
    /// moving away does not; one inside its play keeps its rebound while it still moves
    /// away from that side (an impulse at the other joint of the coupled arm may have
    /// turned it back: that is its apex); a joint not in free play does not rebound.
    fn me_update_rebounds(&mut self, c: &Consts) {
        for i in 0..2 {
            let jc = &c.j[i];
            if jc.model != JointModel::Backlash || self.hy.modes[i] != JointMode::Free {
                self.me_rebound[i] = 0.0;
                continue;
            }
            let (hh, d) = (jc.half_h, self.hy.x[ID + i]);
            // No play: the sides coincide, the distances are the only indicators.
            let side = if hh <= 0.0 {
                self.me_rebound[i] = 0.0;
                continue;
            } else if d >= hh {
                1.0
            } else if d <= -hh {
                -1.0
            } else {
                // In flight: an impulse at the other joint may have turned it back.
                self.me_rebound[i]
            };
            let separating = -side * (self.hy.x[IW + i] - self.hy.x[IDQ + i]);
            self.me_rebound[i] = if side != 0.0 && separating > 0.0 {
                side
            } else {
                0.0
            };
        }
    }

    /// The outputs at the current state for the torques `tau`, the modes held (in
    /// Model Exchange `ddq` is the derivative of `dq`; [`outputs`](Self::outputs) settles
    /// the modes for `tau` first, which the event update does here).
    pub fn me_outputs(&self, tau: [f64; 2]) -> Outputs {
        outputs_of(&self.consts(), &self.hy, tau)
    }

    /// Makes the modes consistent with the state and the torques `tau` (after
    /// initialization, and at every event update): what [`advance`](Self::advance) does
    /// at its start. Refused for non-finite torques.
    pub fn me_settle(&mut self, tau: [f64; 2]) -> Result<MeEventUpdate, String> {
        self.me_update(tau, false)
    }

    /// The event update of Model Exchange at the current time and state for the torques
    /// `tau`: the resets of the crossed indicators (those `<= 0`, and a backlash side's
    /// that falls to 0 within [`ME_ROOT_TIME`]), then
    /// [`me_settle`](Self::me_settle) (see the module docs). Refused for non-finite
    /// torques.
    pub fn me_event_update(&mut self, tau: [f64; 2]) -> Result<MeEventUpdate, String> {
        self.me_update(tau, true)
    }

    fn me_update(&mut self, tau: [f64; 2], events: bool) -> Result<MeEventUpdate, String> {
        if !tau.iter().all(|v| v.is_finite()) {
            return Err(format!("the torques {tau:?} are not finite"));
        }
        let c = self.consts();
        let (x0, modes0) = (self.hy.x, self.hy.modes);
        let rebound0 = self.me_rebound;
        if events {
            for k in 0..ME_EVENT_INDICATORS {
                if !self.me_crossed(&c, tau, k) {
                    continue;
                }
                let i = k / 2;
                if self.me_rebound[i] != 0.0 && rebound_index(i, self.me_rebound[i]) == k {
                    // The apex: the side's indicator is its distance again, an impact
                    // only if the excursion is below the state's resolution.
                    self.me_rebound[i] = 0.0;
                    if !self.me_crossed(&c, tau, k) {
                        continue;
                    }
                }
                self.hy.handle_event(&c, k, tau, self.t);
            }
        }
        self.hy.settle(&c, tau, self.t);
        self.me_update_rebounds(&c);
        // The motor velocities as `set_me_state` leaves them, `dq + dqrel` (rounding
        // once more is idempotent: `set(get())` then changes nothing).
        for i in 0..2 {
            if self.hy.modes[i].separate() {
                let x = &mut self.hy.x;
                x[IW + i] = x[IDQ + i] + (x[IW + i] - x[IDQ + i]);
            }
        }
        // The step cap of a rebound is for the internal integrator; the importer's own
        // root finding locates the return.
        self.hy.cap = None;
        // The solver's memory belongs to the state before the reset.
        self.solver.invalidate();
        self.sin_cos_q2 = c.sin_cos_q2;
        Ok(MeEventUpdate {
            states_changed: self.hy.x.map(f64::to_bits) != x0.map(f64::to_bits),
            modes_changed: self.hy.modes != modes0,
            indicators_switched: self.me_rebound != rebound0,
        })
    }

    /// The partial derivatives of [`me_derivatives`](Self::me_derivatives) with respect
    /// to the state and the torques, analytic, the modes held: columns of slaved values
    /// are 0 (they are ignored on set). `d ddq / d tau` is the inverse of the link inertia
    /// restricted to the joints that are not stuck.
    pub fn me_jacobian(&self, tau: [f64; 2]) -> MeJacobian {
        let c = Consts::new(&self.params);
        let modes = self.hy.modes;
        let x = &self.hy.x;
        // Internal columns: x[0..8] then tau[0..2]; rows ddq0, ddq1, ddqm0, ddqm1.
        let acc = acceleration_partials(&c, &modes, x, tau);
        let mut jac = MeJacobian::default();
        for i in 0..2 {
            let [q, dq, qr, dqr] = me(i);
            // der(q) = dq; der(dq) = ddq.
            if modes[i] != JointMode::Stuck {
                jac.dx[q][dq] = 1.0;
            }
            jac.dx[dq] = to_me_columns(&modes, &acc[i]);
            jac.dtau[dq] = [acc[i][8], acc[i][9]];
            // der(qrel) = dqrel; der(dqrel) = ddqm - ddq (0 for a locked motor).
            if modes[i].separate() {
                jac.dx[qr][dqr] = 1.0;
                let rel: [f64; 10] = std::array::from_fn(|k| acc[2 + i][k] - acc[i][k]);
                jac.dx[dqr] = to_me_columns(&modes, &rel);
                jac.dtau[dqr] = [rel[8], rel[9]];
            }
        }
        jac
    }

    /// The gradient of the energy output with respect to [`me_state`](Self::me_state)
    /// (slaved columns 0).
    pub fn me_energy_gradient(&self) -> [f64; ME_STATES] {
        let c = Consts::new(&self.params);
        let x = &self.hy.x;
        let dq = [x[IDQ], x[IDQ + 1]];
        let m = c.mass(x[IQ + 1]);
        let s2 = if c.a2 != 0.0 { x[IQ + 1].sin() } else { 0.0 };
        let mut e = [0.0; 8];
        e[IDQ] = m[0] * dq[0] + m[1] * dq[1];
        e[IDQ + 1] = m[1] * dq[0] + m[2] * dq[1];
        e[IQ + 1] = -c.a2 * s2 * (dq[0] * dq[0] + dq[0] * dq[1]);
        if c.gc1 != 0.0 || c.gc2 != 0.0 {
            let c12 = (x[IQ] + x[IQ + 1]).cos();
            e[IQ] += c.gc1 * x[IQ].cos() + c.gc2 * c12;
            e[IQ + 1] += c.gc2 * c12;
        }
        for i in 0..2 {
            let jc = &c.j[i];
            if jc.model.has_separate_motor() {
                if self.hy.modes[i].separate() {
                    e[IW + i] = jc.jm * x[IW + i];
                } else {
                    e[IDQ + i] += jc.jm * dq[i];
                }
            }
            if jc.model == super::params::JointModel::Flexible {
                e[ID + i] = jc.km * x[ID + i];
            }
        }
        let mut full = [0.0; 10];
        full[..8].copy_from_slice(&e);
        to_me_columns(&self.hy.modes, &full)
    }
}

/// A row of partial derivatives over the internal state (`[q, dq, qm - q, dqm]`, then
/// the torques) as one over the Model Exchange state: the internal offset is `qrel`, and
/// a separate motor's velocity `dq + dqrel` moves with the link velocity too; slaved
/// columns are 0.
fn to_me_columns(modes: &[JointMode; 2], row: &[f64; 10]) -> [f64; ME_STATES] {
    let mut out = [0.0; ME_STATES];
    for i in 0..2 {
        let [q, dq, qr, dqr] = me(i);
        out[q] = row[IQ + i];
        let sep = modes[i].separate();
        if modes[i] != JointMode::Stuck {
            out[dq] = row[IDQ + i] + if sep { row[IW + i] } else { 0.0 };
        }
        if sep {
            out[qr] = row[ID + i];
            out[dqr] = row[IW + i];
        }
    }
    out
}

/// The partial derivatives of [`dynamics`]'s `[ddq0, ddq1, ddqm0, ddqm1]` with respect
/// to the internal state and the torques (columns `x[0..8]`, `tau[0..2]`): differentiating
/// `A q'' = b` (rows of stuck joints removed, their `q''` fixed at 0) gives
/// `A d q'' = d b - (d A) q''`.
fn acceleration_partials(
    c: &Consts,
    modes: &[JointMode; 2],
    x: &[f64; 8],
    tau: [f64; 2],
) -> [[f64; 10]; 4] {
    let d = dynamics(c, modes, x, tau);
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let (mut a, _) = c.mass_bias(q, dq);
    for i in 0..2 {
        if modes[i].contact_side().is_some() {
            a[2 * i] += c.j[i].jm;
        }
    }
    let s2 = if c.a2 != 0.0 { q[1].sin() } else { 0.0 };
    let db = rhs_partials(c, modes, q, dq);
    // d A / d q2 = [-2 a2 s2, -a2 s2, 0].
    let da = [-2.0 * c.a2 * s2, -c.a2 * s2];
    let stuck = [modes[0] == JointMode::Stuck, modes[1] == JointMode::Stuck];
    let mut out = [[0.0; 10]; 4];
    for col in 0..10 {
        let mut r = db[col];
        if col == IQ + 1 {
            r[0] -= da[0] * d.ddq[0] + da[1] * d.ddq[1];
            r[1] -= da[1] * d.ddq[0];
        }
        let dd = match stuck {
            [false, false] => solve2(&rows(&a), r),
            [true, false] => [0.0, r[1] / a[2]],
            [false, true] => [r[0] / a[0], 0.0],
            [true, true] => [0.0, 0.0],
        };
        out[0][col] = dd[0];
        out[1][col] = dd[1];
        for i in 0..2 {
            out[2 + i][col] = motor_partial(&c.j[i], modes[i], i, col, dd[i]);
        }
    }
    out
}

/// `d b / d column` of `A q'' = b`, `b = -bias + u` (columns `x[0..8]`, `tau[0..2]`).
fn rhs_partials(c: &Consts, modes: &[JointMode; 2], q: [f64; 2], dq: [f64; 2]) -> [[f64; 2]; 10] {
    let (s2, c2) = if c.a2 != 0.0 {
        q[1].sin_cos()
    } else {
        (0.0, 0.0)
    };
    let mut db = [[0.0; 2]; 10];
    db[IQ + 1][0] = c.a2 * c2 * (dq[1] * dq[1] + 2.0 * dq[0] * dq[1]);
    db[IQ + 1][1] = -c.a2 * c2 * dq[0] * dq[0];
    db[IDQ][0] = 2.0 * c.a2 * s2 * dq[1];
    db[IDQ + 1][0] = 2.0 * c.a2 * s2 * (dq[1] + dq[0]);
    db[IDQ][1] = -2.0 * c.a2 * s2 * dq[0];
    if c.gc1 != 0.0 || c.gc2 != 0.0 {
        let s1 = q[0].sin();
        let s12 = (q[0] + q[1]).sin();
        db[IQ][0] += c.gc1 * s1 + c.gc2 * s12;
        db[IQ + 1][0] += c.gc2 * s12;
        db[IQ][1] += c.gc2 * s12;
        db[IQ + 1][1] += c.gc2 * s12;
    }
    for i in 0..2 {
        let jc = &c.j[i];
        match modes[i] {
            JointMode::Rigid | JointMode::Stuck => db[8 + i][i] += 1.0,
            JointMode::ContactPos | JointMode::ContactNeg => db[8 + i][i] += 1.0,
            JointMode::SlidingPos | JointMode::SlidingNeg => {
                db[8 + i][i] += 1.0;
                db[IDQ + i][i] -= jc.bv;
            }
            JointMode::Free => {}
            JointMode::Flexible => db[ID + i][i] += jc.km,
        }
    }
    db
}

/// `d qm_i'' / d column` of joint `i` in `mode`: its own motor equation when the motor
/// moves apart from the link (free play, flexible), else the link's `dd_i`.
fn motor_partial(jc: &JointConsts, mode: JointMode, i: usize, col: usize, dd_i: f64) -> f64 {
    match mode {
        JointMode::Free => {
            if col == 8 + i {
                1.0 / jc.jm
            } else {
                0.0
            }
        }
        JointMode::Flexible => {
            if col == 8 + i {
                1.0 / jc.jm
            } else if col == IW + i {
                -jc.bm / jc.jm
            } else if col == ID + i {
                -jc.km / jc.jm
            } else {
                0.0
            }
        }
        _ => dd_i,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::OdeSystem;
    use crate::robot::params::RobotParams;
    use crate::robot::testutil::{MODELS, modes_of, uniform};

    /// Every pair of joint models and of their modes, coupled with gravity and
    /// decoupled, at random states: `(robot, tau)` with the modes forced.
    fn cases(seed: u64, per_pair: usize) -> Vec<(Robot, [f64; 2])> {
        let mut next = uniform(seed);
        let mut out = Vec::new();
        for m0 in MODELS {
            for m1 in MODELS {
                for (decoupled, g) in [(false, 9.81), (true, 0.0)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    for &mode0 in &modes_of(m0) {
                        for &mode1 in &modes_of(m1) {
                            for _ in 0..per_pair {
                                let mut r = Robot::new(p.clone()).unwrap();
                                r.hy.modes = [mode0, mode1];
                                r.hy.x = std::array::from_fn(|k| {
                                    if k < 2 { 3.0 * next() } else { 2.0 * next() }
                                });
                                for i in 0..2 {
                                    let hh = 0.5 * p.joints[i].h;
                                    match r.hy.modes[i] {
                                        JointMode::Stuck => r.hy.x[IDQ + i] = 0.0,
                                        JointMode::ContactPos => r.hy.x[ID + i] = hh,
                                        JointMode::ContactNeg => r.hy.x[ID + i] = -hh,
                                        JointMode::Free => r.hy.x[ID + i] = hh * next(),
                                        JointMode::Flexible => r.hy.x[ID + i] *= 1e-3,
                                        _ => r.hy.x[ID + i] = 0.0,
                                    }
                                    if !r.hy.modes[i].separate() {
                                        r.hy.x[IW + i] = r.hy.x[IDQ + i];
                                    }
                                }
                                out.push((r, [10.0 * next(), 10.0 * next()]));
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// The ME derivatives are the integrator's right-hand side bit for bit (the link
    /// components, and the motor velocity's derivative where the integrator carries
    /// it), the locked motors' derivatives the link's, and the indicators the
    /// integrator's event functions bit for bit.
    #[test]
    fn derivatives_and_indicators_are_the_integrators_bit_for_bit() {
        for (r, tau) in cases(0x5eed_0001, 20) {
            let c = Consts::new(&r.params);
            let sys = Sys::new(&c, r.hy.modes, tau);
            let mut dx = [0.0; 8];
            sys.rhs(0.0, &r.hy.x, &mut dx);
            let ds = r.me_derivatives(tau);
            let bits = |v: f64| v.to_bits();
            for i in 0..2 {
                let [q, dq, qr, dqr] = me(i);
                let ctx = format!("{:?} joint {i} at {:?}", r.hy.modes, r.hy.x);
                assert_eq!(bits(ds[q]), bits(dx[IQ + i]), "{ctx}");
                assert_eq!(bits(ds[dq]), bits(dx[IDQ + i]), "{ctx}");
                let mode = r.hy.modes[i];
                if mode.separate() {
                    // The integrator carries the offset itself, and the motor velocity.
                    assert_eq!(bits(ds[qr]), bits(dx[ID + i]), "{ctx}");
                    assert_eq!(bits(ds[dqr]), bits(dx[IW + i] - dx[IDQ + i]), "{ctx}");
                } else {
                    assert_eq!(dx[ID + i], 0.0, "{ctx}");
                    assert_eq!((ds[qr], ds[dqr]), (0.0, 0.0), "{ctx}");
                }
            }
            let mut g = [0.0; MAX_EVENTS];
            sys.event_functions(&r.hy.x, &mut g);
            let z = r.me_event_indicators(tau);
            assert_eq!(z.map(bits), [g[0], g[1], g[2], g[3]].map(bits));
        }
    }

    /// Central differences of `me_derivatives` through `set_me_state` (and of the
    /// energy) agree with the analytic partials, for every pair of modes.
    #[test]
    fn jacobian_matches_central_differences() {
        let mut worst: f64 = 0.0;
        for (r, tau) in cases(0x5eed_0002, 4) {
            let jac = r.me_jacobian(tau);
            let grad = r.me_energy_gradient();
            let s = r.me_state();
            for j in 0..ME_STATES {
                let h = 1e-6 * (1.0 + s[j].abs());
                let at = |v: f64| {
                    let mut w = r.clone();
                    let mut sv = s;
                    sv[j] = v;
                    w.set_me_state(&sv).unwrap();
                    (w.me_derivatives(tau), w.me_outputs(tau).energy)
                };
                let ((fp, ep), (fm, em)) = (at(s[j] + h), at(s[j] - h));
                for i in 0..ME_STATES {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let err = (fd - jac.dx[i][j]).abs() / (1.0 + fd.abs());
                    worst = worst.max(err);
                    assert!(
                        err < 1e-6,
                        "{:?} d{i}/d{j}: {} vs fd {fd}",
                        r.hy.modes,
                        jac.dx[i][j]
                    );
                }
                let fd = (ep - em) / (2.0 * h);
                assert!(
                    (fd - grad[j]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "dE/d{j}: {} vs {fd}",
                    grad[j]
                );
            }
            for k in 0..2 {
                let at = |v: f64| {
                    let mut t = tau;
                    t[k] = v;
                    r.me_derivatives(t)
                };
                let (fp, fm) = (at(tau[k] + 1e-3), at(tau[k] - 1e-3));
                for i in 0..ME_STATES {
                    let fd = (fp[i] - fm[i]) / 2e-3;
                    assert!(
                        (fd - jac.dtau[i][k]).abs() < 1e-9 * (1.0 + fd.abs()),
                        "d{i}/dtau{k}"
                    );
                }
            }
        }
        println!("worst relative deviation from central differences: {worst:e}");
    }

    /// `set_me_state` ignores slaved values, keeps `set(get())` exact, refuses
    /// non-finite values without changing anything; `set_time` refuses non-finite times.
    #[test]
    fn state_setter_slaves_locked_motors_and_refuses_non_finite_values() {
        for (mut r, tau) in cases(0x5eed_0003, 2) {
            // A state the importer set (or the event update left): `set(get())` is exact.
            let s = r.me_state();
            r.set_me_state(&s).unwrap();
            let before = r.clone();
            let s = r.me_state();
            r.set_me_state(&s).unwrap();
            assert_eq!(r.hy.x.map(f64::to_bits), before.hy.x.map(f64::to_bits));
            // Going back to a state gives the derivatives it had (a rejected step).
            let d0 = r.me_derivatives(tau);
            let mut other = s;
            for v in &mut other {
                *v = *v * 1.37 + 0.011;
            }
            r.set_me_state(&other).unwrap();
            r.set_me_state(&s).unwrap();
            assert_eq!(
                r.me_derivatives(tau).map(f64::to_bits),
                d0.map(f64::to_bits)
            );
            assert_eq!(r.hy.x.map(f64::to_bits), before.hy.x.map(f64::to_bits));
            let mut bad = s;
            bad[5] = f64::NAN;
            assert!(r.set_me_state(&bad).unwrap_err().contains("state 5"));
            assert_eq!(r, before);
            let mut moved = s.map(|v| v + 0.25);
            r.set_me_state(&moved).unwrap();
            let got = r.me_state();
            for i in 0..2 {
                let [q, dq, qr, dqr] = me(i);
                let mode = r.hy.modes[i];
                if mode == JointMode::Stuck {
                    moved[dq] = 0.0;
                }
                assert_eq!(got[q], moved[q]);
                assert_eq!(got[dq], moved[dq]);
                if mode.separate() {
                    assert_eq!(got[qr], moved[qr]);
                    // `dqm = dq + dqrel` is carried: one rounding of the sum.
                    let round = 4.0 * f64::EPSILON * (moved[dq].abs() + moved[dqr].abs());
                    assert!((got[dqr] - moved[dqr]).abs() <= round, "{mode:?}");
                } else {
                    let off = mode
                        .contact_side()
                        .map_or(0.0, |s| s * 0.5 * r.params.joints[i].h);
                    assert_eq!(got[qr], off, "{mode:?}");
                    assert_eq!(got[dqr], 0.0, "{mode:?}");
                }
            }
        }
        let mut r = Robot::new(RobotParams::default()).unwrap();
        assert!(r.set_time(f64::INFINITY).is_err());
        r.set_time(2.5).unwrap();
        assert_eq!(r.time(), 2.5);
    }
}
