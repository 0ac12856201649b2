//! Periodic steady state of one decoupled joint under a sinusoidal torque, computed with
//! the project's physics ([`jointdf_physics::Robot`], the code inside the Robot2R FMU).
//!
//! # Set-up
//!
//! The joint is simulated as joint 2 of a decoupled arm (`decoupled = true`: no `c`, no
//! `g`, constant diagonal inertia) whose link inertia `m2 r2^2` is the requested link
//! inertia (`r2 = 1`, `m2 = J_link`) and whose motor and gear inertias are half of the
//! requested motor-side inertia each. Joint 1 is rigid and unforced (it never moves: the
//! decoupled plant has no coupling). The decoupled joint-2 dynamics depend on those
//! inertias and the joint parameters only, so this is exactly the FMU's decoupled joint
//! for any joint index.
//!
//! # Sinusoidal torque through a zero-order hold
//!
//! [`Robot::advance`] holds its torque constant over a call, so the torque
//! `T cos(w t)` is applied as a staircase of `N` steps per period, each holding the
//! value at its midpoint. The fundamental of that staircase is exactly
//! `T1 = T sin(pi/N) / (pi/N)` (real, no phase lag), and `N_p = Q1 / T1` uses it: for a
//! linear plant the result is then exact whatever `N` (the staircase's other components
//! sit at the harmonics `k N +- 1`), and for a nonlinear one the error is of the order of
//! the staircase ripple's displacement, `1/N^2` relative.
//!
//! # Steady state
//!
//! * Friction (rigid transmission with Coulomb, viscous friction and stiction): the
//!   only state that matters is the velocity, the periodic solution is unique and
//!   half-wave symmetric (`v(t + T/2) = -v(t)`, the velocity dynamics are order
//!   preserving and contracting), so it is found by *shooting*: the initial velocity
//!   `v0` solving `v(T/2; v0) + v0 = 0`, a strictly increasing function of `v0`, by a
//!   bracketing (Illinois) root search. Sticking phases are simulated by the physics'
//!   own stick/slip events.
//! * Backlash: *settling with a convergence test*. The motor is first placed (by a
//!   zero-net-impulse torque pulse inside the free play, the link untouched) where the
//!   symmetric steady state of a free motor puts it, then the sinusoid is applied period
//!   after period and the fundamental of each period is computed. The sequence of
//!   per-period fundamentals is taken as converged when the last change `d_p` and the
//!   geometric-tail estimate `d_p rho / (1 - rho)` (`rho` the observed contraction ratio)
//!   are both below the tolerance. When that does not happen within `max_periods` (the
//!   forced response is not periodic: elastic or nearly elastic impacts, sub-harmonic or
//!   chaotic motion), the fundamental is averaged over a window of `window_periods`
//!   further periods and the spread between the window's halves is reported instead.
//!
//! The position fundamental is computed from the link position sampled at the `N`
//! sub-step ends of each period, with the drift over the window removed (equivalent to
//! analysing the velocity and dividing by `j w`, so the arbitrary position offset and a
//! residual drift of a free inertia do not matter).

use crate::complex::Complex;
use crate::harmonic::analyse;
use jointdf_physics::robot::{JointModel, JointParams, Robot, RobotParams, SolverParams};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Settings of the numerical describing functions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Numerics {
    /// Zero-order-hold sub-steps per period `N` (the torque staircase and the sampling
    /// of the response). Default 128.
    pub steps_per_period: u32,
    /// Relative tolerance on the fundamental of the response (convergence of the
    /// settling, of the shooting). Default `1e-5`.
    pub rel_tol: f64,
    /// Periods simulated at least before the convergence test may succeed. Default 4.
    pub min_periods: u32,
    /// Periods allowed for the settling before the response is declared not periodic.
    /// Default 40.
    pub max_periods: u32,
    /// Periods of the long-window average of a response that is not periodic. Default 60
    /// (a multiple of the periods 2, 3, 4, 5, 6 of sub-harmonic responses, whose average
    /// over the window is then exact).
    pub window_periods: u32,
    /// Relative tolerance of the physics integrator. Default `1e-10`.
    pub rtol: f64,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            steps_per_period: 128,
            rel_tol: 1e-5,
            min_periods: 4,
            max_periods: 40,
            window_periods: 60,
            rtol: 1e-10,
        }
    }
}

/// Steady-state response of a decoupled joint to `torque * cos(w t)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForcedResponse {
    /// Amplitude `T` of the commanded sinusoid (N m).
    pub torque: f64,
    /// Frequency (rad/s).
    pub frequency: f64,
    /// Fundamental `T1` of the torque actually applied (the staircase) (N m).
    pub torque_fundamental: Complex,
    /// Fundamental `Q1` of the link position (rad).
    pub position: Complex,
    /// Fundamental of the motor position (rad) (equal to `position` for a locked motor).
    pub motor: Complex,
    /// `N_p = Q1 / T1` (rad / (N m)).
    pub np: Complex,
    /// `a = |Q1|` (rad).
    pub amplitude: f64,
    /// Harmonic distortion of the link position (see [`crate::harmonic`]).
    pub distortion: f64,
    /// Whether a periodic steady state was found (otherwise: long-window average).
    pub periodic: bool,
    /// Relative accuracy estimate of `Q1`: the convergence estimate of the settling or
    /// shooting, or, when not periodic, the spread between the halves of the window
    /// `|Q1(first half) - Q1(second half)| / |Q1|`.
    pub rel_error: f64,
    /// Periods simulated (settling and analysis).
    pub periods: u32,
    /// Whether the link moves at all in the steady state (`false`: `N_p = 0`).
    pub moving: bool,
    /// Backlash impacts per period in the analysed window.
    pub impacts_per_period: f64,
    /// Work done by the torque per period in the analysed window (J), exactly
    /// `sum tau_k (qm(t_k+1) - qm(t_k))` over the staircase steps; in a periodic steady
    /// state it equals the energy dissipated per period.
    pub work_per_period: f64,
}

/// Why a numerical describing function could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum DfError {
    /// Invalid parameters (named).
    Param(String),
    /// The physics integration failed.
    Integration(String),
    /// No torque amplitude gives the requested position amplitude within the search.
    NoSolution(String),
}

impl std::fmt::Display for DfError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DfError::Param(m) => write!(f, "invalid parameter: {m}"),
            DfError::Integration(m) => write!(f, "integration failed: {m}"),
            DfError::NoSolution(m) => write!(f, "no solution: {m}"),
        }
    }
}

impl std::error::Error for DfError {}

/// A decoupled joint as simulated by the physics.
#[derive(Clone, Debug)]
pub(crate) struct DecoupledJoint {
    params: RobotParams,
    model: JointModel,
    j_motor: f64,
    j_total: f64,
    half_h: f64,
}

impl DecoupledJoint {
    /// `j_link`: link-side inertia, `j_motor`: motor + gear inertia, `joint`: the
    /// phenomenon's parameters (its `model` selects the phenomenon).
    pub(crate) fn new(
        j_link: f64,
        j_motor: f64,
        joint: JointParams,
        rtol: f64,
    ) -> Result<Self, DfError> {
        let model = joint.model;
        let params = RobotParams {
            m1: 1.0,
            m2: j_link,
            r1: 1.0,
            r2: 1.0,
            j1m: 1.0,
            j1g: 1.0,
            j2m: 0.5 * j_motor,
            j2g: 0.5 * j_motor,
            g: 0.0,
            joints: [
                JointParams {
                    model: JointModel::Rigid,
                    ..JointParams::default()
                },
                joint,
            ],
            decoupled: true,
            q0: [0.0; 2],
            dq0: [0.0; 2],
            solver: SolverParams {
                rtol,
                atol: 1e-14,
                h_max: 1e-2,
                max_steps: 1_000_000,
            },
        };
        params
            .validate()
            .map_err(|e| DfError::Param(e.to_string()))?;
        let half_h = 0.5 * params.joints[1].h;
        Ok(DecoupledJoint {
            params,
            model,
            j_motor,
            j_total: j_link + j_motor,
            half_h,
        })
    }

    fn robot(&self, dq0: f64) -> Result<Robot, DfError> {
        let mut p = self.params.clone();
        p.dq0 = [0.0, dq0];
        Robot::new(p).map_err(|e| DfError::Param(e.to_string()))
    }

    /// Steady-state response to `torque cos(w t)`.
    pub(crate) fn response(
        &self,
        torque: f64,
        w: f64,
        num: &Numerics,
    ) -> Result<ForcedResponse, DfError> {
        if !(torque.is_finite() && torque >= 0.0 && w.is_finite() && w > 0.0) {
            return Err(DfError::Param(format!(
                "torque amplitude {torque} and frequency {w} must be finite, >= 0 and > 0"
            )));
        }
        if num.steps_per_period < 8 {
            return Err(DfError::Param("steps_per_period must be >= 8".into()));
        }
        match self.model {
            JointModel::Friction => self.friction_response(torque, w, num),
            _ => self.settled_response(torque, w, num),
        }
    }

    /// Amplitude of the commanded torque staircase's fundamental.
    fn t1(torque: f64, n: u32) -> f64 {
        let x = PI / f64::from(n);
        torque * x.sin() / x
    }

    fn friction_response(
        &self,
        torque: f64,
        w: f64,
        num: &Numerics,
    ) -> Result<ForcedResponse, DfError> {
        let n = num.steps_per_period;
        let half = n / 2;
        let n = 2 * half;
        let period = 2.0 * PI / w;
        // H(v0) = v(T/2; v0) + v0, strictly increasing.
        let h_of = |v0: f64| -> Result<f64, DfError> {
            let mut r = self.robot(v0)?;
            drive(&mut r, torque, w, n, 0, half, None)?;
            Ok(r.outputs([0.0; 2]).dq[1] + v0)
        };
        let vscale = torque / (self.j_total * w) + 1e-300;
        let tol = num.rel_tol * 1e-2 * vscale;
        let mut evals = 0u32;
        let v0 = {
            let h0 = h_of(0.0)?;
            evals += 1;
            if h0 == 0.0 {
                0.0
            } else {
                // Bracket on the side indicated by H(0).
                let dir = if h0 > 0.0 { -1.0 } else { 1.0 };
                let (mut a, mut fa) = (0.0, h0);
                let mut b = dir * vscale;
                let mut fb = h_of(b)?;
                evals += 1;
                let mut grow = 0;
                while fb.signum() == fa.signum() && fb != 0.0 {
                    a = b;
                    fa = fb;
                    b *= 2.0;
                    fb = h_of(b)?;
                    evals += 1;
                    grow += 1;
                    if grow > 60 {
                        return Err(DfError::NoSolution("friction shooting: no bracket".into()));
                    }
                }
                illinois(&h_of, a, fa, b, fb, tol, &mut evals)?
            }
        };
        let mut r = self.robot(v0)?;
        let mut q = Vec::with_capacity(n as usize + 1);
        let mut qm = Vec::with_capacity(n as usize + 1);
        let mut work = 0.0;
        drive(
            &mut r,
            torque,
            w,
            n,
            0,
            n,
            Some((&mut q, &mut qm, &mut work)),
        )?;
        let hq = analyse(&q, 1, true);
        let t1 = Self::t1(torque, n);
        let v_end = r.outputs([0.0; 2]).dq[1];
        let moving = q.iter().any(|&x| x != q[0]);
        let _ = period;
        Ok(finish(
            torque,
            w,
            t1,
            hq.fundamental,
            hq.fundamental,
            hq.distortion,
            true,
            ((v_end - v0).abs() / vscale).max(num.rel_tol * 1e-2),
            evals * half / n + 1,
            moving,
            0.0,
            work,
        ))
    }

    fn settled_response(
        &self,
        torque: f64,
        w: f64,
        num: &Numerics,
    ) -> Result<ForcedResponse, DfError> {
        let n = num.steps_per_period;
        let t1 = Self::t1(torque, n);
        let mut r = self.robot(0.0)?;
        self.place_motor(&mut r, t1, w)?;
        let t0 = r.time();
        let mut q = Vec::with_capacity(n as usize + 1);
        let mut qm = Vec::with_capacity(n as usize + 1);
        let mut history: Vec<Complex> = Vec::new();
        let mut periods = 0u32;
        let mut converged = None;
        let mut last = None;
        while periods < num.max_periods {
            q.clear();
            qm.clear();
            let mut work = 0.0;
            let imp0 = r.outputs([0.0; 2]).impacts[1];
            drive_from(
                &mut r,
                t0,
                torque,
                w,
                n,
                periods,
                Some((&mut q, &mut qm, &mut work)),
            )?;
            let imp1 = r.outputs([0.0; 2]).impacts[1];
            periods += 1;
            let hq = analyse(&q, 1, true);
            let hm = analyse(&qm, 1, true);
            history.push(hq.fundamental);
            last = Some((hq, hm, work, f64::from(imp1 - imp0)));
            if let Some(err) = convergence(&history, num)
                && periods >= num.min_periods
            {
                converged = Some(err);
                break;
            }
        }
        let Some((hq, hm, work, imp)) = last else {
            return Err(DfError::Param("max_periods must be >= 1".into()));
        };
        if let Some(err) = converged {
            let moving = hq.fundamental.abs() > 0.0 || q.iter().any(|&x| x != q[0]);
            return Ok(finish(
                torque,
                w,
                t1,
                hq.fundamental,
                hm.fundamental,
                hq.distortion,
                true,
                err,
                periods,
                moving,
                imp,
                work,
            ));
        }
        long_window_average(&mut r, t0, torque, w, t1, periods, num)
    }

    /// Places the motor on the symmetric free-motion orbit, `qm - q = -T1/(J_M w^2)` at
    /// `t = 0`, when that orbit fits in the play; otherwise leaves it at the centre (the
    /// choice matters: coexisting attractors exist, see the crate docs).
    fn place_motor(&self, r: &mut Robot, t1: f64, w: f64) -> Result<(), DfError> {
        if self.model == JointModel::Backlash && self.half_h > 0.0 {
            let period = 2.0 * PI / w;
            let amp = t1 / (self.j_motor * w * w);
            let d = if amp < self.half_h { -amp } else { 0.0 };
            if d != 0.0 {
                let t_pulse = 0.125 * period;
                let f = d.abs() * self.j_motor / (t_pulse * t_pulse);
                let s = d.signum();
                r.advance(t_pulse, [0.0, s * f]).map_err(integ)?;
                r.advance(2.0 * t_pulse, [0.0, -s * f]).map_err(integ)?;
            }
        }
        Ok(())
    }
}

/// A response that did not become periodic: the fundamental averaged over
/// `num.window_periods` more periods, with its spread between the window's halves.
fn long_window_average(
    r: &mut Robot,
    t0: f64,
    torque: f64,
    w: f64,
    t1: f64,
    mut periods: u32,
    num: &Numerics,
) -> Result<ForcedResponse, DfError> {
    let n = num.steps_per_period;
    let wp = num.window_periods.max(2);
    let mut qw = Vec::with_capacity((wp * n) as usize + 1);
    let mut qmw = Vec::with_capacity((wp * n) as usize + 1);
    let mut work = 0.0;
    let imp0 = r.outputs([0.0; 2]).impacts[1];
    for p in 0..wp {
        if p > 0 {
            qw.pop();
            qmw.pop();
        }
        drive_from(
            r,
            t0,
            torque,
            w,
            n,
            periods,
            Some((&mut qw, &mut qmw, &mut work)),
        )?;
        periods += 1;
    }
    let imp1 = r.outputs([0.0; 2]).impacts[1];
    let h_all = analyse(&qw, wp as usize, true);
    let hm_all = analyse(&qmw, wp as usize, true);
    let mid = (wp / 2 * n) as usize;
    let h_a = analyse(&qw[..=mid], (wp / 2) as usize, true);
    let h_b = analyse(&qw[mid..], (wp - wp / 2) as usize, true);
    let scale = h_all.fundamental.abs();
    let spread = if scale > 0.0 {
        (h_a.fundamental - h_b.fundamental).abs() / scale
    } else {
        0.0
    };
    let moving = scale > 0.0;
    Ok(finish(
        torque,
        w,
        t1,
        h_all.fundamental,
        hm_all.fundamental,
        h_all.distortion,
        false,
        spread,
        periods,
        moving,
        f64::from(imp1 - imp0) / f64::from(wp),
        work / f64::from(wp),
    ))
}

#[allow(clippy::too_many_arguments)]
fn finish(
    torque: f64,
    w: f64,
    t1: f64,
    q1: Complex,
    qm1: Complex,
    distortion: f64,
    periodic: bool,
    rel_error: f64,
    periods: u32,
    moving: bool,
    impacts: f64,
    work: f64,
) -> ForcedResponse {
    let (np, q1, qm1, distortion) = if moving && t1 > 0.0 {
        (q1 / t1, q1, qm1, distortion)
    } else {
        (
            Complex::ZERO,
            Complex::ZERO,
            if t1 > 0.0 { qm1 } else { Complex::ZERO },
            0.0,
        )
    };
    ForcedResponse {
        torque,
        frequency: w,
        torque_fundamental: Complex::real(t1),
        position: q1,
        motor: qm1,
        np,
        amplitude: q1.abs(),
        distortion,
        periodic,
        rel_error,
        periods,
        moving,
        impacts_per_period: impacts,
        work_per_period: work,
    }
}

/// Convergence estimate of the per-period fundamentals, if converged.
fn convergence(h: &[Complex], num: &Numerics) -> Option<f64> {
    let n = h.len();
    if n < 3 {
        return None;
    }
    let scale = h[n - 1].abs();
    if scale == 0.0 {
        // Not moving at all, twice in a row.
        return if h[n - 2].abs() == 0.0 && h[n - 3].abs() == 0.0 {
            Some(0.0)
        } else {
            None
        };
    }
    let d1 = (h[n - 1] - h[n - 2]).abs() / scale;
    let d0 = (h[n - 2] - h[n - 3]).abs() / scale;
    let tol = num.rel_tol;
    if d1 <= 1e-2 * tol && d0 <= 1e-1 * tol {
        return Some(d1.max(1e-2 * tol));
    }
    if d1 > tol || d0 == 0.0 {
        return None;
    }
    let rho = d1 / d0;
    if rho >= 0.9 {
        return None;
    }
    let tail = d1 * rho / (1.0 - rho);
    if tail <= tol {
        Some(tail.max(d1 * rho))
    } else {
        None
    }
}

fn integ(e: jointdf_physics::robot::AdvanceError) -> DfError {
    DfError::Integration(e.to_string())
}

type Recorder<'a> = Option<(&'a mut Vec<f64>, &'a mut Vec<f64>, &'a mut f64)>;

/// Drives steps `k_begin..k_end` of the staircase starting at the robot's time zero.
fn drive(
    r: &mut Robot,
    torque: f64,
    w: f64,
    n: u32,
    k_begin: u32,
    k_end: u32,
    rec: Recorder,
) -> Result<(), DfError> {
    drive_steps(r, 0.0, torque, w, n, k_begin, k_end, rec)
}

/// Drives period `p` (steps `p N .. (p+1) N`) with time origin `t0`.
fn drive_from(
    r: &mut Robot,
    t0: f64,
    torque: f64,
    w: f64,
    n: u32,
    p: u32,
    rec: Recorder,
) -> Result<(), DfError> {
    let k0 = p
        .checked_mul(n)
        .ok_or_else(|| DfError::Param("too many periods".into()))?;
    drive_steps(r, t0, torque, w, n, k0, k0 + n, rec)
}

#[allow(clippy::too_many_arguments)]
fn drive_steps(
    r: &mut Robot,
    t0: f64,
    torque: f64,
    w: f64,
    n: u32,
    k_begin: u32,
    k_end: u32,
    mut rec: Recorder,
) -> Result<(), DfError> {
    let h = 2.0 * PI / (w * f64::from(n));
    if let Some((q, qm, _)) = rec.as_mut() {
        let o = r.outputs([0.0; 2]);
        q.push(o.q[1]);
        qm.push(o.qm[1]);
    }
    for k in k_begin..k_end {
        let kk = k % n;
        let tau = torque * (w * h * (f64::from(kk) + 0.5)).cos();
        let t_end = t0 + h * f64::from(k + 1);
        r.advance(t_end, [0.0, tau]).map_err(integ)?;
        if let Some((q, qm, work)) = rec.as_mut() {
            let o = r.outputs([0.0; 2]);
            let prev = qm.last().copied().unwrap_or(o.qm[1]);
            **work += tau * (o.qm[1] - prev);
            q.push(o.q[1]);
            qm.push(o.qm[1]);
        }
    }
    Ok(())
}

/// Illinois root search of an increasing function on a bracket `[a, b]` (any order).
fn illinois<F: Fn(f64) -> Result<f64, DfError>>(
    f: &F,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
    evals: &mut u32,
) -> Result<f64, DfError> {
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    let mut side = 0i32;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        let c = if c.is_finite() { c } else { 0.5 * (a + b) };
        let fc = f(c)?;
        *evals += 1;
        if fc == 0.0 || (b - a).abs() < tol || fc.abs() < tol {
            return Ok(c);
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    Ok(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: Complex, b: Complex) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn rigid_joint_is_exact_through_the_staircase() {
        // A linear plant: with T1 = T sinc(pi/N) the only error left is the aliasing of
        // the staircase's components at (N +- 1) w onto the sampled fundamental, of
        // relative size ~ 1/(N (N-1)^2) (their displacement through 1/(J s^2)).
        let jp = JointParams {
            model: JointModel::Rigid,
            ..JointParams::default()
        };
        let dj = DecoupledJoint::new(4.0, 5.0, jp, 1e-10).unwrap();
        let mut worst: f64 = 0.0;
        for &n in &[16u32, 64, 128] {
            for &w in &[0.5, 5.0, 50.0] {
                let num = Numerics {
                    steps_per_period: n,
                    ..Numerics::default()
                };
                let r = dj.response(3.0, w, &num).unwrap();
                let e = rel(-r.np.inv(), Complex::real(9.0 * w * w));
                worst = worst.max(e);
                let bound = 2.0 / f64::from(n * (n - 1) * (n - 1));
                println!("N {n} w {w}: rel err {e:.2e} (bound {bound:.1e})");
                assert!(r.periodic && e < bound, "N {n} w {w}: {:?}", -r.np.inv());
            }
        }
        println!("rigid J w^2 through the physics, N = 16..128: max rel err {worst:.2e}");
    }

    #[test]
    fn flexible_joint_matches_its_closed_form() {
        // The analytic flexible DF -D(jw)/Km against the physics' flexible joint (stiff,
        // damped by Bm: it settles).
        let jp = JointParams {
            model: JointModel::Flexible,
            ..JointParams::default()
        };
        let dj = DecoupledJoint::new(4.0, 5.0, jp, 1e-10).unwrap();
        let (jm, l, km, bm) = (5.0, 4.0, 2e4, 1e2);
        let mut worst: f64 = 0.0;
        for &w in &[1.0, 10.0, 60.0, 95.0, 150.0] {
            let num = Numerics {
                steps_per_period: 256,
                rel_tol: 1e-8,
                max_periods: 400,
                ..Numerics::default()
            };
            let r = dj.response(2.0, w, &num).unwrap();
            let s = Complex::new(0.0, w);
            let d = (s * s * jm + s * bm + km) * (s * s * l + km) - Complex::real(km * km);
            let exact = -d / km;
            let e = rel(-r.np.inv(), exact);
            worst = worst.max(e);
            assert!(e < 1e-6, "w {w}: {:?} vs {exact:?} ({e:e})", -r.np.inv());
        }
        println!("flexible -D(jw)/Km vs physics: max rel err {worst:.2e}");
    }
}
