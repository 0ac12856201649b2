//! A friction joint with stiction under a PID, as a piecewise-linear hybrid system whose
//! flow is exact: the decoupled joint, or the joint on the coupled arm linearized at rest
//! at the references (the velocity terms dropped, `C2 = cos(q_ref2)`), the other joint
//! rigid under its own PID. [`crate::stick_slip_orbit`] finds the periodic orbits.
//!
//! # The model
//!
//! Error coordinates, `e = q_ref - q` for both joints, the state
//! `x = [z_t, e_t, v_t, z_o, e_o, v_o]` (`z` the PID's integral of `e`, `v = e'`; `t` the
//! joint under test, `o` the other). The torques `tau = sat(Kp e + Ki z + Kd v, tau_max)`;
//! the friction of the joint under test `Kc sgn(q') + Bv q'` while it slips (docs/model.md
//! sec. 2). With the mass matrix `M` at the references (motors locked on the links):
//!
//! * **slip** (sign `s = sgn(v_t)`): `M [v_t', v_o'] = [-tau_t - Kc s - Bv v_t, -tau_o]`;
//! * **stick** (`v_t = 0`, `e_t` constant): `m_oo v_o' = -tau_o`; the torque the joint
//!   must hold, as the physics crate's Robot computes it, is
//!   `hold = tau_t - m_to tau_o / m_oo`;
//! * **events**: a slip **stops** where `v_t` returns to 0 (then the joint sticks if
//!   `|hold| <= Fs`, else slips on towards `sgn(hold)`, as the Robot's settle does); a
//!   stuck joint **breaks away** when `|hold|` reaches `Fs`, and slips towards
//!   `sgn(hold)` (`s = -sgn(hold)` in error coordinates); a torque enters or leaves its
//!   **saturation**.
//!
//! Between events the flow is linear with a constant input, `x' = A x + b`: it is the
//! matrix exponential of the augmented `7 x 7` matrix `[[A, b], [0, 0]]` (nalgebra's
//! Pade approximant with scaling and squaring: exact to rounding, ~1e-15 relative). The
//! events are linear forms of the state, looked for every `probe` along the exact flow
//! and located by the Illinois method on the exact flow to 1e-14 s; the state returned is
//! the one just past the event (so the mode that follows is consistent with it). A
//! crossing pair within one probe interval would be missed: the probe (10 ms in slip) is
//! far below the loop's time scales (`sqrt(J / Kp)` ~ 0.4 s for the study's PID).
#![allow(clippy::needless_range_loop)]

use jointdf_physics::controllers::PidParams;
use jointdf_physics::robot::RobotParams;
use nalgebra::{SMatrix, SVector};

type M7 = SMatrix<f64, 7, 7>;
type V7 = SVector<f64, 7>;

/// The state `[z_t, e_t, v_t, z_o, e_o, v_o]`.
pub type State = [f64; 6];

/// The joint's friction mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// At rest, the integral winding.
    Stuck,
    /// Slipping with `sgn(v_t) = s` (`+1` or `-1`; `v_t = e_t'`).
    Slip(f64),
}

/// What ended a piece of the flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// A slip's velocity returned to 0.
    Stop,
    /// A stuck joint's `|hold|` reached `Fs`.
    Breakaway,
    /// A torque entered or left its saturation.
    Saturation,
}

/// One stretch of the flow with a fixed mode and saturation pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub mode: Mode,
    /// Saturation of `[tau_t, tau_o]`: `-1`, `0` or `+1`.
    pub sat: [i8; 2],
    /// Its start state and duration.
    pub x0: State,
    pub duration: f64,
}

/// The numerics of the event location.
#[derive(Clone, Debug, PartialEq)]
pub struct Numerics {
    /// Probe interval of the events while slipping [s].
    pub probe: f64,
    /// Probe interval while stuck [s] (the decoupled joint's hold is linear in time
    /// there, so the probe grows with the expected dwell).
    pub stick_probe: f64,
    /// Longest slip and longest dwell [s] before the flow gives up.
    pub max_slip: f64,
    pub max_dwell: f64,
}

impl Default for Numerics {
    /// 10 ms, 50 ms, 200 s, 1e5 s.
    fn default() -> Self {
        Numerics {
            probe: 1e-2,
            stick_probe: 5e-2,
            max_slip: 200.0,
            max_dwell: 1e5,
        }
    }
}

/// The loop: the joint under test (friction with stiction) under its PID, and on the
/// coupled arm the other joint under its own.
#[derive(Clone, Debug, PartialEq)]
pub struct StickSlipLoop {
    /// The mass matrix `[[m_tt, m_to], [m_to, m_oo]]` at the references (joint side,
    /// motor and gear included); `m_to = 0` for the decoupled joint.
    pub m_tt: f64,
    pub m_to: f64,
    pub m_oo: f64,
    /// Coulomb level, viscous coefficient, static level of the joint under test.
    pub kc: f64,
    pub bv: f64,
    pub fs: f64,
    /// The joint under test's PID.
    pub pid: PidParams,
    /// The other joint's PID on the coupled arm; `None`: the decoupled joint (the other
    /// joint's state stays 0).
    pub other: Option<PidParams>,
    pub numerics: Numerics,
}

/// A linear event `form . [x, 1]` crossing 0 in `dir`, its kind and the saturation
/// pattern after it.
#[derive(Clone, Copy, Debug)]
struct Event {
    form: V7,
    dir: i8,
    kind: EventKind,
    sat_after: [i8; 2],
}

fn aug(x: &State) -> V7 {
    V7::from_column_slice(&[x[0], x[1], x[2], x[3], x[4], x[5], 1.0])
}

fn state(y: &V7) -> State {
    [y[0], y[1], y[2], y[3], y[4], y[5]]
}

fn crosses(dir: i8, ga: f64, gb: f64) -> bool {
    if dir > 0 {
        ga < 0.0 && gb >= 0.0
    } else {
        ga > 0.0 && gb <= 0.0
    }
}

impl StickSlipLoop {
    /// The decoupled joint `joint` (0 or 1) of `p`: `J = L + J_M` (15.75, 9.0 with the
    /// defaults), its friction parameters, under `pid`.
    pub fn decoupled(p: &RobotParams, joint: usize, pid: PidParams) -> Self {
        let j = &p.joints[joint];
        StickSlipLoop {
            m_tt: link_diagonal(p, joint) + motor(p, joint),
            m_to: 0.0,
            m_oo: link_diagonal(p, 1 - joint) + motor(p, 1 - joint),
            kc: j.kc,
            bv: j.bv,
            fs: j.fs,
            pid,
            other: None,
            numerics: Numerics::default(),
        }
    }

    /// The joint `joint` on the coupled arm `p` linearized at rest at `q2 = q_ref2`
    /// (docs/model.md sec. 1, no gravity: the loop is odd only without it), the other joint
    /// rigid under `other`.
    pub fn coupled(
        p: &RobotParams,
        joint: usize,
        pid: PidParams,
        other: PidParams,
        q_ref2: f64,
    ) -> Self {
        let a1 = (p.m1 + p.m2) * p.r1 * p.r1 + p.m2 * p.r2 * p.r2;
        let a2 = p.m2 * p.r1 * p.r2;
        let a3 = p.m2 * p.r2 * p.r2;
        let c2 = q_ref2.cos();
        let l = [a1 + 2.0 * a2 * c2, a3 + a2 * c2, a3];
        let (ltt, loo) = if joint == 0 {
            (l[0], l[2])
        } else {
            (l[2], l[0])
        };
        StickSlipLoop {
            m_tt: ltt + motor(p, joint),
            m_to: l[1],
            m_oo: loo + motor(p, 1 - joint),
            other: Some(other),
            ..Self::decoupled(p, joint, pid)
        }
    }

    /// The PID demands `Kp e + Ki z + Kd v` of both joints (0 for an absent other).
    pub fn demand(&self, x: &State) -> [f64; 2] {
        let (ft, fo) = self.demand_forms();
        let y = aug(x);
        [ft.dot(&y), fo.dot(&y)]
    }

    /// The torques `sat(demand, tau_max)`.
    pub fn torques(&self, x: &State) -> [f64; 2] {
        let u = self.demand(x);
        let lo = self.other.as_ref().map_or(0.0, |o| o.tau_max);
        [
            u[0].clamp(-self.pid.tau_max, self.pid.tau_max),
            u[1].clamp(-lo, lo),
        ]
    }

    /// The torque a stuck joint must hold, `tau_t - m_to tau_o / m_oo`.
    pub fn hold(&self, x: &State) -> f64 {
        let tau = self.torques(x);
        tau[0] - self.m_to / self.m_oo * tau[1]
    }

    /// The saturation pattern at `x` (strict: a torque at its limit is unsaturated).
    pub fn pattern(&self, x: &State) -> [i8; 2] {
        let u = self.demand(x);
        let lo = self.other.as_ref().map_or(f64::INFINITY, |o| o.tau_max);
        let p = |u: f64, l: f64| (u > l) as i8 - (u < -l) as i8;
        [p(u[0], self.pid.tau_max), p(u[1], lo)]
    }

    fn demand_forms(&self) -> (V7, V7) {
        let p = &self.pid;
        let ft = V7::from_column_slice(&[p.ki, p.kp, p.kd, 0.0, 0.0, 0.0, 0.0]);
        let fo = match &self.other {
            Some(o) => V7::from_column_slice(&[0.0, 0.0, 0.0, o.ki, o.kp, o.kd, 0.0]),
            None => V7::zeros(),
        };
        (ft, fo)
    }

    /// The torques as linear forms for a saturation pattern.
    fn torque_forms(&self, sat: [i8; 2]) -> (V7, V7) {
        let (ft, fo) = self.demand_forms();
        let level = |s: i8, l: f64| {
            let mut v = V7::zeros();
            v[6] = f64::from(s) * l;
            v
        };
        let tt = if sat[0] == 0 {
            ft
        } else {
            level(sat[0], self.pid.tau_max)
        };
        let to = match (&self.other, sat[1]) {
            (Some(o), s) if s != 0 => level(s, o.tau_max),
            _ => fo,
        };
        (tt, to)
    }

    /// The augmented matrix `[[A, b], [0, 0]]` of a mode and pattern.
    fn matrix(&self, mode: Mode, sat: [i8; 2]) -> M7 {
        let (tt, to) = self.torque_forms(sat);
        let mut a = M7::zeros();
        a[(0, 1)] = 1.0;
        a[(3, 4)] = 1.0;
        a[(4, 5)] = 1.0;
        // the generalized forces of both rows, as forms of [x, 1]
        let fo = -to;
        match mode {
            Mode::Stuck => {
                let acc_o = fo / self.m_oo;
                a.set_row(5, &acc_o.transpose());
            }
            Mode::Slip(s) => {
                a[(1, 2)] = 1.0;
                let mut ft = -tt;
                ft[2] -= self.bv;
                ft[6] -= self.kc * s;
                let det = self.m_tt * self.m_oo - self.m_to * self.m_to;
                let acc_t = (ft * self.m_oo - fo * self.m_to) / det;
                let acc_o = (fo * self.m_tt - ft * self.m_to) / det;
                a.set_row(2, &acc_t.transpose());
                a.set_row(5, &acc_o.transpose());
            }
        }
        if self.other.is_none() {
            for c in 0..7 {
                a[(5, c)] = 0.0;
            }
            a[(3, 4)] = 0.0;
            a[(4, 5)] = 0.0;
        }
        a
    }

    /// The events of a mode and pattern.
    fn events(&self, mode: Mode, sat: [i8; 2]) -> Vec<Event> {
        let mut ev = Vec::with_capacity(6);
        let (tt, to) = self.torque_forms(sat);
        match mode {
            Mode::Slip(s) => {
                let mut f = V7::zeros();
                f[2] = s;
                ev.push(Event {
                    form: f,
                    dir: -1,
                    kind: EventKind::Stop,
                    sat_after: sat,
                });
            }
            Mode::Stuck => {
                let hold = tt - to * (self.m_to / self.m_oo);
                for side in [1.0, -1.0] {
                    let mut f = hold;
                    f[6] -= side * self.fs;
                    let dir = if side > 0.0 { 1 } else { -1 };
                    ev.push(Event {
                        form: f,
                        dir,
                        kind: EventKind::Breakaway,
                        sat_after: sat,
                    });
                }
            }
        }
        let (ut, uo) = self.demand_forms();
        let mut limits = vec![(0, ut, self.pid.tau_max)];
        if let Some(o) = &self.other {
            limits.push((1, uo, o.tau_max));
        }
        for (i, u, l) in limits {
            for side in [1i8, -1] {
                let mut f = u;
                f[6] -= f64::from(side) * l;
                let (dir, after) = match sat[i] {
                    0 => (side, side),
                    s if s == side => (-side, 0),
                    _ => continue,
                };
                let mut sat_after = sat;
                sat_after[i] = after;
                ev.push(Event {
                    form: f,
                    dir,
                    kind: EventKind::Saturation,
                    sat_after,
                });
            }
        }
        ev
    }

    /// The exact flow of a mode and pattern over `t` from `x`.
    pub fn flow(&self, mode: Mode, sat: [i8; 2], x: &State, t: f64) -> State {
        state(&((self.matrix(mode, sat) * t).exp() * aug(x)))
    }

    /// Runs `mode` from `x` (its pattern from `x`, then switched at the saturation events)
    /// until its first stop or breakaway, within `t_max`: the state just past the event,
    /// the time taken, the segments appended to `segs`. `None`: no event by `t_max`.
    pub fn run(
        &self,
        mode: Mode,
        x: &State,
        t_max: f64,
        segs: &mut Vec<Segment>,
    ) -> Option<(State, f64)> {
        let mut sat = self.pattern(x);
        let mut x = *x;
        let mut t = 0.0;
        let probe = match mode {
            Mode::Slip(_) => self.numerics.probe,
            Mode::Stuck => self.stick_probe(&x),
        };
        while t < t_max {
            let (xe, dt, ev) = self.piece(mode, sat, &x, t_max - t, probe)?;
            segs.push(Segment {
                mode,
                sat,
                x0: x,
                duration: dt,
            });
            t += dt;
            x = xe;
            match ev.kind {
                EventKind::Saturation => sat = ev.sat_after,
                _ => return Some((x, t)),
            }
        }
        None
    }

    fn stick_probe(&self, x: &State) -> f64 {
        let p = self.numerics.stick_probe;
        if self.other.is_some() || self.pid.ki * x[1] == 0.0 {
            return p;
        }
        // the hold is linear in time: a probe of 1/200 of the longest dwell it allows
        (2.0 * self.fs / (self.pid.ki * x[1]).abs() / 200.0).clamp(p, 10.0)
    }

    /// One piece: from `x` in `mode`/`sat` to its first event within `t_max`.
    fn piece(
        &self,
        mode: Mode,
        sat: [i8; 2],
        x: &State,
        t_max: f64,
        probe: f64,
    ) -> Option<(State, f64, Event)> {
        let a = self.matrix(mode, sat);
        let events = self.events(mode, sat);
        let step = (a * probe).exp();
        let mut ya = aug(x);
        let mut t = 0.0;
        while t < t_max {
            let dt = probe.min(t_max - t);
            let yb = if dt == probe {
                step * ya
            } else {
                (a * dt).exp() * ya
            };
            let mut first: Option<(f64, V7, Event)> = None;
            for ev in &events {
                let (ga, gb) = (ev.form.dot(&ya), ev.form.dot(&yb));
                if crosses(ev.dir, ga, gb) {
                    let (tau, y) = locate(&a, &ya, ev, dt, ga, gb);
                    if first.as_ref().is_none_or(|f| tau < f.0) {
                        first = Some((tau, y, *ev));
                    }
                }
            }
            if let Some((tau, y, ev)) = first {
                return Some((state(&y), t + tau, ev));
            }
            ya = yb;
            t += dt;
        }
        None
    }
}

/// The first root of `ev` in `(0, dt]` along the exact flow from `ya` (Illinois, to
/// 1e-14 s): the time and the state just past it.
fn locate(a: &M7, ya: &V7, ev: &Event, dt: f64, ga: f64, gb: f64) -> (f64, V7) {
    let (mut lo, mut hi, mut glo, mut ghi) = (0.0, dt, ga, gb);
    let mut yhi = (a * dt).exp() * ya;
    let mut side = 0i8;
    for _ in 0..200 {
        if hi - lo <= 1e-14 {
            break;
        }
        let mut tau = (lo * ghi - hi * glo) / (ghi - glo);
        if !(tau > lo && tau < hi) {
            tau = 0.5 * (lo + hi);
        }
        let y = (a * tau).exp() * ya;
        let g = ev.form.dot(&y);
        if crosses(ev.dir, glo, g) {
            (hi, ghi, yhi) = (tau, g, y);
            if side == -1 {
                glo *= 0.5;
            }
            side = -1;
        } else {
            (lo, glo) = (tau, g);
            if side == 1 {
                ghi *= 0.5;
            }
            side = 1;
        }
    }
    (hi, yhi)
}

fn link_diagonal(p: &RobotParams, joint: usize) -> f64 {
    if joint == 0 {
        (p.m1 + p.m2) * p.r1 * p.r1 + p.m2 * p.r2 * p.r2
    } else {
        p.m2 * p.r2 * p.r2
    }
}

fn motor(p: &RobotParams, joint: usize) -> f64 {
    if joint == 0 {
        p.j1m + p.j1g
    } else {
        p.j2m + p.j2g
    }
}
