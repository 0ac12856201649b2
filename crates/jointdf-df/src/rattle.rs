//! Periodic-impact solutions ("rattles") of a backlash joint under a VSC (issue 17): the
//! small cycles inside the play that no sinusoidal-torque DF represents (under a sinusoid
//! the link either rests or moves by at least 0.3-0.45 h, README "Findings").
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
//! Impacts: momentum conserved, relative velocity reversed by `eps` (MODEL.md eq. 4).
//!
//! The orbit sought is the symmetric one with one impact per half period: just after an
//! impact on the `+h/2` wall the state is `x = (q0, v, v_m)` (`q_m = q0 + h/2`); the
//! flow to the next impact, which must be on the `-h/2` wall, followed by that impact,
//! gives `P(x)`, and the orbit is `P(x) = -x` (Newton, finite-difference Jacobian,
//! seeded from a grid). Its link motion is a triangle wave of peak `A = |q0|`, so the
//! fundamental amplitude is `8 A / pi^2`; it is stable when the spectral radius of
//! `D(-P)` is below 1 (the full period's multipliers are its eigenvalues squared).
//!
//! Not represented: orbits with a contact phase (the sides moving together, as eps -> 0
//! makes every impact), with several impacts per half period, or asymmetric ones.

use jointdf_physics::controllers::{SurfaceOrder, VscParams};
use serde::Serialize;

/// The joint: motor inertia `jm`, link inertia `jl`, total play `h`, restitution `eps`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RattleJoint {
    pub jm: f64,
    pub jl: f64,
    pub h: f64,
    pub eps: f64,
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
    pub stable: bool,
    /// Spectral radius of the half-period map's Jacobian (< 1: stable), without the
    /// neutral drift mode when `drift_neutral`.
    pub max_multiplier: f64,
    /// The torque stays saturated over the half period: the mean position is neutral
    /// (a multiplier exactly 1, a drift nothing restores).
    pub drift_neutral: bool,
    /// `(q0, v, v_m)` just after the impact on the `+h/2` wall.
    pub state: [f64; 3],
}

/// Motor position and velocity after `t` from `(qm, vm)` under `tau(s) = sat(u0 + u1 s)`.
fn motor(j: &RattleJoint, tm: f64, u: (f64, f64), qm: f64, vm: f64, t: f64) -> (f64, f64) {
    let (u0, u1) = u;
    let mut cuts = vec![0.0, t];
    if u1 != 0.0 {
        for lvl in [-tm, tm] {
            let s = (lvl - u0) / u1;
            if s > 0.0 && s < t {
                cuts.push(s);
            }
        }
    }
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

/// The half map `P`: `None` when the next impact is on the same wall, the sides do not
/// separate (a contact phase), or no impact comes within `t_max`.
fn half_map(j: &RattleJoint, c: &VscParams, x: [f64; 3], t_max: f64) -> Option<[f64; 3]> {
    let [q0, v, vm0] = x;
    if vm0 - v >= 0.0 {
        return None;
    }
    let (s0, s1) = surface(c, x);
    let u = (c.k * s0, c.k * s1);
    let qm0 = q0 + 0.5 * j.h;
    let gap = |t: f64| motor(j, c.tau_max, u, qm0, vm0, t).0 - (q0 + v * t);
    let dt = (t_max / 4000.0).min(2e-4);
    let mut t = 0.0;
    while t < t_max {
        let t1 = t + dt;
        let d1 = gap(t1);
        if d1 >= 0.5 * j.h {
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
fn surface(c: &VscParams, x: [f64; 3]) -> (f64, f64) {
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
    let (s0, s1) = surface(c, x);
    let t_half = -2.0 * x[0] / x[1];
    let (u0, u1) = (c.k * s0, c.k * (s0 + s1 * t_half));
    u0.abs() >= c.tau_max && u1.abs() >= c.tau_max && u0.signum() == u1.signum()
}

fn residual(j: &RattleJoint, c: &VscParams, x: [f64; 3], t_max: f64) -> Option<[f64; 3]> {
    half_map(j, c, x, t_max).map(|y| [y[0] + x[0], y[1] + x[1], y[2] + x[2]])
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(m) / d;
    }
    Some(x)
}

/// Jacobian of `f` at `x` by central differences, steps relative to `scale`.
fn jacobian(
    f: &dyn Fn([f64; 3]) -> Option<[f64; 3]>,
    x: [f64; 3],
    scale: [f64; 3],
) -> Option<[[f64; 3]; 3]> {
    let mut jac = [[0.0; 3]; 3];
    for k in 0..3 {
        let hk = 1e-6 * scale[k];
        let (mut xp, mut xm) = (x, x);
        xp[k] += hk;
        xm[k] -= hk;
        let (fp, fm) = (f(xp)?, f(xm)?);
        for r in 0..3 {
            jac[r][k] = (fp[r] - fm[r]) / (2.0 * hk);
        }
    }
    Some(jac)
}

/// Spectral radius of a 3x3 matrix by Gelfand's formula (normalized powers).
fn spectral_radius(m: [[f64; 3]; 3]) -> f64 {
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    let norm = |a: &[[f64; 3]; 3]| a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
    let (mut p, mut log) = (m, 0.0);
    let mut k = 1.0;
    for _ in 0..8 {
        p = mul(p, p);
        k *= 2.0;
        let n = norm(&p);
        if !(n > 0.0 && n.is_finite()) {
            return if n == 0.0 { 0.0 } else { f64::INFINITY };
        }
        log = 2.0 * log + n.ln();
        p = p.map(|r| r.map(|v| v / n));
    }
    (log / k).exp()
}

/// The symmetric one-impact-per-half-period orbits of `joint` under `vsc`, with link
/// peaks in `[a_min, a_max]` and frequencies in `[w_min, w_max]`.
pub fn rattles(joint: &RattleJoint, vsc: &VscParams, a: (f64, f64), w: (f64, f64)) -> Vec<Rattle> {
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
            out.push(r);
        }
    }
    out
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
            // -P's Jacobian: D(residual) - I.
            let mut m = jacobian(f, x, scale)?;
            for (i, row) in m.iter_mut().enumerate() {
                row[i] -= 1.0;
            }
            // A torque saturated over the whole half period (no switch of the surface)
            // leaves the flow invariant under a shift of both positions: -P's Jacobian
            // has the exact eigenvalue -1 along e_q (a neutral drift of the mean, which
            // nothing restores); the orbit's stability is that of the other two.
            let drift_neutral = saturated_throughout(x);
            let rho = if drift_neutral {
                spectral_radius([
                    [0.0, 0.0, 0.0],
                    [0.0, m[1][1], m[1][2]],
                    [0.0, m[2][1], m[2][2]],
                ])
            } else {
                spectral_radius(m)
            };
            // Triangle wave: the half period is the time the link takes from -A to +A.
            let (peak, v) = (-x[0], x[1]);
            let frequency = std::f64::consts::PI * v / (2.0 * peak);
            return (peak > 0.0 && v > 0.0).then_some(Rattle {
                amplitude: 8.0 * peak / (std::f64::consts::PI * std::f64::consts::PI),
                peak,
                frequency,
                impacts_per_second: frequency / std::f64::consts::PI,
                stable: rho < 1.0,
                max_multiplier: rho,
                drift_neutral,
                state: x,
            });
        }
        let jac = jacobian(f, x, scale)?;
        let dx = solve3(jac, r)?;
        let mut step = 1.0;
        loop {
            let xn = [
                x[0] - step * dx[0],
                x[1] - step * dx[1],
                x[2] - step * dx[2],
            ];
            if let Some(rn) = f(xn) {
                let sn = (rn[0] / scale[0])
                    .hypot(rn[1] / scale[1])
                    .hypot(rn[2] / scale[2]);
                if sn < size {
                    x = xn;
                    break;
                }
            }
            step *= 0.5;
            if step < 1e-6 {
                return None;
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same joint and controller stepped by semi-implicit Euler at 1 us with the
    /// impact law applied at the step the gap is crossed (independent of the exact
    /// piecewise-polynomial flow): over one period the orbit returns to its state.
    fn step_period(j: &RattleJoint, c: &VscParams, r: &Rattle) -> [f64; 4] {
        let [q0, v0, vm0] = r.state;
        let (mut q, mut v, mut qm, mut vm) = (q0, v0, q0 + 0.5 * j.h, vm0);
        let dt = 1e-6;
        // One period and 0.1 ms: past the impact that closes it.
        let n = ((2.0 * std::f64::consts::PI / r.frequency + 1e-4) / dt).round() as usize;
        for _ in 0..n {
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
        }
        [q, v, qm, vm]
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
        let end = step_period(&j, &c, r);
        // The exact flow 0.1 ms after the impact: the link at v0, the motor under the
        // torque sat(K sigma) of that state, nearly constant over 0.1 ms.
        let [q0, v0, vm0] = r.state;
        let (s0, _) = surface(&c, r.state);
        let tau = (c.k * s0).clamp(-c.tau_max, c.tau_max);
        let want = [q0 + v0 * 1e-4, v0, 0.0, vm0 + tau / j.jm * 1e-4];
        for (k, scale) in [(0, r.peak), (1, v0.abs()), (3, v0.abs())] {
            assert!(
                (end[k] - want[k]).abs() < 2e-3 * scale,
                "{k}: {end:?} vs {want:?}"
            );
        }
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
}
