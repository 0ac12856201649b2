"""FMU state, determinism and event logging of the Robot2R FMU.

- FMU state round trips for every joint model (with backlash impacts and stick-slip),
  in the same instance and through serialization into another one: bit-identical; the
  state includes the time and the torques (FMI 2.0 sec. 2.1.8);
- determinism: two instances with the same inputs, stepped in turns with a third in
  between, are bit-identical;
- logEvents (fmi2SetDebugLogging) reports every backlash impact; off, nothing.

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import re

import pytest

from robot2r_common import (
    OUTPUTS,
    _torque,
    new_robot,
    out_tuple,
    raw_do_step,
    set_torques,
    show,
)

from fmpy.fmi2 import fmi2OK  # after the FMU check: the import above


# ================================================================= 6. FMU state
def _drive(inst, model, k0, n, h):
    """Set the torques (a function of the step index), read all outputs, step."""
    rows = []
    for k in range(k0, k0 + n):
        tk = k * h
        set_torques(inst, *_torque(model, tk))
        rows.append(out_tuple(inst))
        inst.fmu.doStep(currentCommunicationPoint=tk, communicationStepSize=h)
    inst.t = (k0 + n) * h
    rows.append(out_tuple(inst))
    return rows


def _state_params(model):
    p = dict(model1=model, model2=model, q1_0=0.2, dq2_0=0.3)
    if model == 2:
        p.update(eps1=0.8, eps2=0.8)
    return p


@pytest.mark.parametrize("model", [0, 1, 2, 3], ids=["rigid", "friction", "backlash", "flexible"])
def test_state_roundtrip_get_set_and_serialize(model):
    h, n1, n2 = 0.01, 40, 120
    inst = new_robot(params=_state_params(model))
    _drive(inst, model, 0, n1, h)
    state = inst.fmu.getFMUstate()
    reference = _drive(inst, model, n1, n2, h)
    i1, i2 = OUTPUTS.index("impacts1"), OUTPUTS.index("impacts2")
    if model == 2:
        assert reference[-1][i1] > reference[0][i1] + 2 and reference[-1][i2] > reference[0][i2] + 2, \
            f"case setup: too few impacts in the window: {reference[0][i1:]} -> {reference[-1][i1:]}"
    if model == 1:
        dq1 = [row[OUTPUTS.index("dq1")] for row in reference]
        assert any(v == 0.0 for v in dq1) and any(v != 0.0 for v in dq1), "case setup: no stick-slip"
    assert len(set(reference)) > n2 // 2, "case setup: the outputs hardly change"

    inst.fmu.setFMUstate(state)
    replay = _drive(inst, model, n1, n2, h)
    assert replay == reference, _first_difference(replay, reference, "after setFMUstate")

    blob = inst.fmu.serializeFMUstate(state)
    other = new_robot()  # default parameters: the state carries the parameters
    state2 = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(state2)
    assert other.get("model1") == model and other.get("q1_0") == 0.2
    replay2 = _drive(other, model, n1, n2, h)
    assert replay2 == reference, _first_difference(replay2, reference, "in another instance "
                                                   "after serialize/deserialize")
    inst.fmu.freeFMUstate(state)
    other.fmu.freeFMUstate(state2)
    inst.free()
    other.free()


def _first_difference(rows, reference, what):
    for k, (a, b) in enumerate(zip(rows, reference)):
        if a != b:
            diff = {n: (x, y) for n, x, y in zip(OUTPUTS, a, b) if x != y}
            return f"outputs {what} differ first at row {k}: (got, expected) {diff}"
    return f"outputs {what}: {len(rows)} rows, expected {len(reference)}"


def test_state_restores_time_and_torques():
    """FMI 2.0 sec. 2.1.8: the state includes the inputs: after setFMUstate without any
    set, ddq is that of the torques at capture time, and doStep continues from its time."""
    inst = new_robot(params=dict(model1=2, model2=1))
    _drive(inst, 2, 0, 30, 0.01)
    set_torques(inst, 1.5, -2.0)
    at_capture = out_tuple(inst)
    state = inst.fmu.getFMUstate()
    set_torques(inst, -4.0, 3.0)
    inst.step(0.01)
    inst.step(0.01)
    assert out_tuple(inst) != at_capture
    inst.fmu.setFMUstate(state)
    assert inst.get("tau1") == 1.5 and inst.get("tau2") == -2.0
    assert out_tuple(inst) == at_capture
    assert raw_do_step(inst, 0.30, 0.01) == fmi2OK
    inst.fmu.freeFMUstate(state)
    inst.free()


# ================================================================ 8. determinism
@pytest.mark.parametrize("models", [(0, 0), (1, 1), (2, 2), (3, 3), (2, 1), (1, 3)],
                         ids=lambda m: f"{m[0]}{m[1]}")
def test_two_instances_are_bit_identical(models):
    """Two instances with the same parameters and inputs, stepped in turns (a third
    with other inputs stepped in between), give bit-identical outputs."""
    p = dict(model1=models[0], model2=models[1], q2_0=0.5, dq1_0=0.4)
    a, b, c = new_robot(params=p), new_robot(params=p), new_robot(params=p)
    h = 0.01
    impacts = 0
    for k in range(150):
        tau = _torque(models[0], k * h)
        for x in (a, b):
            set_torques(x, *tau)
        set_torques(c, -tau[1], tau[0])
        assert out_tuple(a) == out_tuple(b), f"instances differ at step {k} (after set)"
        for x in (a, c, b):
            x.step(h)
        oa = out_tuple(a)
        assert oa == out_tuple(b), f"instances differ after step {k}"
        impacts = oa[OUTPUTS.index("impacts1")] + oa[OUTPUTS.index("impacts2")]
    if 2 in models:
        assert impacts > 0, "case setup: no impacts"
    assert out_tuple(c) != out_tuple(a), "case setup: the third instance is not different"
    for x in (a, b, c):
        x.free()


# ============================================================ logging of events
def test_log_events_report_every_impact():
    """logEvents (switched on by fmi2SetDebugLogging) reports the backlash impacts of each
    step; the counts in the messages add up to impacts1/impacts2. Off: no messages."""
    inst = new_robot(params=dict(decoupled=True, model1=2, model2=2),
                     inputs=dict(tau1=0.5, tau2=-0.5))
    for _ in range(100):
        inst.step(0.01)
    assert not inst.logs(), f"logging is off, yet: {inst.logs()[:3]}"
    inst.fmu.setDebugLogging(True, ["logEvents"])
    mark = len(inst.logs())
    before = (inst.get("impacts1"), inst.get("impacts2"))
    for _ in range(200):
        inst.step(0.01)
    after = (inst.get("impacts1"), inst.get("impacts2"))
    msgs = [m for m in inst.logs()[mark:] if m[2] == "logEvents"]
    assert after[0] - before[0] >= 3, "case setup: too few impacts"
    for j in (0, 1):
        counted = sum(int(x.group(1)) for m in msgs
                      for x in [re.search(rf"joint {j + 1}: (\d+) impact", m[3])] if x)
        assert counted == after[j] - before[j], (
            f"joint {j + 1}: logEvents report {counted} impacts, impacts{j + 1} grew by "
            f"{after[j] - before[j]}:\n{show(msgs[:10])}")
    inst.free()
