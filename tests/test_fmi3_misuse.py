"""Misuse of the FMI 3.0 FMUs through fmpy's low-level API (FMU3Slave, FMU3Model): calls
out of sequence, unknown value references, NaN, a negative or zero step, a time before
the last event, a wrong interface: each returns fmi3Error, logs why through the
importer's callback, and changes nothing (the instance's values are the same after,
and it still works). Also: a saved and serialized state restores exactly.

Skipped (failed under CI) when the FMUs are missing.
"""

from __future__ import annotations

import ctypes
import shutil

import pytest

from conftest import FMI3_PATHS, require_fmi3_fmus

require_fmi3_fmus()

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3Error  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

LOG = []


def logger(env, status, category, message):
    LOG.append((status, category.decode(), message.decode()))


@pytest.fixture(scope="module")
def robot():
    path = str(FMI3_PATHS["Robot2R"])
    md = read_model_description(path)
    d = extract(path)
    yield md, d
    shutil.rmtree(d, ignore_errors=True)


def vrs(md):
    return {v.name: v.valueReference for v in md.modelVariables}


def make(robot, cls=FMU3Slave):
    md, d = robot
    fmu = cls(guid=md.guid, unzipDirectory=d, modelIdentifier="Robot2R",
              instanceName="misuse")
    fmu.instantiate(logMessage=logger)
    return fmu


def refused(call, *args):
    """The call returns fmi3Error and logs a message."""
    n = len(LOG)
    with pytest.raises(FMICallException) as e:
        call(*args)
    assert e.value.status == fmi3Error
    assert len(LOG) > n and LOG[-1][0] == fmi3Error, "no error message logged"
    return LOG[-1][2]


def observe(fmu, v):
    names = ["q1", "q2", "dq1", "qm1", "time", "tau1"]
    return fmu.getFloat64([v[n] for n in names]) + fmu.getInt32([v["impacts1"]])


def test_co_simulation_misuse_changes_nothing(robot):
    md, _ = robot
    v = vrs(md)
    fmu = make(robot)
    assert "not allowed in state Instantiated" in refused(fmu.doStep, 0.0, 1e-3)
    refused(fmu.exitInitializationMode)
    fmu.setInt32([v["model1"]], [2])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.setFloat64([v["tau1"]], [3.0])
    for _ in range(10):
        fmu.doStep(fmu.getFloat64([v["time"]])[0], 1e-3)
    before = observe(fmu, v)
    assert "unknown value reference" in refused(fmu.setFloat64, [9999], [1.0])
    assert "finite" in refused(fmu.setFloat64, [v["tau1"]], [float("nan")])
    assert "fixed parameter" in refused(fmu.setFloat64, [v["m1"]], [2.0])
    refused(fmu.setFloat64, [v["tau1"], v["q1"]], [5.0, 1.0])  # all or nothing
    refused(fmu.setFloat64, [v["time"]], [1.0])
    refused(fmu.getFloat64, [9999])
    refused(fmu.getFloat64, [v["impacts1"]])  # an Int32
    t = fmu.getFloat64([v["time"]])[0]
    assert "> 0" in refused(fmu.doStep, t, -1e-3)
    refused(fmu.doStep, t, 0.0)
    refused(fmu.doStep, t, float("nan"))
    refused(fmu.doStep, t + 1.0, 1e-3)
    refused(fmu.enterEventMode)
    refused(fmu.enterStepMode)
    refused(fmu.enterInitializationMode)
    refused(fmu.updateDiscreteStates)
    assert observe(fmu, v) == before
    fmu.doStep(t, 1e-3)
    assert fmu.getFloat64([v["time"]])[0] == t + 1e-3
    fmu.terminate()
    refused(fmu.doStep, t + 1e-3, 1e-3)
    fmu.reset()
    fmu.freeInstance()


def test_model_exchange_misuse_changes_nothing(robot):
    md, _ = robot
    v = vrs(md)
    fmu = make(robot, FMU3Model)
    nx, nz = md.numberOfContinuousStates, md.numberOfEventIndicators
    refused(fmu.enterContinuousTimeMode)
    fmu.setInt32([v["model1"], v["model2"]], [2, 2])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.updateDiscreteStates()
    fmu.enterContinuousTimeMode()
    fmu.setTime(0.01)
    fmu.completedIntegratorStep()
    before = observe(fmu, v)
    x = (ctypes.c_double * nx)()
    fmu.getContinuousStates(x, nx)
    bad = (ctypes.c_double * nx)(*x)
    bad[0] = float("nan")
    refused(fmu.setContinuousStates, bad, nx)
    refused(fmu.setContinuousStates, x, nx - 1)
    assert "not before" in refused(fmu.setTime, 0.005)
    refused(fmu.setInt32, [v["model1"]], [1])  # not in continuous-time mode
    refused(fmu.setFloat64, [v["m1"]], [2.0])  # a parameter in continuous-time mode
    step_mode = fmu.dll.fmi3EnterStepMode  # a Co-Simulation function
    step_mode.argtypes, step_mode.restype = [ctypes.c_void_p], ctypes.c_int
    assert step_mode(fmu.component) == fmi3Error
    refused(fmu.updateDiscreteStates)  # not in continuous-time mode
    z = (ctypes.c_double * nz)()
    refused(fmu.getEventIndicators, z, nz + 1)
    assert observe(fmu, v) == before
    y = (ctypes.c_double * nx)()
    fmu.getContinuousStates(y, nx)
    assert list(y) == list(x)
    fmu.getEventIndicators(z, nz)
    enter, terminate = fmu.completedIntegratorStep()
    assert not terminate
    fmu.enterEventMode()
    fmu.updateDiscreteStates()
    fmu.terminate()
    fmu.freeInstance()


def test_a_serialized_state_restores_exactly(robot):
    md, _ = robot
    v = vrs(md)
    fmu = make(robot)
    fmu.setInt32([v["model1"], v["model2"]], [2, 2])
    fmu.setFloat64([v["tau1"], v["tau2"]], [3.0, -2.0])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    t = 0.0
    for _ in range(200):
        fmu.doStep(t, 1e-3)
        t += 1e-3
    blob = fmu.serializeFMUState(fmu.getFMUState())
    saved = observe(fmu, v)
    after = []
    for _ in range(300):
        fmu.doStep(t, 1e-3)
        t += 1e-3
    after = observe(fmu, v)
    fmu.setFMUState(fmu.deserializeFMUState(blob))
    assert observe(fmu, v) == saved
    t = saved[4]
    for _ in range(300):
        fmu.doStep(t, 1e-3)
        t += 1e-3
    assert observe(fmu, v) == after, "the restored run is not the same run"
    damaged = bytearray(blob)
    damaged[len(damaged) // 2] ^= 0x40
    assert "checksum" in refused(fmu.deserializeFMUState, bytes(damaged))
    fmu.freeInstance()
