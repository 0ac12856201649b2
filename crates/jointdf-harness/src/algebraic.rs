//! The closed loop at a communication point: the plain exchange, and the algebraic loop
//! of direct feedthrough solved at the point (damped Newton on the torques, bisection
//! as the fallback).

#![allow(unused_imports)]
use crate::fmu::{Fmu, Slave, Var, VarType};
use crate::master::*;
use crate::setup::*;
use crate::{ControllerKind, Error, LoopMode, Master, Scenario, Value, fmulog};
use fmi::fmi2::schema::Causality;
use jointdf_util::closest;
use jointdf_util::{det2, solve2};
use std::collections::{BTreeMap, HashMap};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};
use std::time::{Duration, Instant};

pub(crate) struct Loop<'f> {
    pub(crate) robot: Slave<'f>,
    pub(crate) rv: RobotVrs,
    pub(crate) ctrl: [Controller<'f>; 2],
    /// Joints whose controller output is on an algebraic loop.
    pub(crate) tear: [bool; 2],
    pub(crate) evaluations: u64,
    pub(crate) profile: Option<Duration>,
    /// The Jacobian of `r` last computed (a Newton step from the previous point's
    /// Jacobian usually lands at once: `r` changes little between steps).
    pub(crate) jacobian: Option<[[f64; 2]; 2]>,
}

pub(crate) const TOL: f64 = 1e-12;

impl Loop<'_> {
    /// One evaluation of the loop at `t`: robot torques `x`, then the controllers on the
    /// loop see the robot's `ddq` for them. Returns the controllers' `(tau, sigma)`;
    /// joints off the loop return `x` unchanged (and NaN sigma).
    pub(crate) fn eval(&mut self, x: [f64; 2], t: f64) -> Result<([f64; 2], [f64; 2]), Error> {
        self.evaluations += 1;
        self.robot.set_real(&self.rv.tau, &x, t)?;
        let mut ddq = [0.0; 2];
        self.robot.get_real(&self.rv.ddq, &mut ddq, t)?;
        let mut f = x;
        let mut sigma = [f64::NAN; 2];
        for j in 0..2 {
            if self.tear[j] {
                self.ctrl[j].set_ddq(ddq[j], t)?;
                (f[j], sigma[j]) = self.ctrl[j].outputs(t)?;
            }
        }
        Ok((f, sigma))
    }

    pub(crate) fn residual(&self, x: [f64; 2], f: [f64; 2]) -> [f64; 2] {
        let mut r = [0.0; 2];
        for j in 0..2 {
            if self.tear[j] {
                r[j] = x[j] - f[j];
            }
        }
        r
    }

    /// Solves `x = C(ddq(x))` at `t` from `x0`, whose evaluation `(f0, s0)` the caller has
    /// (the plain-stepping exchange). Leaves the FMUs' inputs at the returned point and
    /// returns `(tau, sigma, |r|, bisected)`: `tau` the controllers' outputs there.
    #[allow(clippy::type_complexity)]
    pub(crate) fn solve(
        &mut self,
        x0: [f64; 2],
        f0: [f64; 2],
        s0: [f64; 2],
        t: f64,
    ) -> Result<([f64; 2], [f64; 2], f64, bool), Error> {
        let norm = |r: [f64; 2]| r[0].abs().max(r[1].abs());
        let hi = [self.ctrl[0].tau_max, self.ctrl[1].tau_max];
        let clamp = |x: [f64; 2]| {
            let mut y = x;
            for j in 0..2 {
                y[j] = y[j].clamp(-hi[j], hi[j]);
            }
            y
        };
        let (mut x, mut f, mut s) = (x0, f0, s0);
        let mut r = self.residual(x, f);
        // the FMUs hold the inputs of the last evaluation: track where that was
        let mut at_x = true;
        let mut fresh = false;
        'newton: for _ in 0..30 {
            if norm(r) <= TOL {
                break;
            }
            let jac = match self.jacobian {
                Some(jac) if !fresh => jac,
                _ => {
                    // finite-difference Jacobian of r on the loop joints
                    let mut jac = [[1.0, 0.0], [0.0, 1.0]];
                    for j in 0..2 {
                        if !self.tear[j] {
                            continue;
                        }
                        let d = 1e-7 * (1.0 + hi[j]);
                        let mut xp = x;
                        xp[j] = if x[j] + d <= hi[j] {
                            x[j] + d
                        } else {
                            x[j] - d
                        };
                        let dd = xp[j] - x[j];
                        let (fp, _) = self.eval(xp, t)?;
                        at_x = false;
                        let rp = self.residual(xp, fp);
                        for i in 0..2 {
                            if self.tear[i] {
                                jac[i][j] = (rp[i] - r[i]) / dd;
                            }
                        }
                    }
                    self.jacobian = Some(jac);
                    fresh = true;
                    jac
                }
            };
            let det = det2(&jac);
            if !det.is_finite() || det.abs() < 1e-14 {
                if fresh {
                    break;
                }
                fresh = true;
                self.jacobian = None;
                continue;
            }
            // the Newton step -J^-1 r (bit for bit the former inline Cramer's rule)
            let step = solve2(&jac, r).map(|s| -s);
            let mut lambda = 1.0;
            for _ in 0..12 {
                let xn = clamp([x[0] + lambda * step[0], x[1] + lambda * step[1]]);
                let (fnew, snew) = self.eval(xn, t)?;
                let rn = self.residual(xn, fnew);
                if norm(rn) < norm(r) {
                    // an old Jacobian that only creeps (the loop crossed a kink, e.g.
                    // into saturation) is recomputed at the new point
                    if !fresh && norm(rn) > 0.1 * norm(r) {
                        fresh = true;
                    }
                    (x, f, s, r) = (xn, fnew, snew, rn);
                    at_x = true;
                    continue 'newton;
                }
                at_x = false;
                if !fresh {
                    // an old Jacobian that does not help: recompute it here
                    break;
                }
                lambda *= 0.5;
            }
            if fresh {
                break;
            }
            fresh = true;
        }
        let mut bisected = false;
        if norm(r) > TOL {
            // Bisection, joint by joint (r_j rises with x_j), swept until nothing moves;
            // the best point seen (Newton's included) is kept.
            bisected = true;
            let mut best = (x, f, s, r);
            for _sweep in 0..50 {
                let before = x;
                for j in 0..2 {
                    if !self.tear[j] {
                        continue;
                    }
                    let (mut lo, mut up) = (-hi[j], hi[j]);
                    for _ in 0..80 {
                        let mid = 0.5 * (lo + up);
                        if mid <= lo || mid >= up {
                            break;
                        }
                        let mut xm = x;
                        xm[j] = mid;
                        let (fm, _) = self.eval(xm, t)?;
                        if xm[j] - fm[j] > 0.0 {
                            up = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    // the end of the bracket with the smaller residual
                    let mut xl = x;
                    xl[j] = lo;
                    let (fl, sl) = self.eval(xl, t)?;
                    let rl = self.residual(xl, fl);
                    let mut xu = x;
                    xu[j] = up;
                    let (fu, su) = self.eval(xu, t)?;
                    let ru = self.residual(xu, fu);
                    (x, f, s, r) = if norm(rl) < norm(ru) {
                        at_x = false;
                        (xl, fl, sl, rl)
                    } else {
                        at_x = true;
                        (xu, fu, su, ru)
                    };
                    if norm(r) < norm(best.3) {
                        best = (x, f, s, r);
                    }
                }
                if norm(r) <= TOL || before == x {
                    break;
                }
            }
            if norm(best.3) < norm(r) {
                (x, f, s, r) = best;
                at_x = false;
            }
        }
        if !at_x {
            let (fx, sx) = self.eval(x, t)?;
            f = fx;
            s = sx;
            r = self.residual(x, f);
        }
        Ok((f, s, norm(r), bisected))
    }

    #[inline]
    pub(crate) fn step_all(&mut self, t: f64, h: f64) -> Result<(), Error> {
        if let Some(acc) = self.profile.as_mut() {
            let t0 = Instant::now();
            self.robot.do_step(t, h)?;
            self.ctrl[0].slave.do_step(t, h)?;
            self.ctrl[1].slave.do_step(t, h)?;
            *acc += t0.elapsed();
            Ok(())
        } else {
            self.robot.do_step(t, h)?;
            self.ctrl[0].slave.do_step(t, h)?;
            self.ctrl[1].slave.do_step(t, h)
        }
    }
}
