"""Variant (c) of bench/run.py: the closed loop in pure Python with scipy.

usage: python bench/scipy_loop.py --traj FILE [--stop 10] [--step 1e-3]
       [--q0 0.2,-0.3] [--method RK45] [--rtol 1e-8] [--atol 1e-10]

The same loop as the jointdf harness (Gauss-Seidel, zero-order hold): at each
communication point t_k the two first-order VSCs (Python, bench/plant.py) see the arm's
q, dq; their torques are held over [t_k, t_k+1], over which the arm's ODE is integrated
by scipy.integrate.solve_ivp (one call per communication step, as a Python user writes
it) at the FMU's tolerances (rtol 1e-8, atol 1e-10). Writes the trajectory (rows t_k:
q1 q2 dq1 dq2 tau1 tau2, float64) to --traj and prints one JSON line of timings.
"""

import time

t_start = time.perf_counter()

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import plant  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--traj", required=True)
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--q0", default="0.2,-0.3")
    ap.add_argument("--method", default="RK45")
    ap.add_argument("--rtol", type=float, default=plant.RTOL)
    ap.add_argument("--atol", type=float, default=plant.ATOL)
    a = ap.parse_args()
    q0 = [float(v) for v in a.q0.split(",")]
    n = round(a.stop / a.step)
    x = plant.initial_state(q0)
    rows = np.empty((n + 1, 6))
    nfev = 0
    t_setup = time.perf_counter()
    for k in range(n + 1):
        t = k * a.step
        tau1, _ = plant.vsc_first_order(0.0, 0.0, x[0], x[2])
        tau2, _ = plant.vsc_first_order(0.0, 0.0, x[1], x[3])
        rows[k] = (x[0], x[1], x[2], x[3], tau1, tau2)
        if k < n:
            sol = solve_ivp(plant.rhs, (t, (k + 1) * a.step), x, method=a.method,
                            rtol=a.rtol, atol=a.atol, args=(tau1, tau2))
            if not sol.success:
                raise SystemExit(f"solve_ivp failed at t = {t}: {sol.message}")
            x = sol.y[:, -1]
            nfev += sol.nfev
    t_loop = time.perf_counter()
    rows.tofile(a.traj)
    print(json.dumps({
        "setup_s": t_setup - t_start,
        "loop_s": t_loop - t_setup,
        "total_s": time.perf_counter() - t_start,
        "steps": n,
        "rhs_evals": nfev,
    }))


main()
