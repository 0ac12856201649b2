//! The stick-slip predictor against an independent reference: the loop's ODE written
//! out here (the torques clamped, the mass matrix solved by Cramer's rule), stepped by
//! RK4 (0.1 ms slipping, 1 ms stuck) with its events located by bisection of the step;
//! the stick's dwell against its closed form; the multipliers against the contraction of
//! the reference map iterated; pure Coulomb friction (Fs = Kc): the step ratio is the same
//! at every amplitude (the slip is homogeneous in e_b) and there is no orbit.

use jointdf_orbit::stick_slip::{Mode, State, StickSlipLoop};
use jointdf_orbit::stick_slip_orbit::{Stability, StickSlipSettings, predict};
use jointdf_physics::controllers::PidParams;
use jointdf_physics::robot::RobotParams;

fn pid(kp: f64, ki: f64, kd: f64) -> PidParams {
    PidParams {
        kp,
        ki,
        kd,
        tau_max: 10.0,
    }
}

fn arm(fs: f64) -> RobotParams {
    let mut p = RobotParams::default();
    p.joints[1].fs = fs;
    p
}

fn loops(fs: f64, p: &PidParams) -> [StickSlipLoop; 2] {
    [
        StickSlipLoop::decoupled(&arm(fs), 1, p.clone()),
        StickSlipLoop::coupled(&arm(fs), 1, p.clone(), PidParams::default(), 0.0),
    ]
}

fn torques(lp: &StickSlipLoop, x: &State) -> (f64, f64) {
    let p = &lp.pid;
    let tt = (p.kp * x[1] + p.ki * x[0] + p.kd * x[2]).clamp(-p.tau_max, p.tau_max);
    let to = lp.other.as_ref().map_or(0.0, |o| {
        (o.kp * x[4] + o.ki * x[3] + o.kd * x[5]).clamp(-o.tau_max, o.tau_max)
    });
    (tt, to)
}

/// The ODE: `stuck`, else slipping with `sgn(v_t) = s`.
fn rhs(lp: &StickSlipLoop, stuck: bool, s: f64, x: &State) -> State {
    let (tt, to) = torques(lp, x);
    let (ft, fo) = (-tt - lp.kc * s - lp.bv * x[2], -to);
    let (at, ao) = if stuck {
        (0.0, fo / lp.m_oo)
    } else {
        let det = lp.m_tt * lp.m_oo - lp.m_to * lp.m_to;
        (
            (ft * lp.m_oo - lp.m_to * fo) / det,
            (lp.m_tt * fo - lp.m_to * ft) / det,
        )
    };
    let et = if stuck { 0.0 } else { x[2] };
    [x[1], et, at, x[4], x[5], ao]
}

fn rk4(lp: &StickSlipLoop, stuck: bool, s: f64, x: &State, h: f64) -> State {
    let add = |a: &State, k: &State, f: f64| std::array::from_fn(|i| a[i] + f * k[i]);
    let k1 = rhs(lp, stuck, s, x);
    let k2 = rhs(lp, stuck, s, &add(x, &k1, 0.5 * h));
    let k3 = rhs(lp, stuck, s, &add(x, &k2, 0.5 * h));
    let k4 = rhs(lp, stuck, s, &add(x, &k3, h));
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Steps until `ended(x)`, the last step bisected: the state there and the time.
fn until(
    lp: &StickSlipLoop,
    stuck: bool,
    s: f64,
    x: &State,
    h: f64,
    ended: &dyn Fn(&State) -> bool,
) -> (State, f64) {
    let (mut x, mut t) = (*x, 0.0);
    loop {
        let next = rk4(lp, stuck, s, &x, h);
        if ended(&next) {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if ended(&rk4(lp, stuck, s, &x, m)) {
                    hi = m
                } else {
                    lo = m
                }
            }
            return (rk4(lp, stuck, s, &x, hi), t + hi);
        }
        x = next;
        t += h;
        assert!(t < 1e4, "no event");
    }
}

fn hold(lp: &StickSlipLoop, x: &State) -> f64 {
    let (tt, to) = torques(lp, x);
    tt - lp.m_to / lp.m_oo * to
}

/// The reference half map from a breakaway state: slip (one, the orbits here stick at
/// their first stop), stick, breakaway; the state there, the slip and dwell times.
fn reference_half_map(lp: &StickSlipLoop, x: &State) -> (State, f64, f64) {
    let s = -hold(lp, x).signum();
    let (mut xs, slip) = until(lp, false, s, x, 1e-4, &|y| y[2] * s <= 0.0 && y[1] != x[1]);
    xs[2] = 0.0;
    assert!(hold(lp, &xs).abs() <= lp.fs, "sticks at the stop");
    let (xb, dwell) = until(lp, true, s, &xs, 1e-3, &|y| hold(lp, y).abs() >= lp.fs);
    (xb, slip, dwell)
}

fn reference_map(lp: &StickSlipLoop, u: &[f64]) -> Vec<f64> {
    let (xb, ..) = reference_half_map(lp, &lp.breakaway_state(u).unwrap());
    lp.unknowns(&xb).iter().map(|v| -v).collect()
}

#[test]
fn exact_slip_flow_is_the_stepped_ode() {
    // a slip from the orbit's breakaway, and the study's start (0.3 rad off, at rest,
    // the torque saturated until the joint nears the reference)
    for lp in loops(8.0, &pid(50.0, 10.0, 20.0)) {
        for e in [0.036, -0.3] {
            let mut u = vec![0.0; lp.unknowns_dim()];
            u[0] = e;
            if u.len() > 1 {
                u[1..].copy_from_slice(&[1e-3, -2e-3, 1e-3]);
            }
            let mut x = lp.breakaway_state(&u).unwrap();
            if e < 0.0 {
                x[0] = 0.0;
            }
            let s = -lp.hold(&x).signum();
            let mut segs = Vec::new();
            let (xe, t) = lp.run(Mode::Slip(s), &x, 100.0, &mut segs).unwrap();
            let (xr, tr) = until(&lp, false, s, &x, 1e-5, &|y| {
                y[2] * s <= 0.0 && y[1] != x[1]
            });
            println!(
                "e_b {e}: stop after {t} s ({} pieces), RK4 {tr}",
                segs.len()
            );
            if e < 0.0 {
                assert!(segs.len() > 1, "the torque saturates: {segs:?}");
            }
            assert!((t - tr).abs() < 1e-7, "stop time {t} vs {tr}");
            for i in 0..6 {
                assert!(
                    (xe[i] - xr[i]).abs() < 1e-8 * (1.0 + xr[i].abs()),
                    "{i}: {xe:?} vs {xr:?}"
                );
            }
        }
    }
}

#[test]
fn decoupled_fs8_orbit_is_the_reference_map_fixed_point() {
    let [lp, _] = loops(8.0, &pid(50.0, 10.0, 20.0));
    let pr = predict(&lp, &StickSlipSettings::default());
    assert_eq!(pr.orbits.len(), 1, "{pr:?}");
    let o = &pr.orbits[0];
    println!("{o:#?}");
    assert_eq!(o.stability, Stability::Stable);
    // the reference map's fixed point by the secant method, its multiplier by a
    // central difference
    let g = |e: f64| reference_map(&lp, &[e])[0] - e;
    let (mut a, mut b) = (0.03, 0.04);
    let (mut ga, mut gb) = (g(a), g(b));
    for _ in 0..20 {
        if (b - a).abs() < 1e-13 {
            break;
        }
        let c = b - gb * (b - a) / (gb - ga);
        (a, ga, b, gb) = (b, gb, c, g(c));
    }
    let d = 1e-6;
    let mu = (reference_map(&lp, &[b + d])[0] - reference_map(&lp, &[b - d])[0]) / (2.0 * d);
    let (_, slip, dwell) = reference_half_map(&lp, &lp.breakaway_state(&[b]).unwrap());
    println!("reference: e_b {b}, slip {slip}, dwell {dwell}, mu {mu}");
    assert!(
        (o.stick_position - b).abs() < 1e-8,
        "e_b {} vs {b}",
        o.stick_position
    );
    assert!((o.slip - slip).abs() < 1e-6 && (o.dwell - dwell).abs() < 1e-5);
    assert!(
        (o.multipliers[0].re - mu).abs() < 1e-5,
        "{:?} vs {mu}",
        o.multipliers
    );
    // the dwell in closed form: the torque winds from its value at the stop to Fs at
    // the rate Ki e_stop
    let (xs, _) = {
        let x = o.breakaway;
        let s = -lp.hold(&x).signum();
        lp.run(Mode::Slip(s), &x, 100.0, &mut Vec::new()).unwrap()
    };
    let tau_stop = lp.pid.kp * xs[1] + lp.pid.ki * xs[0];
    let closed = (-lp.fs - tau_stop) / (lp.pid.ki * xs[1]);
    assert!(
        (o.dwell - closed).abs() < 1e-9 * closed,
        "{} vs {closed}",
        o.dwell
    );
    // the amplitude: a near square wave, 4/pi of the stick position and a little less
    assert!(o.amplitude < 4.0 / std::f64::consts::PI * o.peak && o.amplitude > 1.2 * o.peak);
}

#[test]
fn coupled_fs8_orbit_and_multiplier_against_the_reference_map() {
    let [_, lp] = loops(8.0, &pid(50.0, 10.0, 20.0));
    let pr = predict(&lp, &StickSlipSettings::default());
    assert_eq!(pr.orbits.len(), 1, "{pr:?}");
    let o = &pr.orbits[0];
    println!("{o:#?}");
    assert_eq!(o.stability, Stability::Stable);
    let r = reference_map(&lp, &o.unknowns);
    assert!(
        (r[0] - o.unknowns[0]).abs() < 1e-8,
        "{r:?} vs {:?}",
        o.unknowns
    );
    for i in 1..4 {
        assert!(
            (r[i] - o.unknowns[i]).abs() < 1e-9,
            "{r:?} vs {:?}",
            o.unknowns
        );
    }
    // the reference map iterated from a perturbed start: successive differences contract
    // by the dominant multiplier (the others are below 1e-3)
    let mut u = o.unknowns.clone();
    u[0] += 2e-3;
    u[1] += 1e-3;
    let mut prev = u.clone();
    let mut diffs = Vec::new();
    for _ in 0..4 {
        let next = reference_map(&lp, &prev);
        diffs.push(next[0] - prev[0]);
        prev = next;
    }
    let rate = diffs[3] / diffs[2];
    println!("contraction {rate}, multipliers {:?}", o.multipliers);
    assert!(
        (rate - o.multipliers[0].re).abs() < 2e-3,
        "{rate} vs {:?}",
        o.multipliers
    );
    assert!(o.multipliers[1].norm() < 1e-3);
    assert!(o.multiplier_error < 1e-6);
}

#[test]
fn pure_coulomb_has_no_orbit_and_a_constant_step_ratio() {
    for lp in loops(5.0, &pid(20.0, 20.0, 2.0)) {
        let pr = predict(&lp, &StickSlipSettings::default());
        println!("{:?} {:?}", pr.small_step_ratio, pr.no_orbit);
        assert!(pr.orbits.is_empty(), "{pr:?}");
        assert!(pr.no_orbit.as_deref().unwrap().contains("shrink"));
        let r = pr.small_step_ratio.unwrap();
        assert!(r < 0.0 && r > -1.0, "alternating and shrinking: {r}");
        // the slip is homogeneous in e_b while no torque saturates: the same ratio
        for e in [3e-3, 1e-2, 3e-2] {
            let mut u = vec![0.0; lp.unknowns_dim()];
            u[0] = e;
            let (v, _) = lp.symmetric_map(&u).unwrap();
            assert!((-v[0] / e - r).abs() < 1e-6, "{e}: {} vs {r}", -v[0] / e);
        }
        // and the reference map agrees
        let v = reference_map(&lp, &{
            let mut u = vec![0.0; lp.unknowns_dim()];
            u[0] = 1e-2;
            u
        });
        assert!((-v[0] / 1e-2 - r).abs() < 1e-5, "{} vs {r}", -v[0] / 1e-2);
    }
}

#[test]
fn stable_pid_without_stiction_creeps_in_without_a_cycle() {
    let [lp, _] = loops(5.0, &pid(50.0, 10.0, 20.0));
    let pr = predict(&lp, &StickSlipSettings::default());
    assert!(pr.orbits.is_empty());
    assert!(
        pr.no_orbit.as_deref().unwrap().contains("converges"),
        "{pr:?}"
    );
}
