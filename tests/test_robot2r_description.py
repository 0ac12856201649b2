"""The modelDescription.xml and the binary of the Robot2R FMU (docs/fmus.md, Robot2R).

fmpy's validator and fmutool -check find no problem; only fmi2* symbols are exported,
all 34 of FMI 2.0 Co-Simulation; names, types, causalities, variabilities, units,
declared ranges and defaults (Tables I-IV, g = 0) are those of docs/fmus.md; the
ModelStructure: ddq1/ddq2 depend on tau1, tau2, nothing else on an input, and the states
each output and derivative is declared to depend on cover (and are no more than) what
finite differences of the Model Exchange FMU show in every pair of joint modes
(me_sparsity.py). Also the start values are read back and used, the outputs in
initialization mode are the initial state, and the start time is honoured.

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fmus_common as base
from robot2r_common import (
    DEFAULTS,
    INT_OUTPUTS,
    OUTPUTS,
    PARAMETERS,
    ROBOT_FMU,
    RobotModel,
    _real,
    arm_matrices,
    new_robot,
    out_tuple,
    outputs,
    rigid_energy,
    set_torques,
)

from fmpy.fmi1 import FMICallException  # after the FMU check: the import above
from fmpy.fmi2 import fmi2LastSuccessfulTime
from fmpy.validation import validate_fmu


# ============================================================ 1. model description
INPUT = {n: ("input", "continuous", _real("N.m", 0.0)) for n in ("tau1", "tau2")}
OUTPUT_UNITS = {"q1": "rad", "q2": "rad", "dq1": "rad/s", "dq2": "rad/s", "ddq1": "rad/s2",
                "ddq2": "rad/s2", "qm1": "rad", "qm2": "rad", "dqm1": "rad/s", "dqm2": "rad/s",
                "energy": "J"}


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
    """docs/fmus.md: only fmi2* symbols are exported; and all 34 of FMI 2.0 Co-Simulation are."""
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
    assert set(ports) == expected, (f"variables differ from docs/fmus.md: extra "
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
    for v in md.modelVariables:  # docs/fmus.md: units on every Real
        if v.type == "Real" and not _unit(v):
            problems.append(f"{v.name}: Real without a unit")
    assert not problems, "\n".join(problems)


STATES = ("q1", "q2", "dq1", "dq2", "qrel1", "qrel2", "dqrel1", "dqrel2")


def test_model_structure_dependencies():
    """The input part of the dependencies is exactly docs/fmus.md's (ddq1/ddq2 on tau1,
    tau2, nothing else on an input); the rest are continuous states, the Model Exchange
    knowns (which ones: test_model_structure_covers_the_numerical_sparsity); in
    InitialUnknowns, where the states are calculated, no state."""
    md = RobotModel.the().md
    assert [u.variable.derivative.name for u in md.derivatives] == list(STATES)
    outs = {u.variable.name: u for u in md.outputs}
    assert set(outs) == set(OUTPUTS), f"ModelStructure/Outputs lists {sorted(outs)}"
    for u in [*md.outputs, *md.derivatives]:
        name = u.variable.name
        want = {"tau1", "tau2"} if name in ("ddq1", "ddq2", "ddqrel1", "ddqrel2") else set()
        assert u.dependencies is not None, (
            f"{name}: no dependencies attribute, i.e. it depends on every known")
        got = {d.name for d in u.dependencies}
        assert got & {"tau1", "tau2"} == want, f"{name} depends on inputs {sorted(got)}"
        assert got - want <= set(STATES), f"{name} depends on {sorted(got - want - set(STATES))}"
    init = {u.variable.name: u for u in md.initialUnknowns}
    assert set(OUTPUTS) <= set(init), f"InitialUnknowns lacks {sorted(set(OUTPUTS) - set(init))}"
    for name in OUTPUTS:
        deps = init[name].dependencies
        deps = set() if deps is None else {d.name for d in deps}
        inputs = deps & {"tau1", "tau2"}
        want = {"tau1", "tau2"} if name in ("ddq1", "ddq2") else set()
        assert inputs == want, f"InitialUnknowns: {name} depends on inputs {sorted(inputs)}"
    for name, u in init.items():
        deps = set() if u.dependencies is None else {d.name for d in u.dependencies}
        assert not deps & set(STATES), f"InitialUnknowns: {name} depends on states"


# How each joint is put in a mode: its parameters (the suffix of joint i is i + 1), and
# its part of a state (q, dq, qrel, dqrel) from link values q, dq and random numbers r in
# [-1, 1]. "contact": the motor just past the positive side of the play at the link's
# velocity (the event closes the contact without an impulse, which the coupled inertia
# would pass to the other joint) and a torque that keeps it there.
JOINT_MODES = {
    "rigid": (dict(model=0), lambda q, dq, h, r: (q, dq, 0.0, 0.0)),
    "sliding": (dict(model=1, dq_0=0.5), lambda q, dq, h, r: (q, 0.6 + 0.4 * r[0], 0.0, 0.0)),
    "stuck": (dict(model=1, Fs=1e5, dq_0=0.0), lambda q, dq, h, r: (q, 0.0, 0.0, 0.0)),
    "free": (dict(model=2, eps=0.0), lambda q, dq, h, r: (q, dq, h / 4 * r[0], r[1])),
    "contact": (dict(model=2, eps=0.0, tau=500.0),
                lambda q, dq, h, r: (q, dq, h / 2 + 1e-9, 0.0)),
    "flexible": (dict(model=3), lambda q, dq, h, r: (q, dq, 1e-4 * r[0], r[1])),
}


def _robot_me(modes, rng):
    """Robot2R as Model Exchange (coupled, with gravity), joint i in modes[i], at a
    random state of those modes, in continuous-time mode."""
    from me_master import MeInstance
    from me_sparsity import event, to_continuous_time

    params = dict(g=9.81, decoupled=False, q1_0=0.3, q2_0=-0.4)
    for i, mode in enumerate(modes):
        for k, v in JOINT_MODES[mode][0].items():
            key = {"dq_0": f"dq{i + 1}_0", "tau": f"tau{i + 1}"}.get(k, f"{k}{i + 1}")
            params[key] = v
    inst = MeInstance("Robot2R", params)
    to_continuous_time(inst)
    inst.set_states(_point(inst, modes, rng))
    event(inst)
    return inst


def _point(inst, modes, rng):
    x = np.zeros(8)
    for i, mode in enumerate(modes):
        q, dq = rng.uniform(-1, 1, 2)
        h = inst.get(f"h{i + 1}")[0]
        x[[i, 2 + i, 4 + i, 6 + i]] = JOINT_MODES[mode][1](q, dq, h, rng.uniform(-1, 1, 2))
    return x


def _check_modes(inst, modes):
    """The modes as the state setter shows them: a locked motor's qrel is slaved (a set
    value ignored), a stuck joint's dq is 0; in contact qrel = h/2."""
    x0 = inst.states()
    for i, mode in enumerate(modes):
        x = x0.copy()
        x[4 + i] += 1e-3
        x[2 + i] += 0.1
        inst.set_states(x)
        got = inst.states()
        inst.set_states(x0)
        locked = got[4 + i] == x0[4 + i]
        assert locked == (mode not in ("free", "flexible")), f"joint {i + 1} not {mode}"
        assert (got[2 + i] == 0.0) == (mode == "stuck"), f"joint {i + 1} not {mode}"
        if mode == "contact":
            h = inst.get(f"h{i + 1}")[0]
            assert abs(x0[4 + i] - h / 2) < 1e-12, f"joint {i + 1} not in contact"


def test_model_structure_covers_the_numerical_sparsity():
    """Robot2R as Model Exchange, every pair of joint modes (rigid, friction sliding and
    stuck, backlash free play and contact, flexible), three random states each: every
    derivative and output that a central difference in a state or a torque changes is
    declared dependent on it. And the declaration is no looser than the union of what
    the differences show over all of these cases (no spurious dependency)."""
    from me_sparsity import declared, missing, numerical

    md = RobotModel.the().md
    rng = np.random.default_rng(19)
    union: dict[str, set[str]] = {}
    problems = []
    for modes in [(a, b) for a in JOINT_MODES for b in JOINT_MODES]:
        inst = _robot_me(modes, rng)
        try:
            _check_modes(inst, modes)
            for k in range(3):
                if k:
                    inst.set_states(_point(inst, modes, rng))
                found = numerical(inst, md)
                for name, deps in found.items():
                    union.setdefault(name, set()).update(deps)
                if gap := missing(found, md):
                    problems.append(f"{modes} at {inst.states()}: undeclared {gap}")
        finally:
            inst.free()
    assert not problems, "\n".join(problems)
    decl = declared(md)
    loose = {n: decl[n] - union.get(n, set()) for n in decl if decl[n] - union.get(n, set())}
    assert not loose, f"declared but never seen: {loose}"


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
