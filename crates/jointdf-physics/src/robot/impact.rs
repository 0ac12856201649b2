//! The impact law of the backlash joints: which joints are at a side of their play,
//! the impulses of Newton's restitution law from the 2x2 linear complementarity problem
//! on the Delassus matrix, the accumulation of an impact sequence into contact, the
//! contact complementarity problem, and the bilateral solve that ends an accumulated
//! sequence (the equations are in the docs of [`crate::robot`]).

use super::dynamics::dynamics;
use super::model::{Consts, ID, IDQ, IQ, IW, rows};
use super::modes::{Hybrid, JointEventKind, JointMode};
use super::params::JointModel;
use jointdf_util::{det2, solve2};

/// Return time of a rebound below which a backlash impact sequence counts as
/// accumulated and the joint switches to contact mode (s): a tenth of a 1 ms
/// communication step. Its last rebounds' excursions (`a T^2 / 8`) are far above what a
/// Model Exchange importer resolves of the relative motor angle, so an importer merges
/// the sequence at the impact Co-Simulation merges it, with the same count (a
/// return-time threshold near the resolution, 1e-6 s, left the count to the integrator's
/// rounding: 71 against 83 impacts in fmpy's CVode at rtol 1e-10).
pub const ACCUMULATION_TIME: f64 = 1e-4;

/// Closing speed (rad/s) from which a side that closes counts as an impact in
/// `impacts`. Slower closings are a resting contact touching again, not a velocity jump:
/// a regulated joint at rest to 1e-39 rad, whose torque's sign chatters at 1e-37 N m,
/// leaves and re-enters its contact every other step at 1e-41 rad/s, which counted
/// 500-1000 "impacts" per second. (1e-9 rad/s moves 1e-7 rad in 100 s, 1e-5 of the
/// default play.) The impact law is applied all the same: only the count differs.
pub const IMPACT_SPEED: f64 = 1e-9;

impl Hybrid {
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
    pub(super) fn resolve_backlash(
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
        self.impact(c, side, act, t);
        let closed = self.closed_contacts(c, tau, side, act);
        self.close(c, side, act, closed, t);
        // A rebound returns after 2 v / a: the next step must not jump over it.
        if (0..2).any(|k| act[k] && !closed[k]) {
            let dy = dynamics(c, &self.modes, &self.x, tau);
            for k in 0..2 {
                if act[k] && !closed[k] {
                    let rebound = -closing(&self.x, side, k);
                    let a = side[k] * (dy.ddqm[k] - dy.ddq[k]);
                    if rebound > 0.0 && a > 0.0 {
                        self.set_cap(rebound / a);
                    }
                }
            }
        }
        self.x != x_before || self.modes != modes_before
    }

    /// 1. The impact: approaching sides get the impulse of Newton's restitution law (the
    ///    LCP on the Delassus matrix); an impact of at least `IMPACT_SPEED` is counted.
    fn impact(&mut self, c: &Consts, side: [f64; 2], act: [bool; 2], t: f64) {
        let u = [0, 1].map(|k| {
            if act[k] {
                closing(&self.x, side, k)
            } else {
                0.0
            }
        });
        if !(0..2).any(|k| act[k] && u[k] > 0.0) {
            return;
        }
        let w = delassus(c, self.x[IQ + 1], side);
        let b = [0, 1].map(|k| c.j[k].eps * u[k].max(0.0));
        let pi = lcp2(&w, [-(u[0] + b[0]), -(u[1] + b[1])], act);
        self.apply_impulses(c, side, pi);
        for k in 0..2 {
            if act[k] && pi[k] > 0.0 {
                // Newton's law exactly (momentum holds to rounding).
                self.x[IW + k] = self.x[IDQ + k] - side[k] * b[k];
            }
            if act[k] && u[k] >= IMPACT_SPEED {
                self.impacts[k] = self.impacts[k].saturating_add(1);
                self.record(t, k, JointEventKind::Impact);
            }
        }
    }

    /// 2. The closed contacts: the complementarity problem on accelerations over the
    ///    active sides, a side whose rebound does not return within
    ///    [`ACCUMULATION_TIME`] removed until the set holds.
    fn closed_contacts(
        &self,
        c: &Consts,
        tau: [f64; 2],
        side: [f64; 2],
        act: [bool; 2],
    ) -> [bool; 2] {
        let mut base = self.modes;
        for k in 0..2 {
            if act[k] {
                base[k] = JointMode::Free;
            }
        }
        let mut cand = act;
        loop {
            let set = contact_set(c, &self.x, tau, base, cand, side);
            let mut removed = false;
            for k in 0..2 {
                if !set[k] {
                    continue;
                }
                let rebound = -closing(&self.x, side, k);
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
                return set;
            }
        }
    }

    /// 3. The end of the accumulated sequence (no relative velocity at the closed
    ///    contacts) and the modes of the active sides.
    fn close(&mut self, c: &Consts, side: [f64; 2], act: [bool; 2], closed: [bool; 2], t: f64) {
        if (0..2).any(|k| closed[k] && closing(&self.x, side, k) != 0.0) {
            let w = delassus(c, self.x[IQ + 1], side);
            let u = [0, 1].map(|k| {
                if closed[k] {
                    closing(&self.x, side, k)
                } else {
                    0.0
                }
            });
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
    // The adjugate over the determinant (not a solve: `solve2` with unit vectors would
    // compute `1 m22 - 0 m12` and `0 m11 - 1 m12`, which differ in the sign of zeros).
    let det = det2(&rows(&m));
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
            // `W both = -q`: `solve2` computes `(-q0) w11 - (-q1) w01`, the same bits as
            // `-q0 w11 + q1 w01` (negation is exact and `a - (-b)` is `a + b`).
            let both = solve2(w, [-q[0], -q[1]]);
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
        [true, true] => solve2(w, u),
    }
}

/// The closing speed of joint `k` towards its wall `side[k]` (motor minus link velocity
/// along the side).
#[inline]
fn closing(x: &[f64; 8], side: [f64; 2], k: usize) -> f64 {
    side[k] * (x[IW + k] - x[IDQ + k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{JointModel, RobotParams};

    /// The state the study's `j2-backlash-eps0-som-vsc-decoupled` reaches: the motor
    /// against the side of the play, link and motor at 1e-39 rad/s, the torque's sign
    /// chattering at 1e-37 N m. Closing at 1e-41 rad/s is no impact; at 1e-3 rad/s it is.
    #[test]
    fn a_resting_contact_touching_again_is_not_an_impact() {
        let mut p = RobotParams {
            decoupled: true,
            ..RobotParams::default()
        };
        p.joints[1].model = JointModel::Backlash;
        p.joints[1].eps = 0.0;
        let c = Consts::new(&p);
        let hh = c.j[1].half_h;
        for (v_close, counted) in [(1e-41, 0), (1e-12, 0), (1e-3, 1)] {
            let mut hy = Hybrid {
                x: [0.0; 8],
                modes: [JointMode::Rigid, JointMode::Free],
                impacts: [0; 2],
                last_event: None,
                cap: None,
            };
            hy.x[IQ + 1] = 4e-39;
            hy.x[IDQ + 1] = -8.8e-39;
            hy.x[ID + 1] = hh;
            hy.x[IW + 1] = -8.8e-39 + v_close;
            hy.resolve_backlash(&c, [0.0, 4e-37], 1.0, None);
            assert_eq!(hy.impacts[1], counted, "closing at {v_close:e} rad/s");
            // The impact law applied all the same: the sides close (eps = 0).
            assert_eq!(hy.modes[1], JointMode::ContactPos);
            assert_eq!(hy.x[IW + 1], hy.x[IDQ + 1]);
        }
    }
}
