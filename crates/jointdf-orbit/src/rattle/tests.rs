//! The rattle orbits against their closed forms and the stepped joint and arm.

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
