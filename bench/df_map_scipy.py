"""Plain Python/numpy/scipy backlash describing function: the reference of bench/df_map.rs.

The same definition as jointdf-df (docs/model.md sec. 4, crates/jointdf-df/src/forced.rs),
written independently:

* decoupled joint 2 with dynamic backlash: motor inertia J_M driven by the torque, link
  inertia L, total free play h; in free play J_M qm'' = tau, L q'' = 0; at a side of the
  play an impact, eq. (4a, 4b): momentum J_M vm + L v conserved, relative velocity
  reversed by the factor eps; impacts that return within ACCUMULATION_TIME while the
  torque pushes into the wall accumulate into contact mode ((J_M + L) q'' = tau), which
  ends when the torque changes sign;
* event location by solve_ivp's events (RK45, the Dormand-Prince 5(4) pair the physics
  uses too), one solve_ivp call per smooth segment;
* the torque T cos(w t) applied as the continuous sinusoid (the Rust engine uses a
  128-step zero-order hold and divides by the staircase's exact fundamental);
* start: link at rest at 0, motor at rest at -T/(J_M w^2) inside the play when that
  free-motion orbit fits (otherwise at the centre), as the Rust engine places it;
* settle period by period until the per-period fundamental of q converges (the same
  test: last change and geometric tail below rel_tol, at least 4 periods, at most 40);
  otherwise average the fundamental over a window of 60 periods and report the spread
  between the window's halves;
* N_p = Q1 / T1, the first Fourier coefficients of q (detrended over each period,
  sampled at M points per period) and of the torque.

Usage: df_map_scipy.py --points '[[T, w], ...]' [--L 4 --JM 5 --h 0.018 --eps 0.8
       --rel-tol 1e-4 --rtol 1e-8 --samples 512]
Prints one JSON object per point (torque, frequency, np_re, np_im, amplitude, periodic,
rel_error, periods, impacts_per_period, seconds) and a last line {"total_seconds": ..}.
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

ACCUMULATION_TIME = 1e-6


class Joint:
    def __init__(self, L, JM, h, eps, rtol, atol):
        self.L, self.JM, self.half, self.eps = L, JM, 0.5 * h, eps
        self.rtol, self.atol = rtol, atol

    def torque(self, t):
        return self.T * math.cos(self.w * t)

    # --- one period -------------------------------------------------------------
    def period(self, t0, P, M, state):
        """Integrates [t0, t0 + P]; returns the M + 1 samples of q at t0 + k P / M."""
        mode, y = state  # mode 0 free: y = [q, v, qm, vm]; +1/-1 contact: y = [q, v]
        t_end = t0 + P
        grid = t0 + P * np.arange(M + 1) / M
        q = np.full(M + 1, np.nan)
        impacts = 0
        t = t0
        first = None  # first step after an impact: below the rebound's return time
        while True:
            k0 = int(np.searchsorted(grid, t, side="left"))
            t_eval = grid[k0:]
            if mode == 0:
                sol = self._free(t, t_end, y, t_eval, first)
                first = None
            else:
                sol = self._contact(t, t_end, y, t_eval, mode)
            n = len(sol.t)
            if n:
                idx = np.searchsorted(grid, sol.t)
                idx = np.clip(idx, 0, M)
                q[idx] = sol.y[0]
            if sol.status != 1:  # reached t_end
                y = sol.y_end
                break
            # An event.
            te, ye, which = sol.event
            t = te
            if mode == 0:
                qq, v, qm, vm = ye
                side = 1.0 if which == 0 else -1.0
                vr = vm - v
                if side * vr <= 0.0:
                    # Grazing the wall, not approaching: carry on from it.
                    y = np.array([qq, v, qq + side * self.half, vm])
                    continue
                impacts += 1
                p = self.JM * vm + self.L * v
                vr2 = -self.eps * vr
                tau = self.torque(t)
                a_rel = tau / self.JM
                if side * tau > 0.0 and 2.0 * abs(vr2) < ACCUMULATION_TIME * abs(a_rel):
                    mode = int(side)
                    y = np.array([qq, p / (self.JM + self.L)])
                else:
                    v2 = (p - self.JM * vr2) / (self.JM + self.L)
                    y = np.array([qq, v2, qq + side * self.half, v2 + vr2])
                    # The state starts on the wall: a rebound that returns within the
                    # first step would not change the event function's sign between
                    # step ends, and would be missed.
                    if side * tau > 0.0:
                        first = min(0.25 * 2.0 * abs(vr2) / abs(a_rel), P / 64.0)
                    else:
                        first = P / 1024.0
            else:
                qq, v = ye
                y = np.array([qq, v, qq + mode * self.half, v])
                mode = 0
        # Samples that fell exactly on an event time and were dropped: interpolate.
        bad = np.isnan(q)
        if bad.any():
            good = ~bad
            q[bad] = np.interp(grid[bad], grid[good], q[good])
        return q, impacts, (mode, y)

    def _free(self, t0, t1, y0, t_eval, first=None):
        JM, half = self.JM, self.half
        T, w = self.T, self.w

        def f(t, y):
            return [y[1], 0.0, y[3], T * math.cos(w * t) / JM]

        def hit_pos(t, y):
            return (y[2] - y[0]) - half

        def hit_neg(t, y):
            return (y[2] - y[0]) + half

        hit_pos.terminal, hit_pos.direction = True, 1.0
        hit_neg.terminal, hit_neg.direction = True, -1.0
        return _solve(self, f, t0, t1, y0, t_eval, [hit_pos, hit_neg], first)

    def _contact(self, t0, t1, y0, t_eval, side):
        J = self.JM + self.L
        T, w = self.T, self.w

        def f(t, y):
            return [y[1], T * math.cos(w * t) / J]

        def release(t, y):
            return side * math.cos(w * t)

        release.terminal, release.direction = True, -1.0
        return _solve(self, f, t0, t1, y0, t_eval, [release])


class _Result:
    pass


def _solve(joint, f, t0, t1, y0, t_eval, events, first=None):
    r = _Result()
    t_eval = t_eval[(t_eval >= t0) & (t_eval <= t1)]
    sol = solve_ivp(
        f, (t0, t1), y0, method="RK45", t_eval=t_eval, events=events,
        rtol=joint.rtol, atol=joint.atol,
        first_step=None if first is None else min(first, 0.5 * (t1 - t0)),
    )
    if sol.status < 0:
        raise RuntimeError(sol.message)
    r.t = np.asarray(sol.t, dtype=float)
    r.y = np.asarray(sol.y, dtype=float).reshape(len(y0), -1)
    r.status = sol.status
    if sol.status == 1:
        for i, te in enumerate(sol.t_events):
            if len(te):
                r.event = (te[0], sol.y_events[i][0], i)
                break
        # t_eval points at or after the event are not valid.
        keep = r.t < r.event[0]
        r.t, r.y = r.t[keep], r.y[:, keep]
    else:
        # solve_ivp returns the state at t_eval only: t1 is the last grid sample.
        if len(sol.t) and sol.t[-1] == t1:
            r.y_end = sol.y[:, -1]
        else:
            r.y_end = _end_state(joint, f, t0, t1, y0)
    return r


def _end_state(joint, f, t0, t1, y0):
    sol = solve_ivp(f, (t0, t1), y0, method="RK45", rtol=joint.rtol, atol=joint.atol)
    return sol.y[:, -1]


def fundamental(q, periods=1):
    """First Fourier coefficient of samples over whole periods, detrended (end point
    included), the Rust engine's harmonic::analyse(samples, periods, true)."""
    n = len(q) - 1
    k = np.arange(n)
    x = q[:n] - (q[n] - q[0]) / n * k
    x = x - x.mean()
    z = np.exp(-2j * np.pi * periods * k / n)
    return 2.0 / n * np.sum(x * z)


def converged(h, tol):
    n = len(h)
    if n < 3:
        return None
    scale = abs(h[-1])
    if scale == 0.0:
        return 0.0 if abs(h[-2]) == 0.0 and abs(h[-3]) == 0.0 else None
    d1 = abs(h[-1] - h[-2]) / scale
    d0 = abs(h[-2] - h[-3]) / scale
    if d1 <= 1e-2 * tol and d0 <= 1e-1 * tol:
        return max(d1, 1e-2 * tol)
    if d1 > tol or d0 == 0.0:
        return None
    rho = d1 / d0
    if rho >= 0.9:
        return None
    tail = d1 * rho / (1.0 - rho)
    return max(tail, d1 * rho) if tail <= tol else None


def point(joint, T, w, rel_tol, M, min_periods=4, max_periods=40, window=60):
    joint.T, joint.w = T, w
    P = 2.0 * math.pi / w
    amp = T / (joint.JM * w * w)
    d = -amp if amp < joint.half else 0.0
    state = (0, np.array([0.0, 0.0, d, 0.0]))
    t = 0.0
    hist, periods, impacts = [], 0, 0
    err = None
    while periods < max_periods:
        q, imp, state = joint.period(t, P, M, state)
        t += P
        periods += 1
        hist.append(fundamental(q))
        impacts = imp
        e = converged(hist, rel_tol)
        if e is not None and periods >= min_periods:
            err = e
            break
    if err is not None:
        q1, periodic, rel_error, ipp = hist[-1], True, err, impacts
    else:
        qs, imps = [], 0
        for p in range(window):
            q, imp, state = joint.period(t, P, M, state)
            t += P
            periods += 1
            qs.append(q if p == 0 else q[1:])
            imps += imp
        qw = np.concatenate(qs)
        q1 = fundamental(qw, window)
        mid = window // 2 * M
        qa = fundamental(qw[: mid + 1], window // 2)
        qb = fundamental(qw[mid:], window - window // 2)
        periodic = False
        rel_error = abs(qa - qb) / abs(q1) if abs(q1) > 0 else 0.0
        ipp = imps / window
    np_ = q1 / T
    return {
        "torque": T, "frequency": w, "np_re": np_.real, "np_im": np_.imag,
        "amplitude": abs(q1), "periodic": periodic, "rel_error": rel_error,
        "periods": periods, "impacts_per_period": ipp,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", required=True, help="JSON list of [torque, frequency]")
    ap.add_argument("--L", type=float, default=4.0)
    ap.add_argument("--JM", type=float, default=5.0)
    ap.add_argument("--h", type=float, default=0.018)
    ap.add_argument("--eps", type=float, default=0.8)
    ap.add_argument("--rel-tol", type=float, default=1e-4)
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-14)
    ap.add_argument("--samples", type=int, default=512)
    a = ap.parse_args()
    joint = Joint(a.L, a.JM, a.h, a.eps, a.rtol, a.atol)
    total = 0.0
    for T, w in json.loads(a.points):
        t0 = time.perf_counter()
        r = point(joint, float(T), float(w), a.rel_tol, a.samples)
        r["seconds"] = time.perf_counter() - t0
        total += r["seconds"]
        print(json.dumps(r), flush=True)
    print(json.dumps({"total_seconds": total}), flush=True)


if __name__ == "__main__":
    sys.exit(main())
