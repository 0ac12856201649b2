"""The modelDescription.xml of the VSC and PID FMUs (docs/fmus.md).

fmpy's validator and fmutool -check find no problem; the inputs, outputs and parameters
have the names, types, causalities, variabilities and units of docs/fmus.md; the
ModelStructure lists each output's direct dependencies on the inputs; the start values
are the defaults (docs/model.md for the VSC, docs/fmus.md's table for the PID), and an instance
initialized without setting anything has them.

Helpers: fmus_common.py (importing it skips this module when an FMU is missing).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fmus_common import (
    DEFAULTS,
    FMU_NAMES,
    FMU_PATHS,
    PID_INPUTS,
    VSC_INPUTS,
    Model,
    new_instance,
)

from fmpy.validation import validate_fmu  # after the FMU check: the import above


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
# outputs depend on all six inputs). Beside them the Model Exchange states, the PID's
# integral: which ones, test_pid_model_structure_covers_the_numerical_sparsity.
EXPECTED_DEPENDENCIES = {
    "VSC": {"tau": set(VSC_INPUTS), "sigma": set(VSC_INPUTS)},
    "PID": {"tau": set(PID_INPUTS)},
}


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
        f"inputs/outputs/parameters differ from docs/fmus.md: extra "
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
    states = {u.variable.derivative.name for u in md.derivatives}
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    for out, deps in EXPECTED_DEPENDENCIES[name].items():
        listed = outputs[out].dependencies
        assert listed is not None, f"{out}: no dependencies attribute (depends on every known)"
        got = {d.name for d in listed}
        assert got & inputs == deps, \
            f"{out} depends on inputs {sorted(got & inputs)}, expected {sorted(deps)}"
        assert got - inputs <= states, f"{out} depends on {sorted(got - inputs - states)}"


def test_pid_model_structure_covers_the_numerical_sparsity():
    """The PID as Model Exchange at random inputs and integrals (tau unsaturated): tau and
    der(integral) change, in central differences, only with knowns they are declared to
    depend on; and every declared dependency shows (none is spurious)."""
    import numpy as np
    from me_master import MeInstance
    from me_sparsity import declared, missing, numerical, to_continuous_time

    md = Model.get("PID").md
    rng = np.random.default_rng(19)
    inst = MeInstance("PID", dict(tau_max=1e6))
    union: dict[str, set[str]] = {}
    try:
        to_continuous_time(inst)
        for _ in range(4):
            inst.set(**dict(zip(PID_INPUTS, rng.uniform(-1, 1, len(PID_INPUTS)))))
            inst.set_states(rng.uniform(-1, 1, 1))
            found = numerical(inst, md)
            assert not missing(found, md), f"undeclared {missing(found, md)}"
            for n, deps in found.items():
                union.setdefault(n, set()).update(deps)
    finally:
        inst.free()
    assert union == declared(md), f"numerical {union}, declared {declared(md)}"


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
