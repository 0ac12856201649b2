"""The VSC and PID FMUs compute the formulas of docs/model.md (sec. 3 and 4).

- simulate_fmu() runs, and the recorded outputs are the control laws of docs/model.md sec. 3
  (first- and second-order sliding surface, saturation, the PID's integral of the error
  held over each step);
- the describing functions measured through the binary (open loop, e = a cos(w t)) match
  the closed forms of docs/model.md sec. 4, written here independently of the project's code.

Helpers: fmus_common.py (importing it skips this module when an FMU is missing).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fmus_common import (
    FMU_PATHS,
    VSC_DEFAULTS,
    VSC_INPUTS,
    PID_INPUTS,
    Instance,
    assert_close,
    clamp,
    new_instance,
    pid_tau,
    vsc_sigma,
    vsc_tau,
)

from fmpy import simulate_fmu  # after the FMU check: the import above


# ======================================================================= 2. simulate
def _input_table(names, t, columns):
    table = np.zeros(len(t), dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    table["time"] = t
    for n in names:
        table[n] = columns[n]
    return table


@pytest.mark.parametrize("order", [1, 2])
def test_simulate_vsc_follows_the_formula(order):
    h, stop = 0.01, 3.0
    params = dict(order=order, K=6.0, tau_max=4.0, c=3.0, xi=0.7, omega_n=4.0)
    n = int(round(stop / h)) + 1
    t = np.arange(n) * h
    u = {"q_ref": 0.4 * np.sin(1.3 * t), "dq_ref": 0.52 * np.cos(1.3 * t),
         "ddq_ref": -0.676 * np.sin(1.3 * t), "q": 0.05 * t, "dq": 0.05 + 0 * t,
         "ddq": 0.2 * np.cos(3 * t)}
    res = simulate_fmu(str(FMU_PATHS["VSC"]), start_time=0.0, stop_time=stop,
                       output_interval=h, start_values=params,
                       input=_input_table(VSC_INPUTS, t, u), output=["tau", "sigma"])
    assert len(res) == n and np.allclose(res["time"], t, atol=1e-9)
    # fmpy samples the outputs after each doStep, before it applies the next inputs:
    # the row at t_k (k >= 1) holds the outputs for the inputs applied at t_{k-1}.
    held = {k: np.concatenate([v[:1], v[:-1]]) for k, v in u.items()}
    assert_close(res["sigma"], vsc_sigma(params, held), f"sigma (order {order})", rtol=1e-9, atol=1e-9)
    assert_close(res["tau"], vsc_tau(params, held), f"tau (order {order})", rtol=1e-9, atol=1e-9)
    assert np.any(np.abs(res["tau"]) == params["tau_max"]), "the run never saturates"
    assert np.any(np.abs(res["tau"]) < params["tau_max"]), "the run is always saturated"


def test_simulate_vsc_with_defaults():
    u = dict(q_ref=0.1, dq_ref=0.2, ddq_ref=0.0, q=0.0, dq=0.0, ddq=0.0)
    res = simulate_fmu(str(FMU_PATHS["VSC"]), start_time=0.0, stop_time=0.5,
                       output_interval=0.05, start_values=u, output=["tau", "sigma"])
    assert_close(res["sigma"], 0.2 + 2.5 * 0.1, "sigma with the default c")
    assert_close(res["tau"], 10 * (0.2 + 2.5 * 0.1), "tau with the default K")


def test_simulate_pid_constant_error_integrates_exactly():
    h, stop = 0.01, 4.0
    p = dict(Kp=2.0, Ki=5.0, Kd=1.0, tau_max=3.0)
    u = dict(q_ref=0.3, q=0.1, dq_ref=0.15, dq=0.05)  # e = 0.2, e' = 0.1
    res = simulate_fmu(str(FMU_PATHS["PID"]), start_time=0.0, stop_time=stop,
                       output_interval=h, start_values={**p, **u}, output=["tau"])
    t = res["time"]
    # I(t_k) = k h e exactly (e held over each step); saturation is reached at t = 2.5
    expected = clamp(2.0 * 0.2 + 5.0 * 0.2 * t + 1.0 * 0.1, 3.0)
    assert_close(res["tau"], expected, "PID tau for a constant error", rtol=1e-9, atol=1e-9)
    assert res["tau"][-1] == 3.0


def test_simulate_pid_follows_the_formula():
    h, stop = 0.005, 4.0
    p = dict(Kp=3.0, Ki=2.0, Kd=0.4, tau_max=1.5)
    n = int(round(stop / h)) + 1
    t = np.arange(n) * h
    u = {"q_ref": np.sin(2 * t), "dq_ref": 2 * np.cos(2 * t), "q": 0.2 * t, "dq": 0.2 + 0 * t}
    res = simulate_fmu(str(FMU_PATHS["PID"]), start_time=0.0, stop_time=stop,
                       output_interval=h, start_values=p,
                       input=_input_table(PID_INPUTS, t, u), output=["tau"])
    held = {k: np.concatenate([v[:1], v[:-1]]) for k, v in u.items()}
    e = u["q_ref"] - u["q"]
    integral = np.concatenate([[0.0], np.cumsum(e[:-1] * h)])  # I_k = h sum_{j<k} e_j
    assert_close(res["tau"], pid_tau(p, held, integral), "PID tau", rtol=1e-9, atol=1e-9)
    assert np.any(np.abs(res["tau"]) == p["tau_max"]) and np.any(np.abs(res["tau"]) < p["tau_max"])


# ============================================================ 3. describing functions
def n_sat(x: float) -> float:
    """Describing function of the unit saturation at relative amplitude x."""
    if x <= 1.0:
        return 1.0
    return (2.0 / math.pi) * (math.asin(1.0 / x) + (1.0 / x) * math.sqrt(1.0 - 1.0 / x**2))


def vsc_df_closed_form(p, a, w):
    p = {**VSC_DEFAULTS, **p}
    if p["order"] == 1:
        P = 1j * w + p["c"]
    else:
        P = -w * w + 2j * p["xi"] * p["omega_n"] * w + p["omega_n"] ** 2
    return p["K"] * P * n_sat(p["K"] * abs(P) * a / p["tau_max"])


def pid_df_closed_form(p, w):
    return p["Kp"] + 1j * (p["Kd"] * w - p["Ki"] / w)


def fundamental(samples, t, w):
    """First Fourier coefficient of samples taken uniformly over an integer number of
    periods of w: (2/N) sum x_n exp(-j w t_n), i.e. x ~ Re(X exp(j w t))."""
    return 2.0 / len(samples) * np.sum(np.asarray(samples) * np.exp(-1j * w * np.asarray(t)))


def drive_open_loop(inst: Instance, names, a, w, per_period, periods):
    """e(t) = a cos(w t) on the reference, zero plant signals; tau read at each
    communication point t_n = n h (after the inputs), then doStep(t_n, h)."""
    h = 2 * math.pi / w / per_period
    vrs = [inst.model.vr(n) for n in names]
    tau_vr = [inst.model.vr("tau")]
    t = np.arange(periods * per_period) * h
    tau = np.empty_like(t)
    for k, tk in enumerate(t):
        ref = {"q_ref": a * math.cos(w * tk), "dq_ref": -a * w * math.sin(w * tk),
               "ddq_ref": -a * w * w * math.cos(w * tk)}
        inst.fmu.setReal(vrs, [ref.get(n, 0.0) for n in names])
        tau[k] = inst.fmu.getReal(tau_vr)[0]
        inst.fmu.doStep(currentCommunicationPoint=float(tk), communicationStepSize=h)
    return t, tau


VSC_DF_CASES = [
    # (id, parameters, a [rad], w [rad/s], saturated?)
    ("fom-linear", dict(order=1), 0.1, 2.0, False),
    ("fom-linear-hf", dict(order=1), 0.02, 20.0, False),
    ("fom-sat-mild", dict(order=1), 0.4, 2.0, True),
    ("fom-sat", dict(order=1), 1.0, 2.0, True),
    ("fom-sat-hf", dict(order=1), 0.5, 10.0, True),
    ("fom-tuned-linear", dict(order=1, K=5.0, c=4.0, tau_max=3.0), 0.05, 3.0, False),
    ("fom-tuned-sat", dict(order=1, K=5.0, c=4.0, tau_max=3.0), 0.5, 3.0, True),
    ("som-linear", dict(order=2), 0.005, 1.0, False),
    ("som-linear-hf", dict(order=2), 0.0005, 20.0, False),
    ("som-sat", dict(order=2), 0.1, 1.0, True),
    ("som-sat-hf", dict(order=2), 0.02, 20.0, True),
    ("som-sat-deep", dict(order=2), 1.0, 2.0, True),
    ("som-tuned-sat", dict(order=2, K=2.0, xi=0.5, omega_n=3.0, tau_max=5.0), 0.5, 1.5, True),
]
VSC_DF_SAMPLES_PER_PERIOD = 4000
VSC_DF_TOL = 1e-3


@pytest.mark.parametrize("params,a,w,saturated", [c[1:] for c in VSC_DF_CASES],
                         ids=[c[0] for c in VSC_DF_CASES])
def test_vsc_describing_function(params, a, w, saturated):
    """N_c = (fundamental of tau)/a against K P(jw) n_sat(K |P(jw)| a / tau_max).

    Sampling error: tau is a clamp of a sinusoid, continuous with 4 kinks per period, so
    the discrete fundamental over N uniform samples differs from the integral by
    O((w h)^2 x) (x = K|P|a/tau_max). Rather than trusting the estimate, the test
    evaluates the same discrete sum on the exact saturated signal on the same grid: its
    distance to the closed form IS the sampling error of this grid, and it must stay below
    a tenth of the tolerance (observed: < 4e-7 here at 4000 samples per period).
    """
    p = {**VSC_DEFAULTS, **params}
    x = p["K"] * abs(vsc_df_closed_form({**p, "K": 1.0, "tau_max": 1.0}, 0, w)) * a / p["tau_max"]
    assert (x > 1.0) == saturated, f"case setup: x = {x:.3g}"
    expected = vsc_df_closed_form(p, a, w)

    inst = new_instance("VSC", params=params)
    t, tau = drive_open_loop(inst, VSC_INPUTS, a, w, VSC_DF_SAMPLES_PER_PERIOD, periods=2)
    inst.free()

    # sampling error of this grid, from the exact signal
    e, de, dde = a * np.cos(w * t), -a * w * np.sin(w * t), -a * w * w * np.cos(w * t)
    exact = vsc_tau(p, {"q_ref": e, "dq_ref": de, "ddq_ref": dde, "q": 0, "dq": 0, "ddq": 0})
    sampling_err = abs(fundamental(exact, t, w) / a - expected) / abs(expected)
    assert sampling_err < VSC_DF_TOL / 10, f"sampling error {sampling_err:.2e}: use more samples"

    measured = fundamental(tau, t, w) / a
    rel = abs(measured - expected) / abs(expected)
    assert rel < VSC_DF_TOL, (
        f"N_c measured {measured:.6g}, closed form {expected:.6g} (x = {x:.3g}): "
        f"relative error {rel:.2e} > {VSC_DF_TOL} (sampling error alone {sampling_err:.1e}; "
        f"max |tau - exact samples| = {np.max(np.abs(tau - exact)):.2e})")


PID_DF_CASES = [
    ("slow", dict(Kp=2.0, Ki=1.0, Kd=0.5, tau_max=100.0), 0.1, 0.5),
    ("mid", dict(Kp=2.0, Ki=1.0, Kd=0.5, tau_max=100.0), 0.1, 2.0),
    ("fast", dict(Kp=2.0, Ki=1.0, Kd=0.5, tau_max=100.0), 0.1, 5.0),
    ("integral-dominated", dict(Kp=0.5, Ki=2.0, Kd=0.05, tau_max=100.0), 0.1, 0.5),
    ("default-gains", dict(Kp=50.0, Ki=10.0, Kd=20.0, tau_max=10.0), 0.05, 2.0),
]
PID_DF_SAMPLES_PER_PERIOD = 2000
PID_DF_TOL = 5e-3


@pytest.mark.parametrize("params,a,w", [c[1:] for c in PID_DF_CASES],
                         ids=[c[0] for c in PID_DF_CASES])
def test_pid_describing_function(params, a, w):
    """N_c = Kp + j (Kd w - Ki / w) in the linear range.

    3 periods are run and the first is discarded (the integral starts at 0: its
    constant offset does not enter the fundamental of whole periods anyway). With e held
    over a step the integral lags the exact one by h/2, a phase error of w h / 2 = pi / N
    in the Ki term: at N = 2000 samples per period the error is below 1.6e-3 |N_c|.
    """
    expected = pid_df_closed_form(params, w)
    n = PID_DF_SAMPLES_PER_PERIOD
    inst = new_instance("PID", params=params)
    t, tau = drive_open_loop(inst, PID_INPUTS, a, w, n, periods=3)
    inst.free()
    assert np.max(np.abs(tau)) < params["tau_max"], "case setup: the PID saturates"
    measured = fundamental(tau[n:], t[n:], w) / a
    rel = abs(measured - expected) / abs(expected)
    assert rel < PID_DF_TOL, (f"N_c measured {measured:.6g}, closed form {expected:.6g}: "
                              f"relative error {rel:.2e} > {PID_DF_TOL}")
