//! The evidence of a friction joint's stick-slip (its stops, the cycle they make, whether
//! the steps shrink) and of a chatter at the sampling limit.

use super::*;

/// The stops of joint `joint` over the run kept: `(start, end, e)` of every stretch of
/// exactly zero link velocity over two samples or more.
pub(super) fn stops(run: &RunResult, joint: usize) -> Vec<(f64, f64, f64)> {
    let u = &run.joints[joint - 1];
    let mut out = Vec::new();
    let mut k = 0;
    while k < u.dq.len() {
        let s = k;
        while k < u.dq.len() && u.dq[k] == 0.0 {
            k += 1;
        }
        if k > s + 1 {
            out.push((run.time[s], run.time[k - 1], u.e[s]));
        }
        k += 1;
    }
    out
}

/// A steady stick-slip cycle in the run `w` (a window): at least 5 stops (2 periods),
/// their `|e|` equal within 2 %: the fundamental of `e` over the whole periods between
/// the first stop and the last of an even count after it, and the frequency.
pub(super) fn stick_slip_cycle(w: &RunResult, joint: usize) -> Option<(f64, f64)> {
    let mut st = stops(w, joint);
    if w.time.len() < 2 {
        return None;
    }
    // A stop under way at the window's start: its start is not the stop's.
    if st.first().is_some_and(|x| x.0 <= w.time[0]) {
        st.remove(0);
    }
    if st.len() < 5 {
        return None;
    }
    let v: Vec<f64> = st.iter().map(|x| x.2.abs()).collect();
    let (lo, hi) = (
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(0.0, f64::max),
    );
    if hi > 1.02 * lo || st.windows(2).any(|p| p[0].2 * p[1].2 >= 0.0) {
        return None;
    }
    let last = if (st.len() - 1).is_multiple_of(2) {
        st.len() - 1
    } else {
        st.len() - 2
    };
    let (ta, tb) = (st[0].0, st[last].0);
    let dt = w.time[1] - w.time[0];
    let t0 = w.time[0];
    let (ka, kb) = (
        ((ta - t0) / dt).round() as usize,
        ((tb - t0) / dt).round() as usize,
    );
    let freq = std::f64::consts::PI * last as f64 / (tb - ta);
    let a = super::super::fundamental(&w.joints[joint - 1].e, freq * dt, ka, kb);
    Some((a, freq))
}

/// The stick-slip evidence of joint `joint` (at least 5 stops), `None` without.
pub(super) fn stick_slip(run: &RunResult, joint: usize) -> Option<StickSlip> {
    let st = stops(run, joint);
    if st.len() < 5 {
        return None;
    }
    let last: Vec<&(f64, f64, f64)> = st[st.len() - 5..].iter().collect();
    let v: Vec<f64> = last.iter().map(|x| x.2.abs()).collect();
    let ratios: Vec<f64> = v.windows(2).skip(1).map(|p| p[1] / p[0]).collect();
    let n = last.len();
    Some(StickSlip {
        stops: st.len(),
        stop_errors: v.clone(),
        step_ratio: mean(&ratios),
        dwell_ratio: (last[n - 2].1 - last[n - 2].0) / (last[n - 3].1 - last[n - 3].0),
        stop_interval: (last[n - 1].0 - last[0].0) / (n - 1) as f64,
    })
}

/// Whether the stops shrink geometrically towards 0: the last three `|e|` ratios below
/// 1 by more than the amplitude tolerance and equal within 5 % (converging to a cycle,
/// they tend to 1 instead).
pub(super) fn shrinking(ss: &StickSlip, s: &SettleSettings) -> bool {
    let v = &ss.stop_errors;
    let r: Vec<f64> = v.windows(2).skip(1).map(|p| p[1] / p[0]).collect();
    let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    hi < 1.0 - 5.0 * s.amplitude_tolerance && hi <= 1.05 * lo
}

/// A chatter at the sampling limit: an impact at half the communication points or more,
/// and the torque switching between its extremes (`|tau|` within 1 % of the window's
/// largest, the sign flipping) at half of them or more.
pub(super) fn chatter(run: &RunResult, joint: usize, from: f64) -> bool {
    let w = run.between(from, f64::INFINITY);
    let u = &w.joints[joint - 1];
    let n = u.tau.len();
    if n < 3 || u.impacts.len() < n {
        return false;
    }
    let impacts = f64::from(u.impacts[n - 1] - u.impacts[0]) / (n - 1) as f64;
    let top = peak(&u.tau);
    let flips = u
        .tau
        .windows(2)
        .filter(|p| p[0] * p[1] < 0.0 && p[0].abs() >= 0.99 * top && p[1].abs() >= 0.99 * top)
        .count() as f64
        / (n - 1) as f64;
    impacts >= 0.5 && flips >= 0.5
}
