"""The FMI 3.0 FMUs (target/fmu/fmi3/*.fmu): fmpy's validate_fmu (`fmpy validate`: the XML
schema, variable names, the ModelStructure, start values, causality/variability,
units) reports no problem, nor does fmutool's -check (conformity and semantics against
FMI 3.0); each declares Model Exchange and Co-Simulation with the
modelIdentifier of its FMI 2.0 twin, the same variables with the same value references,
units and start values, and an instantiation token that is not the FMI 2.0 GUID.

Skipped (failed under CI) when the FMUs are missing.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import FMI3_PATHS, FMU_PATHS, require_fmi3_fmus

require_fmi3_fmus()

from fmpy import read_model_description  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

NAMES = sorted(FMI3_PATHS)


@pytest.mark.parametrize("name", NAMES)
def test_validate_fmu_reports_no_problem(name):
    problems = validate_fmu(str(FMI3_PATHS[name]))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("name", NAMES)
def test_same_table_as_the_fmi2_fmu(name):
    md3 = read_model_description(str(FMI3_PATHS[name]))
    md2 = read_model_description(str(FMU_PATHS[name]))
    assert md3.fmiVersion == "3.0"
    assert md3.coSimulation.modelIdentifier == md2.coSimulation.modelIdentifier == name
    assert md3.modelExchange is not None and md3.modelExchange.modelIdentifier == name
    assert md3.guid != md2.guid
    v3 = {v.name: v for v in md3.modelVariables}
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    for v in md2.modelVariables:
        w = v3[v.name]
        assert (w.valueReference, w.causality, w.variability) == (
            v.valueReference, v.causality, v.variability), v.name
        assert w.type == types[v.type], v.name
        assert (w.unit, w.start) == (v.unit, v.start), v.name
    extra = set(v3) - {v.name for v in md2.modelVariables}
    indicators = {f"eventIndicator[{k + 1}]" for k in range(md2.numberOfEventIndicators)}
    assert extra == {"time"} | indicators
    assert v3["time"].causality == "independent"
    assert md3.numberOfEventIndicators == md2.numberOfEventIndicators
    assert md3.numberOfContinuousStates == md2.numberOfContinuousStates
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]
    assert [u.variable.name for u in md3.derivatives] == [u.variable.name for u in md2.derivatives]


@pytest.mark.parametrize("name", NAMES)
def test_fmutool_check(name):
    """fmu-manipulation-toolbox's conformity and semantic checks against FMI 3.0."""
    fmutool = Path(sys.executable).parent / "fmutool"
    if not fmutool.exists():
        fmutool = shutil.which("fmutool")
    assert fmutool, "fmutool (fmu-manipulation-toolbox) is not installed in this environment"
    out = subprocess.run([str(fmutool), "-input", str(FMI3_PATHS[name]), "-check"],
                         capture_output=True, text=True)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "compliant with FMI-3.0" in text and "No semantic error" in text, text
