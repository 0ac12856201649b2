//! The band of a drift-neutral rattle ([`crate::rattle::RattleVerdict`]): where the
//! family of shifted orbits ends, and whether the loop keeps the cycle inside it.
//!
//! With the torque saturated over every half period, the symmetric orbit shifted by any
//! mean offset `m` of its link (and motor) is again an orbit, with the same amplitude and
//! frequency: the mean position and the common velocity of motor and link are neutral.
//! The shift keeps the torque saturated only while the surface's position term does not
//! cancel its velocity term: the family is the band `|m| <= m_e`. Shifted by `m`, the
//! first half period starts from `x + m e_q` and the second (by the oddness of the loop,
//! `-P(-y)`) flows as from `x - m e_q`, so the band is symmetric: `m_e` is the largest
//! `m` for which both halves keep the torque saturated (bisection on the half maps'
//! saturation). For the free link under the SOM surface this is the closed form
//! `m_e = (2 xi w_n v - tau_max / K) / w_n^2 - A` (tests).
//!
//! Beyond an edge the torque leaves saturation for part of the period and the surface's
//! position term acts on the mean. Whether it keeps the cycle in the band is decided by
//! iterating the full-period map, not assumed: from a start beyond the edge and from two
//! starts inside it with a common velocity (the neutral drift), the centre of each period
//! (the mean of its two impact positions) must stay within the band (10 % tolerance: a
//! fast drift overshoots an edge by a few per cent before it is turned back)
//! over the last 90 % of the periods, and the last period's flight and link speed must be the
//! orbit's within 1 %. The loop then has an attracting bounded set: the cycle's amplitude
//! and frequency attract, its mean drifts inside the band and is turned back at its edges
//! (seen in the free-link model: the centre crosses the band at the drift speed and is
//! reflected at each edge, indefinitely).

use crate::rattle::{RattleArm, RattleJoint};
use jointdf_physics::controllers::VscParams;
use serde::Serialize;

/// A drift-neutral orbit's band and the evidence that it holds the cycle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RattleBand {
    /// `m_e` [rad]: the link's mean offset from the reference stays in `[-m_e, m_e]`
    /// (the tracking error's mean too, `e = q_ref - q`).
    pub half_width: f64,
    /// The largest `|centre| / m_e` of every probe over its last 90 % of the periods.
    pub max_centre: f64,
    /// The largest relative error of the probes' last period (flight time, link speed)
    /// against the orbit's.
    pub shape_error: f64,
    /// Periods iterated per probe.
    pub periods: usize,
    /// Every probe stayed in the band (`max_centre <= 1.1`) with the orbit's shape
    /// (`shape_error <= 0.01`) and inside the model's domain (two impacts a period).
    pub bounded: bool,
}

/// A half map: `(state after the next impact, flight time, the torque's sign when it is
/// saturated with that sign throughout, else 0)`. The state's first three entries are the link position relative to
/// the reference, the link velocity and the motor velocity.
type HalfMap<'a, const N: usize> = &'a dyn Fn([f64; N]) -> Option<([f64; N], f64, f64)>;

/// The band of the orbit `x` (`(q0, v, v_m, ...)` just after the `+h/2` impact, `q0 =
/// -A`) under the half map `half`, `periods` full periods per probe.
fn band<const N: usize>(half: HalfMap<N>, x: [f64; N], periods: usize) -> Option<RattleBand> {
    let (peak, v) = (-x[0], x[1]);
    let shifted = |m: f64| {
        let mut s = x;
        s[0] += m;
        s
    };
    // Saturated with the orbit's sign over both halves (a large shift saturates the
    // torque with the other sign: another motion).
    let sign = half(x)?.2;
    if sign == 0.0 {
        return None;
    }
    let sat = |m: f64| {
        [m, -m]
            .iter()
            .all(|&mm| half(shifted(mm)).is_some_and(|(_, _, s)| s == sign))
    };
    // The edge: doubling from the peak, then bisection to 1e-12 of the peak.
    let mut hi = peak;
    while sat(hi) {
        hi *= 2.0;
        if hi > 1e3 * peak {
            return None;
        }
    }
    let mut lo = 0.0;
    while hi - lo > 1e-12 * peak {
        let mid = 0.5 * (lo + hi);
        if sat(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let me = lo;
    let kick = |m: f64, dv: f64| {
        let mut s = shifted(m);
        s[1] += dv;
        s[2] += dv;
        s
    };
    let t_orbit = half(x)?.1;
    let probes = [
        kick(1.1 * me, 0.0),
        kick(0.5 * me, 0.2 * v),
        kick(0.5 * me, -0.2 * v),
    ];
    let (mut max_centre, mut shape_error, mut bounded) = (0.0_f64, 0.0_f64, true);
    for start in probes {
        let mut s = start;
        let mut ok = true;
        for k in 0..periods {
            let Some((y, t1, _)) = half(s) else {
                ok = false;
                break;
            };
            let Some((w, t2, _)) = half(y.map(|c| -c)) else {
                ok = false;
                break;
            };
            if k >= periods / 10 {
                max_centre = max_centre.max((0.5 * (s[0] + y[0])).abs() / me);
            }
            if k + 1 == periods {
                let speed = 0.5 * (s[1].abs() + y[1].abs());
                shape_error = shape_error
                    .max((t1 / t_orbit - 1.0).abs())
                    .max((t2 / t_orbit - 1.0).abs())
                    .max((speed / v - 1.0).abs());
            }
            s = w.map(|c| -c);
        }
        bounded &= ok;
    }
    bounded &= max_centre <= 1.1 && shape_error <= 0.01;
    Some(RattleBand {
        half_width: me,
        max_centre,
        shape_error,
        periods,
        bounded,
    })
}

/// The free link's band ([`crate::rattle::rattles`]' orbit `x`): 1000 periods a probe.
pub fn free_band(
    j: &RattleJoint,
    c: &VscParams,
    x: [f64; 3],
    frequency: f64,
) -> Option<RattleBand> {
    let t_max = 3.0 * std::f64::consts::PI / frequency;
    let half = |s: [f64; 3]| -> Option<([f64; 3], f64, f64)> {
        let y = crate::rattle::half_map(j, c, s, t_max)?;
        let t = (y[0] - s[0]) / s[1];
        Some((y, t, crate::rattle::saturated_sign(c, s, t)))
    };
    band(&half, x, 1000)
}

/// The coupled arm's band ([`crate::rattle::coupled_rattle`]'s orbit `(q0, v, v_m,
/// q_o, w_o)`), its flow by RK4 at `dt`: 300 periods a probe.
pub fn coupled_band(
    arm: &RattleArm,
    c: &VscParams,
    x: [f64; 5],
    frequency: f64,
    dt: f64,
) -> Option<RattleBand> {
    let t_max = 3.0 * std::f64::consts::PI / frequency;
    let half = |s: [f64; 5]| {
        let (y, t, sat) = arm.half_map(c, s, dt, t_max)?;
        let [qt, vt, vm, qo, wo] = s;
        let u = arm.torque_demand(c, [qt, vt, qt + 0.5 * arm.h, vm, qo, wo]);
        Some((y, t, if sat { u.signum() } else { 0.0 }))
    };
    band(&half, x, 300)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rattle::{RattleVerdict, rattles_in_play, som, stepped_joint};

    fn joint(jl: f64, eps: f64) -> RattleJoint {
        RattleJoint {
            jm: 5.0,
            jl,
            h: 0.018,
            eps,
        }
    }

    /// The free link under the SOM surface: in flight `sigma = -(2 xi w_n v + w_n^2 q)`
    /// with `q` running from `m - A` to `m + A` at speed `v` (and back at `-v`), so the
    /// torque keeps the orbit's sign while `2 xi w_n v - w_n^2 (|m| + A) >= tau_max / K`.
    #[test]
    fn the_free_link_band_is_the_closed_form_and_holds() {
        let c = som();
        let mut seen = 0;
        for (jl, eps) in [
            (4.0, 0.0),
            (4.0, 0.2),
            (4.0, 0.5),
            (4.0, 0.8),
            (4.0, 0.95),
            (10.75, 0.8),
        ] {
            let j = joint(jl, eps);
            for r in rattles_in_play(&j, &c) {
                let b = r.band.expect("a drift-neutral orbit has a band");
                let wn2 = c.omega_n * c.omega_n;
                let want = (2.0 * c.xi * c.omega_n * r.state[1] - c.tau_max / c.k) / wn2 - r.peak;
                assert!(
                    (b.half_width / want - 1.0).abs() < 1e-9,
                    "eps {eps}: {} vs {want}",
                    b.half_width
                );
                assert!(b.bounded, "eps {eps}: {b:?}");
                assert_eq!(r.verdict, RattleVerdict::StableBand);
                assert!(r.stable);
                seen += 1;
            }
        }
        assert!(seen >= 6);
    }

    /// The independent check: the stepped joint (semi-implicit Euler at 1 us, jointdf-df
    /// `rattle::stepped_joint`) started beyond the band's edge, or inside it with a common
    /// velocity, keeps its mean in the band.
    #[test]
    fn the_stepped_joint_keeps_its_mean_in_the_band() {
        let c = som();
        let j = joint(4.0, 0.5);
        let r = rattles_in_play(&j, &c)[0];
        let me = r.band.unwrap().half_width;
        let [q0, v, vm] = r.state;
        let period = 2.0 * std::f64::consts::PI / r.frequency;
        for (m, dv) in [(1.1 * me, 0.0), (0.5 * me, 0.2 * v), (0.5 * me, -0.2 * v)] {
            let mut means = Vec::new();
            for t in [10.0, 25.0, 40.0] {
                let (end, mean) = stepped_joint(&j, &c, [q0 + m, v + dv, vm + dv], t, period);
                // The cycle's shape: a link speed near the orbit's (off by the common
                // velocity that drifts the mean).
                assert!((end[1].abs() / v - 1.0).abs() < 0.1, "{end:?}");
                means.push(mean / me);
            }
            assert!(
                means.iter().all(|x| x.abs() <= 1.1),
                "start {m:+.4} {dv:+.4}: means {means:?} of the band"
            );
            // Not merely at rest: a common velocity keeps the mean moving in the band.
            if dv != 0.0 {
                assert!((means[0] - means[2]).abs() > 1e-3, "{means:?}");
            }
        }
    }

    /// A map whose mean drifts with nothing at an edge to turn it back: the probes leave
    /// the band and the band is not `bounded` (the check can fail).
    #[test]
    fn a_drift_nothing_turns_back_is_not_bounded() {
        let (a, v) = (0.005, 0.1);
        // The orbit shifted by its offset m = q0 + A keeps its common velocity u (the
        // link's speed above v) for ever, whatever m: saturated inside |m| < 10 A only.
        let half = |s: [f64; 3]| -> Option<([f64; 3], f64, f64)> {
            let (m, u, t) = (s[0] + a, s[1] - v, 2.0 * a / v);
            let sign = if m.abs() < 10.0 * a { 1.0 } else { 0.0 };
            Some(([s[0] + 2.0 * a + u * t, -v + u, -s[2]], t, sign))
        };
        let b = band(&half, [-a, v, 0.5 * v], 1000).unwrap();
        assert!((b.half_width / (10.0 * a) - 1.0).abs() < 1e-6, "{b:?}");
        assert!(!b.bounded, "{b:?}");
    }
}
