"""Robot2R (and VSC, PID) as FMI 3.0 Model Exchange: fmpy's CVode (relative tolerance
1e-10) on the FMI 3.0 FMU's ME interface against its Co-Simulation at a tight internal
tolerance, as tests/test_robot2r_me.py does for FMI 2.0: within 1e-6 rad over 2 s, the
same impact counts, the same stick time on the output grid; the impacts and the
sticking come from fmi3UpdateDiscreteStates at the events CVode locates on the event
indicators.

Skipped (failed under CI) when the FMUs are missing.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import FMI3_PATHS, require_fmi3_fmus

require_fmi3_fmus()

from fmpy import simulate_fmu  # noqa: E402

FMU = str(FMI3_PATHS["Robot2R"])
STOP, DT = 2.0, 1e-3
ANGLES = ("q1", "q2", "qm1", "qm2")
OUT = list(ANGLES) + ["dq1", "dq2", "impacts1", "impacts2"]

CASES = {
    "rigid": (dict(model1=0, model2=0, tau1=2.0, tau2=-1.0, g=9.81, q1_0=0.3), None),
    "friction": (dict(model1=1, model2=1, tau1=1.0, tau2=7.0, dq1_0=0.15), "stick"),
    "backlash eps 0": (dict(model1=2, model2=2, eps1=0.0, eps2=0.0, tau1=3.0, tau2=-2.0), "impact"),
    "backlash eps 0.8": (dict(model1=2, model2=2, tau1=3.0, tau2=-2.0), "impact"),
    "backlash eps 1": (dict(model1=2, model2=2, eps1=1.0, eps2=1.0, tau1=3.0, tau2=-2.0), "impact"),
    "flexible": (dict(model1=3, model2=3, tau1=5.0, tau2=-3.0), None),
}


def run(start, fmi_type):
    kw = (dict(solver="CVode", relative_tolerance=1e-10, record_events=True)
          if fmi_type == "ModelExchange" else {})
    sv = dict(start)
    if fmi_type == "CoSimulation":
        sv.update(rtol=1e-12, atol=1e-14, h_max=1e-3)
    return simulate_fmu(FMU, fmi_type=fmi_type, start_time=0.0, stop_time=STOP,
                        output_interval=DT, step_size=DT, start_values=sv, output=OUT, **kw)


@pytest.mark.parametrize("case", list(CASES))
def test_me_matches_co_simulation(case):
    start, expect = CASES[case]
    me, cs = run(start, "ModelExchange"), run(start, "CoSimulation")
    n = int(round(STOP / DT)) + 1
    assert len(cs) == n
    grid = np.arange(n) * DT
    idx = [int(np.argmin(np.abs(me["time"] - t))) for t in grid]
    assert np.allclose(me["time"][idx], grid, atol=1e-9)
    worst = max(float(np.max(np.abs(me[a][idx] - cs[a]))) for a in ANGLES)
    print(f"{case}: max |ME - CS| angle {worst:.2e} rad, impacts ME "
          f"{me['impacts1'][-1]}/{me['impacts2'][-1]} CS {cs['impacts1'][-1]}/{cs['impacts2'][-1]}")
    events = int(np.sum(np.diff(me["time"]) == 0.0))
    impacts = int(cs["impacts1"][-1] + cs["impacts2"][-1])
    assert events <= 2 * impacts + 10, f"{case}: {events} events for {impacts} impacts"
    assert worst < 1e-6, f"{case}: ME and CS differ by {worst:e} rad"
    for k in ("impacts1", "impacts2"):
        assert np.array_equal(me[k][idx], cs[k]), f"{case}: {k} differ"
    if expect == "impact":
        assert cs["impacts1"][-1] >= 1 and cs["impacts2"][-1] >= 1
    if expect == "stick":
        stuck_me = np.flatnonzero(me["dq1"][idx] == 0.0)
        stuck_cs = np.flatnonzero(cs["dq1"] == 0.0)
        assert stuck_cs.size > 0 and stuck_me.size > 0, "joint 1 never sticks"
        assert stuck_me[0] == stuck_cs[0], "stick times differ by a grid step"


@pytest.mark.parametrize("name", ["VSC", "PID"])
def test_controllers_run_as_model_exchange(name):
    """The controllers' ME interface under CVode: runs to the end, finite outputs."""
    r = simulate_fmu(str(FMI3_PATHS[name]), fmi_type="ModelExchange", solver="CVode",
                     stop_time=0.5, output_interval=DT,
                     start_values=dict(q_ref=0.3))
    assert len(r) > 100
    for k in r.dtype.names:
        assert np.all(np.isfinite(r[k].astype(float))), k
