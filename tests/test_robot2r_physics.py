"""Independent physical truths of the Robot2R FMU (docs/model.md sec. 1-2), computed here.

- energy: conserved by the frictionless rigid arm (with and without gravity; the
  energy output is 1/2 q'^T H q' + V), by elastic backlash and undamped flexible joints;
  never increasing with friction, inelastic impacts or damping;
- the momentum conjugate to q1 of the coupled arm (Noether): P1 = tau1 t through
  impacts, sticking and springs;
- a stuck joint of the coupled arm holds until the computed breakaway;
- one impact bracketed by bisection obeys the generalized impact law (impulse, the
  restitution factor, the energy lost);
- degenerate joints (no play, no friction, a stiff spring) move as the rigid arm.

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import numpy as np
import pytest

import fmus_common as base
from robot2r_common import (
    FS,
    H_PLAY,
    JM,
    M1,
    M2,
    R1,
    R2,
    _torque,
    arm_matrices,
    close,
    new_robot,
    outputs,
    raw_do_step,
    rigid_energy,
    set_torques,
    simulate,
)

from fmpy.fmi2 import fmi2OK  # after the FMU check: the import above


# =================================================================== 7. energy
def test_energy_conserved_frictionless_rigid_coupled():
    """Zero torque, initial velocities: the energy output is docs/model.md's 1/2 q'^T H q'
    (computed here from the outputs) and stays constant to 1e-7 relative over 5 s, with
    and without gravity."""
    for p in (dict(dq1_0=1.0, dq2_0=-2.0), dict(dq1_0=1.0, dq2_0=-2.0, g=9.81, q1_0=0.3)):
        r = simulate(p, stop=5.0)
        mine = np.array([rigid_energy((a, b), (c, d), p)
                         for a, b, c, d in zip(r["q1"], r["q2"], r["dq1"], r["dq2"])])
        close(r["energy"], mine, f"energy output vs 1/2 q'Hq' + V ({p})", tol=1e-12)
        e0 = r["energy"][0]
        base.assert_close(e0, rigid_energy((p.get("q1_0", 0.0), 0.0), (1.0, -2.0), p),
                          "initial energy", rtol=1e-14)
        drift = np.max(np.abs(r["energy"] - e0)) / abs(e0)
        assert drift < 1e-7, f"energy drift {drift:.2e} over 5 s ({p})"
        assert np.ptp(r["q2"]) > 1.0, "case setup: the arm hardly moved"


ENERGY_CASES = [
    # (id, parameters, conserved?)
    ("friction-both", dict(model1=1, model2=1), False),
    ("friction-rigid", dict(model1=1, model2=0), False),
    ("friction-stiction", dict(model1=1, model2=1, Fs1=7.0, Fs2=6.0, Kc2=3.0), False),
    ("backlash-friction", dict(model1=2, model2=1), False),
    ("backlash-inelastic", dict(model1=2, model2=2, eps1=0.8, eps2=0.3), False),
    ("backlash-elastic", dict(model1=2, model2=2, eps1=1.0, eps2=1.0), True),
    ("flexible-damped", dict(model1=3, model2=3), False),
    ("flexible-undamped", dict(model1=3, model2=3, Bm1=0.0, Bm2=0.0), True),
    ("backlash-elastic-gravity", dict(model1=2, model2=2, eps1=1.0, eps2=1.0, g=9.81), True),
    ("flexible-undamped-gravity", dict(model1=3, model2=3, Bm1=0.0, Bm2=0.0, g=9.81), True),
    ("friction-gravity", dict(model1=1, model2=1, g=9.81, Fs1=60.0, Kc1=50.0, Fs2=30.0, Kc2=25.0),
     False),
]


@pytest.mark.parametrize("params,conserved", [c[1:] for c in ENERGY_CASES],
                         ids=[c[0] for c in ENERGY_CASES])
def test_energy_without_input_power(params, conserved):
    """Zero torque on the coupled arm moving from (dq1_0, dq2_0) = (1, -2): with friction
    or inelastic impacts the energy never increases (and friction brings every friction
    joint exactly to rest); elastic impacts and an undamped spring conserve it."""
    p = dict(dq1_0=1.0, dq2_0=-2.0, **params)
    r = simulate(p, stop=5.0)
    e = r["energy"]
    e0 = e[0]
    assert e0 == pytest.approx(rigid_energy((0.0, 0.0), (1.0, -2.0)), rel=1e-14), \
        "initial energy (motor sides start with the link velocity)"
    if params.get("model1") == 2:
        assert r["impacts1"][-1] > 0, "case setup: no impacts"
    if conserved:
        drift = np.max(np.abs(e - e0)) / e0
        assert drift < 1e-7, f"energy drift {drift:.2e}"
        return
    rise = np.max(np.diff(e)) / e0
    assert rise <= 1e-9, f"the energy increased by {rise:.2e} E0 in one step"
    assert e[-1] < (1 - 1e-3) * e0, "case setup: nothing was dissipated"
    for j in (1, 2):
        if params.get(f"model{j}") == 1 and params.get(f"model{3 - j}") == 1:
            assert r[f"dq{j}"][-1] == 0.0, f"friction joint {j} is not exactly at rest"


# ============================================== more independent truths (coupled arm)
MOMENTUM_CASES = [
    # (joint 1, joint 2, extra parameters): joint 1 frictionless, its motor undamped
    ("rigid-rigid", 0, 0, {}),
    ("rigid-friction", 0, 1, {}),
    ("backlash-backlash", 2, 2, dict(eps1=0.8, eps2=0.5)),
    ("backlash-friction", 2, 1, {}),
    ("flexible-backlash", 3, 2, dict(Bm1=0.0)),
    ("rigid-flexible", 0, 3, {}),
]


@pytest.mark.parametrize("model1,model2,extra", [c[1:] for c in MOMENTUM_CASES],
                         ids=[c[0] for c in MOMENTUM_CASES])
def test_joint1_momentum_of_the_coupled_arm(model1, model2, extra):
    """With g = 0 the arm is invariant under a rotation of link 1 together with motor 1
    (Noether): the momentum conjugate to q1, P1 = (L(q) q')_1 + J_1M qm1' (motor locked:
    H11 q1' + H12 q2'), obeys dP1/dt = tau1 through impacts, sticking of joint 2 (its
    friction is internal) and the spring of a flexible joint: P1 = tau1 t. This checks the
    generalized impact law of docs/model.md on the coupled arm: the impulse of joint 1 acts on
    motor 1 and link coordinate 1 with opposite signs, that of joint 2 does not enter P1."""
    tau = (0.8, -0.6) if model2 != 1 else (0.8, -7.0)
    r = simulate(dict(model1=model1, model2=model2, tau1=tau[0], tau2=tau[1], **extra), stop=3.0)
    c2 = np.cos(r["q2"])
    l11 = (M1 + M2) * R1**2 + M2 * R2**2 + 2 * M2 * R1 * R2 * c2
    l12 = M2 * R2**2 + M2 * R1 * R2 * c2
    if model1 in (2, 3):
        p1 = l11 * r["dq1"] + l12 * r["dq2"] + JM[0] * r["dqm1"]
    else:
        p1 = (l11 + JM[0]) * r["dq1"] + l12 * r["dq2"]
    close(p1, tau[0] * r["time"], "P1 = tau1 t", tol=1e-9)
    if model1 == 2 or model2 == 2:
        assert r["impacts1"][-1] + r["impacts2"][-1] > 0, "case setup: no impacts"
    assert np.ptp(r["q2"]) > 0.01, "case setup: joint 2 hardly moved"


def test_coupled_stuck_joint_holds_until_breakaway():
    """Joint 1 with friction, no torque; rigid joint 2 driven by tau2 = 3. While joint 1
    sticks, q1 is exactly 0 and joint 2 moves with q2'' = tau2 / H22 = tau2 / 9 (c2 vanishes
    at q1' = 0). The friction torque that holds joint 1 is
    h(t) = -c1 - H12 q2'' = m2 r1 r2 sin(q2) q2'^2 - (m2 r2^2 + m2 r1 r2 cos q2) tau2 / 9;
    the joint breaks away when |h| first exceeds Fs = 5 (at about 3.3 s)."""
    tau2 = 3.0
    r = simulate(dict(model1=1, model2=0, tau1=0.0, tau2=tau2), stop=4.0, dt=0.005)
    t = r["time"]
    tf = np.linspace(0.0, 4.0, 400001)
    q2f, dq2f = tau2 * tf**2 / 18.0, tau2 * tf / 9.0
    hold = M2 * R1 * R2 * np.sin(q2f) * dq2f**2 - (M2 * R2**2 + M2 * R1 * R2 * np.cos(q2f)) * tau2 / 9
    beyond = np.nonzero(np.abs(hold) > FS)[0]
    assert len(beyond), "case setup: no breakaway within 4 s"
    t_b = tf[beyond[0]]
    assert 3.0 < t_b < 3.6
    stuck = t < t_b - 1e-3
    assert np.all(r["q1"][stuck] == 0.0) and np.all(r["dq1"][stuck] == 0.0), \
        f"joint 1 moved at t = {t[stuck][r['q1'][stuck] != 0.0][:3]} before breakaway at {t_b:.4f}"
    close(r["q2"][stuck], tau2 * t[stuck] ** 2 / 18.0, "q2 while joint 1 sticks")
    close(r["ddq2"][stuck], tau2 / 9.0 + 0 * t[stuck], "ddq2 while joint 1 sticks", tol=1e-12)
    moved = t > t_b + 0.05
    assert np.all(r["dq1"][moved] != 0.0), f"joint 1 did not break away at {t_b:.4f} s"
    assert np.sign(r["dq1"][moved][0]) == np.sign(hold[beyond[0]]), "broke away the wrong way"


def test_single_impact_obeys_the_generalized_impact_law():
    """Coupled arm, rigid joint 1, backlash joint 2 (eps = 0.5), no torque, moving from
    (1, -2) rad/s: the link's velocity changes through the coupling while the free motor
    coasts, until it hits a side of the play. The impact is bracketed by bisection on the
    step size (fmi2SetFMUstate between trials) to ~1e-12 s, and the velocities just
    before and after obey docs/model.md sec. 2: the impulse p acts on motor 2 (jump -p / J_M)
    and on link coordinate 2 (jump H(q)^-1 e_2 p), and the relative velocity reverses by
    the factor eps."""
    eps2 = 0.5
    inst = new_robot(params=dict(model1=0, model2=2, eps2=eps2, dq1_0=1.0, dq2_0=-2.0))
    t, h = 0.0, 1e-3
    state = None
    for _ in range(2000):
        state = inst.fmu.getFMUstate()
        assert raw_do_step(inst, t, h) == fmi2OK
        if inst.get("impacts2") > 0:
            break
        inst.fmu.freeFMUstate(state)
        t += h
    else:
        pytest.fail("case setup: no impact within 2 s")
    assert inst.get("impacts1") == 0

    def after(dt):
        inst.fmu.setFMUstate(state)
        assert raw_do_step(inst, t, dt) == fmi2OK
        return outputs(inst)

    lo, hi = 0.0, h
    while hi - lo > 2e-12:
        mid = 0.5 * (lo + hi)
        if after(mid)["impacts2"] > 0:
            hi = mid
        else:
            lo = mid
    pre = after(lo) if lo > 0 else None
    post = after(hi)
    assert pre is not None and pre["impacts2"] == 0 and post["impacts2"] == 1
    assert abs(abs(pre["qm2"] - pre["q2"]) - H_PLAY / 2) < 1e-9, "not at a side of the play"
    H, _ = arm_matrices((pre["q1"], pre["q2"]), (0.0, 0.0), rigid_j=(True, False))
    p = JM[1] * (pre["dqm2"] - post["dqm2"])
    dv = np.array([post["dq1"] - pre["dq1"], post["dq2"] - pre["dq2"]])
    assert abs(p) > 0.05, "case setup: a grazing impact"
    base.assert_close(H @ dv, [0.0, p], "H(q) (link velocity jump) = e_2 p", rtol=1e-6, atol=1e-8 * abs(p))
    u_pre, u_post = pre["dqm2"] - pre["dq2"], post["dqm2"] - post["dq2"]
    assert u_post / u_pre == pytest.approx(-eps2, rel=1e-6), \
        f"relative velocity {u_pre!r} -> {u_post!r}, expected the factor -{eps2}"
    # energy lost at the impact: (1 - eps^2) of the relative kinetic energy, 1/2 u^2 / W22
    w22 = 1 / JM[1] + np.linalg.inv(H)[1, 1]
    lost = 0.5 * (1 - eps2**2) * u_pre**2 / w22
    assert pre["energy"] - post["energy"] == pytest.approx(lost, rel=1e-6)
    inst.fmu.freeFMUstate(state)
    inst.free()


DEGENERATE_CASES = [
    ("backlash-no-play", dict(model1=2, model2=2, h1=0.0, h2=0.0), 1e-12),
    ("frictionless-friction", dict(model1=1, model2=1, Kc1=0.0, Kc2=0.0, Bv1=0.0, Bv2=0.0,
                                   Fs1=0.0, Fs2=0.0), 1e-12),
    ("stiff-undamped-spring", dict(model1=3, model2=3, Km1=1e7, Km2=1e7, Bm1=0.0, Bm2=0.0), 1e-4),
]


@pytest.mark.parametrize("params,tol", [c[1:] for c in DEGENERATE_CASES],
                         ids=[c[0] for c in DEGENERATE_CASES])
def test_degenerate_joints_reduce_to_the_rigid_arm(params, tol):
    """docs/model.md sec. 2: backlash without play is a permanent contact (the side changes
    without an impact when the torque reverses), friction with K = B = Fs = 0 is no
    friction, a very stiff undamped spring is nearly rigid: under the same sign-changing
    torques the coupled arm moves as the rigid one."""
    common = dict(q1_0=0.2, dq2_0=0.3)
    rigid, other = new_robot(params=common), new_robot(params={**common, **params})
    h = 0.002
    worst = 0.0
    for k in range(500):
        tau = _torque(0, k * h)
        for x in (rigid, other):
            set_torques(x, *tau)
            x.step(h)
        a, b = outputs(rigid), outputs(other)
        for n in ("q1", "q2", "dq1", "dq2"):
            worst = max(worst, abs(a[n] - b[n]) / max(1.0, abs(a[n])))
        if params.get("model1") == 2:
            assert (b["qm1"], b["qm2"]) == (b["q1"], b["q2"]), "no play, yet qm != q"
            assert b["impacts1"] == 0 and b["impacts2"] == 0, "impacts without play"
    assert worst <= tol, f"differs from the rigid arm by {worst:.2e} (> {tol:g})"
    assert abs(outputs(rigid)["q1"] - 0.2) > 0.01, "case setup: the arm hardly moved"
    rigid.free()
    other.free()
