"""FMU state and direct feedthrough of the VSC and PID FMUs.

- fmi2GetFMUstate/fmi2SetFMUstate and serialize/deserialize round trips (in the same
  instance and into another one) replay bit-identical outputs; the PID's integral is
  restored; the state includes the inputs and tunable parameters (FMI 2.0 sec. 2.1.8);
- direct feedthrough: tau (and the VSC's sigma) follow the inputs and a tunable gain set
  at the same communication point, each input the formula depends on.

Helpers: fmus_common.py (importing it skips this module when an FMU is missing).
"""

from __future__ import annotations

import math

import pytest

from fmus_common import (
    FMU_NAMES,
    INIT_INPUTS,
    PID_PARAMS,
    VSC_INPUTS,
    Instance,
    assert_close,
    expected_tau_now,
    new_instance,
    pid_tau,
    vsc_sigma,
    vsc_tau,
)


# ================================================================= 5. FMU state
def _drive(inst: Instance, name, k0, n, h):
    """Set inputs (a function of the step index), read tau, step: n steps from k0."""
    taus = []
    for k in range(k0, k0 + n):
        tk = k * h
        u = {"q_ref": 0.5 * math.sin(0.7 * tk) + 0.2, "dq_ref": 0.35 * math.cos(0.7 * tk),
             "q": 0.1 * math.cos(1.9 * tk), "dq": -0.19 * math.sin(1.9 * tk)}
        if name == "VSC":
            u.update(ddq_ref=-0.245 * math.sin(0.7 * tk), ddq=-0.361 * math.cos(1.9 * tk))
        inst.set(**u)
        taus.append(inst.get("tau"))
        inst.fmu.doStep(currentCommunicationPoint=tk, communicationStepSize=h)
    inst.t = (k0 + n) * h
    return taus


STATE_PARAMS = {"VSC": dict(order=2, K=0.7, tau_max=50.0, c=1.0, xi=0.6, omega_n=3.0),
                "PID": dict(Kp=2.0, Ki=3.0, Kd=0.5, tau_max=100.0)}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_state_roundtrip_get_set_and_serialize(name):
    h, n1, n2 = 0.01, 100, 60
    params = STATE_PARAMS[name]
    inst = new_instance(name, params=params)
    _drive(inst, name, 0, n1, h)
    state = inst.fmu.getFMUstate()
    reference = _drive(inst, name, n1, n2, h)

    inst.fmu.setFMUstate(state)
    replay = _drive(inst, name, n1, n2, h)
    assert replay == reference, "outputs after setFMUstate differ from the first run"

    blob = inst.fmu.serializeFMUstate(state)
    assert isinstance(blob, bytes) and len(blob) > 0
    state2 = inst.fmu.deSerializeFMUstate(blob)
    inst.fmu.setFMUstate(state2)
    replay2 = _drive(inst, name, n1, n2, h)
    assert replay2 == reference, "outputs after deserialize+setFMUstate differ"

    # the blob carries the state into another instance (same parameters)
    other = new_instance(name, params=params)
    state3 = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(state3)
    replay3 = _drive(other, name, n1, n2, h)
    assert replay3 == reference, "outputs of another instance after deserialize differ"

    if name == "PID":  # the integral is the state that matters: check it was restored
        e = [0.5 * math.sin(0.7 * k * h) + 0.2 - 0.1 * math.cos(1.9 * k * h) for k in range(n1)]
        integral = h * sum(e)
        assert abs(integral) > 0.05
        fresh = new_instance(name, params=params)
        fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
        u = dict(q_ref=0.4, dq_ref=0.0, q=0.0, dq=0.0)
        fresh.set(**u)
        assert_close(fresh.get("tau"), pid_tau(params, u, integral),
                     "PID tau right after restoring (integral from the state)", rtol=1e-9)
        fresh.free()
    for s in (state, state2):
        inst.fmu.freeFMUstate(s)
    other.fmu.freeFMUstate(state3)
    inst.free()
    other.free()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_state_restores_inputs_and_tunable_parameters(name):
    """FMI 2.0 sec. 2.1.8: the FMU state includes parameter and input values. After
    setFMUstate, without setting anything, the outputs are those at capture time."""
    h = 0.01
    inst = new_instance(name, params=STATE_PARAMS[name])
    _drive(inst, name, 0, 20, h)
    tau_at_capture = inst.get("tau")
    state = inst.fmu.getFMUstate()
    gain = "K" if name == "VSC" else "Kp"
    inst.set(**{gain: 9.0, "q_ref": -1.0})
    inst.step(h)
    assert inst.get("tau") != tau_at_capture
    inst.fmu.setFMUstate(state)
    assert inst.get(gain) == STATE_PARAMS[name][gain], f"{gain} not restored"
    assert inst.get("tau") == tau_at_capture, "tau right after setFMUstate differs"
    inst.fmu.doStep(currentCommunicationPoint=20 * h, communicationStepSize=h)  # time restored
    inst.fmu.freeFMUstate(state)
    inst.free()


# ================================================================ 6. feedthrough
@pytest.mark.parametrize("name,order", [("VSC", 1), ("VSC", 2), ("PID", None)])
def test_direct_feedthrough(name, order):
    params = dict(order=order, K=3.0, tau_max=100.0) if name == "VSC" else PID_PARAMS
    inst = new_instance(name, params=params, inputs=INIT_INPUTS[name])
    inst.step(0.01)
    inst.step(0.01)
    t = 0.02
    e0 = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    integral = 2 * 0.01 * e0 if name == "PID" else 0.0
    u1 = dict(INIT_INPUTS[name])
    tau0 = inst.get("tau")
    assert_close(tau0, expected_tau_now(name, params, u1, integral), "tau before the change")
    u2 = {**u1, "q_ref": -0.2, "dq_ref": 0.4, "q": 0.05}
    if name == "VSC":
        u2.update(ddq_ref=0.3, ddq=-0.1)
    inst.set(**u2)
    tau1 = inst.get("tau")
    assert tau1 != tau0, "tau did not change when the inputs changed (no direct feedthrough)"
    assert_close(tau1, expected_tau_now(name, params, u2, integral), "tau after the change")
    if name == "VSC":
        assert_close(inst.get("sigma"), vsc_sigma(params, u2), "sigma after the change")
        # one input at a time: each one the formula depends on moves tau
        for var in (VSC_INPUTS if order == 2 else ("q_ref", "dq_ref", "q", "dq")):
            inst.set(**{var: u2[var] + 0.01})
            assert_close(inst.get("tau"), vsc_tau(params, {**u2, var: u2[var] + 0.01}),
                         f"tau after changing {var} alone")
            inst.set(**{var: u2[var]})
    # a tunable parameter changed at the same communication point acts at once too
    gain = "K" if name == "VSC" else "Kp"
    inst.set(**{gain: 1.5})
    assert_close(inst.get("tau"),
                 expected_tau_now(name, {**params, gain: 1.5}, u2, integral),
                 f"tau after changing the tunable {gain}")
    # and the step after it starts from the same time
    inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
    inst.free()
