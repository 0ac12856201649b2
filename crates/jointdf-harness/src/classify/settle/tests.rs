//! The settled judgement on constructed signals.

use super::*;
use crate::master::JointSeries;

const DT: f64 = 1e-2;

/// A run of `t_end` s whose joint 2 has error `e(t)` (its velocity by differences, its
/// link and motor together), torque `tau(t)`, impacts `imp(t)`; joint 1 at rest; the
/// energy `en(t)`.
fn run(
    e: impl Fn(f64) -> f64,
    tau: impl Fn(f64) -> f64,
    imp: impl Fn(f64) -> i32,
    en: impl Fn(f64) -> f64,
    t_end: f64,
) -> RunResult {
    let n = (t_end / DT).round() as usize + 1;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * DT).collect();
    let mut u = JointSeries::default();
    u.e = time.iter().map(|&t| e(t)).collect();
    // the velocity error: the derivative (central), exactly 0 where e is flat
    u.de = time
        .iter()
        .map(|&t| {
            let (a, b) = (e(t - 0.5 * DT), e(t + 0.5 * DT));
            if a == b { 0.0 } else { (b - a) / DT }
        })
        .collect();
    u.q = u.e.iter().map(|v| -v).collect();
    u.dq = u.de.iter().map(|v| -v + 0.0).collect();
    u.qm = u.q.clone();
    u.dqm = u.dq.clone();
    u.ddq = vec![0.0; n];
    u.tau = time.iter().map(|&t| tau(t)).collect();
    u.impacts = time.iter().map(|&t| imp(t)).collect();
    let mut o = JointSeries::default();
    for x in [
        &mut o.e, &mut o.de, &mut o.q, &mut o.dq, &mut o.qm, &mut o.dqm, &mut o.tau, &mut o.ddq,
    ] {
        *x = vec![0.0; n];
    }
    o.impacts = vec![0; n];
    RunResult {
        energy: time.iter().map(|&t| en(t)).collect(),
        time,
        joints: [o, u],
        ..RunResult::default()
    }
}

fn judged(r: &RunResult, w: f64) -> (bool, Settlement) {
    match judge(r, 2, w, &SettleSettings::default()) {
        Judgement::Settled(s) => (true, s),
        Judgement::Extend(_, s) => (false, s),
    }
}

#[test]
fn a_cycle_after_an_irregular_transient_settles_once_both_windows_hold_it() {
    // A beat of two tones until 60 s, then one tone with a decaying remnant.
    let e = |t: f64| {
        let cycle = 0.01 * (5.0 * t).sin();
        if t < 60.0 {
            cycle + 0.009 * (5.0 * 2f64.sqrt() * t).sin()
        } else {
            cycle
        }
    };
    let tau = |t: f64| 10.0 * (5.0 * t).sin().signum();
    for (t_end, settled) in [(40.0, false), (80.0, false), (100.0, true)] {
        let r = run(e, tau, |_| 0, |_| 1.0, t_end);
        let (ok, s) = judged(&r, 20.0);
        assert_eq!(ok, settled, "{t_end} s: {s:?}");
        if ok {
            assert_eq!(s.class, SettledClass::LimitCycle, "{s:?}");
            assert!((s.last.frequency - 5.0).abs() < 0.01, "{s:?}");
            assert!((s.last.amplitude - 0.01).abs() < 2e-4, "{s:?}");
            assert_eq!(s.class.interface(), Class::LimitCycle);
        }
    }
}

#[test]
fn a_slow_motion_lengthens_the_window_to_several_periods() {
    // A 30 s period: 20 s windows hold less than one.
    let w = std::f64::consts::TAU / 30.0;
    let r = run(
        |t| 0.1 * (w * t).sin(),
        |t| (w * t).sin(),
        |_| 0,
        |_| 1.0,
        200.0,
    );
    // 20 s windows see it turn back twice: at least 80 s; the windows grow until they
    // hold 4 timed periods (120 s), and with them the cycle is settled.
    match judge(&r, 2, 20.0, &SettleSettings::default()) {
        Judgement::Extend(nw, s) => {
            assert!(s.why.contains("fewer than"), "{s:?}");
            assert!((nw - 80.0).abs() < 3.0, "{nw}");
        }
        j => panic!("{j:?}"),
    }
    let r = run(
        |t| 0.1 * (w * t).sin(),
        |t| (w * t).sin(),
        |_| 0,
        |_| 1.0,
        600.0,
    );
    let mut w_now = 80.0;
    for _ in 0..4 {
        match judge(&r, 2, w_now, &SettleSettings::default()) {
            Judgement::Extend(nw, _) => {
                assert!(nw > w_now, "{nw}");
                w_now = nw;
            }
            Judgement::Settled(s) => {
                assert_eq!(s.class, SettledClass::LimitCycle, "{s:?}");
                assert!(w_now >= 119.0, "{w_now}");
                assert!((s.last.frequency - w).abs() < 0.01 * w, "{s:?}");
                return;
            }
        }
    }
    panic!("not settled: {w_now}");
}

#[test]
fn a_drift_settles_as_drifting_and_says_whether_it_turns_back() {
    let w = 20.0;
    // Three windows drifting the same way, after `bounded_after` (200 s).
    let drift = |t_end| {
        run(
            |t| 0.05 * (w * t).sin() + 0.01 * t,
            |t| 10.0 * (w * t).sin().signum(),
            |_| 0,
            |_| 0.5,
            t_end,
        )
    };
    let (ok, s) = judged(&drift(80.0), 20.0);
    assert!(!ok, "{s:?}");
    let (ok, s) = judged(&drift(220.0), 20.0);
    assert!(ok, "{s:?}");
    assert_eq!(s.class, SettledClass::Drifting);
    assert_eq!(s.turns_back, Some(false));
    assert!((s.last.drift_rate - 0.01).abs() < 1e-3, "{s:?}");
    assert_eq!(s.class.interface(), Class::Drifting);
    // The mean goes up for 210 s and comes back: the windows' drift rates of opposite
    // sign, a wandering mean (settled, turning back).
    let r = run(
        |t| 0.05 * (w * t).sin() + 0.01 * if t < 210.0 { t } else { 420.0 - t },
        |t| 10.0 * (w * t).sin().signum(),
        |_| 0,
        |_| 0.5,
        230.0,
    );
    let (ok, s) = judged(&r, 20.0);
    assert!(ok, "{s:?}");
    assert_eq!(s.class, SettledClass::Drifting);
    assert_eq!(s.turns_back, Some(true), "{s:?}");
}

#[test]
fn a_chatter_at_the_sampling_limit_on_an_energy_plateau_is_bounded() {
    // An impact every step, the torque between its limits every step, the mean of e
    // far from the reference, the energy on a plateau with a ripple.
    let k = |t: f64| (t / DT).round() as i64;
    let r = run(
        |t| 0.3 + 1e-3 * if k(t) % 2 == 0 { 1.0 } else { -1.0 } + 1e-4 * (0.37 * t).sin(),
        |t| if k(t) % 2 == 0 { 10.0 } else { -10.0 },
        |t| k(t) as i32,
        |t| 50.0 + 2.0 * (1.3 * t).sin(),
        200.0,
    );
    let (ok, s) = judged(&r, 50.0);
    assert!(ok, "{s:?}");
    assert_eq!(s.class, SettledClass::Bounded, "{s:?}");
    assert_eq!(s.chatter, Some(true));
    assert_eq!(s.reference_held, Some(false));
    assert_eq!(s.class.interface(), Class::Irregular);
}

#[test]
fn energy_growing_from_window_to_window_diverges() {
    // Not before three windows grow one after the other, after `bounded_after`.
    let grow = |t_end| {
        run(
            |t| 0.01 * (0.01 * t).exp() * (4.0 * t).sin(),
            |t| (4.0 * t).sin(),
            |_| 0,
            |t| 1e-3 * (0.02 * t).exp(),
            t_end,
        )
    };
    let (ok, s) = judged(&grow(80.0), 20.0);
    assert!(!ok, "{s:?}");
    let (ok, s) = judged(&grow(260.0), 20.0);
    assert!(ok, "{s:?}");
    assert_eq!(s.class, SettledClass::Diverging, "{s:?}");
    assert!(s.energy_growth.unwrap() > 0.3, "{s:?}");
}

#[test]
fn shrinking_stick_slip_steps_converge_with_their_ratio() {
    // Stops alternating sides, |e| shrinking by 0.6 a stop, the dwells growing: a
    // slip of 1 s, then a dwell of 2 s, 3 s, 4.5 s ...
    let mut marks = vec![(0.0, 0.3)];
    let (mut t, mut e, mut dwell) = (0.0, 0.3, 2.0);
    while t < 400.0 {
        t += dwell;
        marks.push((t, e));
        t += 1.0;
        e *= -0.6;
        marks.push((t, e));
        dwell *= 1.5;
    }
    let f = move |x: f64| {
        let i = marks.partition_point(|m| m.0 <= x).max(1) - 1;
        let (t0, e0) = marks[i];
        let (t1, e1) = marks.get(i + 1).copied().unwrap_or((t0 + 1.0, e0));
        if e0 == e1 {
            e0
        } else {
            e0 + (e1 - e0) * (x - t0) / (t1 - t0)
        }
    };
    let r = run(f, |t| t.sin(), |_| 0, |_| 1.0, 400.0);
    let (ok, s) = judged(&r, 20.0);
    assert!(ok, "{s:?}");
    assert_eq!(s.class, SettledClass::Converging, "{s:?}");
    let ss = s.stick_slip.as_ref().unwrap();
    assert!((ss.step_ratio - 0.6).abs() < 1e-6, "{ss:?}");
    assert!(ss.dwell_ratio > 1.0, "{ss:?}");
    assert_eq!(s.class.interface(), Class::Converged);
}

#[test]
fn rest_settles_at_once_and_a_winding_torque_waits() {
    let r = run(|_| 0.05, |_| 2.0, |_| 0, |_| 0.0, 40.0);
    let (ok, s) = judged(&r, 20.0);
    assert!(ok && s.class == SettledClass::AtRest, "{s:?}");
    let r = run(|_| 0.05, |t| 0.1 * t, |_| 0, |_| 0.0, 40.0);
    match judge(&r, 2, 20.0, &SettleSettings::default()) {
        Judgement::Extend(nw, s) => assert!((nw - 40.0).abs() < 1e-9, "{s:?}"),
        j => panic!("{j:?}"),
    }
}
