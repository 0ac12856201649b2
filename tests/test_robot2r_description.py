"""The modelDescription.xml and the binary of the Robot2R FMU (INTERFACE.md, Robot2R).

fmpy's validator and fmutool -check find no problem; only fmi2* symbols are exported,
all 34 of FMI 2.0 Co-Simulation; names, types, causalities, variabilities, units,
declared ranges and defaults (Tables I-IV, g = 0) are those of INTERFACE.md; the
ModelStructure: ddq1/ddq2 depend on tau1, tau2, nothing else on an input. Also the start
values are read back and used, the outputs in initialization mode are the initial state,
and the start time is honoured.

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
