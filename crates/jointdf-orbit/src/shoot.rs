//! The generic shooting: flows as data ([`Flow`]), the problem ([`Problem`]), the solver
//! settings ([`Settings`]), the damped Newton iteration ([`shoot`]), its stop reasons
//! ([`Stop`]) and the result ([`Orbit`]).

use crate::floquet::{Multipliers, multipliers};
use nalgebra::{DMatrix, DVector};
use std::fmt;

/// A flow failed to advance a state (the integrator's or the model's refusal, as text).
#[derive(Clone, Debug, PartialEq)]
pub struct FlowError(pub String);

impl fmt::Display for FlowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FlowError {}

/// A flow given as data: a state of dimension [`dim`](Flow::dim) advanced by a duration.
/// The flow may contain discontinuities (impacts, mode changes, sampling) inside; the
/// shooting only ever asks for `advance`.
pub trait Flow {
    /// Dimension of the state.
    fn dim(&self) -> usize;

    /// The state reached from `x` at time `t0` after `duration >= 0`.
    fn advance(&self, x: &[f64], t0: f64, duration: f64) -> Result<Vec<f64>, FlowError>;

    /// Whether the flow is autonomous (a time shift of an orbit is an orbit). Then the
    /// period map of a periodic orbit has the trivial multiplier 1 (the flow direction),
    /// which [`shoot`] identifies and excludes. A sampled system is not autonomous in
    /// this sense (the sampling grid breaks the shift symmetry).
    fn autonomous(&self) -> bool;
}

/// A hyperplane section `g(x) = normal . x - offset = 0`, crossed in `direction`.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Normal of the hyperplane (length [`Flow::dim`]).
    pub normal: Vec<f64>,
    /// `g(x) = normal . x - offset`.
    pub offset: f64,
    /// Which crossings count: `+1` rising (`g` from `< 0` to `>= 0`), `-1` falling,
    /// `0` either.
    pub direction: i8,
}

impl Section {
    /// The section `x[component] = value`, crossed rising (`direction = 1`), falling
    /// (`-1`) or either (`0`).
    pub fn coordinate(dim: usize, component: usize, value: f64, direction: i8) -> Self {
        let mut normal = vec![0.0; dim];
        normal[component] = 1.0;
        Section {
            normal,
            offset: value,
            direction,
        }
    }

    /// `g(x)`.
    pub fn g(&self, x: &[f64]) -> f64 {
        self.normal.iter().zip(x).map(|(n, v)| n * v).sum::<f64>() - self.offset
    }

    fn crosses(&self, ga: f64, gb: f64) -> bool {
        let rising = ga < 0.0 && gb >= 0.0;
        let falling = ga > 0.0 && gb <= 0.0;
        match self.direction {
            d if d > 0 => rising,
            d if d < 0 => falling,
            _ => rising || falling,
        }
    }
}

/// What periodic orbit is sought.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// Fixed point of the period-`period` map `x -> Phi_T(x)` from time `t0` (a forced or
    /// sampled system; or an autonomous one with a known period). Unknowns: `x`.
    Period {
        /// The period `T`.
        period: f64,
        /// Start time (phase of a forcing).
        t0: f64,
    },
    /// An autonomous flow with unknown period: unknowns `(x, T)`, equations
    /// `Phi_T(x) - x = 0` and the phase condition `g(x) = 0` on `section`. The monodromy
    /// is that of the period map (the trivial multiplier 1 identified and excluded).
    Autonomous {
        /// The phase condition.
        section: Section,
        /// Seed of the period.
        period_guess: f64,
    },
    /// Fixed point of the Poincaré return map on `section`, restricted to the section
    /// (Newton on `dim - 1` coordinates of the hyperplane). The monodromy is the return
    /// map's derivative on the section: no trivial multiplier.
    Return {
        /// The section.
        section: Section,
        /// Crossings before this time after the start are ignored (the start itself).
        min_time: f64,
        /// No crossing by this time: [`Stop::NoCrossing`].
        max_time: f64,
        /// The section is looked for every `probe` (then located by the Illinois method
        /// on the advance time); smaller than half a period.
        probe: f64,
    },
}

/// Settings of the Newton iteration and of the finite differences (data, diffsol style).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Converged when the residual's max norm is at most `tol`.
    pub tol: f64,
    /// Newton iterations allowed.
    pub max_iterations: usize,
    /// Relative finite-difference step: `d_j = fd_rel * (|u_j| + scale_j)`.
    pub fd_rel: f64,
    /// Per-component typical magnitudes `scale_j` (empty: 1 for each).
    pub scale: Vec<f64>,
    /// Step halvings of the damping (backtracking on the residual norm).
    pub max_halvings: usize,
    /// Diverged when the residual grows above this factor times the initial one.
    pub divergence: f64,
    /// Largest Newton step, in units of `scale` (max norm); longer steps are shortened.
    pub max_step: f64,
}

impl Default for Settings {
    /// `tol = 1e-9`, 30 iterations, `fd_rel = 1e-5`, unit scales, 10 halvings,
    /// divergence factor `1e6`, steps of at most `1.0` scale.
    fn default() -> Self {
        Settings {
            tol: 1e-9,
            max_iterations: 30,
            fd_rel: 1e-5,
            scale: Vec::new(),
            max_halvings: 10,
            divergence: 1e6,
            max_step: 1.0,
        }
    }
}

/// Why [`shoot`] stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// The residual is at most `tol`.
    Converged,
    /// The flow did not reach the section within `max_time` (no return: a decaying
    /// motion, a drift, or a wrong direction).
    NoCrossing,
    /// The residual grew beyond the divergence factor or became non-finite.
    Diverged,
    /// `max_iterations` used up (slow convergence, chaos, or an orbit that is not
    /// periodic with the given period, e.g. quasi-periodic).
    MaxIterations,
    /// The Newton matrix is singular (a family of orbits, or a multiplier at 1).
    Singular,
    /// No damped step decreased the residual: the map is not smooth enough at this
    /// scale (integration noise, Zeno sequences, a discontinuity), or no orbit is near.
    Stalled,
    /// The flow refused to advance (its message).
    FlowFailed(String),
}

/// A periodic orbit (or the last iterate, with the stop reason).
#[derive(Clone, Debug)]
pub struct Orbit {
    /// Why the iteration stopped; the rest is meaningful as an orbit for `Converged`.
    pub stop: Stop,
    /// State on the orbit at `t0` (section point for the return map).
    pub x0: Vec<f64>,
    /// Period (s).
    pub period: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Max norm of the residual at `x0`.
    pub residual: f64,
    /// Monodromy matrix: central finite differences of the period map (n x n) or of the
    /// return map on the section ((n-1) x (n-1), in the section's orthonormal basis).
    /// Empty unless converged.
    pub monodromy: DMatrix<f64>,
    /// Floquet multipliers and stability (None unless converged).
    pub multipliers: Option<Multipliers>,
}

impl Orbit {
    /// Whether the orbit converged and every nontrivial multiplier has `|mu| < 1`.
    pub fn stable(&self) -> bool {
        self.multipliers.as_ref().is_some_and(|m| m.stable)
    }
}

fn max_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(x.abs())
        }
    })
}

/// Orthonormal basis of the hyperplane orthogonal to `normal` (n x (n-1)), by
/// Gram-Schmidt of the unit vectors against the normal.
fn tangent_basis(normal: &[f64]) -> DMatrix<f64> {
    let n = normal.len();
    let nv = DVector::from_column_slice(normal).normalize();
    let mut basis: Vec<DVector<f64>> = vec![nv];
    let mut e_order: Vec<usize> = (0..n).collect();
    // unit vectors least aligned with the normal first
    e_order.sort_by(|&a, &b| normal[a].abs().total_cmp(&normal[b].abs()));
    for j in e_order {
        if basis.len() == n {
            break;
        }
        let mut v = DVector::zeros(n);
        v[j] = 1.0;
        for b in &basis {
            let p = b.dot(&v);
            v -= b * p;
        }
        let len = v.norm();
        if len > 1e-8 {
            basis.push(v / len);
        }
    }
    let cols: Vec<DVector<f64>> = basis.into_iter().skip(1).collect();
    DMatrix::from_columns(&cols)
}

/// Locates the first crossing of `section` by the flow from `x` at `t0`, after
/// `min_time` and within `max_time`: the state there and the time since `t0`.
pub fn next_crossing(
    flow: &dyn Flow,
    x: &[f64],
    t0: f64,
    section: &Section,
    min_time: f64,
    max_time: f64,
    probe: f64,
) -> Result<Option<(Vec<f64>, f64)>, FlowError> {
    let mut s = min_time.max(0.0);
    let mut xa = if s > 0.0 {
        flow.advance(x, t0, s)?
    } else {
        x.to_vec()
    };
    let mut ga = section.g(&xa);
    while s < max_time {
        let dt = probe.min(max_time - s);
        let xb = flow.advance(&xa, t0 + s, dt)?;
        let gb = section.g(&xb);
        if section.crosses(ga, gb) {
            // Illinois on tau in [0, dt]: g(Phi_tau(xa)) from ga to gb
            let (mut lo, mut hi, mut glo, mut ghi) = (0.0, dt, ga, gb);
            let mut side = 0i8;
            let mut xbest = xb.clone();
            let mut tbest = dt;
            for _ in 0..100 {
                if hi - lo <= 1e-14 * (1.0 + (t0 + s).abs()) {
                    break;
                }
                let mut tau = (lo * ghi - hi * glo) / (ghi - glo);
                if !(tau > lo && tau < hi) {
                    tau = 0.5 * (lo + hi);
                }
                let xm = flow.advance(&xa, t0 + s, tau)?;
                let gm = section.g(&xm);
                if section.crosses(glo, gm) || gm == 0.0 {
                    hi = tau;
                    ghi = gm;
                    xbest = xm;
                    tbest = tau;
                    if side == -1 {
                        glo *= 0.5;
                    }
                    side = -1;
                } else {
                    lo = tau;
                    glo = gm;
                    if side == 1 {
                        ghi *= 0.5;
                    }
                    side = 1;
                }
                if gm == 0.0 {
                    break;
                }
            }
            return Ok(Some((xbest, s + tbest)));
        }
        xa = xb;
        ga = gb;
        s += dt;
    }
    Ok(None)
}

/// The map whose fixed point is sought, on the Newton unknowns `u`.
struct Map<'a> {
    flow: &'a dyn Flow,
    problem: &'a Problem,
    /// Return map: a point of the plane and the tangent basis.
    origin: Vec<f64>,
    basis: DMatrix<f64>,
}

enum Eval {
    /// Residual and, for the return map, the return time.
    Ok(Vec<f64>, f64),
    NoCrossing,
}

impl Map<'_> {
    fn state_of(&self, u: &[f64]) -> Vec<f64> {
        match self.problem {
            Problem::Period { .. } => u.to_vec(),
            Problem::Autonomous { .. } => u[..u.len() - 1].to_vec(),
            Problem::Return { .. } => {
                let y = DVector::from_column_slice(u);
                let x = DVector::from_column_slice(&self.origin) + &self.basis * y;
                x.as_slice().to_vec()
            }
        }
    }

    /// The map `u -> image` (state after one period in the unknowns' coordinates) and the
    /// period.
    fn image(&self, u: &[f64]) -> Result<Eval, FlowError> {
        match self.problem {
            Problem::Period { period, t0 } => {
                Ok(Eval::Ok(self.flow.advance(u, *t0, *period)?, *period))
            }
            Problem::Autonomous { section, .. } => {
                let n = u.len() - 1;
                let t = u[n];
                if !(t > 0.0 && t.is_finite()) {
                    return Err(FlowError(format!("the period {t} is not > 0")));
                }
                let mut y = self.flow.advance(&u[..n], 0.0, t)?;
                y.push(t + section.g(&u[..n]));
                Ok(Eval::Ok(y, t))
            }
            Problem::Return {
                section,
                min_time,
                max_time,
                probe,
            } => {
                let x = self.state_of(u);
                match next_crossing(self.flow, &x, 0.0, section, *min_time, *max_time, *probe)? {
                    None => Ok(Eval::NoCrossing),
                    Some((xc, t)) => {
                        let d = DVector::from_column_slice(&xc)
                            - DVector::from_column_slice(&self.origin);
                        let y = self.basis.transpose() * d;
                        Ok(Eval::Ok(y.as_slice().to_vec(), t))
                    }
                }
            }
        }
    }

    fn residual(&self, u: &[f64]) -> Result<Option<(Vec<f64>, f64)>, FlowError> {
        Ok(match self.image(u)? {
            Eval::NoCrossing => None,
            Eval::Ok(img, t) => Some((img.iter().zip(u).map(|(a, b)| a - b).collect(), t)),
        })
    }
}

/// Finds a periodic orbit of `flow` from the seed `x_seed` (a state of dimension
/// `flow.dim()`): damped Newton with a central finite-difference Jacobian, then the
/// monodromy matrix and its multipliers at the solution.
pub fn shoot(flow: &dyn Flow, problem: &Problem, x_seed: &[f64], settings: &Settings) -> Orbit {
    let map = Map::new(flow, problem, x_seed);
    let mut u = initial_unknowns(problem, x_seed, flow.dim());
    let finish = |stop: Stop, u: &[f64], iterations: usize, residual: f64, period: f64| Orbit {
        stop,
        x0: map.state_of(u),
        period,
        iterations,
        residual,
        monodromy: DMatrix::zeros(0, 0),
        multipliers: None,
    };
    let (mut r, mut period) = match map.residual(&u) {
        Err(e) => return finish(Stop::FlowFailed(e.0), &u, 0, f64::NAN, f64::NAN),
        Ok(None) => return finish(Stop::NoCrossing, &u, 0, f64::NAN, f64::NAN),
        Ok(Some(v)) => v,
    };
    let r0 = max_norm(&r);
    let mut iterations = 0;
    let stop = loop {
        let rn = max_norm(&r);
        if !rn.is_finite() {
            break Stop::Diverged;
        }
        if rn <= settings.tol {
            break Stop::Converged;
        }
        if iterations >= settings.max_iterations {
            break Stop::MaxIterations;
        }
        iterations += 1;
        let jac = match fd_jacobian(&map, &u, settings) {
            Ok(jac) => jac,
            Err(s) => break s,
        };
        let Some(step) = capped_newton_step(jac, &r, &u, settings) else {
            break Stop::Singular;
        };
        match line_search(&map, &u, &step, rn, settings) {
            Some((un, rnew, tnew)) => {
                u = un;
                r = rnew;
                period = tnew;
                if max_norm(&r) > settings.divergence * r0.max(settings.tol) {
                    break Stop::Diverged;
                }
            }
            None => break Stop::Stalled,
        }
    };
    let residual = max_norm(&r);
    let mut orbit = finish(stop, &u, iterations, residual, period);
    if orbit.stop != Stop::Converged {
        return orbit;
    }
    match monodromy(&map, &u, settings) {
        Ok(mono) => {
            let trivial = match problem {
                Problem::Return { .. } => None,
                _ if !flow.autonomous() => None,
                _ => flow_direction(flow, &orbit.x0, period).ok(),
            };
            orbit.multipliers = Some(multipliers(&mono, trivial.as_deref()));
            orbit.monodromy = mono;
        }
        Err(stop) => orbit.stop = stop,
    }
    orbit
}

impl<'a> Map<'a> {
    /// The map of `problem`: for a return map, the section's plane through the seed
    /// projected onto it, with a basis of its tangent space.
    fn new(flow: &'a dyn Flow, problem: &'a Problem, x_seed: &[f64]) -> Self {
        let (origin, basis) = match problem {
            Problem::Return { section, .. } => {
                // project the seed onto the plane
                let nv = DVector::from_column_slice(&section.normal);
                let x = DVector::from_column_slice(x_seed);
                let g = section.g(x_seed);
                let p = x - &nv * (g / nv.norm_squared());
                (p.as_slice().to_vec(), tangent_basis(&section.normal))
            }
            _ => (Vec::new(), DMatrix::zeros(0, 0)),
        };
        Map {
            flow,
            problem,
            origin,
            basis,
        }
    }
}

/// Newton's unknowns at the seed: the state, with the period for an autonomous
/// problem; the section coordinates (0 at the seed) for a return map.
fn initial_unknowns(problem: &Problem, x_seed: &[f64], n: usize) -> Vec<f64> {
    match problem {
        Problem::Period { .. } => x_seed.to_vec(),
        Problem::Autonomous { period_guess, .. } => {
            let mut u = x_seed.to_vec();
            u.push(*period_guess);
            u
        }
        Problem::Return { .. } => vec![0.0; n - 1],
    }
}

/// The scale of unknown `j` (1 when the settings give none).
fn scale_of(settings: &Settings, j: usize) -> f64 {
    settings.scale.get(j).copied().unwrap_or(1.0)
}

/// The central-difference Jacobian of the residual at `u`.
fn fd_jacobian(map: &Map, u: &[f64], settings: &Settings) -> Result<DMatrix<f64>, Stop> {
    let m = u.len();
    let mut jac = DMatrix::zeros(m, m);
    for j in 0..m {
        let d = settings.fd_rel * (u[j].abs() + scale_of(settings, j));
        let mut up = u.to_vec();
        up[j] += d;
        let mut um = u.to_vec();
        um[j] -= d;
        match (map.residual(&up), map.residual(&um)) {
            (Ok(Some((rp, _))), Ok(Some((rm, _)))) => {
                for i in 0..m {
                    jac[(i, j)] = (rp[i] - rm[i]) / (2.0 * d);
                }
            }
            (Err(e), _) | (_, Err(e)) => return Err(Stop::FlowFailed(e.0)),
            _ => return Err(Stop::NoCrossing),
        }
    }
    Ok(jac)
}

/// The Newton step `-J^-1 r`, shortened to `settings.max_step` in scaled units; `None`
/// when `J` is singular or the step not finite.
fn capped_newton_step(
    jac: DMatrix<f64>,
    r: &[f64],
    u: &[f64],
    settings: &Settings,
) -> Option<Vec<f64>> {
    let m = u.len();
    let step = jac.lu().solve(&DVector::from_column_slice(r))?;
    let mut step: Vec<f64> = step.iter().map(|s| -s).collect();
    if !step.iter().all(|s| s.is_finite()) {
        return None;
    }
    // trust cap in scaled units
    let longest = (0..m).fold(0.0f64, |a, j| a.max(step[j].abs() / scale_of(settings, j)));
    if longest > settings.max_step {
        let f = settings.max_step / longest;
        step.iter_mut().for_each(|s| *s *= f);
    }
    Some(step)
}

/// The first of `u + step`, `u + step / 2`, ... (up to `settings.max_halvings`
/// halvings) whose residual is finite and below `rn`: the unknowns, residual, period.
fn line_search(
    map: &Map,
    u: &[f64],
    step: &[f64],
    rn: f64,
    settings: &Settings,
) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let mut lambda = 1.0;
    for _ in 0..=settings.max_halvings {
        let un: Vec<f64> = (0..u.len()).map(|j| u[j] + lambda * step[j]).collect();
        if let Ok(Some((rnew, tnew))) = map.residual(&un) {
            let nn = max_norm(&rnew);
            if nn.is_finite() && nn < rn {
                return Some((un, rnew, tnew));
            }
        }
        lambda *= 0.5;
    }
    None
}

/// Monodromy at the solution: central differences of the period map (state part only)
/// or of the return map on the section coordinates.
fn monodromy(map: &Map, u: &[f64], settings: &Settings) -> Result<DMatrix<f64>, Stop> {
    let n = match map.problem {
        Problem::Autonomous { .. } => u.len() - 1,
        _ => u.len(),
    };
    let scale = |j: usize| settings.scale.get(j).copied().unwrap_or(1.0);
    let mut mono = DMatrix::zeros(n, n);
    for j in 0..n {
        let d = settings.fd_rel * (u[j].abs() + scale(j));
        let mut up = u.to_vec();
        up[j] += d;
        let mut um = u.to_vec();
        um[j] -= d;
        let img = |v: &[f64]| match map.image(v) {
            Ok(Eval::Ok(y, _)) => Ok(y),
            Ok(Eval::NoCrossing) => Err(Stop::NoCrossing),
            Err(e) => Err(Stop::FlowFailed(e.0)),
        };
        let (yp, ym) = (img(&up)?, img(&um)?);
        for i in 0..n {
            mono[(i, j)] = (yp[i] - ym[i]) / (2.0 * d);
        }
    }
    Ok(mono)
}

/// `f(x0)` by central differences of the period map in the period:
/// `(Phi_{T+d}(x0) - Phi_{T-d}(x0)) / 2d` (the flow at `x(T) = x0`).
fn flow_direction(flow: &dyn Flow, x0: &[f64], period: f64) -> Result<Vec<f64>, FlowError> {
    let d = 1e-5 * period;
    let a = flow.advance(x0, 0.0, period + d)?;
    let b = flow.advance(x0, 0.0, period - d)?;
    Ok(a.iter().zip(&b).map(|(p, m)| (p - m) / (2.0 * d)).collect())
}
