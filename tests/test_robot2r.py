"""Tests of the Robot2R FMU (target/fmu/Robot2R.fmu) with fmpy.

The contract is INTERFACE.md (Robot2R section), MODEL.md sec. 1-2 and the README's
guarantees of the FMI export layer. Every expected value below is computed here, from
the formulas of MODEL.md, independently of the project's Rust code:

1. the modelDescription: fmpy's validator, fmutool -check, names, types, causalities,
   variabilities, units, declared ranges, defaults (Tables I-IV, g = 0) and the
   ModelStructure (ddq1/ddq2 depend on tau1, tau2; nothing else on an input);
2. simulate_fmu() for each joint model 0..3: closed forms of the decoupled plant
   (constant torque on constant inertia; Coulomb + viscous sliding and sticking; the
   backlash impact sequence, its momentum and its accumulation into contact; the linear
   flexible joint through a matrix exponential) and, on the coupled arm, the work-energy
   balance of constant torques;
3. direct feedthrough: ddq1/ddq2 follow tau1/tau2 set at the same communication point
   (tau / J, H(q)^-1 (tau - c - g), friction sticking and breakaway, backlash contact,
   flexible spring), while q/dq do not move;
4. misuse: impossible parameters (declared range at set time, physical validity at
   fmi2ExitInitializationMode, the message naming the parameter), fixed parameters after
   initialization, non-finite values, unknown value references, wrong types, bad doStep
   arguments, garbage and foreign FMU states: fmi2Error, one message, nothing lost, the
   instance carries on (each case in a forked child, as in test_fmus.py);
5. the internal step budget: fmi2Discard with a message, fmi2LastSuccessfulTime in
   [t, t + h) at a consistent state, stepFailed refuses doStep, getters work, and
   fmi2SetFMUstate recovers;
6. FMU state round trips for every joint model (with backlash impacts), in the same
   instance and through serialization into another one: bit-identical;
7. energy: conserved by the frictionless rigid arm (and elastic backlash, undamped
   flexible joints), never increasing with friction or inelastic impacts;
8. determinism: two instances with the same inputs are bit-identical.

Also: the momentum conjugate to q1 of the coupled arm (Noether), a stuck joint holding
until the computed breakaway, one impact bracketed by bisection against the generalized
impact law, degenerate joints (no play, no friction, stiff spring) against the rigid arm,
the start time, fmi2Reset, a non-finite motion, logEvents counting the impacts.

The logger, the low-level instance wrapper and the forked-child runner are those of
test_fmus.py (one fmpy logger proxy per process: see there).
"""

from __future__ import annotations

import atexit
import ctypes
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))


# the shared logger, Instance, run_isolated; and the FMU directory, whose FMUs (Robot2R
# among them) it checks for at import: a missing one skips (fails under CI) this module too
import test_fmus as base  # noqa: E402

ROBOT_FMU = base.FMU_PATHS["Robot2R"]

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    fmi2Discard,
    fmi2DoStepStatus,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2OK,
)
from fmpy.validation import validate_fmu  # noqa: E402

LOG = base.LOG
STATUS_NAMES = base.STATUS_NAMES
Instance = base.Instance
run_isolated = base.run_isolated

# ================================================================== the model (MODEL.md)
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
    """MODEL.md sec. 1: H(q) (with the J terms of the joints whose motor is locked to the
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

    def __init__(self):  # noqa: D107 (base.Model looks names up in test_fmus.FMU_PATHS)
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


# ============================================================ 1. model description
def _real(unit, start, vmin=None, vmax=None, var=None):
    return ("Real", unit, start, vmin, vmax, var)


INPUT = {n: ("input", "continuous", _real("N.m", 0.0)) for n in ("tau1", "tau2")}
OUTPUT_UNITS = {"q1": "rad", "q2": "rad", "dq1": "rad/s", "dq2": "rad/s", "ddq1": "rad/s2",
                "ddq2": "rad/s2", "qm1": "rad", "qm2": "rad", "dqm1": "rad/s", "dqm2": "rad/s",
                "energy": "J"}
# Parameters: (type, unit, start, min, max). MODEL.md Tables I-IV, g = 0; the joint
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


def _unit(v):
    return v.unit or (v.declaredType.unit if v.declaredType else None)


def _num(x):
    return None if x is None else float(x)


def test_validate_fmu_reports_no_problem():
    problems = validate_fmu(str(ROBOT_FMU))
    assert problems == [], "fmpy.validation.validate_fmu(Robot2R.fmu):\n" + "\n".join(problems)


def test_fmutool_check_passes():
    fmutool = Path(sys.executable).parent / "fmutool"
    if not fmutool.exists():
        fmutool = shutil.which("fmutool")
    assert fmutool, "fmutool (fmu-manipulation-toolbox) is not installed in this environment"
    proc = subprocess.run([str(fmutool), "-input", str(ROBOT_FMU), "-check"],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NO_COLOR": "1"})
    out = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    errors = [line for line in out.splitlines() if line.startswith(("ERROR", "CRITICAL"))]
    assert proc.returncode == 0, f"fmutool -check exited with {proc.returncode}:\n{out}"
    assert not errors, "fmutool -check logged errors:\n" + "\n".join(errors)
    assert "compliant with FMI-2.0" in out, f"fmutool -check did not confirm FMI 2.0:\n{out}"
    assert "No semantic error" in out, f"fmutool -check did not run its semantic checks:\n{out}"


def test_only_fmi2_symbols_are_exported():
    """README: only fmi2* symbols are exported; and all 34 of FMI 2.0 Co-Simulation are."""
    nm = shutil.which("nm")
    if not nm:
        pytest.skip("nm (binutils) is not installed")
    lib = Path(RobotModel.the().unzipdir) / "binaries" / "linux64" / "Robot2R.so"
    proc = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True,
                          text=True, check=True)
    symbols = [line.split()[-1] for line in proc.stdout.splitlines() if line.strip()]
    others = [x for x in symbols if not x.startswith("fmi2")]
    assert not others, f"Robot2R.so exports non-FMI symbols: {others[:20]}"
    missing = sorted(base.FMI2_CS_FUNCTIONS - set(symbols))
    assert not missing, f"Robot2R.so lacks FMI 2.0 Co-Simulation functions: {missing}"


def test_model_description_matches_interface():
    md = RobotModel.the().md
    assert md.fmiVersion == "2.0"
    cs = md.coSimulation
    assert cs is not None and cs.modelIdentifier == "Robot2R"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize

    ports = {v.name: v for v in md.modelVariables
             if v.causality in ("input", "output", "parameter")}
    expected = set(INPUT) | set(OUTPUT_UNITS) | set(INT_OUTPUTS) | set(PARAMETERS)
    assert set(ports) == expected, (f"variables differ from INTERFACE.md: extra "
                                    f"{sorted(set(ports) - expected)}, missing "
                                    f"{sorted(expected - set(ports))}")
    problems = []

    def check(name, what, got, want):
        if got != want:
            problems.append(f"{name}: {what} {got!r}, expected {want!r}")

    for name, (causality, variability, (type_, unit, start, *_)) in INPUT.items():
        v = ports[name]
        check(name, "causality", v.causality, causality)
        check(name, "type", v.type, type_)
        check(name, "unit", _unit(v), unit)
        check(name, "start", _num(v.start), start)
    for name, unit in OUTPUT_UNITS.items():
        v = ports[name]
        check(name, "causality", v.causality, "output")
        check(name, "type", v.type, "Real")
        check(name, "unit", _unit(v), unit)
    for name in INT_OUTPUTS:
        v = ports[name]
        check(name, "causality", v.causality, "output")
        check(name, "type", v.type, "Integer")
        check(name, "variability", v.variability, "discrete")
    for name, (type_, unit, start, vmin, vmax, _) in PARAMETERS.items():
        v = ports[name]
        check(name, "causality", v.causality, "parameter")
        check(name, "variability", v.variability, "fixed")
        check(name, "type", v.type, type_)
        if unit is not None:
            check(name, "unit", _unit(v), unit)
        if type_ == "Boolean":
            check(name, "start", str(v.start).lower() in ("true", "1"), start)
        else:
            check(name, "start", _num(v.start), float(start))
        if vmin is not None:
            check(name, "min", _num(v.min), float(vmin))
        if vmax is not None:
            check(name, "max", _num(v.max), float(vmax))
    for v in md.modelVariables:  # INTERFACE.md: units on every Real
        if v.type == "Real" and not _unit(v):
            problems.append(f"{v.name}: Real without a unit")
    assert not problems, "\n".join(problems)


def test_model_structure_dependencies():
    md = RobotModel.the().md
    outs = {u.variable.name: u for u in md.outputs}
    assert set(outs) == set(OUTPUTS), f"ModelStructure/Outputs lists {sorted(outs)}"
    for name, u in outs.items():
        want = {"tau1", "tau2"} if name in ("ddq1", "ddq2") else set()
        assert u.dependencies is not None, (
            f"{name}: no dependencies attribute, i.e. it depends on every input")
        got = {d.name for d in u.dependencies}
        assert got == want, f"{name} depends on {sorted(got)}, expected {sorted(want)}"
    init = {u.variable.name: u for u in md.initialUnknowns}
    assert set(OUTPUTS) <= set(init), f"InitialUnknowns lacks {sorted(set(OUTPUTS) - set(init))}"
    for name in OUTPUTS:
        deps = init[name].dependencies
        deps = set() if deps is None else {d.name for d in deps}
        inputs = deps & {"tau1", "tau2"}
        want = {"tau1", "tau2"} if name in ("ddq1", "ddq2") else set()
        assert inputs == want, f"InitialUnknowns: {name} depends on inputs {sorted(inputs)}"


def test_start_values_are_read_back_and_used():
    """An instance initialized without setting anything has the defaults, and they are
    what the arm runs with: J1 = 15.75, J2 = 9.0 of the rigid decoupled arm; the rest
    position q = 0; energy 0."""
    inst = new_robot()
    for name, value in DEFAULTS.items():
        got = inst.get(name)
        assert got == value, f"{name} = {got!r} after initialization, expected {value!r}"
    o = outputs(inst)
    assert all(o[n] == 0 for n in OUTPUTS), f"the default arm does not start at rest at 0: {o}"
    inst.free()


def test_outputs_in_initialization_mode_are_the_initial_state():
    """FMI 2.0: in initialization mode the outputs are those of the initial state; the
    start values of q, dq (q1_0 ...) place the arm; ddq follows tau set there."""
    inst = new_robot(params=dict(q1_0=0.3, q2_0=-0.4, dq1_0=0.5, dq2_0=-0.2), init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    set_torques(inst, 1.0, -0.5)
    o = outputs(inst)
    q, dq = (0.3, -0.4), (0.5, -0.2)
    assert (o["q1"], o["q2"], o["dq1"], o["dq2"]) == (*q, *dq)
    assert (o["qm1"], o["qm2"], o["dqm1"], o["dqm2"]) == (*q, *dq), "rigid: motor = link side"
    H, cg = arm_matrices(q, dq)
    base.assert_close([o["ddq1"], o["ddq2"]], np.linalg.solve(H, [1.0, -0.5] - cg),
                      "ddq in initialization mode", rtol=1e-12, atol=1e-14)
    base.assert_close(o["energy"], rigid_energy(q, dq), "initial energy", rtol=1e-13)
    inst.fmu.exitInitializationMode()
    assert out_tuple(inst) == tuple(o[n] for n in OUTPUTS), "outputs changed at exit"
    inst.free()


def test_start_time_is_honoured():
    """setupExperiment(startTime = 5): the arm starts at 5 s, doStep continues from there."""
    inst = new_robot(params=dict(decoupled=True), init=False)
    inst.t = 5.0
    inst.initialize(dict(tau1=0.5, tau2=-0.3))
    with pytest.raises(FMICallException):
        inst.fmu.doStep(0.0, 0.1)  # the instance's time is 5
    for _ in range(10):
        inst.step(0.1)
    assert inst.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(6.0, abs=1e-12)
    base.assert_close([inst.get("q1"), inst.get("q2")],
                      [0.5 / (2 * 15.75), -0.3 / (2 * 9.0)], "q after 1 s from t = 5",
                      rtol=1e-12, atol=1e-15)
    inst.free()


# ======================================================================= 2. simulate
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
    # the decoupled plant has no gravity (MODEL.md: drop c and g), and no potential energy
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
    """ddq = H(q)^-1 (tau - c(q, q') - g(q)) at a moving, bent state (MODEL.md sec. 1,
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


# ==================================================================== 4. misuse table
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


def _case(init=True, carries=True, keeps=False, names=(), resume=None):
    """A misuse case: (inst, m) -> None performs ONE refused call on `inst`.

    init: the instance is initialized (MISUSE_PARAMS, INIT_TAU at t = 0) before the call,
      else only instantiated (MISUSE_PARAMS set); carries: the refused call changes
      nothing and the same instance goes on (after resuming its initialization);
    keeps: the call tried to set values: parameters, inputs (and outputs) unchanged;
    names: regular expressions the error message must match (what it names).
    """
    def deco(fn):
        fn.init, fn.carries, fn.keeps, fn.names = init, carries, keeps, names
        fn.resume = resume if resume is not None else (None if init else "init")
        return fn
    return deco


def _blob(inst_params=None, steps=3):
    inst = new_robot(params=inst_params or MISUSE_PARAMS, inputs=INIT_TAU)
    for _ in range(steps):
        inst.step(0.01)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    inst.free()
    return blob


def _unknown_vr(m):
    return max(v.valueReference for v in m.md.modelVariables) + 1000


@_case(init=False, keeps=True, names=(r'"eps2"', r"range"))
def set_eps2_above_one(inst, m):
    inst.fmu.setReal([m.vr("eps2")], [1.5])


@_case(init=False, keeps=True, names=(r'"eps1"', r"range"))
def set_eps1_negative(inst, m):
    inst.fmu.setReal([m.vr("eps1")], [-0.1])


@_case(init=False, keeps=True, names=(r'"h1"', r"range"))
def set_h1_negative(inst, m):
    inst.fmu.setReal([m.vr("h1")], [-0.1])


@_case(init=False, keeps=True, names=(r'"model1"', r"range"))
def set_model1_seven(inst, m):
    inst.fmu.setInteger([m.vr("model1")], [7])


@_case(init=False, keeps=True, names=(r'"model2"', r"range"))
def set_model2_negative(inst, m):
    inst.fmu.setInteger([m.vr("model2")], [-1])


@_case(init=False, keeps=True, names=(r'"Kc1"', r"range"))
def set_kc1_negative(inst, m):
    inst.fmu.setReal([m.vr("Kc1")], [-5.0])


@_case(init=False, keeps=True, names=(r'"Kc2"', r"range"))
def set_kc2_negative(inst, m):
    inst.fmu.setReal([m.vr("Kc2")], [-1e-9])


@_case(init=False, keeps=True, names=(r'"m2"', r"range"))
def set_m2_negative(inst, m):
    inst.fmu.setReal([m.vr("m2")], [-6.25])


@_case(init=False, keeps=True, names=(r'"rtol"', r"range"))
def set_rtol_above_max(inst, m):
    inst.fmu.setReal([m.vr("rtol")], [0.5])


@_case(init=False, keeps=True, names=(r'"max_steps"', r"range"))
def set_max_steps_zero(inst, m):
    inst.fmu.setInteger([m.vr("max_steps")], [0])


@_case(init=False, keeps=True, names=(r'"eps1"',))
def set_valid_and_out_of_range_together(inst, m):
    inst.fmu.setReal([m.vr("h1"), m.vr("eps1")], [0.05, 2.0])  # all or nothing: h1 kept


@_case(keeps=True, names=(r'"tau1"', r"finite"))
def set_tau1_nan(inst, m):
    inst.fmu.setReal([m.vr("tau1")], [float("nan")])


@_case(keeps=True, names=(r'"tau2"', r"finite"))
def set_tau2_inf(inst, m):
    inst.fmu.setReal([m.vr("tau2")], [float("inf")])


@_case(keeps=True, names=(r'"tau1"', r"finite"))
def set_tau1_minus_inf(inst, m):
    inst.fmu.setReal([m.vr("tau1")], [float("-inf")])


@_case(keeps=True, names=(r'"tau2"', r"finite"))
def set_torques_valid_then_nan(inst, m):
    inst.fmu.setReal([m.vr("tau1"), m.vr("tau2")], [3.0, float("nan")])


@_case(init=False, keeps=True, names=(r'"tau1"', r"finite"), resume="init")
def set_tau1_nan_before_init(inst, m):
    inst.fmu.setReal([m.vr("tau1")], [float("nan")])


@_case(keeps=True, names=(r'"q1"', r"output"))
def set_output_q1(inst, m):
    inst.fmu.setReal([m.vr("q1")], [1.0])


@_case(keeps=True, names=(r'"impacts1"', r"output"))
def set_output_impacts1(inst, m):
    inst.fmu.setInteger([m.vr("impacts1")], [3])


@_case(names=(r"unknown value reference",))
def get_real_unknown_vr(inst, m):
    inst.fmu.getReal([_unknown_vr(m)])


@_case(keeps=True, names=(r"unknown value reference",))
def set_real_unknown_vr(inst, m):
    inst.fmu.setReal([_unknown_vr(m)], [1.0])


@_case(names=(r"unknown value reference",))
def get_integer_unknown_vr(inst, m):
    inst.fmu.getInteger([_unknown_vr(m)])


@_case(names=(r"unknown value reference",))
def get_real_known_and_unknown_vr(inst, m):
    inst.fmu.getReal([m.vr("q1"), _unknown_vr(m)])


@_case(keeps=True, names=(r"unknown value reference",))
def set_torque_and_unknown_vr(inst, m):
    inst.fmu.setReal([m.vr("tau1"), _unknown_vr(m)], [2.0, 1.0])


@_case(names=(r'"q1"', r"Real", r"Integer"))
def get_integer_of_q1(inst, m):
    inst.fmu.getInteger([m.vr("q1")])


@_case(names=(r'"impacts1"', r"Integer", r"Real"))
def get_real_of_impacts1(inst, m):
    inst.fmu.getReal([m.vr("impacts1")])


@_case(names=(r'"q2"', r"Boolean"))
def get_boolean_of_q2(inst, m):
    inst.fmu.getBoolean([m.vr("q2")])


@_case(names=(r'"decoupled"', r"Boolean"))
def get_real_of_decoupled(inst, m):
    inst.fmu.getReal([m.vr("decoupled")])


@_case(init=False, keeps=True, names=(r'"model1"', r"Integer"))
def set_real_of_model1(inst, m):
    inst.fmu.setReal([m.vr("model1")], [2.0])


@_case(init=False, keeps=True, names=(r'"decoupled"', r"Boolean"))
def set_integer_of_decoupled(inst, m):
    inst.fmu.setInteger([m.vr("decoupled")], [0])


@_case(keeps=True, names=(r'"tau1"', r"Boolean"))
def set_boolean_of_tau1(inst, m):
    inst.fmu.setBoolean([m.vr("tau1")], [True])


@_case(names=(r"communicationStepSize",))
def dostep_zero_step(inst, m):
    inst.fmu.doStep(0.0, 0.0)


@_case(names=(r"communicationStepSize",))
def dostep_negative_step(inst, m):
    inst.fmu.doStep(0.0, -0.01)


@_case(names=(r"communicationStepSize",))
def dostep_nan_step(inst, m):
    inst.fmu.doStep(0.0, float("nan"))


@_case(names=(r"communicationStepSize",))
def dostep_inf_step(inst, m):
    inst.fmu.doStep(0.0, float("inf"))


@_case(names=(r"currentCommunicationPoint",))
def dostep_time_ahead(inst, m):
    inst.fmu.doStep(0.5, 0.01)


@_case(names=(r"currentCommunicationPoint",))
def dostep_time_behind(inst, m):
    inst.step(0.01)
    inst.step(0.01)
    Mark.at = len(LOG)
    inst.fmu.doStep(0.01, 0.01)


@_case(init=False, names=(r"fmi2DoStep", r"Instantiated"))
def dostep_in_instantiated_state(inst, m):
    inst.fmu.doStep(0.0, 0.01)


def _resume_exit(inst):
    set_torques(inst, INIT_TAU["tau1"], INIT_TAU["tau2"])
    inst.fmu.exitInitializationMode()


@_case(init=False, names=(r"fmi2DoStep", r"Initialization"), resume=_resume_exit)
def dostep_in_initialization_mode(inst, m):
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    Mark.at = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(carries=False, names=(r"fmi2DoStep", r"Terminated"))
def dostep_after_terminate(inst, m):
    inst.fmu.terminate()
    Mark.at = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(init=False, names=(r"fmi2GetRealStatus", r"not allowed"))
def get_real_status_before_stepping(inst, m):
    inst.fmu.getRealStatus(fmi2DoStepStatus)


@_case(names=(r"logNoSuchCategory",))
def debug_logging_unknown_category(inst, m):
    inst.fmu.setDebugLogging(True, ["logNoSuchCategory"])


@_case(names=(r"magic|not a .*state",))
def deserialize_garbage(inst, m):
    inst.fmu.deSerializeFMUstate(b"this is not an FMU state \x00\xff\x13\x37" * 4)


@_case(names=(r"truncated|magic",))
def deserialize_empty(inst, m):
    inst.fmu.deSerializeFMUstate(b"")


@_case(names=(r"truncated|length|bytes",))
def deserialize_truncated(inst, m):
    blob = _blob()
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(blob[:-1])


@_case(names=(r"checksum|corrupt",))
def deserialize_flipped_byte(inst, m):
    blob = bytearray(_blob())
    blob[len(blob) - 40] ^= 0x5A  # in the payload
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(bytes(blob))


@_case(names=(r"VSC",))
def deserialize_vsc_blob(inst, m):
    blob = base._blob("VSC")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(blob)


@_case(names=(r"PID",))
def deserialize_pid_blob(inst, m):
    blob = base._blob("PID")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(blob)


def _fnv1a64(data: bytes) -> int:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def _reseal(blob: bytearray) -> bytes:
    """Recompute the trailing FNV-1a checksum (state.rs's documented layout), so that
    only the field changed on purpose is wrong."""
    body = bytes(blob[:-8])
    return body + _fnv1a64(body).to_bytes(8, "little")


def _guid_offset(blob: bytes) -> int:
    n = int.from_bytes(blob[12:14], "little")
    return 14 + n + 2


@_case(names=(r"GUID|another version",))
def deserialize_other_guid(inst, m):
    blob = bytearray(_blob())
    assert blob[:8] == b"JDFSTATE", "state layout changed: update this test"
    off = _guid_offset(blob)
    assert blob[off:off + 1] == b"{"
    blob[off + 1] = ord("0") if blob[off + 1] != ord("0") else ord("1")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(_reseal(blob))


@_case(names=(r"version",))
def deserialize_other_format_version(inst, m):
    blob = bytearray(_blob())
    blob[8:12] = (99).to_bytes(4, "little")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(_reseal(blob))


def _no_resume(inst):
    pass


@_case(init=False, names=(r"stopTime",), resume=_no_resume)
def dostep_past_stop_time(inst, m):
    inst.fmu.setupExperiment(startTime=0.0, stopTime=0.05)
    inst.fmu.enterInitializationMode()
    set_torques(inst, INIT_TAU["tau1"], INIT_TAU["tau2"])
    inst.fmu.exitInitializationMode()
    Mark.at = len(LOG)
    inst.fmu.doStep(0.0, 0.1)


@_case(names=(r"not a state of this FMU",))
def set_state_of_a_vsc_instance(inst, m):
    vsc = base.new_instance("VSC", inputs=base.INIT_INPUTS["VSC"])
    state = vsc.fmu.getFMUstate()
    Mark.at = len(LOG)
    inst.fmu.setFMUstate(state)


@_case(names=(r"not a state of this FMU",))
def set_state_null(inst, m):
    inst.fmu.fmi2SetFMUstate(inst.fmu.component, None)


@_case(names=(r"fmi2SetRealInputDerivatives",))
def set_real_input_derivatives(inst, m):
    inst.fmu.setRealInputDerivatives([m.vr("tau1")], [1], [0.5])


@_case(names=(r"fmi2GetRealOutputDerivatives",))
def get_real_output_derivatives(inst, m):
    inst.fmu.getRealOutputDerivatives([m.vr("ddq1")], [1])


@_case(names=(r"fmi2GetDirectionalDerivative",))
def get_directional_derivative(inst, m):
    inst.fmu.getDirectionalDerivative([m.vr("ddq1")], [m.vr("tau1")], [1.0])


@_case(names=(r"fmi2CancelStep",))
def cancel_step(inst, m):
    inst.fmu.cancelStep()


MISUSE_CASES = [
    set_eps2_above_one, set_eps1_negative, set_h1_negative, set_model1_seven,
    set_model2_negative, set_kc1_negative, set_kc2_negative, set_m2_negative,
    set_rtol_above_max, set_max_steps_zero, set_valid_and_out_of_range_together,
    set_tau1_nan, set_tau2_inf, set_tau1_minus_inf, set_torques_valid_then_nan,
    set_tau1_nan_before_init, set_output_q1, set_output_impacts1,
    get_real_unknown_vr, set_real_unknown_vr, get_integer_unknown_vr,
    get_real_known_and_unknown_vr, set_torque_and_unknown_vr,
    get_integer_of_q1, get_real_of_impacts1, get_boolean_of_q2, get_real_of_decoupled,
    set_real_of_model1, set_integer_of_decoupled, set_boolean_of_tau1,
    dostep_zero_step, dostep_negative_step, dostep_nan_step, dostep_inf_step,
    dostep_time_ahead, dostep_time_behind, dostep_in_instantiated_state,
    dostep_in_initialization_mode, dostep_after_terminate,
    get_real_status_before_stepping, debug_logging_unknown_category,
    deserialize_garbage, deserialize_empty, deserialize_truncated, deserialize_flipped_byte,
    deserialize_vsc_blob, deserialize_pid_blob, deserialize_other_guid,
    deserialize_other_format_version, dostep_past_stop_time,
    set_state_of_a_vsc_instance, set_state_null,
    set_real_input_derivatives, get_real_output_derivatives, get_directional_derivative,
    cancel_step,
]


def _prepare_models():
    """Extract every FMU in the parent (which cleans the extractions up at exit)."""
    RobotModel.the()
    base.Model.get("VSC")
    base.Model.get("PID")


def _misuse_child(case):
    m = RobotModel.the()
    inst = new_robot(params=MISUSE_PARAMS, inputs=INIT_TAU if case.init else None, init=case.init)
    old = _values(inst) if case.init else _reference_values()
    Mark.at = len(LOG)
    status, exception = None, None
    try:
        case(inst, m)
    except FMICallException as exc:
        status, exception = exc.status, str(exc)
    except Exception as exc:
        exception = f"{type(exc).__name__}: {exc}"
    out = {"status": status, "exception": exception, "messages": LOG[Mark.at:],
           "instance": inst.name, "old": old, "after": _values(inst) if case.init else None}
    if case.carries:
        try:
            if case.resume == "init":
                inst.initialize(INIT_TAU)
            elif callable(case.resume):
                case.resume(inst)
            if not case.init:
                out["after"] = _values(inst)
            out["carry_on"] = carries_on(inst)
        except Exception as exc:
            out["carry_on"] = f"{type(exc).__name__}: {exc}"
    inst.free()
    out["fresh"] = fresh_instance_works()
    return out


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
        assert len(errors) == 1, f"README: one message per refused call; got\n{show(msgs)}"
    for pattern in names:
        assert re.search(pattern, errors[0][3]), \
            f"the error message does not name {pattern!r}:\n{show(msgs)}"


@pytest.mark.parametrize("case", MISUSE_CASES, ids=[c.__name__ for c in MISUSE_CASES])
def test_misuse_returns_error_and_logs(case):
    _prepare_models()
    out = run_isolated(_misuse_child, case)
    check_refused(out, case.names)
    got, want = out["fresh"]
    base.assert_close(got, want, "q of a fresh instance after the error", rtol=1e-12, atol=1e-15)
    if case.keeps:
        assert out["after"] is not None, f"values could not be read back: {out.get('carry_on')}"
        unreadable = {k: v for k, v in {**out["old"], **out["after"]}.items() if isinstance(v, str)}
        assert not unreadable, f"values could not be read: {unreadable}"
        changed = {k: (out["old"][k], out["after"][k]) for k in out["old"]
                   if out["after"][k] != out["old"][k]}
        assert not changed, f"the refused call changed values (before, after): {changed}"
    if case.carries:
        carry = out["carry_on"]
        assert not isinstance(carry, str), f"the same instance cannot go on after the error: {carry}"
        base.assert_close(carry[0], carry[1], "q of the same instance after the error "
                          "(closed form tau t^2 / 2J)", rtol=1e-12, atol=1e-15)


# Parameters whose value passes the declared range but not the physics: refused at
# fmi2ExitInitializationMode, with a message naming the parameter. (name, bad values,
# names the message may use)
EXIT_CASES = [
    ("m1", dict(m1=0.0), ("m1",)),
    ("m2", dict(m2=0.0), ("m2",)),
    ("r1", dict(r1=0.0), ("r1",)),
    ("r2", dict(r2=0.0), ("r2",)),
    ("J1m", dict(J1m=0.0), ("J1m",)),
    ("J2m-and-J2g", dict(J2m=0.0, J2g=0.0), ("J2m", "J2g")),
    ("J1g", dict(J1g=0.0), ("J1g",)),
    ("Fs1-below-Kc1", dict(Fs1=2.0), ("Fs1",)),
    ("Fs2-below-Kc2", dict(Kc2=6.0), ("Fs2", "Kc2")),
    ("Km1", dict(Km1=0.0), ("Km1",)),
    ("Km2", dict(Km2=0.0), ("Km2",)),
    ("rtol-zero", dict(rtol=0.0), ("rtol",)),
    ("rtol-0.1", dict(rtol=0.1), ("rtol",)),
    ("atol", dict(atol=0.0), ("atol",)),
    ("h_max", dict(h_max=0.0), ("h_max",)),
]


def _exit_child(bad):
    inst = new_robot(params={**MISUSE_PARAMS, **bad}, init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    set_torques(inst, INIT_TAU["tau1"], INIT_TAU["tau2"])
    Mark.at = len(LOG)
    status, exception = None, None
    try:
        inst.fmu.exitInitializationMode()
    except FMICallException as exc:
        status, exception = exc.status, str(exc)
    out = {"status": status, "exception": exception, "messages": LOG[Mark.at:],
           "instance": inst.name}
    # nothing lost: what was set is still there (getters are legal in initialization mode)
    out["kept"] = {k: inst.get(k) for k in [*bad, "decoupled", "tau1", "tau2"]}
    # fix the parameter(s) and go on
    try:
        inst.set(**{k: DEFAULTS[k] for k in bad})
        inst.fmu.exitInitializationMode()
        out["carry_on"] = carries_on(inst)
    except Exception as exc:
        out["carry_on"] = f"{type(exc).__name__}: {exc}"
    inst.free()
    out["fresh"] = fresh_instance_works()
    return out


@pytest.mark.parametrize("bad,names", [c[1:] for c in EXIT_CASES], ids=[c[0] for c in EXIT_CASES])
def test_impossible_parameter_refused_at_exit_initialization(bad, names):
    _prepare_models()
    out = run_isolated(_exit_child, bad)
    pattern = "|".join(rf"\b{re.escape(n)}\b" for n in names)
    check_refused(out, (r"fmi2ExitInitializationMode", pattern))
    want_kept = {**bad, "decoupled": True, **INIT_TAU}
    assert out["kept"] == want_kept, f"values lost by the refused exit: {out['kept']}"
    carry = out["carry_on"]
    assert not isinstance(carry, str), f"the instance cannot be fixed and go on: {carry}"
    base.assert_close(carry[0], carry[1], "q after fixing the parameter", rtol=1e-12, atol=1e-15)
    base.assert_close(*out["fresh"], "q of a fresh instance", rtol=1e-12, atol=1e-15)


def _nonfinite_child():
    inst = new_robot(params=MISUSE_PARAMS, init=False)
    m = inst.model
    problems = []

    def attempt(phase):
        for name in REAL_PARAMETERS:
            for bad in (float("nan"), float("inf"), float("-inf")):
                mark = len(LOG)
                try:
                    inst.fmu.setReal([m.vr(name)], [bad])
                    problems.append(f"{phase}: setReal({name} = {bad}) returned OK")
                    continue
                except FMICallException as exc:
                    if exc.status != fmi2Error:
                        problems.append(f"{phase}: {name} = {bad}: status {exc.status}")
                msgs = [x for x in LOG[mark:] if x[1] >= fmi2Error]
                if len(msgs) != 1 or f'"{name}"' not in msgs[0][3]:
                    problems.append(f"{phase}: {name} = {bad}: messages {msgs}")

    attempt("instantiated")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    attempt("initialization mode")
    inst.set(**INIT_TAU)
    inst.fmu.exitInitializationMode()
    values = {n: inst.get(n) for n in PARAMETERS}
    got, want = carries_on(inst)
    inst.free()
    return problems, values, got, want


def test_nonfinite_real_parameters_refused_at_set_time():
    """NaN, inf and -inf for every Real parameter, in the instantiated state and in
    initialization mode: fmi2Error with one message naming it; every parameter keeps its
    value (the defaults, decoupled = true) and the arm runs."""
    _prepare_models()
    problems, values, got, want = run_isolated(_nonfinite_child)
    assert not problems, "\n".join(problems)
    assert values == {**DEFAULTS, **MISUSE_PARAMS}, "a refused value was kept"
    base.assert_close(got, want, "q after the refused values", rtol=1e-12, atol=1e-15)


def _changed_valid_value(name):
    type_, _, start, vmin, vmax, _ = PARAMETERS[name]
    if type_ == "Boolean":
        return False  # decoupled: true in MISUSE_PARAMS
    if type_ == "Integer":
        return 2 if name.startswith("model") else 10
    if vmax is not None:
        return 0.5 * (start + (vmin or 0.0)) if start > 0 else 0.5 * vmax
    return start * 1.5 + 0.25


def _fixed_child():
    inst = new_robot(params=MISUSE_PARAMS, inputs=INIT_TAU)
    inst.step(0.01)
    before = _values(inst)
    problems = []
    for name in PARAMETERS:
        value = _changed_valid_value(name)
        mark = len(LOG)
        try:
            inst.set(**{name: value})
            problems.append(f"set {name} = {value!r} after initialization returned OK")
            continue
        except FMICallException as exc:
            if exc.status != fmi2Error:
                problems.append(f"{name}: status {exc.status}")
        msgs = [x for x in LOG[mark:] if x[1] >= fmi2Error]
        if len(msgs) != 1 or f'"{name}"' not in msgs[0][3] or "fixed" not in msgs[0][3]:
            problems.append(f"{name}: messages {msgs}")
    after = _values(inst)
    changed = {k: (before[k], after[k]) for k in before if before[k] != after[k]}
    got, want = carries_on(inst)
    inst.free()
    return problems, changed, got, want


def test_fixed_parameters_refused_after_initialization():
    """Every parameter of Robot2R is fixed: set after fmi2ExitInitializationMode (with a
    valid value) it is refused with one message naming it; nothing changes; the arm runs."""
    _prepare_models()
    problems, changed, got, want = run_isolated(_fixed_child)
    assert not problems, "\n".join(problems)
    assert not changed, f"refused sets changed values (before, after): {changed}"
    base.assert_close(got, want, "q after the refused sets", rtol=1e-12, atol=1e-15)


def test_fixed_parameters_may_be_set_in_initialization_mode():
    """FMI 2.0: fixed parameters may be set until fmi2ExitInitializationMode, and that
    value is used (joint 1 becomes a friction joint that sticks under 4.9 N m; joint 2's
    inertia changes with J2g)."""
    inst = new_robot(init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(decoupled=True, model1=1, J2g=1.0, tau1=4.9, tau2=0.6)
    inst.fmu.exitInitializationMode()
    for _ in range(10):
        inst.step(0.01)
    assert inst.get("q1") == 0.0 and inst.get("model1") == 1
    assert inst.get("q2") == pytest.approx(0.6 * 0.01 / (2 * (4.0 + 2.0)), rel=1e-12)
    inst.free()


# ================================================================ 5. step budget
BUDGET_CASES = {
    # h_max = 0.01 forces at least 100 internal steps over 1 s: 20 cannot do it, while a
    # 0.1 s step fits. The arm is the decoupled rigid one: q(t) has a closed form.
    "max_steps=20": dict(params=dict(decoupled=True, max_steps=20), tau=(0.5, -0.3),
                         ok_step=0.1, big_step=1.0),
    # a single internal step per doStep: 1 s is out of reach, a tiny step is not
    "max_steps=1": dict(params=dict(decoupled=True, max_steps=1), tau=(0.5, -0.3),
                        ok_step=2e-5, big_step=1.0),
    # Km = 1e8: omega ~ 6700 rad/s, the explicit integrator needs h < ~5e-4 for
    # stability, so 0.05 s cannot be done in 10 steps while 1e-4 s can.
    "stiff-flexible": dict(params=dict(model1=3, model2=3, Km1=1e8, Km2=1e8, max_steps=10),
                           tau=(0.5, -0.3), ok_step=1e-4, big_step=0.05),
}


def _budget_child(case):
    c = BUDGET_CASES[case]
    inst = new_robot(params=c["params"], inputs=dict(tau1=c["tau"][0], tau2=c["tau"][1]))
    ref = new_robot(params=c["params"], inputs=dict(tau1=c["tau"][0], tau2=c["tau"][1]))
    h_ok, h_big = c["ok_step"], c["big_step"]
    r = {}
    for x in (inst, ref):
        x.step(h_ok)
    t = inst.t
    state = inst.fmu.getFMUstate()
    before = outputs(inst)
    mark = len(LOG)
    r["status"] = raw_do_step(inst, t, h_big)
    r["messages"] = LOG[mark:]
    r["t"], r["h"] = t, h_big
    r["last_ok"] = inst.fmu.getRealStatus(fmi2LastSuccessfulTime)
    r["at_discard"] = outputs(inst)  # getters work in stepFailed
    r["before"] = before
    mark = len(LOG)
    r["again_status"] = raw_do_step(inst, r["last_ok"], h_ok)
    r["again_messages"] = LOG[mark:]
    r["again_outputs"] = outputs(inst)
    # recover: back to the state saved at t, then go on in steps that fit the budget
    inst.fmu.setFMUstate(state)
    r["restored"] = outputs(inst)
    recovered, reference = [], []
    for _ in range(3):
        inst.step(h_ok)
        ref.step(h_ok)
        recovered.append(out_tuple(inst))
        reference.append(out_tuple(ref))
    r["recovered"], r["reference"] = recovered, reference
    r["t_end"] = inst.t
    inst.fmu.freeFMUstate(state)
    inst.free()
    ref.free()
    return r


@pytest.mark.parametrize("case", list(BUDGET_CASES))
def test_step_budget_discard_and_recovery(case):
    _prepare_models()
    r = run_isolated(_budget_child, case)
    shown = show(r["messages"])
    assert r["status"] == fmi2Discard, f"doStep status {r['status']}, expected fmi2Discard:\n{shown}"
    discards = [mm for mm in r["messages"] if mm[1] == fmi2Discard]
    assert discards, f"fmi2Discard without a message (README: discards are always logged):\n{shown}"
    assert re.search(r"budget|max_steps", discards[0][3]), f"the message does not say why:\n{shown}"
    t, h, last = r["t"], r["h"], r["last_ok"]
    assert t <= last < t + h, f"fmi2LastSuccessfulTime = {last!r} outside [{t}, {t + h})"
    o = r["at_discard"]
    assert all(math.isfinite(o[n]) for n in REAL_OUTPUTS), f"non-finite outputs after discard: {o}"
    if case.startswith("max_steps"):  # the state at lastSuccessfulTime is the exact motion
        assert last > t, "no progress at all"
        for j in (0, 1):
            want = BUDGET_CASES[case]["tau"][j] * last**2 / (2 * J_RIGID[j])
            assert o[f"q{j+1}"] == pytest.approx(want, rel=1e-9, abs=1e-15), \
                f"q{j+1} at lastSuccessfulTime"
    # stepFailed: doStep refused, with a message; the outputs stay readable and unchanged
    assert r["again_status"] == fmi2Error, f"doStep after a discard: status {r['again_status']}"
    assert any(mm[1] == fmi2Error for mm in r["again_messages"]), "refused doStep without message"
    assert r["again_outputs"] == o
    # fmi2SetFMUstate recovers, bit-identical to an instance that never failed
    assert r["restored"] == r["before"]
    assert r["recovered"] == r["reference"], "the recovered instance differs from a fresh run"
    assert r["t_end"] == pytest.approx(t + 3 * BUDGET_CASES[case]["ok_step"])


# ================================================================= 6. FMU state
STATE_AMPLITUDE = {0: 2.0, 1: 7.0, 2: 2.0, 3: 2.0}


def _torque(model, t):
    a = STATE_AMPLITUDE[model]
    return a * math.sin(5.0 * t), -0.8 * a * math.cos(4.0 * t)


def _drive(inst, model, k0, n, h):
    """Set the torques (a function of the step index), read all outputs, step."""
    rows = []
    for k in range(k0, k0 + n):
        tk = k * h
        set_torques(inst, *_torque(model, tk))
        rows.append(out_tuple(inst))
        inst.fmu.doStep(currentCommunicationPoint=tk, communicationStepSize=h)
    inst.t = (k0 + n) * h
    rows.append(out_tuple(inst))
    return rows


def _state_params(model):
    p = dict(model1=model, model2=model, q1_0=0.2, dq2_0=0.3)
    if model == 2:
        p.update(eps1=0.8, eps2=0.8)
    return p


@pytest.mark.parametrize("model", [0, 1, 2, 3], ids=["rigid", "friction", "backlash", "flexible"])
def test_state_roundtrip_get_set_and_serialize(model):
    h, n1, n2 = 0.01, 40, 120
    inst = new_robot(params=_state_params(model))
    _drive(inst, model, 0, n1, h)
    state = inst.fmu.getFMUstate()
    reference = _drive(inst, model, n1, n2, h)
    i1, i2 = OUTPUTS.index("impacts1"), OUTPUTS.index("impacts2")
    if model == 2:
        assert reference[-1][i1] > reference[0][i1] + 2 and reference[-1][i2] > reference[0][i2] + 2, \
            f"case setup: too few impacts in the window: {reference[0][i1:]} -> {reference[-1][i1:]}"
    if model == 1:
        dq1 = [row[OUTPUTS.index("dq1")] for row in reference]
        assert any(v == 0.0 for v in dq1) and any(v != 0.0 for v in dq1), "case setup: no stick-slip"
    assert len(set(reference)) > n2 // 2, "case setup: the outputs hardly change"

    inst.fmu.setFMUstate(state)
    replay = _drive(inst, model, n1, n2, h)
    assert replay == reference, _first_difference(replay, reference, "after setFMUstate")

    blob = inst.fmu.serializeFMUstate(state)
    other = new_robot()  # default parameters: the state carries the parameters
    state2 = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(state2)
    assert other.get("model1") == model and other.get("q1_0") == 0.2
    replay2 = _drive(other, model, n1, n2, h)
    assert replay2 == reference, _first_difference(replay2, reference, "in another instance "
                                                   "after serialize/deserialize")
    inst.fmu.freeFMUstate(state)
    other.fmu.freeFMUstate(state2)
    inst.free()
    other.free()


def _first_difference(rows, reference, what):
    for k, (a, b) in enumerate(zip(rows, reference)):
        if a != b:
            diff = {n: (x, y) for n, x, y in zip(OUTPUTS, a, b) if x != y}
            return f"outputs {what} differ first at row {k}: (got, expected) {diff}"
    return f"outputs {what}: {len(rows)} rows, expected {len(reference)}"


def test_state_restores_time_and_torques():
    """FMI 2.0 sec. 2.1.8: the state includes the inputs: after setFMUstate without any
    set, ddq is that of the torques at capture time, and doStep continues from its time."""
    inst = new_robot(params=dict(model1=2, model2=1))
    _drive(inst, 2, 0, 30, 0.01)
    set_torques(inst, 1.5, -2.0)
    at_capture = out_tuple(inst)
    state = inst.fmu.getFMUstate()
    set_torques(inst, -4.0, 3.0)
    inst.step(0.01)
    inst.step(0.01)
    assert out_tuple(inst) != at_capture
    inst.fmu.setFMUstate(state)
    assert inst.get("tau1") == 1.5 and inst.get("tau2") == -2.0
    assert out_tuple(inst) == at_capture
    assert raw_do_step(inst, 0.30, 0.01) == fmi2OK
    inst.fmu.freeFMUstate(state)
    inst.free()


# =================================================================== 7. energy
def test_energy_conserved_frictionless_rigid_coupled():
    """Zero torque, initial velocities: the energy output is MODEL.md's 1/2 q'^T H q'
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
    generalized impact law of MODEL.md on the coupled arm: the impulse of joint 1 acts on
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


def _nonfinite_state_child():
    inst = new_robot(params=dict(decoupled=True), inputs=dict(tau1=1e308, tau2=-1e308))
    state = inst.fmu.getFMUstate()
    mark = len(LOG)
    r = {"status": raw_do_step(inst, 0.0, 1.0), "messages": LOG[mark:]}
    r["q1"] = inst.get("q1")  # fmi2GetReal is legal in the error state
    r["again"] = raw_do_step(inst, 0.0, 0.01)
    inst.fmu.setFMUstate(state)
    set_torques(inst, 0.5, -0.3)
    r["after_restore"] = raw_do_step(inst, 0.0, 0.01)
    r["q1_restored"] = inst.get("q1")
    inst.fmu.freeFMUstate(state)
    inst.free()
    return r


def test_non_finite_motion_is_an_error_and_set_state_recovers():
    """A finite but absurd torque (1e308) overflows the state: fmi2Error with a message
    (never NaN outputs with fmi2OK, never a crash); further doSteps are refused; getters
    work; fmi2SetFMUstate recovers."""
    _prepare_models()
    r = run_isolated(_nonfinite_state_child)
    assert r["status"] == fmi2Error, f"doStep status {r['status']}:\n{show(r['messages'])}"
    assert any(m[1] == fmi2Error and m[3].strip() for m in r["messages"]), show(r["messages"])
    assert math.isfinite(r["q1"])
    assert r["again"] == fmi2Error
    assert r["after_restore"] == fmi2OK
    assert r["q1_restored"] == pytest.approx(0.5 * 0.01**2 / (2 * 15.75), rel=1e-12)


def test_reset_after_discard_restores_the_defaults():
    """fmi2Reset from stepFailed: the instance is as new; without setting anything the
    defaults are back (max_steps = 100000), and the same 1 s step now succeeds."""
    inst = new_robot(params=dict(decoupled=True, max_steps=1), inputs=dict(tau1=0.5))
    assert raw_do_step(inst, 0.0, 1.0) == fmi2Discard
    inst.fmu.reset()
    inst.t = 0.0
    inst.initialize(dict(tau1=0.5))
    assert inst.get("max_steps") == 100000 and not inst.get("decoupled")
    assert raw_do_step(inst, 0.0, 1.0) == fmi2OK
    # the coupled default arm from rest: energy = work of the torque
    assert inst.get("energy") == pytest.approx(0.5 * inst.get("q1"), rel=1e-9)
    inst.free()


def test_single_impact_obeys_the_generalized_impact_law():
    """Coupled arm, rigid joint 1, backlash joint 2 (eps = 0.5), no torque, moving from
    (1, -2) rad/s: the link's velocity changes through the coupling while the free motor
    coasts, until it hits a side of the play. The impact is bracketed by bisection on the
    step size (fmi2SetFMUstate between trials) to ~1e-12 s, and the velocities just
    before and after obey MODEL.md sec. 2: the impulse p acts on motor 2 (jump -p / J_M)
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
    """MODEL.md sec. 2: backlash without play is a permanent contact (the side changes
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


# ================================================================ 8. determinism
@pytest.mark.parametrize("models", [(0, 0), (1, 1), (2, 2), (3, 3), (2, 1), (1, 3)],
                         ids=lambda m: f"{m[0]}{m[1]}")
def test_two_instances_are_bit_identical(models):
    """Two instances with the same parameters and inputs, stepped in turns (a third
    with other inputs stepped in between), give bit-identical outputs."""
    p = dict(model1=models[0], model2=models[1], q2_0=0.5, dq1_0=0.4)
    a, b, c = new_robot(params=p), new_robot(params=p), new_robot(params=p)
    h = 0.01
    impacts = 0
    for k in range(150):
        tau = _torque(models[0], k * h)
        for x in (a, b):
            set_torques(x, *tau)
        set_torques(c, -tau[1], tau[0])
        assert out_tuple(a) == out_tuple(b), f"instances differ at step {k} (after set)"
        for x in (a, c, b):
            x.step(h)
        oa = out_tuple(a)
        assert oa == out_tuple(b), f"instances differ after step {k}"
        impacts = oa[OUTPUTS.index("impacts1")] + oa[OUTPUTS.index("impacts2")]
    if 2 in models:
        assert impacts > 0, "case setup: no impacts"
    assert out_tuple(c) != out_tuple(a), "case setup: the third instance is not different"
    for x in (a, b, c):
        x.free()


# ============================================================ logging of events
def test_log_events_report_every_impact():
    """logEvents (switched on by fmi2SetDebugLogging) reports the backlash impacts of each
    step; the counts in the messages add up to impacts1/impacts2. Off: no messages."""
    inst = new_robot(params=dict(decoupled=True, model1=2, model2=2),
                     inputs=dict(tau1=0.5, tau2=-0.5))
    for _ in range(100):
        inst.step(0.01)
    assert not inst.logs(), f"logging is off, yet: {inst.logs()[:3]}"
    inst.fmu.setDebugLogging(True, ["logEvents"])
    mark = len(inst.logs())
    before = (inst.get("impacts1"), inst.get("impacts2"))
    for _ in range(200):
        inst.step(0.01)
    after = (inst.get("impacts1"), inst.get("impacts2"))
    msgs = [m for m in inst.logs()[mark:] if m[2] == "logEvents"]
    assert after[0] - before[0] >= 3, "case setup: too few impacts"
    for j in (0, 1):
        counted = sum(int(x.group(1)) for m in msgs
                      for x in [re.search(rf"joint {j + 1}: (\d+) impact", m[3])] if x)
        assert counted == after[j] - before[j], (
            f"joint {j + 1}: logEvents report {counted} impacts, impacts{j + 1} grew by "
            f"{after[j] - before[j]}:\n{show(msgs[:10])}")
    inst.free()
