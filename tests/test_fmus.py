"""Tests of the VSC and PID FMUs (target/fmu/VSC.fmu, target/fmu/PID.fmu) with fmpy.

What is tested is the contract of the FMI 2.0 Co-Simulation export layer and of the two
controllers (INTERFACE.md, MODEL.md sec. 3 and 4):

- the modelDescription.xml: fmpy's validator, fmutool -check, names, types, causalities,
  variabilities, units, defaults and the ModelStructure of INTERFACE.md;
- simulate_fmu() runs, and the recorded outputs are the formulas of MODEL.md sec. 3;
- the describing functions measured through the binary (open loop, e = a cos(w t)) match
  the closed forms of MODEL.md sec. 4, written here independently of the project's code;
- misuse of the FMI API returns fmi2Error and logs a message through the logger callback,
  without killing the process (each case runs in a forked child, so that a crash is
  reported as that case's failure), and a fresh instance works afterwards;
- FMU state get/set and serialize/deserialize round trips;
- direct feedthrough: outputs follow inputs set at the same communication point.

- guarantees the README states on top of that: a refused call changes nothing and the
  same instance carries on, fmi2Reset recovers, instances are independent, only fmi2*
  symbols are exported, logCalls follows fmi2SetDebugLogging.

The FMUs are looked for in $JOINTDF_FMU_DIR, by default where fmu-build writes them
($CARGO_TARGET_DIR/fmu, or <repo>/target/fmu; tests/conftest.py). If one is missing the
module is skipped, unless the environment variable CI is set: then a missing FMU is a
failure.
"""

from __future__ import annotations

import atexit
import ctypes
import itertools
import math
import os
import pickle
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

# One BLAS thread: the misuse cases fork, and a fork of a process with idle BLAS worker
# threads is safe, but nothing here needs them.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

# the FMU directory ($JOINTDF_FMU_DIR, $CARGO_TARGET_DIR/fmu or target/fmu) and the
# missing-FMU skip (a failure under CI): tests/conftest.py
from conftest import FMU_PATHS, require_fmus  # noqa: E402

require_fmus()

# (imported after the skip: nothing to load without FMUs)
from fmpy import calloc, extract, free, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2DoStepStatus,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)
from fmpy.logging import addLoggerProxy  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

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
    """MODEL.md (5a)/(5b) with e = q_ref - q, e' = dq_ref - dq, e'' = ddq_ref - ddq."""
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


# ============================================================ 1. model description
EXPECTED_VARIABLES = {
    # name: (type, causality, variability or None = not prescribed, unit or None = any)
    "VSC": {
        "q_ref": ("Real", "input", None, "rad"),
        "dq_ref": ("Real", "input", None, "rad/s"),
        "ddq_ref": ("Real", "input", None, "rad/s2"),
        "q": ("Real", "input", None, "rad"),
        "dq": ("Real", "input", None, "rad/s"),
        "ddq": ("Real", "input", None, "rad/s2"),
        "tau": ("Real", "output", None, "N.m"),
        "sigma": ("Real", "output", None, None),
        "order": ("Integer", "parameter", "fixed", None),
        "K": ("Real", "parameter", "tunable", None),
        "tau_max": ("Real", "parameter", "tunable", "N.m"),
        "c": ("Real", "parameter", "tunable", None),
        "xi": ("Real", "parameter", "tunable", None),
        "omega_n": ("Real", "parameter", "tunable", None),
    },
    "PID": {
        "q_ref": ("Real", "input", None, "rad"),
        "dq_ref": ("Real", "input", None, "rad/s"),
        "q": ("Real", "input", None, "rad"),
        "dq": ("Real", "input", None, "rad/s"),
        "tau": ("Real", "output", None, "N.m"),
        "Kp": ("Real", "parameter", "tunable", None),
        "Ki": ("Real", "parameter", "tunable", None),
        "Kd": ("Real", "parameter", "tunable", None),
        "tau_max": ("Real", "parameter", "tunable", "N.m"),
    },
}
# Outputs and the inputs they depend on directly (order is a parameter, so the VSC's
# outputs depend on all six inputs).
EXPECTED_DEPENDENCIES = {
    "VSC": {"tau": set(VSC_INPUTS), "sigma": set(VSC_INPUTS)},
    "PID": {"tau": set(PID_INPUTS)},
}

FMU_NAMES = ["VSC", "PID"]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_validate_fmu_reports_no_problem(name):
    problems = validate_fmu(str(FMU_PATHS[name]))
    assert problems == [], f"fmpy.validation.validate_fmu({name}.fmu):\n" + "\n".join(problems)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmutool_check_passes(name):
    fmutool = Path(sys.executable).parent / "fmutool"
    if not fmutool.exists():
        fmutool = shutil.which("fmutool")
    assert fmutool, "fmutool (fmu-manipulation-toolbox) is not installed in this environment"
    proc = subprocess.run([str(fmutool), "-input", str(FMU_PATHS[name]), "-check"],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NO_COLOR": "1"})
    out = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    errors = [line for line in out.splitlines() if line.startswith(("ERROR", "CRITICAL"))]
    assert proc.returncode == 0, f"fmutool -check exited with {proc.returncode}:\n{out}"
    assert not errors, "fmutool -check logged errors:\n" + "\n".join(errors)
    assert "compliant with FMI-2.0" in out, f"fmutool -check did not confirm FMI 2.0:\n{out}"
    assert "No semantic error" in out, f"fmutool -check did not run its semantic checks:\n{out}"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_description_matches_interface(name):
    m = Model.get(name)
    md = m.md
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None, "no CoSimulation element"
    assert md.coSimulation.modelIdentifier == name
    assert md.coSimulation.canGetAndSetFMUstate, "canGetAndSetFMUState is not true"
    assert md.coSimulation.canSerializeFMUstate, "canSerializeFMUState is not true"

    expected = EXPECTED_VARIABLES[name]
    ports = {v.name: v for v in md.modelVariables
             if v.causality in ("input", "output", "parameter")}
    assert set(ports) == set(expected), (
        f"inputs/outputs/parameters differ from INTERFACE.md: extra "
        f"{sorted(set(ports) - set(expected))}, missing {sorted(set(expected) - set(ports))}")
    problems = []
    for vname, (type_, causality, variability, unit) in expected.items():
        v = ports[vname]
        if v.type != type_:
            problems.append(f"{vname}: type {v.type}, expected {type_}")
        if v.causality != causality:
            problems.append(f"{vname}: causality {v.causality}, expected {causality}")
        if variability and v.variability != variability:
            problems.append(f"{vname}: variability {v.variability}, expected {variability}")
    for v in md.modelVariables:
        if v.type == "Real":
            declared = v.unit or (v.declaredType.unit if v.declaredType else None)
            want = expected.get(v.name, (None, None, None, None))[3]
            if not declared:
                problems.append(f"{v.name}: Real without a unit")
            elif want and declared != want:
                problems.append(f"{v.name}: unit {declared!r}, expected {want!r}")
    assert not problems, "\n".join(problems)

    outputs = {u.variable.name: u for u in md.outputs}
    assert set(outputs) == set(EXPECTED_DEPENDENCIES[name]), \
        f"ModelStructure/Outputs lists {sorted(outputs)}"
    for out, deps in EXPECTED_DEPENDENCIES[name].items():
        listed = outputs[out].dependencies
        if listed is not None:  # None: attribute absent, i.e. depends on all knowns
            assert {d.name for d in listed} == deps, \
                f"{out} dependencies {sorted(d.name for d in listed)}, expected {sorted(deps)}"


# VSC: the contract (MODEL.md, Fig. 5 of the paper); PID: the README's table.
DEFAULTS = {"VSC": VSC_DEFAULTS, "PID": dict(Kp=50.0, Ki=10.0, Kd=20.0, tau_max=10.0)}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_start_values_are_the_defaults(name):
    m = Model.get(name)
    for vname, value in DEFAULTS[name].items():
        start = m.vars[vname].start
        assert start is not None and float(start) == value, f"{vname} start {start!r}, expected {value}"
    # and an instance really starts from them
    inst = new_instance(name)
    for vname, value in DEFAULTS[name].items():
        assert inst.get(vname) == value, f"{vname} = {inst.get(vname)} after initialization"
    inst.free()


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


# ==================================================================== 4. misuse table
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


INIT_INPUTS = {"VSC": dict(q_ref=0.3, dq_ref=0.1, ddq_ref=0.05, q=0.1, dq=0.02, ddq=0.01),
               "PID": dict(q_ref=0.3, dq_ref=0.1, q=0.1, dq=0.02)}
PID_PARAMS = dict(Kp=2.0, Ki=1.0, Kd=0.5, tau_max=10.0)
MISUSE_PARAMS_OF = {"VSC": {}, "PID": PID_PARAMS}  # parameters of the misused instances
GAIN = {"VSC": "K", "PID": "Kp"}


def expected_tau_now(name, params, inputs, integral=0.0):
    if name == "VSC":
        return float(vsc_tau(params, inputs))
    return float(pid_tau({**PID_PARAMS, **params}, inputs, integral))


def fresh_instance_works(name):
    """A new instance, created after the error in the same process, computes tau."""
    params = dict(K=4.0) if name == "VSC" else PID_PARAMS
    inst = new_instance(name, params=params, inputs=INIT_INPUTS[name])
    got = [inst.get("tau")]
    inst.step(0.01)
    got.append(inst.get("tau"))
    e = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    want = [expected_tau_now(name, params, INIT_INPUTS[name]),
            expected_tau_now(name, params, INIT_INPUTS[name], integral=e * 0.01)]
    inst.free()
    return got, want


def same_instance_carries_on(inst: Instance, name, resume):
    """After the refused call, the same instance goes on: it completes its initialization
    if it had not, then computes tau at its time and after one more step."""
    if resume == "init":
        inst.initialize(INIT_INPUTS[name])
    elif resume == "exit":
        inst.set(**INIT_INPUTS[name])
        inst.fmu.exitInitializationMode()
    params = MISUSE_PARAMS_OF[name]
    e = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    values = _values(inst, name, True)
    got = [inst.get("tau")]
    inst.step(0.01)
    got.append(inst.get("tau"))
    want = [expected_tau_now(name, params, INIT_INPUTS[name], integral=e * (inst.t - 0.01)),
            expected_tau_now(name, params, INIT_INPUTS[name], integral=e * inst.t)]
    return got, want, values


def reference_values(name):
    """What _values() reads from an untouched instance initialized like the misused ones."""
    inst = new_instance(name, params=MISUSE_PARAMS_OF[name], inputs=INIT_INPUTS[name])
    values = _values(inst, name, True)
    inst.free()
    return values


def _unknown_vr(m: Model) -> int:
    return max(v.valueReference for v in m.md.modelVariables) + 1000


def _vr_only_of(m: Model, name: str, not_type: str):
    """The value reference of `name`, provided no variable of type `not_type` shares it
    (FMI 2.0 lets value references of different types coincide)."""
    vr = m.vr(name)
    return None if vr in m.vrs_of_type(not_type) else vr


def _blob(model_name):
    inst = new_instance(model_name, inputs=INIT_INPUTS[model_name])
    inst.step(0.01)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    return blob


def _case(fmus, init=True, carries_on=False, keeps_values=False, resume=None):
    """Metadata of a misuse case.

    init: the instance is initialized (at t = 0, INIT_INPUTS) before the call, else only
      instantiated; carries_on: README promises the refused call "changes nothing (the
      instance carries on)" and logs one message: checked on the same instance, resuming
      its initialization as `resume` says ("init": all of it, "exit": exit only);
    keeps_values: the call tried to set a value: inputs and parameters are unchanged.
    """
    def deco(fn):
        fn.fmus, fn.init, fn.carries_on, fn.keeps_values = fmus, init, carries_on, keeps_values
        fn.resume = resume if resume is not None else (None if init else "init")
        return fn
    return deco


class SkipCase(Exception):
    pass


LOG_MARK = [0]  # index in LOG from which the misuse call's messages are counted
BOTH = ("VSC", "PID")

# Each case: (inst, m) -> None; performs ONE misuse call on `inst` (auxiliary calls
# before it move LOG_MARK past their own messages).


@_case(BOTH, init=False, carries_on=True)
def dostep_in_instantiated_state(inst, m):
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, init=False, carries_on=True)
def dostep_after_setup_experiment(inst, m):
    inst.fmu.setupExperiment(startTime=0.0)
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, init=False, carries_on=True, resume="exit")
def dostep_in_initialization_mode(inst, m):
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, init=False, carries_on=True)
def exit_initialization_without_enter(inst, m):
    inst.fmu.exitInitializationMode()


@_case(BOTH)
def dostep_after_terminate(inst, m):
    inst.fmu.terminate()
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, carries_on=True)
def get_real_unknown_vr(inst, m):
    inst.fmu.getReal([_unknown_vr(m)])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_real_unknown_vr(inst, m):
    inst.fmu.setReal([_unknown_vr(m)], [1.0])


@_case(BOTH, carries_on=True)
def get_real_known_and_unknown_vr(inst, m):
    inst.fmu.getReal([m.vr("tau"), _unknown_vr(m)])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_real_valid_and_unknown_vr(inst, m):
    inst.fmu.setReal([m.vr("q_ref"), _unknown_vr(m)], [0.7, 1.0])


@_case(("VSC",), carries_on=True, keeps_values=True)
def set_fixed_order_after_init(inst, m):
    inst.fmu.setInteger([m.vr("order")], [2])


@_case(("VSC",), init=False, carries_on=True, keeps_values=True)
def set_order_outside_declared_range(inst, m):
    inst.fmu.setInteger([m.vr("order")], [3])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_tau_max_below_declared_min(inst, m):
    inst.fmu.setReal([m.vr("tau_max")], [-1.0])


@_case(BOTH, carries_on=True)
def dostep_zero_step(inst, m):
    inst.fmu.doStep(0.0, 0.0)


@_case(BOTH, carries_on=True)
def dostep_negative_step(inst, m):
    inst.fmu.doStep(0.0, -0.01)


@_case(BOTH, carries_on=True)
def dostep_nan_step(inst, m):
    inst.fmu.doStep(0.0, float("nan"))


@_case(BOTH, carries_on=True)
def dostep_time_ahead(inst, m):
    inst.fmu.doStep(0.5, 0.01)


@_case(BOTH, carries_on=True)
def dostep_time_behind(inst, m):
    inst.step(0.01)
    inst.step(0.01)
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, carries_on=True, keeps_values=True)
def set_input_nan(inst, m):
    inst.fmu.setReal([m.vr("q_ref")], [float("nan")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_input_inf(inst, m):
    inst.fmu.setReal([m.vr("q_ref")], [float("inf")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_input_minus_inf(inst, m):
    inst.fmu.setReal([m.vr("q")], [float("-inf")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_inputs_valid_then_nan(inst, m):
    inst.fmu.setReal([m.vr("q_ref"), m.vr("dq_ref")], [0.7, float("nan")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_parameter_nan(inst, m):
    inst.fmu.setReal([m.vr(GAIN[m.name])], [float("nan")])


@_case(BOTH, init=False, carries_on=True, keeps_values=True)
def set_parameter_inf_before_init(inst, m):
    inst.fmu.setReal([m.vr(GAIN[m.name])], [float("inf")])


@_case(BOTH)
def deserialize_garbage(inst, m):
    inst.fmu.deSerializeFMUstate(b"this is not an FMU state \x00\xff\x13\x37" * 4)


@_case(BOTH)
def deserialize_empty(inst, m):
    inst.fmu.deSerializeFMUstate(b"")


@_case(BOTH)
def deserialize_truncated_half(inst, m):
    blob = _blob(m.name)
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(blob[: len(blob) // 2])


@_case(BOTH)
def deserialize_truncated_last_byte(inst, m):
    blob = _blob(m.name)
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(blob[:-1])


@_case(BOTH)
def deserialize_flipped_byte(inst, m):
    blob = bytearray(_blob(m.name))
    blob[len(blob) // 2] ^= 0x5A
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(bytes(blob))


@_case(BOTH)
def deserialize_other_models_blob(inst, m):
    blob = _blob("PID" if m.name == "VSC" else "VSC")
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(blob)


@_case(BOTH, carries_on=True)
def get_integer_of_real(inst, m):
    vr = _vr_only_of(m, "tau", "Integer")
    if vr is None:
        raise SkipCase("tau's value reference is also an Integer's")
    inst.fmu.getInteger([vr])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_integer_of_real(inst, m):
    vr = _vr_only_of(m, "tau_max", "Integer")
    if vr is None:
        raise SkipCase("tau_max's value reference is also an Integer's")
    inst.fmu.setInteger([vr], [3])


@_case(BOTH, carries_on=True)
def get_boolean_of_real(inst, m):
    vr = _vr_only_of(m, "tau", "Boolean")
    if vr is None:
        raise SkipCase("tau's value reference is also a Boolean's")
    inst.fmu.getBoolean([vr])


@_case(("VSC",), carries_on=True)
def get_real_of_integer(inst, m):
    vr = _vr_only_of(m, "order", "Real")
    if vr is None:
        raise SkipCase("order's value reference is also a Real's")
    inst.fmu.getReal([vr])


@_case(("VSC",), init=False, carries_on=True, keeps_values=True)
def set_real_of_integer(inst, m):
    vr = _vr_only_of(m, "order", "Real")
    if vr is None:
        raise SkipCase("order's value reference is also a Real's")
    inst.fmu.setReal([vr], [2.0])


@_case(BOTH)
def set_real_input_derivatives(inst, m):
    inst.fmu.setRealInputDerivatives([m.vr("q_ref")], [1], [0.5])


@_case(BOTH)
def get_real_output_derivatives(inst, m):
    inst.fmu.getRealOutputDerivatives([m.vr("tau")], [1])


@_case(BOTH)
def cancel_step(inst, m):
    inst.fmu.cancelStep()


@_case(BOTH, init=False)
def get_status_before_stepping(inst, m):
    inst.fmu.getStatus(fmi2DoStepStatus)


MISUSE_CASES = [
    dostep_in_instantiated_state, dostep_after_setup_experiment, dostep_in_initialization_mode,
    exit_initialization_without_enter, dostep_after_terminate,
    get_real_unknown_vr, set_real_unknown_vr, get_real_known_and_unknown_vr,
    set_real_valid_and_unknown_vr,
    set_fixed_order_after_init, set_order_outside_declared_range, set_tau_max_below_declared_min,
    dostep_zero_step, dostep_negative_step, dostep_nan_step,
    dostep_time_ahead, dostep_time_behind,
    set_input_nan, set_input_inf, set_input_minus_inf, set_inputs_valid_then_nan,
    set_parameter_nan, set_parameter_inf_before_init,
    deserialize_garbage, deserialize_empty, deserialize_truncated_half,
    deserialize_truncated_last_byte, deserialize_flipped_byte, deserialize_other_models_blob,
    get_integer_of_real, set_integer_of_real, get_boolean_of_real,
    get_real_of_integer, set_real_of_integer,
    set_real_input_derivatives, get_real_output_derivatives, cancel_step,
    get_status_before_stepping,
]
MISUSE_PARAMS = [pytest.param(name, case, id=f"{name}-{case.__name__}")
                 for case in MISUSE_CASES for name in FMU_NAMES if name in case.fmus]


def _values(inst: Instance, name, with_outputs):
    """Inputs, parameters (and tau once initialized) as read back; errors as text."""
    keys = ["q_ref", "dq_ref", "q", GAIN[name], "tau_max"] + (["order"] if name == "VSC" else [])
    keys += ["tau"] if with_outputs else []
    out = {}
    for key in keys:
        try:
            out[key] = inst.get(key)
        except Exception as exc:
            out[key] = f"{type(exc).__name__}: {exc}"
    return out


def _misuse_child(name, case):
    m = Model.get(name)
    inst = new_instance(name, params=MISUSE_PARAMS_OF[name],
                        inputs=INIT_INPUTS[name] if case.init else None, init=case.init)
    # Values are compared before and after the call when the instance is initialized
    # (fmi2GetXXX is allowed in the error state, for debugging: FMI 2.0 table 2.1); an
    # instance that is only instantiated is compared once its initialization is resumed
    # (these FMUs refuse fmi2GetReal in the Instantiated state).
    old = _values(inst, name, True) if case.init else reference_values(name)
    LOG_MARK[0] = len(LOG)
    outcome = {"status": None, "exception": None, "skip": None}
    try:
        case(inst, m)
    except FMICallException as exc:
        outcome["status"] = exc.status
        outcome["exception"] = str(exc)
    except SkipCase as exc:
        outcome["skip"] = str(exc)
        return outcome
    except Exception as exc:  # not an FMI status: e.g. fmpy could not even make the call
        outcome["exception"] = f"{type(exc).__name__}: {exc}"
    outcome["messages"] = LOG[LOG_MARK[0]:]
    outcome["instance"] = inst.name
    outcome["old"], outcome["after"] = old, _values(inst, name, True) if case.init else None
    if case.carries_on:
        try:
            outcome["carry_on"] = same_instance_carries_on(inst, name, case.resume)
            if not case.init:
                outcome["after"] = outcome["carry_on"][2]
        except Exception as exc:
            outcome["carry_on"] = f"{type(exc).__name__}: {exc}"
    try:
        inst.free()
    except Exception as exc:
        outcome["free"] = f"{type(exc).__name__}: {exc}"
    outcome["fresh"] = fresh_instance_works(name)
    return outcome


@pytest.mark.parametrize("name,case", MISUSE_PARAMS)
def test_misuse_returns_error_and_logs(name, case):
    """The contract: fmi2Error, a message through the logger callback (debug logging is
    off), the process survives, a fresh instance works. For the README's "changes
    nothing" cases also: exactly one message, values unchanged, the same instance goes on."""
    for model_name in FMU_NAMES:  # extracted in the parent, which cleans them up at exit
        Model.get(model_name)
    out = run_isolated(_misuse_child, name, case)
    if out["skip"]:
        pytest.skip(out["skip"])
    msgs = out["messages"]
    shown = "\n".join(f"  [{STATUS_NAMES[s] if 0 <= s < 6 else s}] {inst!r} {cat!r}: {msg}"
                      for inst, s, cat, msg in msgs) or "  (none)"
    status = out["status"]
    assert status == fmi2Error, (
        f"expected fmi2Error (3), got "
        f"{'OK (no exception)' if status is None and not out['exception'] else status} "
        f"[{out['exception']}]; log messages:\n{shown}")
    errors = [m for m in msgs if m[1] >= fmi2Error and m[3].strip()]
    assert errors, f"fmi2Error returned but no error message was logged; log messages:\n{shown}"
    assert any(m[0] == out["instance"] for m in errors), (
        f"the error message does not carry the instance name {out['instance']!r}:\n{shown}")
    got, want = out["fresh"]
    assert_close(got, want, "tau of a fresh instance after the error")
    if case.keeps_values:
        assert out["after"] is not None, f"values could not be read back: {out['carry_on']}"
        unreadable = {k: v for k, v in out["old"].items() if isinstance(v, str)}
        assert not unreadable, f"values could not be read: {unreadable}"
        changed = {k: (out["old"][k], out["after"][k]) for k in out["old"]
                   if out["after"][k] != out["old"][k]}
        assert not changed, f"the refused call changed values (before, after): {changed}"
    if case.carries_on:
        assert len(errors) == 1, f"README: one message per refused call; got\n{shown}"
        carry = out["carry_on"]
        assert not isinstance(carry, str), f"the same instance cannot go on after the error: {carry}"
        assert_close(carry[0], carry[1], "tau of the same instance after the error (README: "
                     "the instance carries on)")


# ====================================================== README guarantees, more
@pytest.mark.parametrize("name", FMU_NAMES)
def test_reset_after_error_recovers(name):
    """README: after an error, fmi2Reset recovers; the instance is as newly instantiated
    (FMI 2.0: all variables have their default values)."""
    inst = new_instance(name, params={GAIN[name]: 3.0}, inputs=INIT_INPUTS[name])
    inst.step(0.01)
    with pytest.raises(FMICallException) as exc_info:
        inst.fmu.doStep(1.0, 0.01)
    assert exc_info.value.status == fmi2Error
    inst.fmu.reset()
    inst.t = 0.0
    inst.initialize(INIT_INPUTS[name])  # no parameter set: the defaults are back
    assert inst.get(GAIN[name]) == DEFAULTS[name][GAIN[name]], "the gain was not reset to its start"
    assert_close(inst.get("tau"), expected_tau_now(name, DEFAULTS[name], INIT_INPUTS[name]),
                 "tau after fmi2Reset and a new initialization")
    inst.step(0.01)
    inst.free()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_instances_are_independent(name):
    """README: no global mutable state. Two instances with different parameters and
    inputs, stepped in turns, each follow their own formula."""
    params_a = {"VSC": dict(order=1, K=2.0, tau_max=50.0), "PID": dict(PID_PARAMS, Ki=3.0)}[name]
    params_b = {"VSC": dict(order=2, K=0.5, tau_max=50.0, omega_n=3.0),
                "PID": dict(PID_PARAMS, Ki=-1.0, Kp=0.5)}[name]
    a = new_instance(name, params=params_a, inputs=INIT_INPUTS[name])
    b = new_instance(name, params=params_b)
    u_b = {k: -v for k, v in INIT_INPUTS[name].items()}
    b.set(**u_b)
    e_a = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    h = 0.01
    for k in range(30):
        assert_close(a.get("tau"), expected_tau_now(name, params_a, INIT_INPUTS[name], e_a * k * h),
                     f"instance a, step {k}")
        assert_close(b.get("tau"), expected_tau_now(name, params_b, u_b, -e_a * b.t),
                     f"instance b, step {k} (t = {b.t})")
        a.step(h)
        if k % 2 == 0:  # b is two steps behind every other step, then catches up
            continue
        b.step(h)
        b.step(h)
    a.free()
    b.free()


# The status getters and the kinds each cannot give (all of them but
# fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated)).
UNAVAILABLE_STATUS = [("getStatus", (0, 1, 2, 3)), ("getRealStatus", (0, 1, 3)),
                      ("getIntegerStatus", (0, 1, 2, 3)), ("getBooleanStatus", (0, 1, 2)),
                      ("getStringStatus", (0, 1, 2, 3))]


@pytest.mark.parametrize("name", FMU_NAMES + ["Robot2R"])
def test_a_status_it_cannot_give_is_discarded(name):
    """FMI 2.0 sec. 4.2.3: "If a status is required which cannot be retrieved by the slave,
    it returns fmi2Discard": one message saying so, nothing changed, the instance steps on."""
    inst = new_instance(name, inputs=INIT_INPUTS.get(name))
    inst.step(0.01)
    outputs = inst.get("tau") if name != "Robot2R" else inst.get("q1")
    for function, kinds in UNAVAILABLE_STATUS:
        for kind in kinds:
            mark = len(inst.logs())
            with pytest.raises(FMICallException) as exc:
                getattr(inst.fmu, function)(kind)
            assert exc.value.status == fmi2Discard, f"{function}({kind}): {exc.value}"
            new = inst.logs()[mark:]
            assert len(new) == 1 and new[0][1] == fmi2Discard, f"{function}({kind}): {new}"
            assert "cannot be given" in new[0][3], new
    assert (inst.get("tau") if name != "Robot2R" else inst.get("q1")) == outputs
    assert inst.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(0.01, abs=1e-15)
    assert inst.fmu.getBooleanStatus(fmi2Terminated) is False
    inst.step(0.01)
    inst.free()


FMI2_CS_FUNCTIONS = {"fmi2" + f for f in (
    "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment "
    "EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger "
    "GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate "
    "FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate "
    "GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep "
    "CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus"
).split()}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_only_fmi2_symbols_are_exported(name):
    """README: only fmi2* symbols are exported; and all 34 of FMI 2.0 Co-Simulation are."""
    nm = shutil.which("nm")
    if not nm:
        pytest.skip("nm (binutils) is not installed")
    m = Model.get(name)
    lib = Path(m.unzipdir) / "binaries" / "linux64" / f"{name}.so"
    proc = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True,
                          text=True, check=True)
    symbols = [line.split()[-1] for line in proc.stdout.splitlines() if line.strip()]
    others = [s for s in symbols if not s.startswith("fmi2")]
    assert not others, f"{name}.so exports non-FMI symbols: {others[:20]}"
    missing = sorted(FMI2_CS_FUNCTIONS - set(symbols))
    assert not missing, f"{name}.so lacks FMI 2.0 Co-Simulation functions: {missing}"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_debug_logging_switches_log_calls(name):
    """README: errors are always logged; logCalls is switched by fmi2SetDebugLogging."""
    inst = new_instance(name, inputs=INIT_INPUTS[name])
    mark = len(inst.logs())
    inst.get("tau")
    assert len(inst.logs()) == mark, f"logging is off, yet: {inst.logs()[mark:]}"
    inst.fmu.setDebugLogging(True, ["logCalls"])
    mark = len(inst.logs())
    inst.get("tau")
    inst.step(0.01)
    calls = [m for m in inst.logs()[mark:] if m[2] == "logCalls"]
    assert calls, f"no logCalls message after fmi2SetDebugLogging(on, [logCalls]): {inst.logs()[mark:]}"
    inst.fmu.setDebugLogging(False, [])
    mark = len(inst.logs())
    inst.get("tau")
    inst.step(0.01)
    assert len(inst.logs()) == mark, f"logging switched off, yet: {inst.logs()[mark:]}"
    inst.free()


def test_vsc_order_can_be_set_in_initialization_mode():
    """A fixed parameter may be set until fmi2ExitInitializationMode (FMI 2.0 sec. 2.2.7)."""
    inst = new_instance("VSC", init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(order=2, K=0.5, tau_max=100.0, **INIT_INPUTS["VSC"])
    inst.fmu.exitInitializationMode()
    p = dict(order=2, K=0.5, tau_max=100.0)
    assert inst.get("order") == 2
    assert_close(inst.get("tau"), vsc_tau(p, INIT_INPUTS["VSC"]), "tau of the SOM")
    inst.free()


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
