"""Robot2R as Model Exchange: fmpy's CVode (relative tolerance 1e-10) on the
FMU's ME interface against the same FMU's Co-Simulation at a tight internal tolerance,
for every joint model, with constant torques that make friction joints stick and slip
and backlash joints hit: trajectories within 1e-6 rad over 2 s, the same impact counts,
the same stick times (on the output grid); and fmpy's validate_fmu and fmutool's check.

Skipped (failed under CI) when the built FMU does not declare ModelExchange yet.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import require_fmus, under_ci

require_fmus()

import robot2r_common as rc  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

FMU = str(rc.ROBOT_FMU)
if read_model_description(FMU).modelExchange is None:
    reason = "Robot2R.fmu declares no ModelExchange (build the ME export layer first)"
    if under_ci():
        pytest.fail(reason, pytrace=False)
    pytest.skip(reason, allow_module_level=True)

STOP, DT = 2.0, 1e-3
ANGLES = ("q1", "q2", "qm1", "qm2")
OUT = list(ANGLES) + ["dq1", "dq2", "impacts1", "impacts2"]

# joint model code -> (start values, what must happen)
CASES = {
    "rigid": (dict(model1=0, model2=0, tau1=2.0, tau2=-1.0, g=9.81, q1_0=0.3), None),
    # joint 1 slides against a torque below Fs and sticks; joint 2 breaks away at once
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
    res = simulate_fmu(FMU, fmi_type=fmi_type, start_time=0.0, stop_time=STOP,
                       output_interval=DT, step_size=DT, start_values=sv, output=OUT, **kw)
    return res


# The backlash cases at 0 < eps < 1 end accumulating impact sequences (both joints at
# once on the coupled arm, 0.637 s at eps 0.8): the same counts need the relative motor
# states (CVode's error in qm - q is then ~rtol h/2, not ~rtol |q|) and a merge of the
# sequence where the rebounds are still well resolved (ACCUMULATION_TIME, 1e-4 s).
PARAMS = list(CASES)


@pytest.mark.parametrize("case", PARAMS)
def test_me_matches_co_simulation(case):
    start, expect = CASES[case]
    me, cs = run(start, "ModelExchange"), run(start, "CoSimulation")
    n = int(round(STOP / DT)) + 1
    assert len(cs) == n
    # ME may record extra points at events: compare on the output grid.
    grid = np.arange(n) * DT
    idx = [int(np.argmin(np.abs(me["time"] - t))) for t in grid]
    assert np.allclose(me["time"][idx], grid, atol=1e-9)
    worst = max(float(np.max(np.abs(me[a][idx] - cs[a]))) for a in ANGLES)
    print(f"{case}: max |ME - CS| angle {worst:.2e} rad, impacts ME "
          f"{me['impacts1'][-1]}/{me['impacts2'][-1]} CS {cs['impacts1'][-1]}/{cs['impacts2'][-1]}")
    # fmpy records each event twice at its time (before and after the update)
    events = int(np.sum(np.diff(me["time"]) == 0.0))
    impacts = int(cs["impacts1"][-1] + cs["impacts2"][-1])
    print(f"{case}: {events} events")
    # nothing crawls: two events per rebound (the impact, its apex), a few for contacts
    # and stick/slip changes; a chattering forced impact would be one per CVode step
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
        assert cs["dq2"][-1] != 0.0, "joint 2 slips"


def test_eps08_sequences_agree_at_tighter_tolerances_and_stay_in_the_play():
    """The accumulating eps 0.8 run at rtol 1e-11 and 1e-12 as well: the same impact
    counts as CS and closer trajectories (the agreement is CVode's error, not a tuned
    coincidence at one tolerance), the motors never out of the play, events bounded."""
    start = CASES["backlash eps 0.8"][0]
    cs = run(start, "CoSimulation")
    assert cs["impacts1"][-1] > 20, "no accumulating sequence in the run"
    grid = np.arange(len(cs)) * DT
    last = None
    for rtol in (1e-11, 1e-12):
        me = simulate_fmu(FMU, fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=rtol, record_events=True, stop_time=STOP,
                          output_interval=DT, start_values=start, output=OUT)
        idx = np.array([int(np.argmin(np.abs(me["time"] - t))) for t in grid])
        worst = max(float(np.max(np.abs(me[a][idx] - cs[a]))) for a in ANGLES)
        print(f"rtol {rtol:g}: max |ME - CS| {worst:.2e} rad")
        for k in ("impacts1", "impacts2"):
            assert np.array_equal(me[k][idx], cs[k]), f"rtol {rtol:g}: {k} differ"
        assert worst < 1e-8, f"rtol {rtol:g}: ME and CS differ by {worst:e} rad"
        if last is not None:
            assert worst < last, "a tighter tolerance did not bring ME closer to CS"
        last = worst
        for j in ("1", "2"):
            out = np.max(np.abs(me["q" + j] - me["qm" + j])) - 0.5 * 0.018
            assert out < 1e-12, f"joint {j} left its play by {out:e} rad"
        events = int(np.sum(np.diff(me["time"]) == 0.0))
        impacts = int(cs["impacts1"][-1] + cs["impacts2"][-1])
        assert events <= 2 * impacts + 10, f"{events} events for {impacts} impacts"


def test_validate_fmu_and_fmutool_check():
    problems = validate_fmu(FMU)
    assert problems == [], "\n".join(problems)
    fmutool = Path(sys.executable).parent / "fmutool"
    if not fmutool.exists():
        fmutool = shutil.which("fmutool")
    assert fmutool, "fmutool (fmu-manipulation-toolbox) is not installed in this environment"
    out = subprocess.run([str(fmutool), "-input", FMU, "-check"], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
