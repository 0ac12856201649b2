"""The FMU Compliance Checker (`$FMUCHECK`, see fmi_tools.py) on each FMU, each interface
on its own (`-k cs`, `-k me`; without `-k` it checks both, its ME run a forward Euler),
at log level 3 (warnings): no warning, no error. And a forced Co-Simulation run of
Robot2R (constant torques from an input file) against an independent solution of the
arm's equations (docs/model.md sec. 1, written in robot2r_common.py, integrated by scipy).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import FMU_PATHS, require_fmus

require_fmus()

from fmi_tools import load_csv, run, tool  # noqa: E402
from robot2r_common import arm_matrices  # noqa: E402


def fmucheck(tmp_path, fmu: str, kind: str, *extra) -> tuple:
    """fmuCheck's report (its log file, level 3) and its result CSV."""
    out, log = tmp_path / f"{fmu}_{kind}.csv", tmp_path / f"{fmu}_{kind}.log"
    run([tool("FMUCHECK"), "-l", "3", "-k", kind, "-o", out, "-e", log, "-t", tmp_path,
         *extra, FMU_PATHS[fmu]], tmp_path)
    return log.read_text(), out


@pytest.mark.parametrize("kind", ["cs", "me"])
@pytest.mark.parametrize("fmu", sorted(FMU_PATHS))
def test_fmucheck_finds_no_warning_and_no_error(fmu, kind, tmp_path):
    report, out = fmucheck(tmp_path, fmu, kind, "-h", "1e-3", "-s", "1")
    assert "\t0 Warning(s)" in report and "\t0 Error(s)" in report, report[-3000:]
    flagged = [ln for ln in report.splitlines()
               if ("WARNING" in ln.upper() or "ERROR" in ln.upper())
               and "0 warning" not in ln.lower() and "0 error" not in ln.lower()]
    assert not flagged, "\n".join(flagged)
    assert len(load_csv(out)["time"]) > 10


def test_fmucheck_forced_cs_run_against_the_arm_equations(tmp_path):
    """Robot2R's defaults (rigid coupled arm, g = 0, at rest at 0) under tau = (1, -0.5)
    N.m for 2 s, communication step 1 ms, every step written (-n 0)."""
    tau = np.array([1.0, -0.5])
    inputs = tmp_path / "torques.csv"
    inputs.write_text(f"time,tau1,tau2\n0,{tau[0]},{tau[1]}\n2,{tau[0]},{tau[1]}\n")
    report, out = fmucheck(tmp_path, "Robot2R", "cs", "-h", "1e-3", "-s", "2", "-n", "0",
                           "-i", inputs)
    assert "\t0 Warning(s)" in report and "\t0 Error(s)" in report, report[-3000:]
    res = load_csv(out)

    def rhs(_t, x):
        q, dq = x[:2], x[2:]
        h, c = arm_matrices(q, dq)
        return np.concatenate([dq, np.linalg.solve(h, tau - c)])

    exact = solve_ivp(rhs, (0.0, 2.0), np.zeros(4), t_eval=res["time"], rtol=1e-12,
                      atol=1e-14, method="DOP853")
    assert exact.success
    assert abs(res["q1"][-1]) > 0.05 and abs(res["q2"][-1]) > 0.05  # the arm moved
    for i, q in enumerate(("q1", "q2", "dq1", "dq2")):
        assert np.max(np.abs(res[q] - exact.y[i])) <= 1e-8, q
