"""simulate_fmu() on the Robot2R FMU against closed forms, for each joint model 0..3.

The decoupled plant: constant torque on constant inertia (rigid, also with g set: the
decoupled plant has no gravity); Coulomb + viscous sliding, sticking, reversal and
stiction (friction); the backlash impact sequence, its momentum and its accumulation
into contact, and a plastic impact; the linear flexible joint through a matrix
exponential. On the coupled arm: the work-energy balance of constant torques (equal
without dissipation, below it otherwise).

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot2r_common import (
    BM,
    BV,
    EPS,
    H_PLAY,
    J_RIGID,
    JM,
    KC,
    KM,
    L_DIAG,
    close,
    expm,
    simulate,
)


# ======================================================================= 2. simulate




def test_simulate_rigid_decoupled_closed_form():
    """Constant torque on constant inertia: q = tau t^2 / (2 J), dq = tau t / J,
    ddq = tau / J, J1 = 15.75, J2 = 9.0; motor side = link side; energy = sum J dq^2/2."""
    tau = (0.5, -0.3)
    r = simulate(dict(decoupled=True, tau1=tau[0], tau2=tau[1]), stop=3.0)
    t = r["time"]
    for j in (0, 1):
        n, J = j + 1, J_RIGID[j]
        close(r[f"q{n}"], tau[j] * t**2 / (2 * J), f"q{n}")
        close(r[f"dq{n}"], tau[j] * t / J, f"dq{n}")
        close(r[f"ddq{n}"], tau[j] / J + 0 * t, f"ddq{n}", tol=1e-14)
        assert np.array_equal(r[f"qm{n}"], r[f"q{n}"]) and np.array_equal(r[f"dqm{n}"], r[f"dq{n}"])
        assert np.all(r[f"impacts{n}"] == 0)
    close(r["energy"], 0.5 * (J_RIGID[0] * r["dq1"] ** 2 + J_RIGID[1] * r["dq2"] ** 2), "energy",
          tol=1e-13)
    assert abs(r["q1"][-1]) > 0.1, "case setup: the arm hardly moved"
    # the decoupled plant has no gravity (docs/model.md: drop c and g), and no potential energy
    q0 = (0.3, -1.1)
    r = simulate(dict(decoupled=True, g=9.81, q1_0=q0[0], q2_0=q0[1], tau1=tau[0], tau2=tau[1]),
                 stop=1.0)
    t = r["time"]
    for j in (0, 1):
        close(r[f"q{j+1}"], q0[j] + tau[j] * t**2 / (2 * J_RIGID[j]), f"q{j+1} with g = 9.81")
    close(r["energy"], 0.5 * (J_RIGID[0] * r["dq1"] ** 2 + J_RIGID[1] * r["dq2"] ** 2),
          "energy of the decoupled plant with g = 9.81", tol=1e-13)


def test_simulate_friction_decoupled_closed_form():
    """J v' = tau - K sgn(v) - B v (K = 5, B = 0.5, Fs = K). Joint 1, no torque, from
    v0 = 0.5: v = (v0 + K/B) e^(-B t/J) - K/B until it stops at t* = (J/B) ln(1 + B v0/K),
    then stays EXACTLY at rest (0 < Fs). Joint 2, tau = -7 > Fs from rest: it breaks away,
    v = ((tau + K)/B)(1 - e^(-B t/J))."""
    v0, tau2 = 0.5, -7.0
    r = simulate(dict(decoupled=True, model1=1, model2=1, dq1_0=v0, tau1=0.0, tau2=tau2), stop=2.5)
    t = r["time"]
    J, K, B = J_RIGID[0], KC, BV
    t_stop = (J / B) * math.log(1 + B * v0 / K)
    assert 1.0 < t_stop < 2.0
    ts = np.minimum(t, t_stop)
    close(r["dq1"], (v0 + K / B) * np.exp(-B * ts / J) - K / B, "dq1 (sliding, then stuck)")
    close(r["q1"], (J / B) * (v0 + K / B) * (1 - np.exp(-B * ts / J)) - (K / B) * ts, "q1")
    after = t > t_stop + 1e-6
    assert np.all(r["dq1"][after] == 0.0), "joint 1 is not exactly at rest after stopping"
    assert np.all(r["q1"][after] == r["q1"][after][0]), "joint 1 creeps after stopping"
    assert np.all(r["ddq1"][after] == 0.0)
    J2 = J_RIGID[1]
    vinf = (tau2 + K) / B
    close(r["dq2"], vinf * (1 - np.exp(-B * t / J2)), "dq2 (breakaway)")
    close(r["q2"], vinf * (t - (J2 / B) * (1 - np.exp(-B * t / J2))), "q2")
    # reversal: joint 1 from v0 = -1 under tau = 7 > Fs decelerates (friction +K), passes
    # zero WITHOUT sticking and slides on (friction -K); joint 2 from v0 = 1 under
    # tau = -3 (|tau| < Fs) stops and sticks for good.
    r = simulate(dict(decoupled=True, model1=1, model2=1, dq1_0=-1.0, dq2_0=1.0, tau1=7.0,
                      tau2=-3.0), stop=2.5)
    t = r["time"]
    a1, t0 = 7.0 + K, (J / B) * math.log((7.0 + K + B * 1.0) / (7.0 + K))
    v_a = (-1.0 - a1 / B) * np.exp(-B * t / J) + a1 / B
    q_a = (a1 / B) * t + (J / B) * (-1.0 - a1 / B) * (1 - np.exp(-B * t / J))
    q_t0 = (a1 / B) * t0 + (J / B) * (-1.0 - a1 / B) * (1 - math.exp(-B * t0 / J))
    s_ = np.maximum(t - t0, 0.0)
    a2 = 7.0 - K
    v_b = (a2 / B) * (1 - np.exp(-B * s_ / J))
    q_b = q_t0 + (a2 / B) * (s_ - (J / B) * (1 - np.exp(-B * s_ / J)))
    close(r["dq1"], np.where(t < t0, v_a, v_b), "dq1 through the reversal")
    close(r["q1"], np.where(t < t0, q_a, q_b), "q1 through the reversal")
    assert np.all(r["dq1"][t > t0 + 1e-6] > 0), "joint 1 stuck at the reversal"
    a3, t_stop2 = -3.0 - K, (J2 / B) * math.log((3.0 + K + B * 1.0) / (3.0 + K))
    ts = np.minimum(t, t_stop2)
    close(r["dq2"], (1.0 - a3 / B) * np.exp(-B * ts / J2) + a3 / B, "dq2 (stops, sticks)")
    close(r["q2"], (a3 / B) * ts + (J2 / B) * (1.0 - a3 / B) * (1 - np.exp(-B * ts / J2)), "q2")
    assert np.all(r["dq2"][t > t_stop2 + 1e-6] == 0.0), "joint 2 not exactly at rest"
    # stiction: joint 1 from v0 = -1 under tau = 5.5, between K = 5 and Fs1 = 6, stops at
    # t0 = (J/B) ln((5.5 + K + B)/(5.5 + K)) and sticks for good (|tau| < Fs)
    r = simulate(dict(decoupled=True, model1=1, Fs1=6.0, dq1_0=-1.0, tau1=5.5), stop=2.5)
    t = r["time"]
    a1 = 5.5 + K
    t0 = (J / B) * math.log((a1 + B) / a1)
    ts = np.minimum(t, t0)
    close(r["dq1"], (-1.0 - a1 / B) * np.exp(-B * ts / J) + a1 / B, "dq1 (stiction)")
    close(r["q1"], (a1 / B) * ts + (J / B) * (-1.0 - a1 / B) * (1 - np.exp(-B * ts / J)), "q1")
    assert np.all(r["dq1"][t > t0 + 1e-6] == 0.0), "stiction did not hold the joint"
    # below the static level a joint at rest stays exactly at rest
    r = simulate(dict(decoupled=True, model1=1, model2=1, tau1=4.9, tau2=-4.9), stop=1.0)
    for name in ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "energy"):
        assert np.all(r[name] == 0.0), f"{name} moved under a torque below Fs: {r[name][-1]!r}"


def _backlash_impact_times(tau, jm, half_h, eps, t_max):
    """Decoupled backlash joint from rest, constant torque: the motor crosses the play
    (qm = tau t^2/(2 J_M)) and hits at t_c = sqrt(2 J_M (h/2) / |tau|); every rebound of
    approach speed u leaves with eps u and returns (link coasting, motor accelerated by
    tau / J_M) after 2 eps u / a: t_{k+1} = t_k + 2 eps^k t_c; accumulated at
    t_c (1 + eps) / (1 - eps)."""
    t_c = math.sqrt(2 * jm * half_h / abs(tau))
    times, tk, k = [t_c], t_c, 1
    while tk < t_max:
        tk += 2 * eps**k * t_c
        k += 1
        times.append(tk)
    return t_c, np.array(times), t_c * (1 + eps) / (1 - eps)


def test_simulate_backlash_decoupled_impacts_and_contact():
    """Decoupled backlash joints from rest under constant torques +-0.5 (J_M = 5, link
    inertia 10.75 and 4.0, h = 0.018, eps = 0.8). Independent truths: the link does not
    move before the first impact; momentum J_M qm' + L q' = tau t and its integral
    J_M qm + L q = tau t^2/2 hold through every impact; the impact count follows the
    geometric sequence of rebound times; |qm - q| <= h/2; once the impacts have
    accumulated (t_acc = 3.82 s) the two sides move together, q = (tau t^2/2 -
    s J_M h/2)/(J_M + L)."""
    tau = (0.5, -0.5)
    r = simulate(dict(decoupled=True, model1=2, model2=2, eps1=EPS, eps2=EPS,
                      tau1=tau[0], tau2=tau[1]), stop=5.0)
    t = r["time"]
    half_h = H_PLAY / 2
    for j in (0, 1):
        n, jm, L, s = j + 1, JM[j], L_DIAG[j], math.copysign(1.0, tau[j])
        q, qm, dq, dqm = r[f"q{n}"], r[f"qm{n}"], r[f"dq{n}"], r[f"dqm{n}"]
        t_c, times, t_acc = _backlash_impact_times(tau[j], jm, half_h, EPS, 3.2)
        assert 0.4 < t_c < 0.45 and 3.8 < t_acc < 3.85
        free = t < t_c - 1e-6
        assert np.all(q[free] == 0.0) and np.all(dq[free] == 0.0), \
            f"link {n} moved before the first impact"
        close(qm[free], tau[j] * t[free] ** 2 / (2 * jm), f"qm{n} in free play")
        close(jm * dqm + L * dq, tau[j] * t, f"momentum of joint {n}", tol=1e-10)
        close(jm * qm + L * q, tau[j] * t**2 / 2, f"J_M qm + L q of joint {n}", tol=1e-10)
        assert np.all(np.abs(qm - q) <= half_h * (1 + 1e-9)), f"joint {n} left its play"
        # impact count between impacts (away from the impact instants)
        check = (t <= 3.0) & np.all(np.abs(t[:, None] - times[None, :]) > 1e-4, axis=1)
        want = np.searchsorted(times, t[check], side="right")
        got = r[f"impacts{n}"][check]
        assert np.array_equal(got, want), (
            f"impacts{n} at t = {t[check][got != want][:5]}: got {got[got != want][:5]}, "
            f"expected {want[got != want][:5]} (impact times {np.round(times[:9], 4)})")
        assert r[f"impacts{n}"][-1] >= 8
        contact = t > t_acc + 0.05
        close(q[contact], (tau[j] * t[contact] ** 2 / 2 - s * jm * half_h) / (jm + L),
              f"q{n} in contact")
        close(dq[contact], tau[j] * t[contact] / (jm + L), f"dq{n} in contact")
        close(qm[contact] - q[contact], s * half_h + 0 * t[contact], f"qm{n} - q{n} in contact")
        assert np.all(r[f"impacts{n}"][contact] == r[f"impacts{n}"][-1]), \
            f"impacts{n} still counting in contact mode"
        close(r[f"ddq{n}"][contact], tau[j] / (jm + L) + 0 * t[contact], f"ddq{n} in contact")
    energy = (0.5 * JM[0] * r["dqm1"] ** 2 + 0.5 * L_DIAG[0] * r["dq1"] ** 2
              + 0.5 * JM[1] * r["dqm2"] ** 2 + 0.5 * L_DIAG[1] * r["dq2"] ** 2)
    close(r["energy"], energy, "energy of the free motors and links", tol=1e-12)
    # eps = 0: one plastic impact, then contact at once
    r = simulate(dict(decoupled=True, model1=2, model2=2, eps1=0.0, eps2=0.0,
                      tau1=tau[0], tau2=tau[1]), stop=2.0)
    t = r["time"]
    for j in (0, 1):
        n, jm, L, s = j + 1, JM[j], L_DIAG[j], math.copysign(1.0, tau[j])
        t_c = math.sqrt(2 * jm * half_h / abs(tau[j]))
        contact = t > t_c + 1e-6
        assert np.all(r[f"impacts{n}"][contact] == 1) and np.all(r[f"impacts{n}"][~contact] == 0)
        close(r[f"q{n}"][contact], (tau[j] * t[contact] ** 2 / 2 - s * jm * half_h) / (jm + L),
              f"q{n} in contact after a plastic impact")
        close(r[f"dq{n}"][contact], tau[j] * t[contact] / (jm + L), f"dq{n} after a plastic impact")


def test_simulate_flexible_decoupled_closed_form():
    """Decoupled flexible joints, eq. (3) with L constant: linear, so
    x(t_{k+1}) = Phi x(t_k) + Gamma with [Phi Gamma] = expm([[A, b], [0, 0]] dt)."""
    tau = (0.5, -0.3)
    dt, stop = 0.01, 1.0
    r = simulate(dict(decoupled=True, model1=3, model2=3, tau1=tau[0], tau2=tau[1]),
                 stop=stop, dt=dt)
    for j in (0, 1):
        n, jm, L = j + 1, JM[j], L_DIAG[j]
        # x = (q, dq, qm, dqm)
        a = np.array([[0, 1, 0, 0], [-KM / L, 0, KM / L, 0], [0, 0, 0, 1],
                      [KM / jm, 0, -KM / jm, -BM / jm]], dtype=float)
        aug = np.zeros((5, 5))
        aug[:4, :4] = a
        aug[3, 4] = tau[j] / jm
        phi = expm(aug * dt)
        x = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
        xs = [x[:4]]
        for _ in range(len(r) - 1):
            x = phi @ x
            xs.append(x[:4])
        xs = np.array(xs)
        for k, name in enumerate(("q", "dq", "qm", "dqm")):
            close(r[f"{name}{n}"], xs[:, k], f"{name}{n} (linear flexible joint)", tol=1e-8)
        close(r[f"ddq{n}"], KM * (r[f"qm{n}"] - r[f"q{n}"]) / L, f"ddq{n} = Km (qm - q) / L",
              tol=1e-9)
    assert np.max(np.abs(r["qm1"] - r["q1"])) > 1e-6, "case setup: the spring is not deflected"
    energy = sum(0.5 * L_DIAG[j] * r[f"dq{j+1}"] ** 2 + 0.5 * JM[j] * r[f"dqm{j+1}"] ** 2
                 + 0.5 * KM * (r[f"qm{j+1}"] - r[f"q{j+1}"]) ** 2 for j in (0, 1))
    close(r["energy"], energy, "energy (kinetic + spring)", tol=1e-12)


WORK_CASES = [
    # (id, start values, relation of energy E to the work W = tau . qm of the torques)
    ("rigid", dict(), "equal"),
    ("friction", dict(model1=1, model2=1, tau1=6.0, tau2=-5.5), "less"),
    ("backlash", dict(model1=2, model2=2, eps1=EPS, eps2=EPS), "less"),
    ("backlash-elastic", dict(model1=2, model2=2, eps1=1.0, eps2=1.0), "equal"),
    ("flexible", dict(model1=3, model2=3), "less"),
    ("flexible-undamped", dict(model1=3, model2=3, Bm1=0.0, Bm2=0.0), "equal"),
]


@pytest.mark.parametrize("start,relation", [c[1:] for c in WORK_CASES], ids=[c[0] for c in WORK_CASES])
def test_simulate_coupled_work_energy(start, relation):
    """Coupled arm from rest at q = 0, constant torques: the energy equals the work of the
    torques, tau1 qm1 + tau2 qm2, when nothing dissipates (rigid frictionless, elastic
    impacts, undamped spring) and stays below it otherwise."""
    sv = {"tau1": 0.5, "tau2": -0.3, **start}
    r = simulate(sv, stop=3.0)
    work = sv["tau1"] * r["qm1"] + sv["tau2"] * r["qm2"]
    scale = np.max(np.abs(work))
    assert scale > 5e-3, "case setup: the torques did no work"
    if relation == "equal":
        close(r["energy"], work, "energy = work of the torques", tol=1e-9 * scale)
    else:
        assert np.all(r["energy"] <= work + 1e-10 * scale), "energy above the work done"
        assert r["energy"][-1] < work[-1] - 1e-3 * scale, "nothing was dissipated"
    if "model1" in start and start["model1"] == 2:
        assert r["impacts1"][-1] > 0 and r["impacts2"][-1] > 0, "case setup: no impacts"
    if start.get("model1", 0) in (0, 1):
        assert np.array_equal(r["qm1"], r["q1"]) and np.array_equal(r["dqm2"], r["dq2"])
