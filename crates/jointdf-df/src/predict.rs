//! Limit-cycle prediction: every solution of the harmonic balance
//! `N_c(a, w) = -1 / N_p(a, w)` in a box, with stability and distortion.
//!
//! # Harmonic balance
//!
//! Regulation loop `e = -q`, `tau = C(e)`, `q = P(tau)`. With `q ~ Re(Q1 e^{jwt})`,
//! `e` has the fundamental `-Q1` (amplitude `a = |Q1|`), `tau` the fundamental
//! `-N_c(a, w) Q1`, and `Q1 = N_p T1 = -N_p N_c Q1`: a limit cycle needs
//!
//! ```text
//! F(a, w) = 1 + N_c(a, w) N_p(a, w) = 0        (U = Re F = 0, V = Im F = 0)
//! ```
//!
//! `F` is used rather than `N_c + 1/N_p` because it stays bounded where the link does not
//! move (`N_p = 0`: `F = 1`, no spurious root); both have the same roots and, at a root,
//! Jacobian determinants of the same sign (they differ by the factor `N_p`, a complex
//! multiplication, whose real 2x2 Jacobian determinant `|N_p|^2` is positive).
//!
//! # Solver
//!
//! Unknowns `(xi, eta) = (ln x, ln w)`, `x` the plant's natural amplitude
//! ([`Coordinate`]): the position amplitude for closed forms, the torque amplitude for
//! numerical plants (then `a = a(x, w)` comes out of the simulation, no inner inversion).
//! 1. Seeding: `F` on a grid (`grid_amplitude x grid_frequency` nodes, log spaced; for
//!    torque-coordinate plants each frequency column spans the torque range that covers
//!    `[a_min, a_max]` by the plant's closed-form backbone, widened by 2 each side).
//!    A cell is a candidate when the winding number of `F` around it is non-zero (the
//!    degree of the map `(xi, eta) -> (U, V)`: a simple root inside), when both `U` and
//!    `V` change sign over its corners, or when `|F|` has a small local minimum at a
//!    node (near-tangent pairs of roots).
//! 2. Damped Newton from each candidate: central finite-difference Jacobian, step
//!    limited to 1 in log units, backtracking until `|F|` decreases.
//! 3. Solutions inside the box are deduplicated.
//!
//! # Stability: Loeb's criterion
//!
//! Perturb a limit cycle `(a, w)` to the amplitude `a + da` and let the oscillation grow
//! like `e^{sigma t}` at the frequency `w + dw`. In the quasi-static approximation the
//! perturbed oscillation is again a harmonic balance, now at the complex frequency
//! `s = sigma + j (w + dw)`: `F(a + da, w + dw - j sigma) = 0` (`w` enters the DFs as
//! `s / j`). To first order, with `F_a = U_a + j V_a`, `F_w = U_w + j V_w`:
//!
//! ```text
//! F_a da + F_w (dw - j sigma) = 0
//!   real:  U_a da + U_w dw + V_w sigma = 0
//!   imag:  V_a da + V_w dw - U_w sigma = 0
//! => sigma = -(U_a V_w - U_w V_a) / (U_w^2 + V_w^2) * da
//! ```
//!
//! The cycle is stable (a larger amplitude decays, `sigma < 0` for `da > 0`) iff
//!
//! ```text
//! det [[U_a, U_w], [V_a, V_w]] = U_a V_w - U_w V_a > 0       (Loeb)
//! ```
//!
//! In log coordinates the determinant is multiplied by `a w > 0`; in the torque
//! coordinate by `1 / (d ln a / d ln T)`, the sign of which is taken into account. This is
//! a first-order, quasi-static criterion (it assumes the DFs extend analytically to
//! slowly growing oscillations); it is checked in the tests against textbook cases with
//! known stable (saturation, relay) and unstable (dead zone) limit cycles.
//!
//! # Distortion
//!
//! Each prediction reports the distortion of the signal the harmonic balance neglects:
//! the controller's output harmonics `T_k` (for `e = a cos(w t)`) filtered by the plant's
//! linear backbone `P` ([`PlantDf::linear_part`]),
//! `d_c = sqrt(sum_{k>=2} |P(jkw) T_k|^2) / |P(jw) T1|`, combined with the plant's own
//! output distortion `d_p` under a sinusoidal torque: `distortion = sqrt(d_c^2 + d_p^2)`.

use crate::complex::Complex;
use crate::controller::ControllerDf;
use crate::forced::{DfError, Numerics};
use crate::plant::{Coordinate, PlantDf, PlantPoint};
use jointdf_util::{det2, solve2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The search box, in position amplitude (rad) and frequency (rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Smallest amplitude (> 0).
    pub a_min: f64,
    /// Largest amplitude.
    pub a_max: f64,
    /// Smallest frequency (> 0).
    pub w_min: f64,
    /// Largest frequency.
    pub w_max: f64,
}

impl Bounds {
    /// `[a_min, a_max] x [w_min, w_max]`.
    pub fn new(a_min: f64, a_max: f64, w_min: f64, w_max: f64) -> Self {
        Bounds {
            a_min,
            a_max,
            w_min,
            w_max,
        }
    }

    fn validate(&self) -> Result<(), DfError> {
        let ok = |lo: f64, hi: f64| lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo;
        if ok(self.a_min, self.a_max) && ok(self.w_min, self.w_max) {
            Ok(())
        } else {
            Err(DfError::Param(format!(
                "invalid bounds {self:?}: need 0 < min < max, finite"
            )))
        }
    }

    fn contains(&self, a: f64, w: f64) -> bool {
        let r = 1e-9;
        a >= self.a_min * (1.0 - r)
            && a <= self.a_max * (1.0 + r)
            && w >= self.w_min * (1.0 - r)
            && w <= self.w_max * (1.0 + r)
    }
}

/// Settings of the intersection solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveOptions {
    /// Grid nodes along the amplitude axis. Default 24.
    pub grid_amplitude: usize,
    /// Grid nodes along the frequency axis. Default 32.
    pub grid_frequency: usize,
    /// Newton iterations per seed. Default 60.
    pub max_iter: usize,
    /// Convergence tolerance on `|F|`, `F = 1 + N_c N_p`; for numerical plants it is
    /// raised to `50 rel_tol` of their numerics. Default `1e-10`.
    pub tol: f64,
    /// Controller harmonics used in the distortion estimate. Default 31.
    pub harmonics: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            grid_amplitude: 24,
            grid_frequency: 32,
            max_iter: 60,
            tol: 1e-10,
            harmonics: 31,
        }
    }
}

/// A predicted limit cycle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// Amplitude `a` of the link position (and of the error) (rad).
    pub amplitude: f64,
    /// Frequency (rad/s).
    pub frequency: f64,
    /// Amplitude of the torque's fundamental at the plant input (N m).
    pub torque: f64,
    /// Loeb's criterion: `true` if the limit cycle is stable.
    pub stable: bool,
    /// Loeb's determinant `U_a V_w - U_w V_a` in `(ln a, ln w)` coordinates (> 0: stable).
    pub loeb: f64,
    /// Combined distortion estimate `sqrt(d_c^2 + d_p^2)` (see the module docs).
    pub distortion: f64,
    /// Controller harmonics filtered by the plant backbone, `d_c`.
    pub controller_distortion: f64,
    /// Plant output distortion under a sinusoidal torque, `d_p`.
    pub plant_distortion: f64,
    /// `|1 + N_c N_p|` at the solution.
    pub residual: f64,
    /// `N_c(a, w)`.
    pub nc: Complex,
    /// `-1 / N_p(a, w)`.
    pub neg_inv_np: Complex,
    /// Relative accuracy estimate of the plant DF at the solution (numerical plants).
    pub plant_rel_error: f64,
    /// Whether the plant's steady state at the solution was periodic.
    pub plant_periodic: bool,
}

/// All limit cycles of `controller` + `plant` in `bounds`, with default options.
pub fn predict(
    controller: &ControllerDf,
    plant: &PlantDf,
    bounds: Bounds,
) -> Result<Vec<Prediction>, DfError> {
    predict_with(controller, plant, bounds, &SolveOptions::default())
}

/// A plant the harmonic balance can be solved for: what [`predict_loop`] needs of it.
/// [`PlantDf`] (a decoupled joint, the paper's) and
/// [`CoupledPlant`](crate::coupled::CoupledPlant) (the joint on the linearized coupled
/// arm) implement it.
pub trait LoopPlant: Sync {
    /// Checks the parameters.
    fn validate(&self) -> Result<(), DfError>;
    /// Whether evaluations simulate (numerical DF: coarser steps and tolerances).
    fn is_numerical(&self) -> bool;
    /// The numerical settings of a numerical plant.
    fn numerics(&self) -> Option<&Numerics>;
    /// The coordinate [`at_natural`](Self::at_natural) takes.
    fn coordinate(&self) -> Coordinate;
    /// The natural-coordinate value (torque amplitude) for the position amplitude `a`,
    /// an estimate used to span the seeding grid.
    fn torque_estimate(&self, a: f64, w: f64) -> f64;
    /// The plant DF at the natural coordinate `x` and frequency `w`.
    fn at_natural(&self, x: f64, w: f64) -> Result<PlantPoint, DfError>;
    /// The linear backbone, filtering the controller's harmonics (distortion).
    fn linear_part(&self, w: f64) -> Complex;
}

impl LoopPlant for PlantDf {
    fn validate(&self) -> Result<(), DfError> {
        PlantDf::validate(self)
    }
    fn is_numerical(&self) -> bool {
        PlantDf::is_numerical(self)
    }
    fn numerics(&self) -> Option<&Numerics> {
        PlantDf::numerics(self)
    }
    fn coordinate(&self) -> Coordinate {
        PlantDf::coordinate(self)
    }
    fn torque_estimate(&self, a: f64, w: f64) -> f64 {
        PlantDf::torque_estimate(self, a, w)
    }
    fn at_natural(&self, x: f64, w: f64) -> Result<PlantPoint, DfError> {
        PlantDf::at_natural(self, x, w)
    }
    fn linear_part(&self, w: f64) -> Complex {
        PlantDf::linear_part(self, w)
    }
}

#[derive(Clone, Copy)]
struct Eval {
    f: Complex,
    ln_a: f64,
    point: PlantPoint,
}

struct Problem<'a, P: LoopPlant + ?Sized> {
    c: &'a ControllerDf,
    p: &'a P,
    numerical: bool,
}

impl<P: LoopPlant + ?Sized> Problem<'_, P> {
    fn eval(&self, xi: f64, eta: f64) -> Result<Eval, DfError> {
        let (x, w) = (xi.exp(), eta.exp());
        let point = self.p.at_natural(x, w)?;
        let a = point.amplitude;
        let f = if point.moving && a > 0.0 {
            Complex::ONE + self.c.df(a, w) * point.np
        } else {
            Complex::ONE
        };
        Ok(Eval {
            f,
            ln_a: if a > 0.0 { a.ln() } else { f64::NEG_INFINITY },
            point,
        })
    }
}

/// [`predict`] with explicit options.
pub fn predict_with(
    controller: &ControllerDf,
    plant: &PlantDf,
    bounds: Bounds,
    opts: &SolveOptions,
) -> Result<Vec<Prediction>, DfError> {
    predict_loop(controller, plant, bounds, opts)
}

/// The harmonic balance `1 + N_c(a, w) N_p(a, w) = 0` for any [`LoopPlant`]: the solver
/// of [`predict_with`] (seeding, Newton, Loeb, distortion), unchanged.
pub fn predict_loop<P: LoopPlant + ?Sized>(
    controller: &ControllerDf,
    plant: &P,
    bounds: Bounds,
    opts: &SolveOptions,
) -> Result<Vec<Prediction>, DfError> {
    controller.validate().map_err(DfError::Param)?;
    plant.validate()?;
    bounds.validate()?;
    let na = opts.grid_amplitude.max(2);
    let nw = opts.grid_frequency.max(2);
    let prob = Problem {
        c: controller,
        p: plant,
        numerical: plant.is_numerical(),
    };
    let tol = match plant.numerics() {
        Some(n) => opts.tol.max(50.0 * n.rel_tol),
        None => opts.tol,
    };
    let (etas, nodes) = grid_nodes(plant, &bounds, na, nw);
    let vals: Vec<Option<Complex>> = nodes
        .par_iter()
        .map(|&(xi, eta)| prob.eval(xi, eta).ok().map(|e| e.f))
        .collect();
    let mut seeds = sign_change_seeds(&vals, &nodes, na, nw);
    seeds.extend(small_minimum_seeds(&vals, &nodes, na, nw));
    // Newton from every seed.
    let box_xi = {
        let (lo0, hi0) = xi_range(plant, &bounds, etas[0]);
        let (lo1, hi1) = xi_range(plant, &bounds, etas[nw - 1]);
        (lo0.min(lo1) - 2.0, hi0.max(hi1) + 2.0)
    };
    let box_eta = (etas[0] - 1.0, etas[nw - 1] + 1.0);
    let sols: Vec<Option<Prediction>> = seeds
        .par_iter()
        .map(|&s| {
            newton(&prob, s, tol, opts, box_xi, box_eta)
                .and_then(|z| finish(&prob, z, opts, &bounds, tol))
        })
        .collect();
    let merge = if prob.numerical { 2e-2 } else { 1e-5 };
    Ok(deduplicated(sols.into_iter().flatten(), merge))
}

/// The range of the grid's first coordinate `xi` at `eta = ln w`: `ln a` over the
/// amplitude bounds, or `ln T` over the torques that give them (halved and doubled).
fn xi_range<P: LoopPlant + ?Sized>(plant: &P, bounds: &Bounds, eta: f64) -> (f64, f64) {
    match plant.coordinate() {
        Coordinate::Amplitude => (bounds.a_min.ln(), bounds.a_max.ln()),
        Coordinate::Torque => {
            let w = eta.exp();
            let lo = plant.torque_estimate(bounds.a_min, w);
            let hi = plant.torque_estimate(bounds.a_max, w);
            ((0.5 * lo).ln(), (2.0 * hi).ln())
        }
    }
}

/// The seeding grid: `nw` frequencies log-spaced over the bounds, and the `na x nw`
/// nodes `(xi, eta)`, amplitude index fastest.
fn grid_nodes<P: LoopPlant + ?Sized>(
    plant: &P,
    bounds: &Bounds,
    na: usize,
    nw: usize,
) -> (Vec<f64>, Vec<(f64, f64)>) {
    let etas: Vec<f64> = (0..nw)
        .map(|j| {
            bounds.w_min.ln() + (bounds.w_max.ln() - bounds.w_min.ln()) * j as f64 / (nw - 1) as f64
        })
        .collect();
    let nodes: Vec<(f64, f64)> = (0..na * nw)
        .map(|k| {
            let (i, j) = (k % na, k / na);
            let eta = etas[j];
            let (lo, hi) = xi_range(plant, bounds, eta);
            (lo + (hi - lo) * i as f64 / (na - 1) as f64, eta)
        })
        .collect();
    (etas, nodes)
}

/// The centres of the grid cells where `F` winds around 0 or both its parts change sign.
fn sign_change_seeds(
    vals: &[Option<Complex>],
    nodes: &[(f64, f64)],
    na: usize,
    nw: usize,
) -> Vec<(f64, f64)> {
    let mut seeds: Vec<(f64, f64)> = Vec::new();
    let idx = |i: usize, j: usize| j * na + i;
    for j in 0..nw - 1 {
        for i in 0..na - 1 {
            let corners = [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)];
            let fs: Option<Vec<Complex>> = corners.iter().map(|&k| vals[k]).collect();
            let Some(fs) = fs else { continue };
            let mut wind = 0.0;
            for k in 0..4 {
                wind += (fs[(k + 1) % 4] / fs[k]).arg();
            }
            let winding = (wind / (2.0 * std::f64::consts::PI)).round() as i64;
            let u_change = fs.iter().any(|f| f.re > 0.0) && fs.iter().any(|f| f.re < 0.0);
            let v_change = fs.iter().any(|f| f.im > 0.0) && fs.iter().any(|f| f.im < 0.0);
            if winding != 0 || (u_change && v_change) {
                let (mut xs, mut es) = (0.0, 0.0);
                for &k in &corners {
                    xs += nodes[k].0;
                    es += nodes[k].1;
                }
                seeds.push((0.25 * xs, 0.25 * es));
            }
        }
    }
    seeds
}

/// The interior nodes where `|F|` is a local minimum below 0.2.
fn small_minimum_seeds(
    vals: &[Option<Complex>],
    nodes: &[(f64, f64)],
    na: usize,
    nw: usize,
) -> Vec<(f64, f64)> {
    let mut seeds = Vec::new();
    let idx = |i: usize, j: usize| j * na + i;
    for j in 1..nw - 1 {
        for i in 1..na - 1 {
            let Some(f0) = vals[idx(i, j)] else { continue };
            let m = f0.abs();
            if m > 0.2 {
                continue;
            }
            let mut is_min = true;
            for dj in [-1i64, 0, 1] {
                for di in [-1i64, 0, 1] {
                    if di == 0 && dj == 0 {
                        continue;
                    }
                    let k = idx((i as i64 + di) as usize, (j as i64 + dj) as usize);
                    if let Some(f) = vals[k]
                        && f.abs() < m
                    {
                        is_min = false;
                    }
                }
            }
            if is_min {
                seeds.push(nodes[idx(i, j)]);
            }
        }
    }
    seeds
}

/// The solutions with the ones closer than `merge` in `ln a` and `ln w` merged (the
/// smaller residual kept), sorted by frequency then amplitude.
fn deduplicated(sols: impl Iterator<Item = Prediction>, merge: f64) -> Vec<Prediction> {
    let mut out: Vec<Prediction> = Vec::new();
    for p in sols {
        if let Some(q) = out.iter_mut().find(|q| {
            (q.amplitude.ln() - p.amplitude.ln()).abs() < merge
                && (q.frequency.ln() - p.frequency.ln()).abs() < merge
        }) {
            if p.residual < q.residual {
                *q = p;
            }
        } else {
            out.push(p);
        }
    }
    out.sort_by(|a, b| {
        a.frequency
            .total_cmp(&b.frequency)
            .then(a.amplitude.total_cmp(&b.amplitude))
    });
    out
}

/// Finite-difference steps in (xi, eta).
fn fd_step<P: LoopPlant + ?Sized>(prob: &Problem<P>) -> f64 {
    if prob.numerical { 3e-3 } else { 1e-6 }
}

/// Central-difference Jacobian of (U, V) and of ln a w.r.t. (xi, eta).
fn jacobian<P: LoopPlant + ?Sized>(
    prob: &Problem<P>,
    xi: f64,
    eta: f64,
) -> Option<([[f64; 2]; 2], [f64; 2])> {
    let h = fd_step(prob);
    let xp = prob.eval(xi + h, eta).ok()?;
    let xm = prob.eval(xi - h, eta).ok()?;
    let ep = prob.eval(xi, eta + h).ok()?;
    let em = prob.eval(xi, eta - h).ok()?;
    let dx = (xp.f - xm.f) / (2.0 * h);
    let de = (ep.f - em.f) / (2.0 * h);
    let da = [
        (xp.ln_a - xm.ln_a) / (2.0 * h),
        (ep.ln_a - em.ln_a) / (2.0 * h),
    ];
    Some(([[dx.re, de.re], [dx.im, de.im]], da))
}

fn newton<P: LoopPlant + ?Sized>(
    prob: &Problem<P>,
    start: (f64, f64),
    tol: f64,
    opts: &SolveOptions,
    box_xi: (f64, f64),
    box_eta: (f64, f64),
) -> Option<(f64, f64)> {
    let (mut xi, mut eta) = start;
    let mut f = prob.eval(xi, eta).ok()?.f;
    for _ in 0..opts.max_iter {
        if f.abs() <= 1e-3 * tol {
            return Some((xi, eta));
        }
        let (j, _) = jacobian(prob, xi, eta)?;
        let det = det2(&j);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        // the Newton step -J^-1 f (bit for bit the former inline Cramer's rule)
        let [mut dx, mut de] = solve2(&j, [f.re, f.im]).map(|s| -s);
        let big = dx.abs().max(de.abs());
        if big > 1.0 {
            dx /= big;
            de /= big;
        }
        let mut lambda = 1.0;
        let mut accepted = false;
        while lambda >= 1.0 / 256.0 {
            let (x1, e1) = (xi + lambda * dx, eta + lambda * de);
            if let Ok(ev) = prob.eval(x1, e1)
                && ev.f.abs() < (1.0 - 0.25 * lambda) * f.abs()
            {
                xi = x1;
                eta = e1;
                f = ev.f;
                accepted = true;
                break;
            }
            lambda *= 0.5;
        }
        if !accepted {
            // No further decrease: the noise floor of a numerical DF (or a true failure).
            return if f.abs() <= tol {
                Some((xi, eta))
            } else {
                None
            };
        }
        if xi < box_xi.0 || xi > box_xi.1 || eta < box_eta.0 || eta > box_eta.1 {
            return None;
        }
        if (dx * lambda).abs().max((de * lambda).abs()) < 1e-12 {
            return if f.abs() <= tol {
                Some((xi, eta))
            } else {
                None
            };
        }
    }
    if f.abs() <= tol {
        Some((xi, eta))
    } else {
        None
    }
}

fn finish<P: LoopPlant + ?Sized>(
    prob: &Problem<P>,
    z: (f64, f64),
    opts: &SolveOptions,
    bounds: &Bounds,
    tol: f64,
) -> Option<Prediction> {
    let (xi, eta) = z;
    let ev = prob.eval(xi, eta).ok()?;
    let a = ev.point.amplitude;
    let w = eta.exp();
    if !bounds.contains(a, w) || ev.f.abs() > tol {
        return None;
    }
    let (j, da) = jacobian(prob, xi, eta)?;
    let det = det2(&j);
    // Transform to (ln a, ln w): d ln a = da0 dxi + da1 deta; det scales by 1/da0.
    if da[0] == 0.0 || !da[0].is_finite() {
        return None;
    }
    let loeb = det / da[0];
    let nc = prob.c.df(a, w);
    // Distortion: controller harmonics through the plant backbone.
    let kmax = opts.harmonics.max(2);
    let th = prob.c.output_harmonics(a, w, kmax, 1024.max(8 * kmax));
    let p1 = (prob.p.linear_part(w) * th[0]).abs();
    let mut rest = 0.0;
    for (k, t) in th.iter().enumerate().skip(1) {
        rest += (prob.p.linear_part(w * (k + 1) as f64) * *t).norm_sqr();
    }
    let dc = if p1 > 0.0 {
        rest.sqrt() / p1
    } else {
        f64::INFINITY
    };
    let dp = ev.point.distortion;
    Some(Prediction {
        amplitude: a,
        frequency: w,
        torque: ev.point.torque,
        stable: loeb > 0.0,
        loeb,
        distortion: (dc * dc + dp * dp).sqrt(),
        controller_distortion: dc,
        plant_distortion: dp,
        residual: ev.f.abs(),
        nc,
        neg_inv_np: ev.point.neg_inv.unwrap_or(Complex::new(f64::INFINITY, 0.0)),
        plant_rel_error: ev.point.rel_error,
        plant_periodic: ev.point.periodic,
    })
}
