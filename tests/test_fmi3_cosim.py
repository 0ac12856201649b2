"""fmpy's Co-Simulation of the FMI 3.0 FMUs equals that of the FMI 2.0 ones bit for bit:
one model code, one variable table. Robot2R on plant runs of the scenarios' kind
(backlash joints at eps 0, 0.8 and 1 under constant torques, a friction and a flexible
joint, and a table of torques in time), VSC (both surfaces) and PID under input
tables; every output at every communication point compared with ==.

Skipped (failed under CI) when the FMUs are missing.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import FMI3_PATHS, FMU_PATHS, require_fmi3_fmus

require_fmi3_fmus()

from fmpy import read_model_description, simulate_fmu  # noqa: E402

DT = 1e-3


def outputs(name):
    md = read_model_description(str(FMU_PATHS[name]))
    return [v.name for v in md.modelVariables if v.causality == "output"]


def run(path, name, stop, start, inputs=None):
    return simulate_fmu(str(path), fmi_type="CoSimulation", start_time=0.0, stop_time=stop,
                        step_size=DT, output_interval=DT, start_values=dict(start),
                        input=inputs, output=outputs(name))


def assert_identical(name, stop, start, inputs=None):
    r2 = run(FMU_PATHS[name], name, stop, start, inputs)
    r3 = run(FMI3_PATHS[name], name, stop, start, inputs)
    assert len(r2) == len(r3) == int(round(stop / DT)) + 1
    for k in r2.dtype.names:
        a, b = np.asarray(r2[k]), np.asarray(r3[k])
        assert np.array_equal(a, b), f"{name}: {k} differs, max {np.max(np.abs(a - b))}"
    return r3


def table(names, times, rows):
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    return np.array([(t, *r) for t, r in zip(times, rows)], dtype=dtype)


ROBOT = {
    "backlash eps 0": dict(model1=2, model2=2, eps1=0.0, eps2=0.0, tau1=3.0, tau2=-2.0),
    "backlash eps 0.8": dict(model1=2, model2=2, tau1=3.0, tau2=-2.0),
    "backlash eps 1": dict(model1=2, model2=2, eps1=1.0, eps2=1.0, tau1=3.0, tau2=-2.0),
    "friction": dict(model1=1, model2=1, tau1=1.0, tau2=7.0, dq1_0=0.15),
    "flexible": dict(model1=3, model2=3, tau1=5.0, tau2=-3.0),
}


@pytest.mark.parametrize("case", list(ROBOT))
def test_robot2r_constant_torques(case):
    r = assert_identical("Robot2R", 1.0, ROBOT[case])
    if case.startswith("backlash"):
        assert r["impacts1"][-1] >= 1 and r["impacts2"][-1] >= 1


def test_robot2r_backlash_under_a_torque_table():
    t = np.linspace(0.0, 1.0, 11)
    rows = [(3.0 * np.sin(8 * x), -2.0 * np.cos(5 * x)) for x in t]
    r = assert_identical("Robot2R", 1.0, dict(model1=2, model2=2),
                         table(["tau1", "tau2"], t, rows))
    assert r["impacts1"][-1] >= 1


@pytest.mark.parametrize("order", [1, 2])
def test_vsc_under_inputs(order):
    t = np.linspace(0.0, 0.5, 21)
    rows = [(0.3, 0.0, 0.0, 0.3 * np.sin(20 * x), 6 * np.cos(20 * x), -120 * np.sin(20 * x))
            for x in t]
    names = ["q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq"]
    assert_identical("VSC", 0.5, dict(order=order), table(names, t, rows))


def test_pid_under_inputs():
    t = np.linspace(0.0, 0.5, 21)
    rows = [(0.3, 0.0, 0.3 * np.sin(15 * x), 4.5 * np.cos(15 * x)) for x in t]
    assert_identical("PID", 0.5, {}, table(["q_ref", "dq_ref", "q", "dq"], t, rows))
