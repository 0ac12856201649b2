"""What the tests of the Robot2R FMU (test_robot2r_*.py) share: not a test module.

- the model (docs/model.md sec. 1-2, Tables I-IV): the constants, H(q), c(q, q') + g(q) and
  the energy of the rigid arm (`arm_matrices`, `rigid_energy`), a matrix exponential;
  every expected value of the tests is computed from these formulas, independently of
  the project's Rust code;
- access to the FMU: `RobotModel` (one extraction), `new_robot`, the outputs (`outputs`,
  `out_tuple`), `raw_do_step` (fmi2DoStep's status, whatever it is), `set_torques`,
  `show` (log messages for an assertion);
- the parameters of docs/fmus.md with their types, units, defaults and ranges
  (`PARAMETERS`, `DEFAULTS`, `REAL_PARAMETERS`);
- `simulate` (simulate_fmu on the output grid) and `close` (a relative comparison);
- `_torque`: the sign-changing torques of the state, determinism and degenerate tests;
- for the misuse tests (test_robot2r_misuse.py, test_robot2r_parameters.py): the misused
  instances (`MISUSE_PARAMS`, `INIT_TAU`), `_values`, `carries_on`,
  `fresh_instance_works`, `Mark`, `check_refused`, `_prepare_models`.

The logger, the low-level instance wrapper and the forked-child runner are those of
fmus_common.py (one fmpy logger proxy per process: see there); importing it skips a
test module when an FMU is missing (a failure under CI).
"""

from __future__ import annotations

import atexit
import ctypes
import math
import re
import shutil
import tempfile

import numpy as np
import pytest

# the shared logger, Instance, run_isolated; and the FMU directory, whose FMUs (Robot2R
# among them) it checks for at import: a missing one skips (fails under CI) the importer
import fmus_common as base

ROBOT_FMU = base.FMU_PATHS["Robot2R"]

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi2 import fmi2Error  # noqa: E402

LOG = base.LOG
STATUS_NAMES = base.STATUS_NAMES
Instance = base.Instance
run_isolated = base.run_isolated


# ================================================================== the model (docs/model.md)
# Table I
M1, M2, R1, R2 = 0.5, 6.25, 1.0, 0.8
J1M = J2M = 1.0
J1G = J2G = 4.0
JM = (J1M + J1G, J2M + J2G)                       # motor side inertia J_M = J_im + J_ig
L_DIAG = ((M1 + M2) * R1**2 + M2 * R2**2, M2 * R2**2)  # 10.75, 4.0: the links alone
J_RIGID = (L_DIAG[0] + JM[0], L_DIAG[1] + JM[1])  # 15.75, 9.0
KC, BV, FS = 5.0, 0.5, 5.0                        # Table II, Fs = K
H_PLAY, EPS = 0.018, 0.8                          # Table III
KM, BM = 2e4, 1e2                                 # Table IV

assert np.allclose(J_RIGID, (15.75, 9.0), rtol=1e-15) and np.allclose(L_DIAG, (10.75, 4.0), rtol=1e-15)


def arm_matrices(q, dq, p=None, rigid_j=(True, True)):
    """docs/model.md sec. 1: H(q) (with the J terms of the joints whose motor is locked to the
    link), c(q, q') + g(q); coupled arm. p overrides masses, lengths, inertias, g."""
    p = {"m1": M1, "m2": M2, "r1": R1, "r2": R2, "J1m": J1M, "J2m": J2M, "J1g": J1G,
         "J2g": J2G, "g": 0.0, **(p or {})}
    m1, m2, r1, r2, g = p["m1"], p["m2"], p["r1"], p["r2"], p["g"]
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    h11 = (m1 + m2) * r1**2 + m2 * r2**2 + 2 * m2 * r1 * r2 * c2
    h12 = m2 * r2**2 + m2 * r1 * r2 * c2
    h22 = m2 * r2**2
    if rigid_j[0]:
        h11 += p["J1m"] + p["J1g"]
    if rigid_j[1]:
        h22 += p["J2m"] + p["J2g"]
    H = np.array([[h11, h12], [h12, h22]])
    c = np.array([-m2 * r1 * r2 * s2 * (dq[1] ** 2 + 2 * dq[0] * dq[1]),
                  m2 * r1 * r2 * s2 * dq[0] ** 2])
    grav = np.array([g * ((m1 + m2) * r1 * c1 + m2 * r2 * c12), g * m2 * r2 * c12])
    return H, c + grav


def rigid_energy(q, dq, p=None):
    """1/2 q'^T H q' + V(q), V = g ((m1+m2) r1 sin q1 + m2 r2 sin(q1+q2)) (dV/dq = g(q))."""
    p = {"m1": M1, "m2": M2, "r1": R1, "r2": R2, "g": 0.0, **(p or {})}
    H, _ = arm_matrices(q, (0.0, 0.0), p)
    dq = np.asarray(dq)
    v = p["g"] * ((p["m1"] + p["m2"]) * p["r1"] * math.sin(q[0])
                  + p["m2"] * p["r2"] * math.sin(q[0] + q[1]))
    return 0.5 * dq @ H @ dq + v


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (numpy only)."""
    norm = np.max(np.sum(np.abs(a), axis=1))
    s = max(0, int(math.ceil(math.log2(norm / 0.05)))) if norm > 0 else 0
    x = a / 2.0**s
    term = np.eye(len(a))
    out = np.eye(len(a))
    for k in range(1, 20):
        term = term @ x / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


# ============================================================= access to the FMU
class RobotModel(base.Model):
    """Robot2R.fmu: its model description and one extraction shared by all instances."""

    _the: "RobotModel | None" = None

    def __init__(self):  # noqa: D107 (base.Model looks names up in fmus_common.FMU_PATHS)
        self.name = "Robot2R"
        self.path = ROBOT_FMU
        self.md = read_model_description(str(self.path))
        self.unzipdir = extract(str(self.path), tempfile.mkdtemp(prefix="jointdf-Robot2R-"))
        atexit.register(shutil.rmtree, self.unzipdir, True)
        self.vars = {v.name: v for v in self.md.modelVariables}

    @classmethod
    def the(cls) -> "RobotModel":
        if cls._the is None:
            cls._the = RobotModel()
        return cls._the


def new_robot(params=None, inputs=None, init=True, logging_on=False) -> Instance:
    return Instance(RobotModel.the(), params=params, inputs=inputs, init=init,
                    logging_on=logging_on)


REAL_OUTPUTS = ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "qm1", "qm2", "dqm1", "dqm2", "energy")
INT_OUTPUTS = ("impacts1", "impacts2")
OUTPUTS = REAL_OUTPUTS + INT_OUTPUTS


def outputs(inst: Instance) -> dict:
    m = inst.model
    reals = inst.fmu.getReal([m.vr(n) for n in REAL_OUTPUTS])
    ints = inst.fmu.getInteger([m.vr(n) for n in INT_OUTPUTS])
    return dict(zip(REAL_OUTPUTS, reals)) | dict(zip(INT_OUTPUTS, ints))


def out_tuple(inst: Instance) -> tuple:
    o = outputs(inst)
    return tuple(o[n] for n in OUTPUTS)


def raw_do_step(inst: Instance, t: float, h: float) -> int:
    """fmi2DoStep through the C function itself: its status, whatever it is (fmpy's
    wrapper raises on fmi2Discard and hides the status of a refused call)."""
    f = inst.fmu.dll.fmi2DoStep
    f.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    f.restype = ctypes.c_int
    return int(f(inst.fmu.component, ctypes.c_double(t), ctypes.c_double(h), 0))


def set_torques(inst: Instance, tau1: float, tau2: float):
    m = inst.model
    inst.fmu.setReal([m.vr("tau1"), m.vr("tau2")], [float(tau1), float(tau2)])


def show(msgs) -> str:
    return "\n".join(f"  [{STATUS_NAMES[s] if 0 <= s < 6 else s}] {i!r} {c!r}: {m}"
                     for i, s, c, m in msgs) or "  (none)"


# ======================================================== the parameters (docs/fmus.md)
def _real(unit, start, vmin=None, vmax=None, var=None):
    return ("Real", unit, start, vmin, vmax, var)


# Parameters: (type, unit, start, min, max). docs/model.md Tables I-IV, g = 0; the joint
# models rigid, the coupled arm, at rest at q = 0 by default; the solver's settings.
PARAMETERS = {
    "m1": _real("kg", 0.5, 0.0), "m2": _real("kg", 6.25, 0.0),
    "r1": _real("m", 1.0, 0.0), "r2": _real("m", 0.8, 0.0),
    "J1m": _real("kg.m2", 1.0, 0.0), "J2m": _real("kg.m2", 1.0, 0.0),
    "J1g": _real("kg.m2", 4.0, 0.0), "J2g": _real("kg.m2", 4.0, 0.0),
    "g": _real("m/s2", 0.0),
    "model1": ("Integer", None, 0, 0, 3, None), "model2": ("Integer", None, 0, 0, 3, None),
    "Kc1": _real("N.m", 5.0, 0.0), "Kc2": _real("N.m", 5.0, 0.0),
    "Bv1": _real("N.m.s/rad", 0.5, 0.0), "Bv2": _real("N.m.s/rad", 0.5, 0.0),
    "Fs1": _real("N.m", 5.0, 0.0), "Fs2": _real("N.m", 5.0, 0.0),
    "h1": _real("rad", 0.018, 0.0), "h2": _real("rad", 0.018, 0.0),
    "eps1": _real("1", 0.8, 0.0, 1.0), "eps2": _real("1", 0.8, 0.0, 1.0),
    "Km1": _real("N.m/rad", 2e4, 0.0), "Km2": _real("N.m/rad", 2e4, 0.0),
    "Bm1": _real("N.m.s/rad", 1e2, 0.0), "Bm2": _real("N.m.s/rad", 1e2, 0.0),
    "decoupled": ("Boolean", None, False, None, None, None),
    "q1_0": _real("rad", 0.0), "q2_0": _real("rad", 0.0),
    "dq1_0": _real("rad/s", 0.0), "dq2_0": _real("rad/s", 0.0),
    # "the internal solver's tolerance and step limits are parameters too" (any unit)
    "rtol": _real(None, 1e-8, 0.0, 0.1), "atol": _real(None, 1e-10, 0.0),
    "h_max": _real("s", 1e-2, 0.0), "max_steps": ("Integer", None, 100000, 1, None, None),
}
DEFAULTS = {n: spec[2] for n, spec in PARAMETERS.items()}
REAL_PARAMETERS = [n for n, spec in PARAMETERS.items() if spec[0] == "Real"]


# ========================================= simulate_fmu() (sec. 2 and the energy tests)
SIM_OUT = list(OUTPUTS)


def simulate(start_values, stop, dt=0.01):
    res = simulate_fmu(str(ROBOT_FMU), start_time=0.0, stop_time=stop, output_interval=dt,
                       step_size=dt, start_values=start_values, output=SIM_OUT)
    n = int(round(stop / dt)) + 1
    assert len(res) == n and np.allclose(res["time"], np.arange(n) * dt, atol=1e-9), \
        "simulate_fmu did not run to the stop time on the output grid"
    for name in REAL_OUTPUTS:
        assert np.all(np.isfinite(res[name])), f"{name} is not finite"
    return res


def close(actual, expected, what, tol=1e-9):
    """|actual - expected| <= tol * max(1, |expected|), elementwise."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    err = np.abs(actual - expected) / np.maximum(1.0, np.abs(expected))
    if not np.all(err <= tol):
        i = int(np.argmax(err))
        pytest.fail(f"{what}: error {err.flat[i]:.3e} > {tol:g} at index {i}: "
                    f"got {actual.flat[i]!r}, expected {expected.flat[i]!r}")


# the sign-changing torques of the state, determinism and degenerate-joint tests
STATE_AMPLITUDE = {0: 2.0, 1: 7.0, 2: 2.0, 3: 2.0}


def _torque(model, t):
    a = STATE_AMPLITUDE[model]
    return a * math.sin(5.0 * t), -0.8 * a * math.cos(4.0 * t)


# =========================================== the misuse tests (test_robot2r_misuse*.py)
# The misused instances: decoupled rigid arm, torques (0.5, -0.3) from t = 0, so that the
# same instance's later motion has a closed form: q = tau t^2 / (2 J).
MISUSE_PARAMS = dict(decoupled=True)
INIT_TAU = dict(tau1=0.5, tau2=-0.3)
VALUE_KEYS = list(PARAMETERS) + ["tau1", "tau2"]


def _values(inst, with_outputs=True):
    keys = VALUE_KEYS + (list(OUTPUTS) if with_outputs else [])
    out = {}
    for key in keys:
        try:
            out[key] = inst.get(key)
        except Exception as exc:
            out[key] = f"{type(exc).__name__}: {exc}"
    return out


def _reference_values():
    inst = new_robot(params=MISUSE_PARAMS, inputs=INIT_TAU)
    v = _values(inst)
    inst.free()
    return v


def _closed_form_q(t):
    return [INIT_TAU["tau1"] * t * t / (2 * 15.75), INIT_TAU["tau2"] * t * t / (2 * 9.0)]


def carries_on(inst):
    """The same instance computes the closed form at its time and after two more steps."""
    got, want = [], []
    for _ in range(2):
        got += [inst.get("q1"), inst.get("q2")]
        want += _closed_form_q(inst.t)
        inst.step(0.01)
    got += [inst.get("q1"), inst.get("q2")]
    want += _closed_form_q(inst.t)
    return got, want


def fresh_instance_works():
    inst = new_robot(params=MISUSE_PARAMS, inputs=INIT_TAU)
    got, want = carries_on(inst)
    inst.free()
    return got, want


class Mark:
    """Index in LOG from which the misuse call's messages are counted."""
    at = 0


def _prepare_models():
    """Extract every FMU in the parent (which cleans the extractions up at exit)."""
    RobotModel.the()
    base.Model.get("VSC")
    base.Model.get("PID")


def check_refused(out, names, one_message=True):
    """fmi2Error, an error message carrying the instance name and matching `names`."""
    msgs = out["messages"]
    status = out["status"]
    assert status == fmi2Error, (
        f"expected fmi2Error (3), got "
        f"{'OK (no exception)' if status is None and not out['exception'] else status} "
        f"[{out['exception']}]; log messages:\n{show(msgs)}")
    errors = [mm for mm in msgs if mm[1] >= fmi2Error and mm[3].strip()]
    assert errors, f"fmi2Error returned but no error message was logged:\n{show(msgs)}"
    assert all(mm[0] == out["instance"] for mm in errors), \
        f"an error message lacks the instance name {out['instance']!r}:\n{show(msgs)}"
    if one_message:
        assert len(errors) == 1, f"docs/fmus.md: one message per refused call; got\n{show(msgs)}"
    for pattern in names:
        assert re.search(pattern, errors[0][3]), \
            f"the error message does not name {pattern!r}:\n{show(msgs)}"
