//! The sampled loop's cycle ([`sampled_cycle`]): what the co-simulated loop (torques held
//! over each communication step, [`SampledLoop`]) settles on, measured on a long run of
//! its exact step map, with the stability of that attractor from the multipliers of the
//! map over whole periods.
//!
//! **Why not a fixed point.** The sampled loop is a flow forced at the sampling period
//! `h`: its cycle is a periodic orbit only if the period locks to a whole number of steps
//! (then it is a fixed point of the `N`-step map). The SOM-VSC cycle of the flexible
//! joint takes 59.7 steps: not locked. The augmented state (arm state, held torque, time
//! since the last sample) makes the loop an autonomous hybrid flow, but the motion on it
//! is quasi-periodic, on a 2-torus: a Poincaré section cuts it in an invariant circle,
//! the sample phase advancing by the fractional part of `T / h` at each return, so no
//! return map of it has a fixed point either. The cycle is that invariant circle; its
//! period is the mean return time (the rotation number), its amplitude and offset the
//! fundamental and the mean of `q` over many returns.
//!
//! **Method.** Settle `settle` steps from the seed; over the next `periods` periods,
//! record `q`, `q'` of the measured joint at every communication point; the upward
//! crossings of `q` about its trend (linear interpolation between samples; the trend a
//! linear fit over the whole cycles between the crossings of the window's mean, the drift
//! rate) give the mean period, and its change between the two
//! halves of the window; a least-squares fit `c0 + c1 t + A cos wt + B sin wt` over the
//! whole cycles gives the amplitude `sqrt(A^2 + B^2)` (the DF's `a`) and the mean, and the
//! amplitude change between the halves. Settled: both changes below the tolerances.
//! Locked: `T / h` within `lock_tol` of a whole number `N` (the `N`-step map then has a
//! fixed point and [`shoot`](crate::shoot::shoot) on [`Problem::Period`](crate::Problem::Period)
//! finds it).
//!
//! **Stability.** The multipliers of the `M`-step map at a point of the circle, `M` the
//! whole number of steps nearest to `k T / h` over `k = 1..8` periods (the `k` whose
//! `k T / h` is nearest to a whole number), restricted to the coordinates `perturbed`
//! (those of the loops that interact: for a decoupled joint its own): its Jacobian by
//! central differences in coordinates scaled by the cycle's own excursions; per period,
//! the `k`-th roots of the moduli of its eigenvalues, the one nearest to 1 the circle's
//! own (`tangent`). The `M`-step map carries the point along the circle by
//! `k T / h - M` steps, not back onto itself, so the multipliers are the cycle's up to an
//! error of that order: `|tangent - 1|` (0 for the exact cycle) says how large, and
//! [`SampledCycle::stable`] decides only beyond it. (Lyapunov
//! exponents by the QR method would be exact in the limit, but the speed along the
//! circle varies with the phase and the slow transverse mode is near 1: they need far
//! more periods than the study can afford.) The map must be smooth at the difference
//! scale: joints with impacts or sticking are not for this (the caller skips the
//! stability there).

use crate::arm::SampledLoop;
use crate::floquet::eigenvalues;
use crate::shoot::FlowError;
use nalgebra::{Complex, DMatrix, DVector};

/// Periods of the map whose multipliers are taken, at most.
const MAX_PERIODS: usize = 8;

/// What [`sampled_cycle`] does.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleSettings {
    /// The measured joint (0 or 1).
    pub joint: usize,
    /// Steps run before measuring.
    pub settle: usize,
    /// Periods measured.
    pub periods: usize,
    /// First guess of the period (s): sets the window's length.
    pub period_guess: f64,
    /// Whether to compute the stability (the `N`-step map's multipliers).
    pub stability: bool,
    /// Coordinates of the state perturbed for the stability (empty: all).
    pub perturbed: Vec<usize>,
    /// Finite-difference step, relative to each coordinate's excursion over the cycle.
    pub fd_rel: f64,
    /// Settled when the period changes by at most this (relative) between the halves.
    pub period_tol: f64,
    /// ... and the amplitude by at most this (relative).
    pub amplitude_tol: f64,
    /// Locked when `|T / h - N| <= lock_tol`.
    pub lock_tol: f64,
}

impl Default for CycleSettings {
    /// Joint 0, 500 steps settling, 30 periods, the stability over all coordinates,
    /// `fd_rel = 1e-4`, tolerances `1e-3` (period) and `1e-2` (amplitude), lock `1e-3`.
    fn default() -> Self {
        CycleSettings {
            joint: 0,
            settle: 500,
            periods: 30,
            period_guess: f64::NAN,
            stability: true,
            perturbed: Vec::new(),
            fd_rel: 1e-4,
            period_tol: 1e-3,
            amplitude_tol: 1e-2,
            lock_tol: 1e-3,
        }
    }
}

/// How [`sampled_cycle`] ended.
#[derive(Clone, Debug, PartialEq)]
pub enum CycleStop {
    /// A settled cycle not locked to the sampling: an invariant circle of the step map.
    InvariantCircle,
    /// A settled cycle of (nearly) `N` whole steps: a fixed point of the `N`-step map.
    Locked(usize),
    /// The period or the amplitude still changes between the window's halves by more
    /// than the tolerances (a transient, a slow modulation, or no regular cycle).
    Unsettled,
    /// Fewer than three upward crossings in the window: no oscillation.
    NoOscillation,
    /// The loop refused to advance (its message).
    FlowFailed(String),
}

/// The sampled loop's cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledCycle {
    /// How it ended; the numbers below are meaningful for `InvariantCircle` and `Locked`.
    pub stop: CycleStop,
    /// Mean period (s) and in steps.
    pub period: f64,
    pub steps_per_period: f64,
    /// Fundamental amplitude and mean of the measured joint's `q` (rad), drift of the
    /// mean (rad/s).
    pub amplitude: f64,
    pub mean: f64,
    pub drift: f64,
    /// Relative changes of the period and the amplitude between the window's halves.
    pub period_change: f64,
    pub amplitude_change: f64,
    /// Upward crossings counted.
    pub cycles: usize,
    /// Moduli of the transverse multipliers of the `N`-step map, decreasing (empty when
    /// not computed).
    pub multipliers: Vec<f64>,
    /// The multiplier along the circle (1 up to the `O(T / h - N)` error).
    pub tangent: Option<f64>,
    /// The largest transverse modulus.
    pub max_multiplier: Option<f64>,
    /// Steps of the map whose multipliers were taken (0: none).
    pub map_steps: usize,
    /// The measured joint's `(q, q')` at the communication points of the last period.
    pub points: Vec<[f64; 2]>,
    /// The state at the end of the run.
    pub end: Vec<f64>,
}

impl SampledCycle {
    fn failed(stop: CycleStop) -> Self {
        SampledCycle {
            stop,
            period: f64::NAN,
            steps_per_period: f64::NAN,
            amplitude: f64::NAN,
            mean: f64::NAN,
            drift: f64::NAN,
            period_change: f64::NAN,
            amplitude_change: f64::NAN,
            cycles: 0,
            multipliers: Vec::new(),
            tangent: None,
            max_multiplier: None,
            map_steps: 0,
            points: Vec::new(),
            end: Vec::new(),
        }
    }

    /// Stable: every transverse modulus below 1 by more than the error the tangent
    /// multiplier shows (`|tangent - 1|`); unstable: one above 1 by more; `None` when
    /// within it or not computed.
    pub fn stable(&self) -> Option<bool> {
        let (m, t) = (self.max_multiplier?, self.tangent?);
        let err = (t - 1.0).abs();
        if m + err < 1.0 {
            Some(true)
        } else if m - err > 1.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// Least squares `v ~ c0 + c1 (t - tc) + A cos(w t) + B sin(w t)` over `t`; returns
/// `(c0, c1, amplitude)`.
fn fit(t: &[f64], v: &[f64], w: f64) -> (f64, f64, f64) {
    let tc = t.iter().sum::<f64>() / t.len() as f64;
    let mut a = DMatrix::zeros(4, 4);
    let mut b = DVector::zeros(4);
    for (&ti, &vi) in t.iter().zip(v) {
        let row = [1.0, ti - tc, (w * ti).cos(), (w * ti).sin()];
        for i in 0..4 {
            b[i] += row[i] * vi;
            for j in 0..4 {
                a[(i, j)] += row[i] * row[j];
            }
        }
    }
    match a.lu().solve(&b) {
        Some(c) => (c[0], c[1], c[2].hypot(c[3])),
        None => (f64::NAN, f64::NAN, f64::NAN),
    }
}

/// The samples with `a <= t < b`.
fn between(t: &[f64], v: &[f64], a: f64, b: f64) -> (Vec<f64>, Vec<f64>) {
    t.iter()
        .zip(v)
        .filter(|(ti, _)| **ti >= a && **ti < b)
        .map(|(ti, vi)| (*ti, *vi))
        .unzip()
}

/// Upward crossings of `v` (linear interpolation between the samples at `t`).
fn upward_crossings(t: &[f64], v: &[f64]) -> Vec<f64> {
    let mut ups = Vec::new();
    for k in 1..v.len() {
        if v[k - 1] < 0.0 && v[k] >= 0.0 {
            let s = v[k - 1] / (v[k - 1] - v[k]);
            ups.push(t[k - 1] + s * (t[k] - t[k - 1]));
        }
    }
    ups
}

fn mean_interval(ups: &[f64]) -> f64 {
    (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
}

/// The cycle of `lp` reached from the state `seed` at time `t0` (see the module docs).
pub fn sampled_cycle(
    lp: &SampledLoop,
    seed: &[f64],
    t0: f64,
    settings: &CycleSettings,
) -> SampledCycle {
    match measure(lp, seed, t0, settings) {
        Ok(c) => c,
        Err(e) => SampledCycle::failed(CycleStop::FlowFailed(e.0)),
    }
}

/// The sampled run of one cycle measurement: times, the joint's position and velocity,
/// the state excursion rows of both joints, and the state at the end.
struct Samples {
    t: Vec<f64>,
    q: Vec<f64>,
    dq: Vec<f64>,
    excursion: Vec<Vec<f64>>,
    end: Vec<f64>,
}

/// `n` steps of `lp` from `x` at `t1`, recorded.
fn record(
    lp: &SampledLoop,
    x: &[f64],
    t1: f64,
    n: usize,
    joint: usize,
) -> Result<Samples, FlowError> {
    let (mut t, mut q, mut dq) = (Vec::new(), Vec::new(), Vec::new());
    let mut excursion: Vec<Vec<f64>> = Vec::new();
    let end = lp.run_outputs(x, t1, n, |ti, y, _| {
        t.push(ti);
        q.push(y.q[joint]);
        dq.push(y.dq[joint]);
        let mut row = Vec::new();
        for j in 0..2 {
            row.extend([y.q[j], y.dq[j], y.qm[j] - y.q[j], y.dqm[j]]);
        }
        excursion.push(row);
    })?;
    Ok(Samples {
        t,
        q,
        dq,
        excursion,
        end,
    })
}

/// The upward crossings of `q`'s mean, then of the trend fitted over those whole cycles
/// (a linear fit over the raw window would take a partial cycle for a drift).
fn trend_crossings(t: &[f64], q: &[f64]) -> Vec<f64> {
    let qm = q.iter().sum::<f64>() / q.len() as f64;
    let r: Vec<f64> = q.iter().map(|qi| qi - qm).collect();
    let mut ups = upward_crossings(t, &r);
    if ups.len() >= 5 {
        let w = std::f64::consts::TAU / mean_interval(&ups);
        let (tw, qw) = between(t, q, ups[0], ups[ups.len() - 1]);
        let (c0, c1, _) = fit(&tw, &qw, w);
        let tc = tw.iter().sum::<f64>() / tw.len() as f64;
        let r: Vec<f64> = t
            .iter()
            .zip(q)
            .map(|(ti, qi)| qi - c0 - c1 * (ti - tc))
            .collect();
        ups = upward_crossings(t, &r);
    }
    ups
}

fn measure(
    lp: &SampledLoop,
    seed: &[f64],
    t0: f64,
    s: &CycleSettings,
) -> Result<SampledCycle, FlowError> {
    let h = lp.h;
    let x = lp.run(seed, t0, s.settle, |_, _, _| {})?;
    let t1 = t0 + s.settle as f64 * h;
    let n = ((s.periods as f64 * s.period_guess / h).ceil() as usize).max(8);
    let Samples {
        t,
        q,
        dq,
        excursion,
        end,
    } = record(lp, &x, t1, n, s.joint)?;
    let ups = trend_crossings(&t, &q);
    if ups.len() < 5 {
        return Ok(SampledCycle {
            end,
            ..SampledCycle::failed(CycleStop::NoOscillation)
        });
    }
    let period = mean_interval(&ups);
    let half = ups.len() / 2;
    let (p1, p2) = (mean_interval(&ups[..=half]), mean_interval(&ups[half..]));
    let w = std::f64::consts::TAU / period;
    let window = |a: f64, b: f64| between(&t, &q, a, b);
    let (tw, qw) = window(ups[0], ups[ups.len() - 1]);
    let (mean, drift, amplitude) = fit(&tw, &qw, w);
    let (ta, qa) = window(ups[0], ups[half]);
    let (tb, qb) = window(ups[half], ups[ups.len() - 1]);
    let (a1, a2) = (fit(&ta, &qa, w).2, fit(&tb, &qb, w).2);
    let period_change = (p2 - p1).abs() / period;
    let amplitude_change = (a2 - a1).abs() / amplitude;
    let steps_per_period = period / h;
    let whole = steps_per_period.round();
    let stop = if period_change > s.period_tol || amplitude_change > s.amplitude_tol {
        CycleStop::Unsettled
    } else if (steps_per_period - whole).abs() <= s.lock_tol {
        CycleStop::Locked(whole as usize)
    } else {
        CycleStop::InvariantCircle
    };
    let last = ups[ups.len() - 1];
    let points: Vec<[f64; 2]> = t
        .iter()
        .zip(q.iter().zip(&dq))
        .filter(|(ti, _)| **ti >= last - period && **ti < last)
        .map(|(_, (a, b))| [*a, *b])
        .collect();
    let mut cycle = SampledCycle {
        stop,
        period,
        steps_per_period,
        amplitude,
        mean,
        drift,
        period_change,
        amplitude_change,
        cycles: ups.len() - 1,
        multipliers: Vec::new(),
        tangent: None,
        max_multiplier: None,
        map_steps: 0,
        points,
        end,
    };
    let settled = matches!(
        cycle.stop,
        CycleStop::InvariantCircle | CycleStop::Locked(_)
    );
    if settled && s.stability {
        let scale = scales(lp, &excursion[excursion.len() - whole as usize..]);
        add_multipliers(lp, &mut cycle, &scale, t1 + n as f64 * h, s)?;
    }
    Ok(cycle)
}

/// The multipliers of a settled cycle: of the map of `k` periods of `M` whole steps,
/// `k <= MAX_PERIODS` chosen so that `M` is nearest to `k T / h` (the map then returns
/// nearest to its start along the circle), per period; the one nearest to 1 is the
/// circle's own (`tangent`).
fn add_multipliers(
    lp: &SampledLoop,
    cycle: &mut SampledCycle,
    scale: &[f64],
    t_end: f64,
    s: &CycleSettings,
) -> Result<(), FlowError> {
    let start = cycle.end.clone();
    let whole = cycle.steps_per_period.round();
    let (k, m) = (1..=MAX_PERIODS)
        .map(|k| (k, k as f64 * cycle.steps_per_period))
        .min_by(|a, b| {
            let off = |x: f64| (x - x.round()).abs();
            off(a.1).total_cmp(&off(b.1))
        })
        .map(|(k, x)| (k as f64, x.round() as usize))
        .unwrap_or((1.0, whole as usize));
    let mu = step_map_multipliers(lp, &start, t_end, m, scale, s)?;
    let per_period = |z: Complex<f64>| z.norm().powf(1.0 / k);
    let i = (0..mu.len())
        .min_by(|&a, &b| (mu[a] - 1.0).norm().total_cmp(&(mu[b] - 1.0).norm()))
        .unwrap_or(0);
    cycle.tangent = mu.get(i).map(|z| per_period(*z));
    cycle.multipliers = (0..mu.len())
        .filter(|&j| j != i)
        .map(|j| per_period(mu[j]))
        .collect();
    cycle.max_multiplier = cycle.multipliers.first().copied();
    cycle.map_steps = m;
    Ok(())
}

/// Half the excursion of each state coordinate over `rows` (outputs per joint `q, q',
/// qm - q, qm'`), mapped to the loop's state (a PID integral gets 1), floored.
fn scales(lp: &SampledLoop, rows: &[Vec<f64>]) -> Vec<f64> {
    let half_range = |k: usize| {
        let (lo, hi) = rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
                (l.min(r[k]), h.max(r[k]))
            });
        (0.5 * (hi - lo)).max(1e-9)
    };
    let mut out = Vec::new();
    for (j, jp) in lp.arm.params().joints.iter().enumerate() {
        let m = if jp.model.has_separate_motor() { 4 } else { 2 };
        for c in 0..m {
            out.push(half_range(4 * j + c));
        }
    }
    let dim = crate::shoot::Flow::dim(lp);
    out.resize(dim, 1.0);
    out
}

/// The eigenvalues (decreasing modulus) of the central-difference Jacobian of the
/// `steps`-step map at `start` on the perturbed coordinates (scaled).
fn step_map_multipliers(
    lp: &SampledLoop,
    start: &[f64],
    t_start: f64,
    steps: usize,
    scale: &[f64],
    s: &CycleSettings,
) -> Result<Vec<Complex<f64>>, FlowError> {
    let idx: Vec<usize> = if s.perturbed.is_empty() {
        (0..start.len()).collect()
    } else {
        s.perturbed.clone()
    };
    let m = idx.len();
    let mut jac = DMatrix::zeros(m, m);
    for (c, &kc) in idx.iter().enumerate() {
        let shifted = |sign: f64| {
            let mut y = start.to_vec();
            y[kc] += sign * s.fd_rel * scale[kc];
            lp.run(&y, t_start, steps, |_, _, _| {})
        };
        let (a, b) = (shifted(1.0)?, shifted(-1.0)?);
        for (r, &k) in idx.iter().enumerate() {
            jac[(r, c)] = (a[k] - b[k]) / (2.0 * s.fd_rel * scale[k]);
        }
    }
    let mut mu = eigenvalues(&jac);
    mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Ok(mu)
}
