"""What the tests of the FMUs share (test_fmus_*.py, test_robot2r_*.py): not a test module.

- the logger: fmpy's native logger proxy forwards the messages of every instance to ONE
  Python function, so one is installed here, for the whole session; LOG collects
  (instanceName, status, category, message) and messages are attributed to instances by
  their instanceName (never pass logger= to simulate_fmu);
- `Model` (an FMU file, extracted once), `Instance` (one Co-Simulation instance through
  fmpy's low-level API, FMU2Slave) and `new_instance`;
- the formulas of docs/model.md sec. 3 for the VSC and PID (`vsc_sigma`, `vsc_tau`, `pid_tau`,
  `clamp`) and `assert_close`;
- what several topics use: `FMU_NAMES` (the controllers), their `DEFAULTS`, the inputs and
  parameters of the misused instances (`INIT_INPUTS`, `PID_PARAMS`, `GAIN`,
  `expected_tau_now`), `_blob` (a serialized state), `FMI2_CS_FUNCTIONS`;
- `run_isolated`: a call in a forked child, so that a crash fails one test, not the session.

Importing this module calls conftest.require_fmus(): a test module that imports it is
skipped when an FMU is missing (a failure under CI); the FMU directory is conftest's.
"""

from __future__ import annotations

import atexit
import ctypes
import itertools
import os
import pickle
import select
import shutil
import signal
import sys
import tempfile
import time
import traceback

import numpy as np
import pytest

# the FMU directory ($JOINTDF_FMU_DIR, $CARGO_TARGET_DIR/fmu or target/fmu) and the
# missing-FMU skip (a failure under CI): tests/conftest.py
from conftest import FMU_PATHS, require_fmus  # FMU_PATHS: the test modules take it from here

require_fmus()

# (imported after the skip: nothing to load without FMUs)
from fmpy import calloc, extract, free, read_model_description  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy  # noqa: E402


STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


# ----------------------------------------------------------------------------- logging
# fmpy's native logger proxy (it formats the variadic message) forwards to ONE global
# Python function: whoever calls addLoggerProxy last receives the messages of every
# instance, including those instantiated by simulate_fmu() with fmpy's default
# callbacks. So one logger is installed here, for the whole session, and messages are
# attributed to instances by their instanceName. Never pass logger= to simulate_fmu.
LOG: list[tuple[str, int, str, str]] = []  # (instanceName, status, category, message)


def _decode(b) -> str:
    return b.decode("utf-8", errors="replace") if b else ""


def _log_message(_env, instance_name, status, category, message):
    LOG.append((_decode(instance_name), int(status), _decode(category), _decode(message)))


_LOGGER = fmi2CallbackLoggerTYPE(_log_message)
_ALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = _LOGGER
CALLBACKS.allocateMemory = _ALLOC
CALLBACKS.freeMemory = _FREE
addLoggerProxy(ctypes.byref(CALLBACKS))



# ----------------------------------------------------------------- access to the FMUs
class Model:
    """An FMU file: its model description and one extraction shared by all instances."""

    _cache: dict[str, "Model"] = {}

    def __init__(self, name: str):
        self.name = name
        self.path = FMU_PATHS[name]
        self.md = read_model_description(str(self.path))
        self.unzipdir = extract(str(self.path), tempfile.mkdtemp(prefix=f"jointdf-{name}-"))
        atexit.register(shutil.rmtree, self.unzipdir, True)
        self.vars = {v.name: v for v in self.md.modelVariables}

    @classmethod
    def get(cls, name: str) -> "Model":
        if name not in cls._cache:
            cls._cache[name] = Model(name)
        return cls._cache[name]

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def vrs_of_type(self, type_: str) -> set[int]:
        return {v.valueReference for v in self.md.modelVariables if v.type == type_}


_instance_ids = itertools.count()


class Instance:
    """One Co-Simulation instance driven through fmpy's low-level API (FMU2Slave)."""

    def __init__(self, model: Model, params=None, inputs=None, init=True, logging_on=False):
        self.model = model
        self.name = f"{model.name.lower()}_{next(_instance_ids)}"
        self.fmu = FMU2Slave(
            guid=model.md.guid,
            unzipDirectory=model.unzipdir,
            modelIdentifier=model.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self.fmu.instantiate(callbacks=CALLBACKS, loggingOn=logging_on)
        self.t = 0.0
        if params:
            self.set(**params)
        if init:
            self.initialize(inputs)

    def initialize(self, inputs=None):
        self.fmu.setupExperiment(startTime=self.t)
        self.fmu.enterInitializationMode()
        if inputs:
            self.set(**inputs)
        self.fmu.exitInitializationMode()

    def set(self, **values):
        for name, value in values.items():
            var = self.model.vars[name]
            if var.type == "Real":
                self.fmu.setReal([var.valueReference], [float(value)])
            elif var.type == "Integer":
                self.fmu.setInteger([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: type {var.type} not handled")

    def get(self, name: str):
        var = self.model.vars[name]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean}[var.type]
        return getter([var.valueReference])[0]

    def step(self, h: float):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def logs(self):
        return [m for m in LOG if m[0] == self.name]

    def free(self):
        # fmi2FreeInstance only: fmpy's freeInstance() also unloads the shared library,
        # which other live instances of the same FMU still use.
        self.fmu.fmi2FreeInstance(self.fmu.component)
        self.fmu.component = None


def new_instance(name: str, **kwargs) -> Instance:
    return Instance(Model.get(name), **kwargs)


# ------------------------------------------------------------------- the formulas
VSC_DEFAULTS = dict(order=1, K=10.0, tau_max=10.0, c=2.5, xi=2.5, omega_n=10.0)
VSC_INPUTS = ("q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq")
PID_INPUTS = ("q_ref", "dq_ref", "q", "dq")


def clamp(x, limit):
    return np.minimum(np.maximum(x, -limit), limit)


def vsc_sigma(p, u):
    """docs/model.md (5a)/(5b) with e = q_ref - q, e' = dq_ref - dq, e'' = ddq_ref - ddq."""
    p = {**VSC_DEFAULTS, **p}
    e = np.asarray(u["q_ref"]) - np.asarray(u["q"])
    de = np.asarray(u["dq_ref"]) - np.asarray(u["dq"])
    dde = np.asarray(u.get("ddq_ref", 0.0)) - np.asarray(u.get("ddq", 0.0))
    if p["order"] == 1:
        return de + p["c"] * e
    return dde + 2 * p["xi"] * p["omega_n"] * de + p["omega_n"] ** 2 * e


def vsc_tau(p, u):
    p = {**VSC_DEFAULTS, **p}
    return clamp(p["K"] * vsc_sigma(p, u), p["tau_max"])


def pid_tau(p, u, integral):
    e = np.asarray(u["q_ref"]) - np.asarray(u["q"])
    de = np.asarray(u["dq_ref"]) - np.asarray(u["dq"])
    return clamp(p["Kp"] * e + p["Ki"] * np.asarray(integral) + p["Kd"] * de, p["tau_max"])


def assert_close(actual, expected, what, rtol=1e-12, atol=1e-12):
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    if not np.allclose(actual, expected, rtol=rtol, atol=atol):
        err = np.abs(actual - expected)
        i = int(np.argmax(err))
        pytest.fail(f"{what}: max |error| {err.flat[i]:.3e} at index {i}: "
                    f"got {actual.flat[i]!r}, expected {expected.flat[i]!r}")


# -------------------------------------------------------------- what several topics use
FMU_NAMES = ["VSC", "PID"]  # the controllers (Robot2R has its own modules)

# VSC: the contract (docs/model.md, Fig. 5 of the paper); PID: the table of docs/fmus.md.
DEFAULTS = {"VSC": VSC_DEFAULTS, "PID": dict(Kp=50.0, Ki=10.0, Kd=20.0, tau_max=10.0)}


INIT_INPUTS = {"VSC": dict(q_ref=0.3, dq_ref=0.1, ddq_ref=0.05, q=0.1, dq=0.02, ddq=0.01),
               "PID": dict(q_ref=0.3, dq_ref=0.1, q=0.1, dq=0.02)}
PID_PARAMS = dict(Kp=2.0, Ki=1.0, Kd=0.5, tau_max=10.0)
GAIN = {"VSC": "K", "PID": "Kp"}


def expected_tau_now(name, params, inputs, integral=0.0):
    if name == "VSC":
        return float(vsc_tau(params, inputs))
    return float(pid_tau({**PID_PARAMS, **params}, inputs, integral))


def _blob(model_name):
    """A serialized FMU state of an instance of model_name, one step in."""
    inst = new_instance(model_name, inputs=INIT_INPUTS[model_name])
    inst.step(0.01)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    return blob


# ------------------------------------------- the forked-child runner (the misuse tests)
CHILD_TIMEOUT = 120.0  # s; one misuse case takes well under a second


def run_isolated(fn, *args):
    """Run fn(*args) in a forked child; return its result, or fail this test (and only
    this test) if the child crashed, hung or raised."""
    sys.stdout.flush()
    sys.stderr.flush()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        code = 0
        try:
            os.close(r)
            try:
                payload = ("ok", fn(*args))
            except BaseException:
                payload = ("raised", traceback.format_exc())
            with os.fdopen(w, "wb") as f:
                pickle.dump(payload, f)
        except BaseException:
            code = 3
        finally:
            os._exit(code)
    os.close(w)
    chunks, deadline = [], time.monotonic() + CHILD_TIMEOUT
    with os.fdopen(r, "rb", buffering=0) as f:
        while True:
            ready, _, _ = select.select([f], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                pytest.fail(f"the child hung for {CHILD_TIMEOUT} s and was killed", pytrace=False)
            chunk = f.read(65536)
            if not chunk:
                break
            chunks.append(chunk)
    data = b"".join(chunks)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        pytest.fail(f"the process did not survive: killed by signal {sig} "
                    f"({_signal_name(sig)})", pytrace=False)
    if not data:
        pytest.fail(f"the process did not survive: exit status {os.WEXITSTATUS(status)}, "
                    "no result", pytrace=False)
    kind, value = pickle.loads(data)
    if kind == "raised":
        pytest.fail(f"the test body raised in the child:\n{value}", pytrace=False)
    return value


def _signal_name(sig):
    try:
        return signal.Signals(sig).name
    except ValueError:
        return "?"


# the 34 functions of FMI 2.0 Co-Simulation (the exported-symbol tests of every FMU)
FMI2_CS_FUNCTIONS = {"fmi2" + f for f in (
    "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment "
    "EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger "
    "GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate "
    "FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate "
    "GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep "
    "CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus"
).split()}
