//! The hybrid side of the arm: the modes of the joints (stick/slip of a friction joint,
//! free play/contact of a backlash joint), the joint events, the hybrid state, and how
//! the modes follow the state: the event functions the integrator locates, the resets at
//! located events, and the settling of the modes after each event and at new torques.

use super::dynamics::{Dyn, Sys, dynamics};
use super::model::{Consts, ID, IDQ};
use crate::ode::MAX_EVENTS;
use serde::{Deserialize, Serialize};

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
    pub(super) fn contact_side(self) -> Option<f64> {
        match self {
            JointMode::ContactPos => Some(1.0),
            JointMode::ContactNeg => Some(-1.0),
            _ => None,
        }
    }

    pub(super) fn contact(side: f64) -> Self {
        if side > 0.0 {
            JointMode::ContactPos
        } else {
            JointMode::ContactNeg
        }
    }

    pub(super) fn sliding(sign: f64) -> Self {
        if sign > 0.0 {
            JointMode::SlidingPos
        } else {
            JointMode::SlidingNeg
        }
    }

    /// Whether the motor state is integrated separately (free play, flexible): the motor
    /// moves on its own, not locked to its link (its Model Exchange states are then not
    /// slaved).
    pub fn separate(self) -> bool {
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

/// The hybrid state: continuous state, modes, counters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Hybrid {
    /// `[q1, q2, dq1, dq2, qm1 - q1, qm2 - q2, dqm1, dqm2]`; for locked motors the last
    /// four are slaved to the link (offset 0 or `±h/2`, velocity `dq`).
    pub(super) x: [f64; 8],
    pub(super) modes: [JointMode; 2],
    pub(super) impacts: [u32; 2],
    pub(super) last_event: Option<JointEvent>,
    /// Step cap requested by the last handler (consumed by `advance`).
    pub(super) cap: Option<f64>,
}

impl Hybrid {
    /// Whether no joint has modes (all rigid or flexible): nothing to settle.
    pub(super) fn smooth_modes(&self) -> bool {
        self.modes
            .iter()
            .all(|m| matches!(m, JointMode::Rigid | JointMode::Flexible))
    }

    pub(super) fn record(&mut self, t: f64, joint: usize, kind: JointEventKind) {
        self.last_event = Some(JointEvent { t, joint, kind });
    }

    pub(super) fn set_cap(&mut self, h: f64) {
        if h.is_finite() && h > 0.0 {
            self.cap = Some(self.cap.map_or(h, |c| c.min(h)));
        }
    }

    /// Makes the modes consistent with the state and the torques; returns whether
    /// anything (modes or state) changed.
    pub(super) fn settle(&mut self, c: &Consts, tau: [f64; 2], t: f64) -> bool {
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
    pub(super) fn handle_event(&mut self, c: &Consts, index: usize, tau: [f64; 2], t: f64) -> bool {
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
}

impl Sys<'_> {
    /// The event functions of the joints' modes, two per joint (`Sys::events`): a sliding
    /// joint's velocity, a stuck joint's margin `Fs - |hold|`, the distances to both sides
    /// of the play in free play, a contact torque along its side; constant 1 otherwise.
    #[inline]
    pub(super) fn event_functions(&self, x: &[f64; 8], g: &mut [f64; MAX_EVENTS]) {
        let d = if self.dyn_events {
            dynamics(self.c, &self.modes, x, self.tau)
        } else {
            Dyn::default()
        };
        for i in 0..2 {
            let jc = &self.c.j[i];
            // The holding and contact torques are differences of torques of order
            // `|tau|`: near 0 they take the value 0 exactly over a stretch of time (one
            // rounding unit over their rate), where an importer's root finder may stop.
            // An indicator that stayed at 0 there after an event update that changed
            // nothing would never cross again (CVode ignores a root at its start), so
            // the indicators cross a rounding margin beyond 0, where the torque has the
            // sign that ends the stick or the contact.
            let margin = || 16.0 * f64::EPSILON * (self.tau[i].abs() + d.hold[i].abs() + jc.fs);
            let (g0, g1) = match self.modes[i] {
                JointMode::SlidingPos => (x[IDQ + i], 1.0),
                JointMode::SlidingNeg => (-x[IDQ + i], 1.0),
                JointMode::Stuck => (jc.fs - d.hold[i].abs() + margin(), 1.0),
                JointMode::Free => (jc.half_h - x[ID + i], jc.half_h + x[ID + i]),
                JointMode::ContactPos => (d.hold[i] + margin(), 1.0),
                JointMode::ContactNeg => (-d.hold[i] + margin(), 1.0),
                JointMode::Rigid | JointMode::Flexible => (1.0, 1.0),
            };
            g[2 * i] = g0;
            g[2 * i + 1] = g1;
        }
    }
}
