"""VSC and PID as Model Exchange FMUs, through fmpy.

- the packed FMUs declare <ModelExchange> with the same modelIdentifier as
  <CoSimulation> (one FMU, one modelDescription: fmpy's validator and fmutool -check of
  test_fmus_description.py check the Model Exchange parts too);
- fmpy's Model Exchange simulation (its own solver, CVode) of the PID with constant
  inputs gives the closed form of the integral, tau = sat(Kp e + Ki e t + Kd e');
- the VSC as Model Exchange gives the same tau as the VSC as Co-Simulation for the same
  inputs (and as the formula of docs/model.md sec. 3).

Helpers: fmus_common.py (importing it skips this module when an FMU is missing).
"""

from __future__ import annotations

import numpy as np
import pytest

from fmus_common import FMU_PATHS, VSC_INPUTS, assert_close, clamp, vsc_tau

from fmpy import read_model_description, simulate_fmu  # after the FMU check above

CONTROLLERS = ["VSC", "PID"]


@pytest.mark.parametrize("name", CONTROLLERS)
def test_model_exchange_is_declared_with_the_same_identifier(name):
    md = read_model_description(str(FMU_PATHS[name]))
    assert md.modelExchange is not None, "no ModelExchange element"
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == name
    assert md.modelExchange.providesDirectionalDerivative
    states = {"VSC": [], "PID": ["integral"]}[name]
    assert [d.variable.derivative.name for d in md.derivatives] == states
    assert md.numberOfEventIndicators == 0


PID = dict(Kp=2.0, Ki=1.5, Kd=0.5, tau_max=10.0)
PID_U = dict(q_ref=0.5, dq_ref=0.2, q=0.1, dq=-0.1)


@pytest.mark.parametrize("stop", [2.0, 20.0])  # 20 s: tau saturates after 15.08 s
def test_pid_model_exchange_integrates_the_error_in_closed_form(stop):
    res = simulate_fmu(str(FMU_PATHS["PID"]), fmi_type="ModelExchange", stop_time=stop,
                       output_interval=0.05, start_values={**PID, **PID_U},
                       output=["tau", "integral"])
    t = res["time"]
    e, de = PID_U["q_ref"] - PID_U["q"], PID_U["dq_ref"] - PID_U["dq"]
    assert_close(res["integral"], e * t, "integral = e t", rtol=1e-6, atol=1e-8)
    expected = clamp(PID["Kp"] * e + PID["Ki"] * e * t + PID["Kd"] * de, PID["tau_max"])
    assert_close(res["tau"], expected, "tau = sat(Kp e + Ki e t + Kd e')", rtol=1e-6, atol=1e-6)
    if stop > 10:
        assert np.any(np.abs(res["tau"]) == PID["tau_max"]), "the run should saturate"


def test_vsc_model_exchange_tau_equals_co_simulation_tau():
    u = dict(q_ref=0.3, dq_ref=0.1, ddq_ref=0.05, q=0.1, dq=0.02, ddq=0.01)
    params = dict(order=2, K=0.5, tau_max=4.0, xi=0.7, omega_n=4.0)
    runs = {kind: simulate_fmu(str(FMU_PATHS["VSC"]), fmi_type=kind, stop_time=1.0,
                               output_interval=0.1, start_values={**params, **u},
                               output=["tau", "sigma"])
            for kind in ("ModelExchange", "CoSimulation")}
    me, cs = runs["ModelExchange"], runs["CoSimulation"]
    assert len(me) == len(cs)
    assert_close(me["tau"], cs["tau"], "ME tau = CS tau", rtol=0, atol=0)
    expected = vsc_tau(params, {k: np.full(len(me), v) for k, v in u.items()})
    assert_close(me["tau"], expected, "tau = sat(K sigma)")
    assert set(VSC_INPUTS) <= set(u)
