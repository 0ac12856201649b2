//! Periodic-impact solutions ("rattles") of a backlash joint under a VSC: the
//! small cycles inside the play that no sinusoidal-torque DF represents (under a sinusoid
//! the link either rests or moves by at least 0.3-0.45 h, docs/study.md, "Findings in brief").
//!
//! # Formulation
//!
//! Between impacts the link is free: `q(t) = q0 + v t` (no friction, no gravity; on the
//! coupled arm its inertia is the one it sees through the coupling,
//! [`crate::CoupledPlant::link_inertia_seen`]). The VSC's surface is then linear in
//! time, `sigma = -(v + c q)` (FOM) or `-(2 xi w_n v + w_n^2 q)` (SOM, `e'' = 0` in free
//! flight; the impulsive acceleration at an impact is an instant the controller does not
//! see), so the torque `sat(K sigma)` is piecewise linear in time and the motor's motion
//! `J_M q_m'' = tau` is a piecewise polynomial: the flow from impact to impact is exact.
//! Impacts: momentum conserved, relative velocity reversed by `eps` (docs/model.md eq. 4).
//!
//! The orbit sought is the symmetric one with one impact per half period: just after an
//! impact on the `+h/2` wall the state is `x = (q0, v, v_m)` (`q_m = q0 + h/2`); the
//! flow to the next impact, which must be on the `-h/2` wall, followed by that impact,
//! gives `P(x)`, and the orbit is `P(x) = -x` (Newton, finite-difference Jacobian,
//! seeded from a grid). Its link motion is a triangle wave of peak `A = |q0|`, so the
//! fundamental amplitude is `8 A / pi^2`; it is stable when the spectral radius of
//! `D(-P)` is below 1 (the full period's multipliers are its eigenvalues squared).
//!
//! At eps = 0 every impact is plastic: the sides leave it moving together, and the orbit
//! exists when the torque pulls the motor off the wall at once (the SOM-VSC's saturated
//! torque does); two unknowns then, `v_m = v` (`plastic_rattles`). Not represented:
//! orbits with a contact phase (the sides moving together for a while), with several
//! impacts per half period. The asymmetric ones (the
//! mean free): [`crate::rattle_asym`].

use crate::rattle_band::RattleBand;
use jointdf_physics::controllers::{SurfaceOrder, VscParams};
use jointdf_physics::robot::RobotParams;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The joint: motor inertia `jm`, link inertia `jl`, total play `h`, restitution `eps`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RattleJoint {
    pub jm: f64,
    pub jl: f64,
    pub h: f64,
    pub eps: f64,
}

impl RattleJoint {
    /// Joint `joint` (0 or 1) of the arm `p` with restitution `eps`: its motor + gear
    /// inertia, its decoupled link inertia and its play.
    pub fn from_robot(p: &RobotParams, joint: usize, eps: f64) -> Self {
        RattleJoint {
            jm: crate::plant::motor_inertia(p, joint),
            jl: crate::plant::link_inertia(p, joint),
            h: p.joints[joint].h,
            eps,
        }
    }
}

/// How a rattle orbit's multipliers decide its stability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RattleVerdict {
    /// Every multiplier below 1 by more than its error: asymptotically stable.
    Stable,
    /// A torque saturated over the whole half period: the mean position and the common
    /// velocity of motor and link are neutral (two multipliers exactly 1, a Jordan pair:
    /// a common velocity makes the mean drift linearly, nothing restores it); the
    /// multiplier transverse to that family is below 1 by more than its error. The
    /// orbit's shape (amplitude, frequency) attracts; its position is not shown to be
    /// held (no band, or the band's probes left it: [`Rattle::band`]).
    StableButNeutralDrift,
    /// As [`RattleVerdict::StableButNeutralDrift`], and the family is a bounded band
    /// that holds the cycle ([`crate::rattle_band`]): beyond the band's edges the torque
    /// leaves saturation and turns the mean back, so from starts beyond an edge or with a
    /// common velocity the cycle keeps its amplitude and frequency and its mean stays in
    /// the band. A stable prediction of the cycle (its amplitude and frequency), whose
    /// mean is neutral inside the band.
    StableBand,
    /// A (transverse) multiplier above 1 by more than its error.
    Unstable,
    /// The largest (transverse) multiplier is within its error of 1.
    Undecided,
}

impl RattleVerdict {
    /// The verdict on the largest multiplier modulus `rho` with its error `err`, the
    /// neutral pair excluded when `drift_neutral`: a verdict only beyond the error.
    pub fn of(rho: f64, err: f64, drift_neutral: bool) -> Self {
        if rho < 1.0 - err {
            if drift_neutral {
                RattleVerdict::StableButNeutralDrift
            } else {
                RattleVerdict::Stable
            }
        } else if rho > 1.0 + err {
            RattleVerdict::Unstable
        } else {
            RattleVerdict::Undecided
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            RattleVerdict::Stable => "stable",
            RattleVerdict::StableButNeutralDrift => "stable_but_neutral_drift",
            RattleVerdict::StableBand => "stable_band",
            RattleVerdict::Unstable => "unstable",
            RattleVerdict::Undecided => "undecided",
        }
    }

    /// Whether the orbit's shape attracts: stable, or stable apart from the neutral
    /// drift family.
    pub fn attracting(self) -> bool {
        matches!(
            self,
            RattleVerdict::Stable
                | RattleVerdict::StableButNeutralDrift
                | RattleVerdict::StableBand
        )
    }
}

/// A periodic-impact orbit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rattle {
    /// Fundamental amplitude of the link position (rad): `8 A / pi^2`.
    pub amplitude: f64,
    /// Peak link excursion `A` (rad).
    pub peak: f64,
    pub frequency: f64,
    /// Two impacts a period.
    pub impacts_per_second: f64,
    /// The predicted cycle attracts: asymptotically stable ([`RattleVerdict::Stable`]),
    /// or a band that holds it ([`RattleVerdict::StableBand`]: its amplitude and
    /// frequency attract, its mean stays in the band); `false` for an unstable or
    /// undecided orbit and for a neutral drift whose band is not shown to hold.
    pub stable: bool,
    pub verdict: RattleVerdict,
    /// The largest modulus of the half-period map's multipliers (eigenvalues of the
    /// Jacobian of `-P`; the full period's are their squares), without the two neutral
    /// ones when `drift_neutral`: the transverse multiplier then.
    pub max_multiplier: f64,
    /// The half-period map's three multipliers `[re, im]`, by decreasing modulus. When
    /// `drift_neutral`, the two neutral ones are the exact `-1` of the structure (their
    /// finite-difference eigenvalues are a Jordan pair, split by the square root of the
    /// differences' error: `neutral_defect` says how far the Jacobian is from the
    /// structure) and the third is `trace + 2`. On the coupled arm ([`coupled_rattle`],
    /// five multipliers): with `drift_neutral` the two neutral ones and the largest of the
    /// quotient's three, else the spectral radius only (the other two NaN, null in JSON).
    pub multipliers: [[f64; 2]; 3],
    /// Error estimate of the multipliers: their change between central differences of
    /// step 1e-5 and 1e-6 (relative to the state's scale).
    pub multiplier_error: f64,
    /// The torque stays saturated over the half period: the mean position and the common
    /// velocity are neutral (a drift nothing restores).
    pub drift_neutral: bool,
    /// When `drift_neutral`: the largest deviation of the Jacobian from the neutral
    /// structure (`-e_q` and `-(0, 1, 1) - t e_q`, t the half period), relative; 0 else.
    pub neutral_defect: f64,
    /// `(q0, v, v_m)` just after the impact on the `+h/2` wall.
    pub state: [f64; 3],
    /// On the coupled arm ([`coupled_rattle`]): the other joint's `(q_o, w_o)` then.
    pub other_state: Option<[f64; 2]>,
    /// When `drift_neutral`: the band of mean offsets and whether it holds the cycle
    /// ([`crate::rattle_band`]).
    pub band: Option<RattleBand>,
}

/// An orbit's multipliers as [`Rattle`] records them.
struct Stability {
    multipliers: [[f64; 2]; 3],
    error: f64,
    /// The largest (transverse, when `drift_neutral`) modulus.
    max: f64,
    defect: f64,
    drift_neutral: bool,
}

impl Rattle {
    /// The free link's orbit through `x` (just after the `+h/2` impact, `q0 = -A`): a
    /// triangle wave of peak `A`, the half period the time the link takes from `-A` to
    /// `+A`; `None` unless `A > 0` and `v > 0`.
    fn triangle(x: [f64; 3], s: Stability) -> Option<Self> {
        let (peak, v) = (-x[0], x[1]);
        if !(peak > 0.0 && v > 0.0) {
            return None;
        }
        let verdict = RattleVerdict::of(s.max, s.error, s.drift_neutral);
        let frequency = std::f64::consts::PI * v / (2.0 * peak);
        Some(Rattle {
            amplitude: 8.0 * peak / (std::f64::consts::PI * std::f64::consts::PI),
            peak,
            frequency,
            impacts_per_second: frequency / std::f64::consts::PI,
            stable: verdict == RattleVerdict::Stable,
            verdict,
            max_multiplier: s.max,
            multipliers: s.multipliers,
            multiplier_error: s.error,
            drift_neutral: s.drift_neutral,
            neutral_defect: s.defect,
            state: x,
            other_state: None,
            band: None,
        })
    }

    /// With `band` found (a drift-neutral orbit): the verdict `StableBand` and `stable`
    /// when the band holds the cycle and the orbit's shape attracts.
    fn with_band(mut self, band: Option<RattleBand>) -> Self {
        self.band = band;
        if self.verdict == RattleVerdict::StableButNeutralDrift && band.is_some_and(|b| b.bounded) {
            self.verdict = RattleVerdict::StableBand;
            self.stable = true;
        }
        self
    }
}

/// Motor position and velocity after `t` from `(qm, vm)` under `tau(s) = sat(u0 + u1 s)`.
fn motor(j: &RattleJoint, tm: f64, u: (f64, f64), qm: f64, vm: f64, t: f64) -> (f64, f64) {
    let (u0, u1) = u;
    // The pieces' ends: 0, the (at most two) saturation crossings inside, t.
    let mut cuts = [0.0, t, t, t];
    let mut n = 1;
    if u1 != 0.0 {
        for lvl in [-tm, tm] {
            let s = (lvl - u0) / u1;
            if s > 0.0 && s < t {
                cuts[n] = s;
                n += 1;
            }
        }
    }
    cuts[n] = t;
    let cuts = &mut cuts[..=n];
    cuts.sort_by(f64::total_cmp);
    let (mut q, mut v) = (qm, vm);
    for w in cuts.windows(2) {
        let (a, l) = (w[0], w[1] - w[0]);
        let mid = u0 + u1 * (a + 0.5 * l);
        let (al, be) = if mid.abs() >= tm {
            (tm.copysign(mid), 0.0)
        } else {
            (u0 + u1 * a, u1)
        };
        q += v * l + (al * l * l / 2.0 + be * l * l * l / 6.0) / j.jm;
        v += (al * l + be * l * l / 2.0) / j.jm;
    }
    (q, v)
}

/// The positive root `s` of `(a/2) s^2 + b s = d` (`a > 0`, `d >= 0`), in the form
/// without cancellation.
fn first_reach(a: f64, b: f64, d: f64) -> f64 {
    let r = (b * b + 2.0 * a * d).sqrt();
    if b > 0.0 {
        2.0 * d / (b + r)
    } else {
        (r - b) / a
    }
}

/// The half map `P`: `None` when the next impact is on the same wall, the sides do not
/// separate (a contact phase), or no impact comes within `t_max`.
pub(crate) fn half_map(
    j: &RattleJoint,
    c: &VscParams,
    x: [f64; 3],
    t_max: f64,
) -> Option<[f64; 3]> {
    let [q0, v, vm0] = x;
    let (s0, s1) = surface(c, x);
    // The motor must leave the +h/2 wall: moving away from it, or (after a plastic
    // impact, eps = 0) at rest against it with a torque that pulls it away; a torque
    // pressing it on is a contact phase, not represented.
    if vm0 - v > 0.0 || (vm0 - v == 0.0 && c.k * s0 >= 0.0) {
        return None;
    }
    let u = (c.k * s0, c.k * s1);
    let qm0 = q0 + 0.5 * j.h;
    let gap = |t: f64| motor(j, c.tau_max, u, qm0, vm0, t).0 - (q0 + v * t);
    // Steps no longer than the gap needs to reach a wall at the largest relative
    // acceleration `tau_max / J_M` (the link is free): no crossing is stepped over,
    // and the crossing is then bisected.
    let acc = c.tau_max / j.jm;
    let floor = 1e-9 * t_max;
    let mut t = 0.0;
    while t < t_max {
        let (qm, vm) = motor(j, c.tau_max, u, qm0, vm0, t);
        let (d, gd) = (qm - (q0 + v * t), vm - v);
        let to_upper = first_reach(acc, gd, (0.5 * j.h - d).max(0.0));
        let to_lower = first_reach(acc, -gd, (d + 0.5 * j.h).max(0.0));
        let t1 = t + to_upper.min(to_lower).max(floor);
        let d1 = gap(t1);
        // Back at the +h/2 wall (beyond the rounding of the gap, which starts there: a
        // plastic impact leaves the sides at rest against each other).
        if d1 >= 0.5 * j.h * (1.0 + 1e-12) {
            return None;
        }
        if d1 <= -0.5 * j.h {
            let (mut lo, mut hi) = (t, t1);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if gap(m) <= -0.5 * j.h {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            let (_, vm) = motor(j, c.tau_max, u, qm0, vm0, hi);
            let (p, rel) = (j.jm * vm + j.jl * v, vm - v);
            let vm_after = (p - j.jl * j.eps * rel) / (j.jm + j.jl);
            let v_after = vm_after + j.eps * rel;
            return Some([q0 + v * hi, v_after, vm_after]);
        }
        t = t1;
    }
    None
}

/// The surface's linear coefficients `sigma = s0 + s1 t` in free flight from `x`.
pub(crate) fn surface(c: &VscParams, x: [f64; 3]) -> (f64, f64) {
    let [q0, v, _] = x;
    match c.order {
        SurfaceOrder::First => (-(v + c.c * q0), -c.c * v),
        SurfaceOrder::Second => {
            let wn2 = c.omega_n * c.omega_n;
            (-(2.0 * c.xi * c.omega_n * v + wn2 * q0), -wn2 * v)
        }
    }
}

/// Whether `|K sigma| >= tau_max` with one sign over the half period `2 A / v` from `x`.
fn saturated(c: &VscParams, x: [f64; 3]) -> bool {
    saturated_sign(c, x, -2.0 * x[0] / x[1]) != 0.0
}

/// The torque's sign when `|K sigma| >= tau_max` with that sign over the free flight of
/// `t` from `x` (sigma is linear along it: at both ends), else 0.
pub(crate) fn saturated_sign(c: &VscParams, x: [f64; 3], t: f64) -> f64 {
    let (s0, s1) = surface(c, x);
    let (u0, u1) = (c.k * s0, c.k * (s0 + s1 * t));
    if u0.abs() >= c.tau_max && u1.abs() >= c.tau_max && u0.signum() == u1.signum() {
        u0.signum()
    } else {
        0.0
    }
}

fn residual(j: &RattleJoint, c: &VscParams, x: [f64; 3], t_max: f64) -> Option<[f64; 3]> {
    half_map(j, c, x, t_max).map(|y| [y[0] + x[0], y[1] + x[1], y[2] + x[2]])
}

/// Jacobian of `f` at `x` by central differences, steps `rel * scale`.
fn jacobian<const N: usize>(
    f: &dyn Fn([f64; N]) -> Option<[f64; N]>,
    x: [f64; N],
    scale: [f64; N],
    rel: f64,
) -> Option<[[f64; N]; N]> {
    let mut jac = [[0.0; N]; N];
    for k in 0..N {
        let hk = rel * scale[k];
        let (mut xp, mut xm) = (x, x);
        xp[k] += hk;
        xm[k] -= hk;
        let (fp, fm) = (f(xp)?, f(xm)?);
        for r in 0..N {
            jac[r][k] = (fp[r] - fm[r]) / (2.0 * hk);
        }
    }
    Some(jac)
}

/// `a` as a nalgebra matrix.
fn matrix<const N: usize>(a: &[[f64; N]; N]) -> DMatrix<f64> {
    DMatrix::from_fn(N, N, |r, c| a[r][c])
}

/// The solution of `a x = b` (LU with partial pivoting), `None` when `a` is singular or
/// the solution not finite.
fn solve_n<const N: usize>(a: [[f64; N]; N], b: [f64; N]) -> Option<[f64; N]> {
    let x = matrix(&a).lu().solve(&DVector::from_column_slice(&b))?;
    x.iter()
        .all(|v| v.is_finite())
        .then(|| std::array::from_fn(|i| x[i]))
}

/// The eigenvalues `[re, im]` of a real matrix (nalgebra's Schur decomposition), by
/// decreasing modulus.
fn eigenvalues_n<const N: usize>(m: [[f64; N]; N]) -> [[f64; 2]; N] {
    let ev = matrix(&m).complex_eigenvalues();
    let mut out: [[f64; 2]; N] = std::array::from_fn(|i| [ev[i].re, ev[i].im]);
    out.sort_by(|x, y| y[0].hypot(y[1]).total_cmp(&x[0].hypot(x[1])));
    out
}

/// The multipliers of the half-period map at the orbit `x`: `(multipliers, error,
/// transverse maximum modulus, neutral defect)`. `m_fine`, `m_coarse`: the Jacobians of
/// `-P` by the two difference steps; `t_half`: the half period.
fn multipliers(
    m_fine: [[f64; 3]; 3],
    m_coarse: [[f64; 3]; 3],
    drift_neutral: bool,
    t_half: f64,
) -> ([[f64; 2]; 3], f64, f64, f64) {
    let (ef, ec) = (eigenvalues_n(m_fine), eigenvalues_n(m_coarse));
    if !drift_neutral {
        let err = ef
            .iter()
            .zip(&ec)
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
            .fold(0.0, f64::max);
        return (ef, err, ef[0][0].hypot(ef[0][1]), 0.0);
    }
    // The neutral family's invariant plane {e_q, w = (0, 1, 1)}: -P maps e_q to -e_q and
    // w to -w - t e_q exactly, so the third eigenvalue is trace + 2.
    let third = |m: &[[f64; 3]; 3]| m[0][0] + m[1][1] + m[2][2] + 2.0;
    let (l3, err) = (third(&m_fine), (third(&m_fine) - third(&m_coarse)).abs());
    let col = |m: &[[f64; 3]; 3], v: [f64; 3]| {
        [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
    };
    let me = col(&m_fine, [1.0, 0.0, 0.0]);
    let mw = col(&m_fine, [0.0, 1.0, 1.0]);
    let defect = [me[0] + 1.0, me[1], me[2]]
        .iter()
        .chain(&[(mw[0] + t_half) / t_half, mw[1] + 1.0, mw[2] + 1.0])
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut all = [[-1.0, 0.0], [-1.0, 0.0], [l3, 0.0]];
    all.sort_by(|x, y| y[0].abs().total_cmp(&x[0].abs()));
    (all, err, l3.abs(), defect)
}

/// The symmetric one-impact-per-half-period orbits of `joint` under `vsc`, with link
/// peaks in `[a_min, a_max]` and frequencies in `[w_min, w_max]`.
pub fn rattles(joint: &RattleJoint, vsc: &VscParams, a: (f64, f64), w: (f64, f64)) -> Vec<Rattle> {
    if joint.eps == 0.0 {
        return plastic_rattles(joint, vsc, a, w);
    }
    let t_max = 2.0 * std::f64::consts::PI / w.0;
    let f = |x: [f64; 3]| residual(joint, vsc, x, t_max);
    let grid = |lo: f64, hi: f64, n: usize| crate::map::logspace(lo, hi, n);
    let mut seeds: Vec<(f64, [f64; 3])> = Vec::new();
    for &peak in &grid(a.0, a.1, 14) {
        for &om in &grid(w.0, w.1, 18) {
            let v = 2.0 * peak * om / std::f64::consts::PI;
            for &u in &grid(1e-2 * v, 10.0 * v, 8) {
                let x = [-peak, v, v - u];
                if let Some(r) = f(x) {
                    let n = (r[0] / peak).hypot(r[1] / v).hypot(r[2] / v);
                    seeds.push((n, x));
                }
            }
        }
    }
    seeds.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out: Vec<Rattle> = Vec::new();
    for &(_, x0) in seeds.iter().take(12) {
        let Some(r) = newton(&f, &|x| saturated(vsc, x), x0) else {
            continue;
        };

        let peak = -r.state[0];
        let w_r = r.frequency;
        if !(peak >= a.0 && peak <= a.1 && w_r >= w.0 && w_r <= w.1) {
            continue;
        }
        if !out
            .iter()
            .any(|o| (o.frequency / w_r - 1.0).abs() < 1e-4 && (o.peak / peak - 1.0).abs() < 1e-4)
        {
            let band = r
                .drift_neutral
                .then(|| crate::rattle_band::free_band(joint, vsc, r.state, r.frequency))
                .flatten();
            out.push(r.with_band(band));
        }
    }
    out
}

/// The orbits at eps = 0: every impact is plastic, so just after it motor and link move
/// together (`v_m = v`) and the motor leaves the wall at once only when its torque pulls
/// it away (else a contact phase follows, not represented). The unknowns are `(q0, v)`;
/// the relative velocity the impact resets to 0 is a multiplier 0 exactly (the `eps^2`
/// of eps > 0), and the verdict is the 2 x 2 map's (with a torque saturated throughout
/// its two multipliers are the neutral pair, as for eps > 0, and the band decides).
fn plastic_rattles(
    joint: &RattleJoint,
    vsc: &VscParams,
    a: (f64, f64),
    w: (f64, f64),
) -> Vec<Rattle> {
    let t_max = 2.0 * std::f64::consts::PI / w.0;
    let f = |x: [f64; 2]| -> Option<[f64; 2]> {
        let y = half_map(joint, vsc, [x[0], x[1], x[1]], t_max)?;
        Some([y[0] + x[0], y[1] + x[1]])
    };
    let grid = |lo: f64, hi: f64, n: usize| crate::map::logspace(lo, hi, n);
    let mut out: Vec<Rattle> = Vec::new();
    let mut seeds: Vec<(f64, [f64; 2])> = Vec::new();
    for &peak in &grid(a.0, a.1, 14) {
        for &om in &grid(w.0, w.1, 18) {
            let v = 2.0 * peak * om / std::f64::consts::PI;
            let x = [-peak, v];
            if let Some(r) = f(x) {
                seeds.push(((r[0] / peak).hypot(r[1] / v), x));
            }
        }
    }
    seeds.sort_by(|x, y| x.0.total_cmp(&y.0));
    for &(_, x0) in seeds.iter().take(12) {
        let Some(x) = newton_2(&f, x0) else {
            continue;
        };
        let (peak, v) = (-x[0], x[1]);
        if !(peak > 0.0 && v > 0.0) {
            continue;
        }
        let frequency = std::f64::consts::PI * v / (2.0 * peak);
        if !(peak >= a.0 && peak <= a.1 && frequency >= w.0 && frequency <= w.1)
            || out.iter().any(|o| {
                (o.frequency / frequency - 1.0).abs() < 1e-4 && (o.peak / peak - 1.0).abs() < 1e-4
            })
        {
            continue;
        }
        let scale = [peak, v];
        let minus_p = |rel: f64| -> Option<[[f64; 2]; 2]> {
            let mut m = jacobian(&f, x, scale, rel)?.map(|r| r.map(|v| -v));
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += 1.0;
            }
            Some(m)
        };
        let (Some(mf), Some(mc)) = (minus_p(1e-6), minus_p(1e-5)) else {
            continue;
        };
        let state = [x[0], x[1], x[1]];
        let drift_neutral = saturated(vsc, state);
        let t_half = 2.0 * peak / v;
        let (ef, ec) = (eigenvalues_n(mf), eigenvalues_n(mc));
        let err = ef
            .iter()
            .zip(&ec)
            .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
            .fold(0.0, f64::max);
        let (mults, rho, defect) = if drift_neutral {
            // -P maps e_q to -e_q and (0, 1) (the common velocity) to -(0, 1) - t e_q.
            let defect = [
                mf[0][0] + 1.0,
                mf[1][0],
                (mf[0][1] + t_half) / t_half,
                mf[1][1] + 1.0,
            ]
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.abs()));
            ([[-1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]], 0.0, defect)
        } else {
            ([ef[0], ef[1], [0.0, 0.0]], ef[0][0].hypot(ef[0][1]), 0.0)
        };
        let Some(r) = Rattle::triangle(
            state,
            Stability {
                multipliers: mults,
                error: err,
                max: rho,
                defect,
                drift_neutral,
            },
        ) else {
            continue;
        };
        let band = drift_neutral
            .then(|| crate::rattle_band::free_band(joint, vsc, state, frequency))
            .flatten();
        out.push(r.with_band(band));
    }
    out
}

/// The damped Newton step from `x` along `-dx`: the first of `x - s dx`, `s = 1, 1/2,
/// ...` down to `floor`, where `f` is defined and `norm(f)` is below `size`.
pub(crate) fn damped<const N: usize>(
    f: &dyn Fn([f64; N]) -> Option<[f64; N]>,
    norm: &dyn Fn(&[f64; N]) -> f64,
    x: [f64; N],
    dx: [f64; N],
    size: f64,
    floor: f64,
) -> Option<[f64; N]> {
    let mut step = 1.0;
    while step >= floor {
        let xn = std::array::from_fn(|i| x[i] - step * dx[i]);
        if f(xn).is_some_and(|rn| norm(&rn) < size) {
            return Some(xn);
        }
        step *= 0.5;
    }
    None
}

/// Newton on `f(x) = 0` in two unknowns (central-difference Jacobian, halved steps),
/// to `1e-10` of the state's scale.
fn newton_2(f: &dyn Fn([f64; 2]) -> Option<[f64; 2]>, mut x: [f64; 2]) -> Option<[f64; 2]> {
    for _ in 0..40 {
        let scale = [x[0].abs(), x[1].abs()];
        let norm = |r: &[f64; 2]| (r[0] / scale[0]).hypot(r[1] / scale[1]);
        let r = f(x)?;
        let size = norm(&r);
        if size < 1e-10 {
            return Some(x);
        }
        let dx = solve_n(jacobian(f, x, scale, 1e-6)?, r)?;
        x = damped(f, &norm, x, dx, size, 1e-6)?;
    }
    None
}

fn newton(
    f: &dyn Fn([f64; 3]) -> Option<[f64; 3]>,
    saturated_throughout: &dyn Fn([f64; 3]) -> bool,
    mut x: [f64; 3],
) -> Option<Rattle> {
    for _ in 0..40 {
        let scale = [x[0].abs(), x[1].abs(), x[1].abs().max(x[2].abs())];
        let r = f(x)?;
        let size = (r[0] / scale[0])
            .hypot(r[1] / scale[1])
            .hypot(r[2] / scale[2]);
        if size < 1e-10 {
            // -P's Jacobian: I - D(residual), by two difference steps (their change is
            // the error estimate).
            let minus_p = |rel: f64| -> Option<[[f64; 3]; 3]> {
                let mut m = jacobian(f, x, scale, rel)?.map(|r| r.map(|v| -v));
                for (i, row) in m.iter_mut().enumerate() {
                    row[i] += 1.0;
                }
                Some(m)
            };
            let (m_fine, m_coarse) = (minus_p(1e-6)?, minus_p(1e-5)?);
            // A torque saturated over the whole half period (no switch of the surface)
            // leaves the flow invariant under a shift of both positions and under a
            // common velocity of motor and link (the relative motion, the impact and
            // the torque unchanged): -P has the exact eigenvalue -1 twice (a Jordan
            // pair); the orbit's stability transverse to that family is the third.
            let drift_neutral = saturated_throughout(x);
            let (peak, v) = (-x[0], x[1]);
            let t_half = 2.0 * peak / v;
            let (mults, err, rho, defect) = multipliers(m_fine, m_coarse, drift_neutral, t_half);
            return Rattle::triangle(
                x,
                Stability {
                    multipliers: mults,
                    error: err,
                    max: rho,
                    defect,
                    drift_neutral,
                },
            );
        }
        let jac = jacobian(f, x, scale, 1e-6)?;
        let dx = solve_n(jac, r)?;
        let norm = |r: &[f64; 3]| {
            (r[0] / scale[0])
                .hypot(r[1] / scale[1])
                .hypot(r[2] / scale[2])
        };
        x = damped(f, &norm, x, dx, size, 1e-6)?;
    }
    None
}

/// The search box of the study and of the example: link peaks from 0.01 h to 5 h,
/// frequencies from 1 to 400 rad/s.
pub fn rattles_in_play(joint: &RattleJoint, vsc: &VscParams) -> Vec<Rattle> {
    rattles(joint, vsc, (1e-2 * joint.h, 5.0 * joint.h), (1.0, 400.0))
}

/// The orbits of a joint whose link inertia depends on the frequency (the coupled arm's
/// link seen through the coupling, `seen(w)`): the orbits with `joint.jl`, then, one
/// fixed-point pass, with the inertia seen at the first orbit's frequency (at
/// `w_default` when there is none). Returns the inertia used and the orbits.
pub fn rattles_seen(
    joint: &RattleJoint,
    vsc: &VscParams,
    seen: &dyn Fn(f64) -> f64,
    w_default: f64,
) -> (f64, Vec<Rattle>) {
    let first = rattles_in_play(joint, vsc);
    let w = first.first().map_or(w_default, |r| r.frequency);
    let j = RattleJoint {
        jl: seen(w),
        ..*joint
    };
    (j.jl, rattles_in_play(&j, vsc))
}

/// The joint under test on the coupled arm (linearized at rest at the references 0, the
/// velocity terms dropped): its link coupled to the other joint, rigid, under a FOM-VSC
/// (the study's other loop). Between impacts the links obey
/// `M [q_t'', q_o''] = [0, tau_o]`, `M = [[m_tt, m_to], [m_to, m_oo]]` (`m_oo` with the
/// other joint's motor), so the link accelerates as the other loop answers the impacts'
/// reaction; an impact's impulse acts on the motor and on the link coordinate (docs/model.md
/// sec. 2), so on both links through `M^-1`.
#[derive(Clone, Debug)]
pub struct RattleArm {
    pub jm: f64,
    pub h: f64,
    pub eps: f64,
    pub m_tt: f64,
    pub m_to: f64,
    pub m_oo: f64,
    /// The other joint's controller (first order).
    pub other: VscParams,
}

impl RattleArm {
    /// The arm `p` at rest at `q = 0` (docs/model.md sec. 1, `C2 = 1`), joint `joint` (0 or 1)
    /// under test, the other joint rigid (its motor and gear on its diagonal) under
    /// `other`.
    pub fn from_robot(p: &RobotParams, joint: usize, eps: f64, other: VscParams) -> Self {
        let coupled = RobotParams {
            decoupled: false,
            ..p.clone()
        };
        let (l, _) = crate::coupled::link_matrices(&coupled, [0.0; 2]);
        let o = 1 - joint;
        RattleArm {
            jm: crate::plant::motor_inertia(p, joint),
            h: p.joints[joint].h,
            eps,
            m_tt: l[joint][joint],
            m_to: l[0][1],
            m_oo: l[o][o] + crate::plant::motor_inertia(p, o),
            other,
        }
    }

    /// The link inertia an impact sees, `1 / (M^-1)_tt`.
    pub fn impact_inertia(&self) -> f64 {
        1.0 / self.minv().0
    }

    /// `M^-1`'s `(tt, to, oo)` entries.
    pub(crate) fn minv(&self) -> (f64, f64, f64) {
        let det = self.m_tt * self.m_oo - self.m_to * self.m_to;
        (self.m_oo / det, -self.m_to / det, self.m_tt / det)
    }

    /// `d/dt [q_t, v_t, q_m, v_m, q_o, w_o]` and the torque of the joint under test.
    pub(crate) fn rhs(&self, c: &VscParams, s: [f64; 6]) -> ([f64; 6], f64) {
        let [_, vt, _, vm, qo, wo] = s;
        let (_, i_to, i_oo) = self.minv();
        let o = &self.other;
        let tau_o = (o.k * -(wo + o.c * qo)).clamp(-o.tau_max, o.tau_max);
        let at = i_to * tau_o;
        let tau = self.torque_demand(c, s).clamp(-c.tau_max, c.tau_max);
        ([vt, at, vm, tau / self.jm, wo, i_oo * tau_o], tau)
    }

    /// The joint's unsaturated torque demand `K sigma` at `s` (as [`Self::rhs`]).
    pub(crate) fn torque_demand(&self, c: &VscParams, s: [f64; 6]) -> f64 {
        let [qt, vt, _, _, qo, wo] = s;
        let (_, i_to, _) = self.minv();
        let o = &self.other;
        let tau_o = (o.k * -(wo + o.c * qo)).clamp(-o.tau_max, o.tau_max);
        let at = i_to * tau_o;
        let sigma = match c.order {
            SurfaceOrder::First => -(vt + c.c * qt),
            SurfaceOrder::Second => {
                -(at + 2.0 * c.xi * c.omega_n * vt + c.omega_n * c.omega_n * qt)
            }
        };
        c.k * sigma
    }

    pub(crate) fn rk4(&self, c: &VscParams, s: [f64; 6], dt: f64) -> [f64; 6] {
        let add = |a: [f64; 6], k: [f64; 6], f: f64| [0, 1, 2, 3, 4, 5].map(|i| a[i] + f * k[i]);
        let k1 = self.rhs(c, s).0;
        let k2 = self.rhs(c, add(s, k1, 0.5 * dt)).0;
        let k3 = self.rhs(c, add(s, k2, 0.5 * dt)).0;
        let k4 = self.rhs(c, add(s, k3, dt)).0;
        [0, 1, 2, 3, 4, 5].map(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// The half map from just after an impact on the `+h/2` wall, `x = (q_t, v_t, v_m,
    /// q_o, w_o)`, to just after the next, on the `-h/2` wall, by RK4 steps of `dt`
    /// (the crossing step shortened to the crossing): the state, the flight time, and
    /// whether the torque stayed saturated with one sign.
    pub(crate) fn half_map(
        &self,
        c: &VscParams,
        x: [f64; 5],
        dt: f64,
        t_max: f64,
    ) -> Option<([f64; 5], f64, bool)> {
        let [qt, vt, vm, qo, wo] = x;
        if vm - vt >= 0.0 {
            return None;
        }
        let mut st = [qt, vt, qt + 0.5 * self.h, vm, qo, wo];
        let tau0 = self.rhs(c, st).1;
        let mut sat = tau0.abs() >= c.tau_max;
        let gap = |s: &[f64; 6]| s[2] - s[0];
        let mut t = 0.0;
        while t < t_max {
            let next = self.rk4(c, st, dt);
            if gap(&next) >= 0.5 * self.h {
                return None;
            }
            if gap(&next) <= -0.5 * self.h {
                let (mut lo, mut hi) = (0.0, dt);
                for _ in 0..60 {
                    let m = 0.5 * (lo + hi);
                    if gap(&self.rk4(c, st, m)) <= -0.5 * self.h {
                        hi = m;
                    } else {
                        lo = m;
                    }
                }
                let [qt, vt, _, vm, qo, wo] = self.rk4(c, st, hi);
                let (i_tt, i_to, _) = self.minv();
                let u = vm - vt;
                let p = (1.0 + self.eps) * u / (1.0 / self.jm + i_tt);
                return Some((
                    [qt, vt + i_tt * p, vm - p / self.jm, qo, wo + i_to * p],
                    t + hi,
                    sat,
                ));
            }
            st = next;
            t += dt;
            let tau = self.rhs(c, st).1;
            sat &= tau.abs() >= c.tau_max && tau.signum() == tau0.signum();
        }
        None
    }
}

/// The symmetric one-impact-per-half-period orbit of the joint under test on the
/// coupled arm ([`RattleArm`]), by Newton on `P(x) = -x` in the five unknowns, seeded
/// from `seed` (the free link's orbit: its `(q0, v, v_m)`, the other joint at rest).
/// The flow by RK4 at `dt`; the multipliers as for the free link (two difference steps;
/// with a torque saturated throughout, the mean position and the common velocity of the
/// joint's motor and link are still neutral, the other joint's loop sees neither, and
/// the stability is that of the quotient map, the largest of its three multipliers).
/// `Rattle::multipliers` holds the three of largest modulus; `state` the joint's
/// `(q0, v, v_m)`, `other_state` the other joint's `(q_o, w_o)`.
pub fn coupled_rattle(arm: &RattleArm, vsc: &VscParams, seed: &Rattle, dt: f64) -> Option<Rattle> {
    coupled_rattles(arm, vsc, std::slice::from_ref(seed), dt)
        .into_iter()
        .next()
}

/// The distinct coupled-arm orbits ([`coupled_rattle`]) Newton reaches from `seeds` (free
/// link orbits; a seed whose frequency is within 2 % of an earlier one's is skipped),
/// with their bands.
pub fn coupled_rattles(arm: &RattleArm, vsc: &VscParams, seeds: &[Rattle], dt: f64) -> Vec<Rattle> {
    let mut tried: Vec<f64> = Vec::new();
    let mut out: Vec<Rattle> = Vec::new();
    for seed in seeds {
        if tried
            .iter()
            .any(|w| (seed.frequency / w - 1.0).abs() < 0.02)
        {
            continue;
        }
        tried.push(seed.frequency);
        let Some(r) = coupled_orbit(arm, vsc, seed, dt) else {
            continue;
        };
        if !out.iter().any(|o| {
            (o.frequency / r.frequency - 1.0).abs() < 1e-4 && (o.peak / r.peak - 1.0).abs() < 1e-4
        }) {
            out.push(r);
        }
    }
    out.into_iter()
        .map(|r| {
            let band = match (r.drift_neutral, r.other_state) {
                (true, Some([qo, wo])) => {
                    let [q, v, vm] = r.state;
                    crate::rattle_band::coupled_band(arm, vsc, [q, v, vm, qo, wo], r.frequency, dt)
                }
                _ => None,
            };
            r.with_band(band)
        })
        .collect()
}

/// [`coupled_rattle`]'s orbit from `seed`, without its band.
fn coupled_orbit(arm: &RattleArm, vsc: &VscParams, seed: &Rattle, dt: f64) -> Option<Rattle> {
    let t_max = 3.0 * std::f64::consts::PI / seed.frequency;
    let f = |x: [f64; 5]| -> Option<[f64; 5]> {
        arm.half_map(vsc, x, dt, t_max)
            .map(|(y, _, _)| [0, 1, 2, 3, 4].map(|i| y[i] + x[i]))
    };
    let [q0, v0, vm0] = seed.state;
    let mut x = [q0, v0, vm0, 0.0, 0.0];
    let scale = [
        q0.abs(),
        v0.abs(),
        v0.abs().max(vm0.abs()),
        q0.abs(),
        v0.abs(),
    ];
    let norm = |r: &[f64; 5]| {
        (0..5)
            .map(|i| (r[i] / scale[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let jac = |x: [f64; 5], rel: f64| jacobian(&f, x, scale, rel);
    for _ in 0..40 {
        let r = f(x)?;
        let size = norm(&r);
        if size < 1e-10 {
            break;
        }
        let dx = solve_n(jac(x, 1e-6)?, r)?;
        x = damped(&f, &norm, x, dx, size, 1e-6)?;
    }
    if norm(&f(x)?) >= 1e-8 {
        return None;
    }
    let (_, t_half, drift_neutral) = arm.half_map(vsc, x, dt, t_max)?;
    // -P's Jacobian: I - D(residual).
    let minus_p = |rel: f64| -> Option<[[f64; 5]; 5]> {
        let mut m = jac(x, rel)?.map(|r| r.map(|v| -v));
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += 1.0;
        }
        Some(m)
    };
    let (mf, mc) = (minus_p(1e-6)?, minus_p(1e-5)?);
    let (mults, err, rho, defect) = if drift_neutral {
        // The quotient by {e_q, w = (0, 1, 1, 0, 0)}: in the basis (e_q, w, e_v, e_qo,
        // e_wo) the coordinates of y are (y0, y2, y1 - y2, y3, y4).
        let quotient = |m: &[[f64; 5]; 5]| {
            let mut q = [[0.0; 3]; 3];
            for (jc, col) in [1usize, 3, 4].iter().enumerate() {
                let y: [f64; 5] = [0, 1, 2, 3, 4].map(|r| m[r][*col]);
                q[0][jc] = y[1] - y[2];
                q[1][jc] = y[3];
                q[2][jc] = y[4];
            }
            q
        };
        let (ef, ec) = (eigenvalues_n(quotient(&mf)), eigenvalues_n(quotient(&mc)));
        let err = ef
            .iter()
            .zip(&ec)
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
            .fold(0.0, f64::max);
        let col =
            |v: [f64; 5]| [0, 1, 2, 3, 4].map(|r| (0..5).map(|k| mf[r][k] * v[k]).sum::<f64>());
        let me = col([1.0, 0.0, 0.0, 0.0, 0.0]);
        let mw = col([0.0, 1.0, 1.0, 0.0, 0.0]);
        let want_e = [-1.0, 0.0, 0.0, 0.0, 0.0];
        let want_w = [-t_half, -1.0, -1.0, 0.0, 0.0];
        let defect = (0..5)
            .map(|i| {
                (me[i] - want_e[i])
                    .abs()
                    .max((mw[i] - want_w[i]).abs() / if i == 0 { t_half } else { 1.0 })
            })
            .fold(0.0, f64::max);
        let rho = ef[0][0].hypot(ef[0][1]);
        let mut m3 = [[-1.0, 0.0], [-1.0, 0.0], ef[0]];
        m3.sort_by(|a, b| b[0].hypot(b[1]).total_cmp(&a[0].hypot(a[1])));
        (m3, err, rho, defect)
    } else {
        let radius = |m: [[f64; 5]; 5]| {
            let e = eigenvalues_n(m)[0];
            e[0].hypot(e[1])
        };
        let (rf, rc) = (radius(mf), radius(mc));
        (
            [[rf, 0.0], [f64::NAN, 0.0], [f64::NAN, 0.0]],
            (rf - rc).abs(),
            rf,
            0.0,
        )
    };
    let verdict = RattleVerdict::of(rho, err, drift_neutral);
    let peak = -x[0];
    let frequency = std::f64::consts::PI / t_half;
    // The link's motion is no longer a triangle wave: its fundamental over the period
    // (the half period's flight sampled, the second half by the symmetry).
    let amplitude = {
        let n = 400;
        let h = t_half / n as f64;
        let mut st = [x[0], x[1], x[0] + 0.5 * arm.h, x[2], x[3], x[4]];
        let (mut a, mut b) = (0.0, 0.0);
        for k in 0..n {
            let t = (k as f64 + 0.5) * h;
            let mid = arm.rk4(vsc, st, 0.5 * h);
            // the second half period is -q(t - T/2): the same contribution to the
            // odd harmonics
            a += 2.0 * mid[0] * (frequency * t).cos() * h;
            b += 2.0 * mid[0] * (frequency * t).sin() * h;
            st = arm.rk4(vsc, st, h);
        }
        let period = 2.0 * t_half;
        2.0 / period * a.hypot(b)
    };
    (peak > 0.0 && x[1] > 0.0).then_some(Rattle {
        amplitude,
        peak,
        frequency,
        impacts_per_second: frequency / std::f64::consts::PI,
        stable: verdict == RattleVerdict::Stable,
        verdict,
        max_multiplier: rho,
        multipliers: mults,
        multiplier_error: err,
        drift_neutral,
        neutral_defect: defect,
        state: [x[0], x[1], x[2]],
        other_state: Some([x[3], x[4]]),
        band: None,
    })
}

/// The SOM-VSC at the Fig. 5 gains (tests).
#[cfg(test)]
pub(crate) fn som() -> VscParams {
    VscParams {
        order: SurfaceOrder::Second,
        ..VscParams::default()
    }
}

/// A direct simulation of the free-link rattle system, independent of the exact flow
/// (tests): the joint and controller stepped by semi-implicit Euler at 1 us, the impact
/// law applied at the step the gap is crossed, from `(q0, v, v_m)` just after a `+h/2`
/// impact over `t`: the final `(q, v, q_m, v_m)` and the link's mean over the last
/// `window`.
#[cfg(test)]
pub(crate) fn stepped_joint(
    j: &RattleJoint,
    c: &VscParams,
    x: [f64; 3],
    t: f64,
    window: f64,
) -> ([f64; 4], f64) {
    let [q0, v0, vm0] = x;
    let (mut q, mut v, mut qm, mut vm) = (q0, v0, q0 + 0.5 * j.h, vm0);
    let dt = 1e-6;
    let n = (t / dt).round() as usize;
    let n_win = ((window / dt).round() as usize).min(n);
    let mut mean = 0.0;
    for k in 0..n {
        let (s0, _) = surface(c, [q, v, vm]);
        let tau = (c.k * s0).clamp(-c.tau_max, c.tau_max);
        vm += tau / j.jm * dt;
        qm += vm * dt;
        q += v * dt;
        let d = qm - q;
        if d.abs() >= 0.5 * j.h && (vm - v) * d > 0.0 {
            let (p, rel) = (j.jm * vm + j.jl * v, vm - v);
            vm = (p - j.jl * j.eps * rel) / (j.jm + j.jl);
            v = vm + j.eps * rel;
        }
        if k >= n - n_win {
            mean += q / n_win as f64;
        }
    }
    ([q, v, qm, vm], mean)
}

/// A direct simulation of the coupled-arm rattle system, independent of the orbit
/// solvers (tests): semi-implicit Euler at 1 us on the link, motor and other joint, the
/// impact applied at the step where the gap is crossed; from the state just after an
/// impact on the `+h/2` wall (`state` = link position, link velocity, motor velocity;
/// `other` = the other joint's position and velocity) for `duration`. Returns the link
/// position and velocity and the other joint's velocity at the end.
#[cfg(test)]
pub(crate) fn stepped_arm(
    arm: &RattleArm,
    c: &VscParams,
    state: [f64; 3],
    other: [f64; 2],
    duration: f64,
) -> (f64, f64, f64) {
    let (i_tt, i_to, i_oo) = arm.minv();
    let [q0, v0, vm0] = state;
    let [qo0, wo0] = other;
    let (mut qt, mut vt, mut qm, mut vm, mut qo, mut wo) =
        (q0, v0, q0 + 0.5 * arm.h, vm0, qo0, wo0);
    let dt = 1e-6;
    let n = (duration / dt).round() as usize;
    for _ in 0..n {
        let o = &arm.other;
        let tau_o = (o.k * -(wo + o.c * qo)).clamp(-o.tau_max, o.tau_max);
        let at = i_to * tau_o;
        let sigma = -(at + 2.0 * c.xi * c.omega_n * vt + c.omega_n * c.omega_n * qt);
        let tau = (c.k * sigma).clamp(-c.tau_max, c.tau_max);
        vm += tau / arm.jm * dt;
        vt += at * dt;
        wo += i_oo * tau_o * dt;
        qm += vm * dt;
        qt += vt * dt;
        qo += wo * dt;
        let d = qm - qt;
        if d.abs() >= 0.5 * arm.h && (vm - vt) * d > 0.0 {
            let p = (1.0 + arm.eps) * (vm - vt) / (1.0 / arm.jm + i_tt);
            vm -= p / arm.jm;
            vt += i_tt * p;
            wo += i_to * p;
        }
    }
    (qt, vt, wo)
}

/// Asserts that the orbit through `state`, `other` (as [`stepped_arm`] takes them) of
/// frequency `frequency` returns to itself in the stepped arm: 0.1 ms after the period's
/// closing impact, nearly the state after it (velocities within 0.5 % of the link's, the
/// link within 0.5 % of `peak`).
#[cfg(test)]
pub(crate) fn assert_returns_in_stepped_arm(
    arm: &RattleArm,
    c: &VscParams,
    state: [f64; 3],
    other: [f64; 2],
    frequency: f64,
    peak: f64,
) {
    let ([q0, v0, _], [_, wo0]) = (state, other);
    let period = 2.0 * std::f64::consts::PI / frequency;
    let (qt, vt, wo) = stepped_arm(arm, c, state, other, period + 1e-4);
    let scale = v0.abs();
    assert!((vt - v0).abs() < 5e-3 * scale, "link velocity {vt} vs {v0}");
    assert!((wo - wo0).abs() < 5e-3 * scale, "other joint {wo} vs {wo0}");
    assert!(
        (qt - (q0 + v0 * 1e-4)).abs() < 5e-3 * peak,
        "link {qt} vs {q0}"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stepped joint from the orbit, one period and 0.1 ms later, against the exact
    /// flow 0.1 ms after the impact: the link at v0, the motor under the torque sat(K
    /// sigma) of that state, nearly constant over 0.1 ms.
    fn assert_returns_after_a_period(j: &RattleJoint, c: &VscParams, r: &Rattle) {
        let end = step_period(j, c, r);
        let [q0, v0, vm0] = r.state;
        let (s0, _) = surface(c, r.state);
        let tau = (c.k * s0).clamp(-c.tau_max, c.tau_max);
        let want = [q0 + v0 * 1e-4, v0, 0.0, vm0 + tau / j.jm * 1e-4];
        for (k, scale) in [(0, r.peak), (1, v0.abs()), (3, v0.abs())] {
            assert!(
                (end[k] - want[k]).abs() < 2e-3 * scale,
                "{k}: {end:?} vs {want:?}"
            );
        }
    }

    /// One period and 0.1 ms (past the impact that closes it) of the stepped joint.
    fn step_period(j: &RattleJoint, c: &VscParams, r: &Rattle) -> [f64; 4] {
        let period = 2.0 * std::f64::consts::PI / r.frequency;
        stepped_joint(j, c, r.state, period + 1e-4, 0.0).0
    }

    #[test]
    fn fom_rattle_is_a_periodic_orbit_of_the_stepped_joint() {
        let j = RattleJoint {
            jm: 5.0,
            jl: 4.0,
            h: 0.018,
            eps: 0.8,
        };
        let c = VscParams::default();
        let found = rattles(&j, &c, (1e-2 * j.h, 5.0 * j.h), (1.0, 400.0));
        let r = found.iter().find(|r| r.stable).expect("a stable rattle");
        assert!(!r.drift_neutral);
        assert_returns_after_a_period(&j, &c, r);
    }

    #[test]
    fn saturated_som_rattle_is_drift_neutral() {
        let j = RattleJoint {
            jm: 5.0,
            jl: 4.0,
            h: 0.018,
            eps: 0.8,
        };
        let c = VscParams {
            order: SurfaceOrder::Second,
            ..VscParams::default()
        };
        let found = rattles(&j, &c, (1e-2 * j.h, 5.0 * j.h), (1.0, 400.0));
        assert!(!found.is_empty());
        assert!(found.iter().all(|r| r.drift_neutral));
    }

    /// The saturated SOM rattle by hand: under a constant torque `T = tau_max` the gap
    /// `u t + T t^2 / (2 J_M) = -h` closes in `t`, the impact reverses `u + T t / J_M`
    /// by `eps`, and the symmetric orbit (`P = -P(0) - T t / 2` of the momentum, `u' =
    /// -u`) has `t^2 = 2 h J_M (1 - eps) / (T (1 + eps))`, whatever the link inertia;
    /// the impacts are where the centre of mass is at 0, so the link's peak is `h J_M /
    /// (2 (J_M + J_L))`. Transverse to the neutral family (the relative velocity
    /// `u`), `du'/du = -eps u / u_impact = -eps^2`: `-P`'s third multiplier is `eps^2`.
    /// At eps = 0 (plastic impacts, the torque pulling the motor off the wall at once)
    /// the same forms hold, the third multiplier 0.
    #[test]
    fn saturated_som_rattle_matches_the_closed_form() {
        for (jl, eps) in [
            (4.0, 0.8),
            (4.0, 0.5),
            (10.75, 0.95),
            (0.854, 0.8),
            (4.0, 0.0),
        ] {
            let j = RattleJoint {
                jm: 5.0,
                jl,
                h: 0.018,
                eps,
            };
            let c = som();
            let found = rattles_in_play(&j, &c);
            let r = found.first().expect("a SOM rattle");
            let t = (2.0 * j.h * j.jm * (1.0 - eps) / (c.tau_max * (1.0 + eps))).sqrt();
            let w = std::f64::consts::PI / t;
            assert!(
                (r.frequency / w - 1.0).abs() < 1e-6,
                "{} vs {w}",
                r.frequency
            );
            let peak = j.h * j.jm / (2.0 * (j.jm + j.jl));
            assert!((r.peak / peak - 1.0).abs() < 1e-6, "{} vs {peak}", r.peak);
            assert!(r.drift_neutral);
            // Its band holds it (rattle_band's tests check the band itself).
            assert_eq!(r.verdict, RattleVerdict::StableBand);
            assert!(r.stable && r.band.is_some_and(|b| b.bounded));
            // The multiplier, its error estimate, and the neutral structure of the
            // finite-difference Jacobian.
            assert!(r.multiplier_error < 1e-5, "{}", r.multiplier_error);
            assert!(
                (r.max_multiplier - eps * eps).abs() < 1e-5,
                "{} vs eps^2 {}",
                r.max_multiplier,
                eps * eps
            );
            assert!(r.neutral_defect < 1e-5, "{}", r.neutral_defect);
        }
    }

    /// The plastic (eps = 0) SOM orbit, found in two unknowns, is an orbit of the stepped
    /// joint (its own impact law, eps = 0): one period and 0.1 ms after the impact, the
    /// state just after it advanced by 0.1 ms.
    #[test]
    fn plastic_som_rattle_is_a_periodic_orbit_of_the_stepped_joint() {
        let j = RattleJoint {
            jm: 5.0,
            jl: 4.0,
            h: 0.018,
            eps: 0.0,
        };
        let c = som();
        let r = *rattles_in_play(&j, &c)
            .first()
            .expect("a plastic SOM rattle");
        assert_eq!(
            r.state[1], r.state[2],
            "motor and link together after a plastic impact"
        );
        let (s0, _) = surface(&c, r.state);
        assert!(c.k * s0 < 0.0, "the torque pulls the motor off the wall");
        assert_returns_after_a_period(&j, &c, &r);
    }

    /// The common velocity of motor and link is neutral in a direct simulation (the
    /// stepped joint, independent of the exact flow): a kick of the motor's velocity
    /// leaves the link's mean velocity at the kick's share of the momentum, period after
    /// period (the mean drifts, nothing restores it), while the cycle's shape returns.
    #[test]
    fn som_rattle_common_velocity_is_neutral_in_the_stepped_joint() {
        let j = RattleJoint {
            jm: 5.0,
            jl: 4.0,
            h: 0.018,
            eps: 0.8,
        };
        let c = som();
        let r = *rattles_in_play(&j, &c).first().expect("a SOM rattle");
        let dv = 2e-3 * r.state[1];
        let kicked = Rattle {
            state: [r.state[0], r.state[1], r.state[2] + dv],
            ..r
        };
        let period = 2.0 * std::f64::consts::PI / r.frequency;
        // Over the k-th period, less the stepped orbit's own drift.
        let mean_v = |k: f64| {
            let drift = |r: &Rattle| {
                step_for(&j, &c, r, k * period).0 - step_for(&j, &c, r, (k - 1.0) * period).0
            };
            (drift(&kicked) - drift(&r)) / period
        };
        let (v10, v20) = (mean_v(10.0), mean_v(20.0));
        // The kick's momentum share, less what the decaying transient of the relative
        // velocity moves (the flight times, so the torque's impulses, change with it).
        let share = j.jm * dv / (j.jm + j.jl);
        assert!(
            v20 > 0.5 * share && v20 < 1.5 * share,
            "mean link velocity {v20} vs the momentum share {share}"
        );
        assert!(
            (v20 / v10 - 1.0).abs() < 0.02,
            "{v10} then {v20}: not neutral"
        );
        // The FOM orbit is asymptotically stable: the same kick dies out.
        let f = VscParams::default();
        let rf = *rattles_in_play(&j, &f)
            .iter()
            .find(|r| r.stable)
            .expect("a stable FOM rattle");
        assert!(!rf.drift_neutral && rf.verdict == RattleVerdict::Stable);
        let kicked = Rattle {
            state: [rf.state[0], rf.state[1], rf.state[2] + 2e-3 * rf.state[1]],
            ..rf
        };
        let pf = 2.0 * std::f64::consts::PI / rf.frequency;
        let (q, _) = step_for(&j, &f, &kicked, 30.0 * pf);
        let (q29, _) = step_for(&j, &f, &kicked, 29.0 * pf);
        assert!(
            ((q - q29) / pf).abs() < 0.05 * j.jm * 2e-3 * rf.state[1] / (j.jm + j.jl),
            "FOM mean velocity {}",
            (q - q29) / pf
        );
    }

    /// The stepped joint from `r.state` over `t`: `(q, v)`.
    fn step_for(j: &RattleJoint, c: &VscParams, r: &Rattle, t: f64) -> (f64, f64) {
        let ([q, v, _, _], _) = stepped_joint(j, c, r.state, t, 0.0);
        (q, v)
    }

    /// The coupled-arm orbit (RK4 flow, numerical fundamental) without coupling is the
    /// free link's (exact piecewise-polynomial flow, triangle wave): two implementations
    /// of the same orbit, its multipliers included.
    #[test]
    fn uncoupled_arm_rattle_is_the_free_link_rattle() {
        for c in [VscParams::default(), som()] {
            let j = RattleJoint {
                jm: 5.0,
                jl: 4.0,
                h: 0.018,
                eps: 0.8,
            };
            let arm = RattleArm {
                jm: j.jm,
                h: j.h,
                eps: j.eps,
                m_tt: j.jl,
                m_to: 0.0,
                m_oo: 15.75,
                other: VscParams::default(),
            };
            let free = rattles_in_play(&j, &c);
            let r = free
                .iter()
                .find(|r| r.verdict.attracting())
                .expect("an orbit");
            let a = coupled_rattle(&arm, &c, r, 1e-5).expect("the coupled-arm orbit");
            assert!(
                (a.frequency / r.frequency - 1.0).abs() < 1e-6,
                "{a:?} vs {r:?}"
            );
            assert!((a.peak / r.peak - 1.0).abs() < 1e-6, "{a:?} vs {r:?}");
            assert!(
                (a.amplitude / r.amplitude - 1.0).abs() < 1e-4,
                "{a:?} vs {r:?}"
            );
            assert_eq!(a.verdict, r.verdict);
            assert_eq!(a.drift_neutral, r.drift_neutral);
            // The other joint stays at rest; its multipliers join the free link's: its
            // linear loop `m_oo q'' = -K (q' + c q)`, underdamped, decays by
            // `exp(-K t / (2 m_oo))` over the half period `t`.
            let [qo, wo] = a.other_state.unwrap();
            assert!(qo.abs() < 1e-9 && wo.abs() < 1e-9, "{qo} {wo}");
            let o = &arm.other;
            assert!(o.k * o.k < 4.0 * arm.m_oo * o.k * o.c);
            let t_half = std::f64::consts::PI / r.frequency;
            let other = (-o.k * t_half / (2.0 * arm.m_oo)).exp();
            let want = r.max_multiplier.max(other);
            assert!(
                (a.max_multiplier - want).abs() < 1e-4,
                "{} vs {want} (free link {}, other joint {other})",
                a.max_multiplier,
                r.max_multiplier
            );
        }
    }

    /// The coupled-arm orbit is a periodic orbit of the same arm stepped directly
    /// (semi-implicit Euler at 1 us, the impact applied at the step the gap is crossed).
    #[test]
    fn coupled_arm_rattle_is_a_periodic_orbit_of_the_stepped_arm() {
        let arm = RattleArm::from_robot(&RobotParams::default(), 1, 0.8, VscParams::default());
        let c = som();
        let j = RattleJoint {
            jm: arm.jm,
            jl: arm.impact_inertia(),
            h: arm.h,
            eps: arm.eps,
        };
        let seed = *rattles_in_play(&j, &c).first().expect("a free-link orbit");
        let r = coupled_rattle(&arm, &c, &seed, 1e-5).expect("the coupled-arm orbit");
        // It differs from the free link's: the link accelerates between impacts.
        assert!(
            r.frequency < 0.95 * seed.frequency,
            "{} vs {}",
            r.frequency,
            seed.frequency
        );
        assert_returns_in_stepped_arm(
            &arm,
            &c,
            r.state,
            r.other_state.unwrap(),
            r.frequency,
            r.peak,
        );
    }
}
