//! What the rattle tests share (band.rs and asym.rs too): the SOM gains, and direct
//! simulations of the joint and the arm, independent of the exact flow.

use super::*;

/// The SOM-VSC at the Fig. 5 gains (tests).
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
