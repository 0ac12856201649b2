"""Direct feedthrough of the Robot2R FMU: ddq1/ddq2 follow tau1/tau2 set at the same
communication point, while q, dq (and the motor side) do not move.

ddq = tau / J (rigid decoupled, and the next step uses the new torques), H(q)^-1
(tau - c - g) (coupled, with gravity), friction sticking below Fs and the sliding
acceleration beyond it, backlash (free play, no play, contact pushed and opened), and
the flexible joint (driven by its spring only).

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fmus_common as base
from robot2r_common import (
    BV,
    H_PLAY,
    J_RIGID,
    JM,
    KC,
    KM,
    L_DIAG,
    OUTPUTS,
    arm_matrices,
    new_robot,
    outputs,
    rigid_energy,
    set_torques,
)


# ================================================================ 3. feedthrough
def _assert_states_unchanged(before, after, what):
    moved = {n: (before[n], after[n]) for n in OUTPUTS if n not in ("ddq1", "ddq2")
             and before[n] != after[n]}
    assert not moved, f"{what}: setting the torques changed outputs other than ddq: {moved}"


def test_feedthrough_rigid_decoupled():
    inst = new_robot(params=dict(decoupled=True), inputs=dict(tau1=0.5, tau2=-0.3))
    for _ in range(5):
        inst.step(0.01)
    before = outputs(inst)
    for tau in ((-1.2, 0.8), (3.0, 0.0), (0.0, -2.5)):
        set_torques(inst, *tau)
        after = outputs(inst)
        _assert_states_unchanged(before, after, f"tau = {tau}")
        for j in (0, 1):
            got, want = after[f"ddq{j+1}"], tau[j] / J_RIGID[j]
            assert got == pytest.approx(want, rel=1e-15, abs=0), \
                f"ddq{j+1} = {got!r} after tau = {tau}, expected tau/J = {want!r}"
    # the step after the change uses the new torques, from the same time
    t, h = inst.t, 0.02
    inst.step(h)
    for j in (0, 1):
        n = j + 1
        want = before[f"q{n}"] + before[f"dq{n}"] * h + (0.0, -2.5)[j] * h * h / (2 * J_RIGID[j])
        assert inst.get(f"q{n}") == pytest.approx(want, rel=1e-12, abs=1e-16), f"q{n} at {t + h}"
    inst.free()


def test_feedthrough_rigid_coupled_with_gravity():
    """ddq = H(q)^-1 (tau - c(q, q') - g(q)) at a moving, bent state (docs/model.md sec. 1,
    computed here), for several torques set at the same communication point."""
    p = dict(g=9.81, q1_0=0.4, q2_0=-0.7, dq1_0=0.3, dq2_0=-0.5)
    inst = new_robot(params=p, inputs=dict(tau1=20.0, tau2=10.0))
    for _ in range(7):
        inst.step(0.01)
    before = outputs(inst)
    q, dq = (before["q1"], before["q2"]), (before["dq1"], before["dq2"])
    H, cg = arm_matrices(q, dq, dict(g=9.81))
    assert abs(cg[0]) > 1 and abs(cg[1]) > 1, "case setup: no bias torques"
    base.assert_close(before["energy"], rigid_energy(q, dq, dict(g=9.81)) + 0.0,
                      "energy (kinetic + gravity, V(0) = 0)", rtol=1e-12, atol=1e-12)
    for tau in ((0.0, 0.0), (5.0, -3.0), (-12.0, 40.0)):
        set_torques(inst, *tau)
        after = outputs(inst)
        _assert_states_unchanged(before, after, f"tau = {tau}")
        base.assert_close([after["ddq1"], after["ddq2"]], np.linalg.solve(H, np.array(tau) - cg),
                          f"ddq for tau = {tau}", rtol=1e-12, atol=1e-13)
    inst.free()


def test_feedthrough_friction_sticking_and_breakaway():
    """At rest, a friction joint reports ddq = 0 while |tau| <= Fs and the sliding
    acceleration (tau - K sgn(tau)) / J beyond it; with stiction (Fs1 = 6 > K = 5) a torque
    of 5.5 holds the joint exactly, also over the following step."""
    inst = new_robot(params=dict(decoupled=True, model1=1, model2=1, Fs1=6.0))
    before = outputs(inst)
    cases = [((4.9, 4.9), (0.0, 0.0)), ((5.5, -4.9), (0.0, 0.0)),
             ((6.5, -5.5), ((6.5 - KC) / 15.75, (-5.5 + KC) / 9.0)),
             ((-7.0, 6.0), ((-7.0 + KC) / 15.75, (6.0 - KC) / 9.0))]
    for tau, want in cases:
        set_torques(inst, *tau)
        after = outputs(inst)
        _assert_states_unchanged(before, after, f"tau = {tau}")
        for j in (0, 1):
            got = after[f"ddq{j+1}"]
            if want[j] == 0.0:
                assert got == 0.0, f"ddq{j+1} = {got!r} for tau = {tau}: the joint should stick"
            else:
                assert got == pytest.approx(want[j], rel=1e-14), f"ddq{j+1} for tau = {tau}"
    set_torques(inst, 5.5, 4.9)
    for _ in range(10):
        inst.step(0.01)
    o = outputs(inst)
    assert (o["q1"], o["dq1"], o["q2"], o["dq2"]) == (0.0, 0.0, 0.0, 0.0), \
        f"a torque below the static level moved the joints: {o}"
    set_torques(inst, 6.5, -5.5)
    inst.step(0.01)
    for j, tau in ((0, 6.5), (1, -5.5)):  # sliding from rest: v = (u/B)(1 - e^(-B t/J))
        u = tau - math.copysign(KC, tau)
        want = (u / BV) * (1 - math.exp(-BV * 0.01 / J_RIGID[j]))
        assert inst.get(f"dq{j+1}") == pytest.approx(want, rel=1e-9), f"dq{j+1} after breakaway"
    inst.free()


def test_feedthrough_backlash():
    """Free play (h = 0.018): the link receives no torque, ddq = 0 whatever tau. No play
    (h = 0): the motor pushes the link, ddq = tau / (J_M + L) in either direction (the
    side changes without an impact)."""
    inst = new_robot(params=dict(decoupled=True, model1=2, model2=2), inputs=dict(tau1=0.3))
    inst.step(0.01)
    before = outputs(inst)
    for tau in ((2.0, -1.0), (-3.0, 4.0)):
        set_torques(inst, *tau)
        after = outputs(inst)
        _assert_states_unchanged(before, after, f"free play, tau = {tau}")
        assert (after["ddq1"], after["ddq2"]) == (0.0, 0.0), f"free play: ddq = {after}"
    inst.free()
    inst = new_robot(params=dict(decoupled=True, model1=2, model2=2, h1=0.0, h2=0.0),
                     inputs=dict(tau1=0.3, tau2=0.2))
    inst.step(0.01)
    before = outputs(inst)
    for tau in ((2.0, -1.0), (-3.0, 4.0), (0.5, 0.5)):
        set_torques(inst, *tau)
        after = outputs(inst)
        _assert_states_unchanged(before, after, f"no play, tau = {tau}")
        for j in (0, 1):
            want = tau[j] / (JM[j] + L_DIAG[j])
            assert after[f"ddq{j+1}"] == pytest.approx(want, rel=1e-13), \
                f"no play: ddq{j+1} for tau = {tau}"
        inst.step(0.01)
        before = outputs(inst)
        assert before["impacts1"] == 0 and before["impacts2"] == 0, "impacts without play"
    inst.free()
    # In contact (h = 0.018, the impacts of tau = 0.5 have accumulated by 3.82 s): a push
    # keeps the contact, ddq = tau / (J_M + L); a pull opens it, the link gets nothing.
    inst = new_robot(params=dict(decoupled=True, model1=2), inputs=dict(tau1=0.5))
    for _ in range(40):
        inst.step(0.1)
    before = outputs(inst)
    assert before["qm1"] - before["q1"] == pytest.approx(H_PLAY / 2, rel=1e-12), "not in contact"
    for tau1, want in ((2.0, 2.0 / 15.75), (0.5, 0.5 / 15.75), (-0.5, 0.0), (-3.0, 0.0)):
        set_torques(inst, tau1, 0.0)
        after = outputs(inst)
        _assert_states_unchanged(before, after, f"contact, tau1 = {tau1}")
        assert after["ddq1"] == pytest.approx(want, rel=1e-13, abs=0), f"contact, tau1 = {tau1}"
    inst.step(0.01)  # tau1 = -3: the motor leaves, the link coasts
    o = outputs(inst)
    assert o["dq1"] == before["dq1"] and o["impacts1"] == before["impacts1"]
    assert o["dqm1"] == pytest.approx(before["dqm1"] - 3.0 * 0.01 / JM[0], rel=1e-12)
    inst.free()


def test_feedthrough_flexible():
    """The link of a flexible joint is driven by the spring only: ddq = Km (qm - q) / L
    does not move when tau changes."""
    inst = new_robot(params=dict(decoupled=True, model1=3, model2=3), inputs=dict(tau1=2.0, tau2=-1.0))
    for _ in range(3):
        inst.step(0.01)
    before = outputs(inst)
    for j in (0, 1):
        n = j + 1
        want = KM * (before[f"qm{n}"] - before[f"q{n}"]) / L_DIAG[j]
        assert abs(want) > 1e-3 and before[f"ddq{n}"] == pytest.approx(want, rel=1e-12)
    set_torques(inst, -5.0, 7.0)
    assert outputs(inst) == before, "a flexible link's outputs moved with the motor torque"
    inst.free()
