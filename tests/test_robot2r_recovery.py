"""Failed steps of the Robot2R FMU and the recovery from them.

- the internal step budget (max_steps, a stiff flexible joint): fmi2Discard with a
  message saying why, fmi2LastSuccessfulTime in [t, t + h) at a consistent state (the
  exact motion), stepFailed refuses doStep, getters work, and fmi2SetFMUstate recovers
  bit-identically;
- a non-finite motion (a torque of 1e308): fmi2Error with a message, further doSteps
  refused, getters work, fmi2SetFMUstate recovers;
- fmi2Reset after a discard restores the defaults.

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import math
import re

import pytest

from robot2r_common import (
    J_RIGID,
    LOG,
    REAL_OUTPUTS,
    _prepare_models,
    new_robot,
    out_tuple,
    outputs,
    raw_do_step,
    run_isolated,
    set_torques,
    show,
)

from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2LastSuccessfulTime, fmi2OK


# ================================================================ 5. step budget
BUDGET_CASES = {
    # h_max = 0.01 forces at least 100 internal steps over 1 s: 20 cannot do it, while a
    # 0.1 s step fits. The arm is the decoupled rigid one: q(t) has a closed form.
    "max_steps=20": dict(params=dict(decoupled=True, max_steps=20), tau=(0.5, -0.3),
                         ok_step=0.1, big_step=1.0),
    # a single internal step per doStep: 1 s is out of reach, a tiny step is not
    "max_steps=1": dict(params=dict(decoupled=True, max_steps=1), tau=(0.5, -0.3),
                        ok_step=2e-5, big_step=1.0),
    # Km = 1e8: omega ~ 6700 rad/s, the explicit integrator needs h < ~5e-4 for
    # stability, so 0.05 s cannot be done in 10 steps while 1e-4 s can.
    "stiff-flexible": dict(params=dict(model1=3, model2=3, Km1=1e8, Km2=1e8, max_steps=10),
                           tau=(0.5, -0.3), ok_step=1e-4, big_step=0.05),
}


def _budget_child(case):
    c = BUDGET_CASES[case]
    inst = new_robot(params=c["params"], inputs=dict(tau1=c["tau"][0], tau2=c["tau"][1]))
    ref = new_robot(params=c["params"], inputs=dict(tau1=c["tau"][0], tau2=c["tau"][1]))
    h_ok, h_big = c["ok_step"], c["big_step"]
    r = {}
    for x in (inst, ref):
        x.step(h_ok)
    t = inst.t
    state = inst.fmu.getFMUstate()
    before = outputs(inst)
    mark = len(LOG)
    r["status"] = raw_do_step(inst, t, h_big)
    r["messages"] = LOG[mark:]
    r["t"], r["h"] = t, h_big
    r["last_ok"] = inst.fmu.getRealStatus(fmi2LastSuccessfulTime)
    r["at_discard"] = outputs(inst)  # getters work in stepFailed
    r["before"] = before
    mark = len(LOG)
    r["again_status"] = raw_do_step(inst, r["last_ok"], h_ok)
    r["again_messages"] = LOG[mark:]
    r["again_outputs"] = outputs(inst)
    # recover: back to the state saved at t, then go on in steps that fit the budget
    inst.fmu.setFMUstate(state)
    r["restored"] = outputs(inst)
    recovered, reference = [], []
    for _ in range(3):
        inst.step(h_ok)
        ref.step(h_ok)
        recovered.append(out_tuple(inst))
        reference.append(out_tuple(ref))
    r["recovered"], r["reference"] = recovered, reference
    r["t_end"] = inst.t
    inst.fmu.freeFMUstate(state)
    inst.free()
    ref.free()
    return r


@pytest.mark.parametrize("case", list(BUDGET_CASES))
def test_step_budget_discard_and_recovery(case):
    _prepare_models()
    r = run_isolated(_budget_child, case)
    shown = show(r["messages"])
    assert r["status"] == fmi2Discard, f"doStep status {r['status']}, expected fmi2Discard:\n{shown}"
    discards = [mm for mm in r["messages"] if mm[1] == fmi2Discard]
    assert discards, f"fmi2Discard without a message (docs/fmus.md: discards are always logged):\n{shown}"
    assert re.search(r"budget|max_steps", discards[0][3]), f"the message does not say why:\n{shown}"
    t, h, last = r["t"], r["h"], r["last_ok"]
    assert t <= last < t + h, f"fmi2LastSuccessfulTime = {last!r} outside [{t}, {t + h})"
    o = r["at_discard"]
    assert all(math.isfinite(o[n]) for n in REAL_OUTPUTS), f"non-finite outputs after discard: {o}"
    if case.startswith("max_steps"):  # the state at lastSuccessfulTime is the exact motion
        assert last > t, "no progress at all"
        for j in (0, 1):
            want = BUDGET_CASES[case]["tau"][j] * last**2 / (2 * J_RIGID[j])
            assert o[f"q{j+1}"] == pytest.approx(want, rel=1e-9, abs=1e-15), \
                f"q{j+1} at lastSuccessfulTime"
    # stepFailed: doStep refused, with a message; the outputs stay readable and unchanged
    assert r["again_status"] == fmi2Error, f"doStep after a discard: status {r['again_status']}"
    assert any(mm[1] == fmi2Error for mm in r["again_messages"]), "refused doStep without message"
    assert r["again_outputs"] == o
    # fmi2SetFMUstate recovers, bit-identical to an instance that never failed
    assert r["restored"] == r["before"]
    assert r["recovered"] == r["reference"], "the recovered instance differs from a fresh run"
    assert r["t_end"] == pytest.approx(t + 3 * BUDGET_CASES[case]["ok_step"])


# ======================================================= a non-finite motion; fmi2Reset
def _nonfinite_state_child():
    inst = new_robot(params=dict(decoupled=True), inputs=dict(tau1=1e308, tau2=-1e308))
    state = inst.fmu.getFMUstate()
    mark = len(LOG)
    r = {"status": raw_do_step(inst, 0.0, 1.0), "messages": LOG[mark:]}
    r["q1"] = inst.get("q1")  # fmi2GetReal is legal in the error state
    r["again"] = raw_do_step(inst, 0.0, 0.01)
    inst.fmu.setFMUstate(state)
    set_torques(inst, 0.5, -0.3)
    r["after_restore"] = raw_do_step(inst, 0.0, 0.01)
    r["q1_restored"] = inst.get("q1")
    inst.fmu.freeFMUstate(state)
    inst.free()
    return r


def test_non_finite_motion_is_an_error_and_set_state_recovers():
    """A finite but absurd torque (1e308) overflows the state: fmi2Error with a message
    (never NaN outputs with fmi2OK, never a crash); further doSteps are refused; getters
    work; fmi2SetFMUstate recovers."""
    _prepare_models()
    r = run_isolated(_nonfinite_state_child)
    assert r["status"] == fmi2Error, f"doStep status {r['status']}:\n{show(r['messages'])}"
    assert any(m[1] == fmi2Error and m[3].strip() for m in r["messages"]), show(r["messages"])
    assert math.isfinite(r["q1"])
    assert r["again"] == fmi2Error
    assert r["after_restore"] == fmi2OK
    assert r["q1_restored"] == pytest.approx(0.5 * 0.01**2 / (2 * 15.75), rel=1e-12)


def test_reset_after_discard_restores_the_defaults():
    """fmi2Reset from stepFailed: the instance is as new; without setting anything the
    defaults are back (max_steps = 100000), and the same 1 s step now succeeds."""
    inst = new_robot(params=dict(decoupled=True, max_steps=1), inputs=dict(tau1=0.5))
    assert raw_do_step(inst, 0.0, 1.0) == fmi2Discard
    inst.fmu.reset()
    inst.t = 0.0
    inst.initialize(dict(tau1=0.5))
    assert inst.get("max_steps") == 100000 and not inst.get("decoupled")
    assert raw_do_step(inst, 0.0, 1.0) == fmi2OK
    # the coupled default arm from rest: energy = work of the torque
    assert inst.get("energy") == pytest.approx(0.5 * inst.get("q1"), rel=1e-9)
    inst.free()
