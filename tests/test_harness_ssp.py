"""The closed loop exported as SSP 1.0 (`jointdf simulate SCENARIO --export-ssp FILE.ssp`)
runs in fmpy, and matches the harness.

Two routes, both from the same .ssp file:

1. fmpy's SSP master (`fmpy.ssp.simulation.simulate_ssp`) reads and runs the file. It
   does not apply the SSD's ParameterBindings itself (they are handed to it as its
   `parameter_set` argument, with hierarchical names), and its algorithm is not the
   harness's: a Jacobi scheme whose connections all start at 0 (not at the components'
   initial outputs), so the robot gets zero torque over the first step. Its trajectory is
   therefore checked to agree only closely (1e-3 rad), not exactly.
2. fmpy's container FMU (`fmpy.container_fmu`), built here from the .ssp: the same
   components, the SSD's connections in their document order, the ParameterBindings as
   start values of container parameters. Its master propagates every connection in that
   order (a get/set pair each), in initialization mode and after each step of all
   components; with the order the exporter writes (robot outputs first for Gauss-Seidel,
   torques first for Jacobi) it computes what the harness computes: the trajectories
   agree to 1e-9 (in fact bit for bit).

Two quirks of fmpy 0.3.32's container tool are worked around in `ssp_to_container`: the
container binary reads value reference 0 as `time` and variable k at value reference
k + 1 (the Python side numbers them from 0), so a `time` variable is put first; and
connections of FMI 2.0 Reals must be typed `Float64` in container.json.
"""

from __future__ import annotations

import copy
import os
import subprocess
import uuid
import zipfile
from pathlib import Path

import numpy as np
import pytest

import test_harness as th  # noqa: F401  (skips the module without FMUs, like test_harness)
from test_harness import FMU_DIR, SCENARIOS, TOL, run_harness  # noqa: F401

from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.container_fmu import Configuration  # noqa: E402
from fmpy.container_fmu.cli import create_container_fmu  # noqa: E402
from fmpy.container_fmu.config import Component, Connection  # noqa: E402
from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable  # noqa: E402
from fmpy.ssp.simulation import simulate_ssp  # noqa: E402
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd  # noqa: E402


def export(jointdf: Path, scenario: Path, tmp_path: Path, *args: str) -> tuple[Path, np.ndarray]:
    ssp = tmp_path / (scenario.stem + ".ssp")
    csv = tmp_path / (scenario.stem + ".csv")
    subprocess.run(
        [str(jointdf), "simulate", str(scenario), "--fmu-dir", str(FMU_DIR), "--export-ssp", str(ssp),
         "--csv", str(csv), "-q", *args],
        check=True,
        capture_output=True,
        text=True,
    )
    return ssp, np.genfromtxt(csv, delimiter=",", names=True)


def master_annotation(ssp: Path) -> dict[str, str]:
    from lxml import etree

    with zipfile.ZipFile(ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    (m,) = root.xpath("//*[local-name()='Master']")
    return dict(m.attrib)


def ssp_to_container(ssp: Path, out: Path, workdir: Path) -> Path:
    """A container FMU (fmpy.container_fmu) of the SSP's system."""
    step = float(master_annotation(ssp)["step"])
    unzipped = workdir / "ssp"
    with zipfile.ZipFile(ssp) as z:
        z.extractall(unzipped)
    ssd = read_ssd(str(ssp))
    components = {}
    for element in ssd.system.elements:
        filename = unzipped / element.source
        md = read_model_description(str(filename))
        components[element.name] = (
            Component(name=element.name, filename=filename, modelDescription=md),
            {v.name: v for v in md.modelVariables},
            element,
        )
    md = ModelDescription(fmiVersion="2.0", modelName=ssd.system.name,
                          instantiationToken="{" + str(uuid.uuid4()) + "}")
    md.coSimulation = CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=step,
                                   canHandleVariableCommunicationStepSize=True)
    md.defaultExperiment = DefaultExperiment(stepSize=str(step))
    # value reference 0 is time for the container binary
    md.modelVariables.append(ModelVariable(name="time", type="Real", causality="independent",
                                           variability="continuous"))
    mappings = {}

    def expose(name, component, variable, causality, start=None):
        v = ModelVariable(name=name, type=variable.type, causality=causality,
                          variability=(variable.variability if causality == "parameter" else "continuous"))
        v.start = start
        md.modelVariables.append(v)
        mappings[v] = [(component, variable)]

    for name, (component, variables, element) in components.items():
        for c in element.connectors:
            expose(f"{name}.{c.name}", component, variables[c.name], "output")
        for binding in element.parameterBindings:
            for parameter_set in binding.parameterValues:
                for p in parameter_set.parameters:
                    v = variables[p.name]
                    causality = "parameter" if v.causality == "parameter" else "input"
                    expose(f"{name}.{p.name}", component, v, causality, start=p.value)
    connections = []
    for k in ssd.system.connections:
        src, src_vars, _ = components[k.startElement]
        dst, dst_vars, _ = components[k.endElement]
        a, b = copy.copy(src_vars[k.startConnector]), copy.copy(dst_vars[k.endConnector])
        a.type = b.type = "Float64"
        connections.append(Connection(startElement=src, startConnectors=[a], endElement=dst, endConnectors=[b]))
    config = Configuration(parallelDoStep=False, modelDescription=md,
                           components=[c[0] for c in components.values()],
                           connections=connections, variableMappings=mappings)
    (workdir / "container").mkdir()
    create_container_fmu(config, workdir / "container", out)
    return out


def bindings_as_parameter_set(ssp: Path) -> ParameterSet:
    """The SSD's component ParameterBindings as one set with hierarchical names."""
    ssd = read_ssd(str(ssp))
    ps = ParameterSet(name="bindings")
    for element in ssd.system.elements:
        for binding in element.parameterBindings:
            for parameter_set in binding.parameterValues:
                for p in parameter_set.parameters:
                    q = Parameter(name=f"{element.name}.{p.name}")
                    q.type, q.value = p.type, p.value
                    ps.parameters.append(q)
    return ps


COLUMNS = {  # harness CSV column -> SSP connector path
    "q1": "robot.q1", "q2": "robot.q2", "dq1": "robot.dq1", "dq2": "robot.dq2",
    "ddq1": "robot.ddq1", "ddq2": "robot.ddq2", "qm1": "robot.qm1", "qm2": "robot.qm2",
    "dqm1": "robot.dqm1", "dqm2": "robot.dqm2", "energy": "robot.energy",
    "tau1": "robot.tau1", "tau2": "robot.tau2",
}


def run_container(container: Path, stop: float, step: float, names: list[str]) -> np.ndarray:
    return simulate_fmu(str(container), stop_time=stop, step_size=step, output_interval=step,
                        output=names)


@pytest.mark.parametrize("name,extra", [
    ("rigid_fom_vsc", []),
    ("friction_pid", []),
    ("flexible_fom_vsc", []),
    ("backlash_pid", ["--master", "jacobi"]),
    ("rigid_som_vsc", ["--loop", "none"]),
])
def test_exported_ssp_as_container_fmu_matches_the_harness(jointdf, tmp_path, name, extra):
    ssp, ours = export(jointdf, SCENARIOS / f"{name}.toml", tmp_path, *extra)
    annotation = master_annotation(ssp)
    assert annotation["algorithm"] == ("jacobi" if "jacobi" in extra else "gauss_seidel")
    container = ssp_to_container(ssp, tmp_path / "container.fmu", tmp_path)
    step = float(annotation["step"])
    stop = float(ours["time"][-1])
    columns = dict(COLUMNS)
    for j in (1, 2):
        if f"sigma{j}" in ours.dtype.names:
            columns[f"sigma{j}"] = f"joint{j}.sigma"
    # the robot's torque inputs are observed through the container as outputs
    theirs = run_container(container, stop, step, list(columns.values()))
    assert len(theirs) == len(ours)
    assert np.max(np.abs(theirs["time"] - ours["time"])) < 1e-9
    diffs = {c: float(np.max(np.abs(ours[c] - theirs[p]))) for c, p in columns.items()}
    worst = max(diffs, key=diffs.get)
    print(f"{name} {extra}: container vs harness, max difference {diffs[worst]:.3e} ({worst})")
    assert diffs[worst] <= TOL, diffs


def test_fmpy_simulate_ssp_runs_the_export(jointdf, tmp_path):
    ssp, ours = export(jointdf, SCENARIOS / "rigid_fom_vsc.toml", tmp_path)
    result = simulate_ssp(str(ssp), stop_time=float(ours["time"][-1]), step_size=1e-3,
                          parameter_set=bindings_as_parameter_set(ssp))
    # fmpy's own loop accumulates time and stops one step short of stop_time
    assert len(result) in (len(ours) - 1, len(ours))
    k = len(result) - 1
    for c in ["q1", "q2"]:
        diff = abs(result[f"robot.{c}"][k] - ours[c][k])
        print(f"fmpy simulate_ssp vs harness at t = {ours['time'][k]}: |delta {c}| = {diff:.3e}")
        assert diff < 1e-3
    # and it did follow the references (the bindings were applied)
    assert abs(result["robot.q1"][-1] - 0.2) < 0.02 and abs(result["robot.q2"][-1] + 0.3) < 0.02


def test_ssd_validates_and_carries_the_scenario(jointdf, tmp_path):
    text = (SCENARIOS / "rigid_som_vsc.toml").read_text()
    text = text.replace("decoupled = false", "decoupled = true\nq2_0 = 0.25\nKc1 = 3")
    scen = tmp_path / "custom.toml"
    scen.write_text(text)
    ssp, _ = export(jointdf, scen, tmp_path)
    ssd = read_ssd(str(ssp))  # validates against the SSP 1.0 schema
    by_component = {}
    for element in ssd.system.elements:
        values = {}
        for binding in element.parameterBindings:
            for parameter_set in binding.parameterValues:
                for p in parameter_set.parameters:
                    values[p.name] = (p.type, p.value)
        by_component[element.name] = (element.source, values)
    assert by_component["robot"][0] == "resources/Robot2R.fmu"
    robot = by_component["robot"][1]
    assert robot["decoupled"] == ("Boolean", "true")
    assert robot["model2"] == ("Integer", "0")
    assert float(robot["q2_0"][1]) == 0.25 and robot["q2_0"][0] == "Real"
    assert float(robot["Kc1"][1]) == 3.0 and robot["Kc1"][0] == "Real"
    joint2 = by_component["joint2"][1]
    assert joint2["order"] == ("Integer", "2") and float(joint2["q_ref"][1]) == -0.3
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
    assert names == {"SystemStructure.ssd", "resources/Robot2R.fmu", "resources/VSC.fmu"}
    assert master_annotation(ssp)["loop"] == "resolve"


def test_export_refuses_a_time_varying_reference(jointdf, tmp_path):
    text = (SCENARIOS / "rigid_pid.toml").read_text().replace(
        'reference = { type = "constant", value = 0.2 }',
        'reference = { type = "sinusoid", amplitude = 0.2, frequency = 3.0 }')
    scen = tmp_path / "sine.toml"
    scen.write_text(text)
    p = subprocess.run([str(jointdf), "simulate", str(scen), "--fmu-dir", str(FMU_DIR),
                        "--export-ssp", str(tmp_path / "x.ssp")], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.strip() == (
        f"jointdf simulate: {scen}: joint1.reference: only constant references can be exported "
        "to SSP (SSP 1.0 has no signal sources)")
    assert not (tmp_path / "x.ssp").exists()


if os.environ.get("JOINTDF_KEEP_SSP"):  # pragma: no cover - a manual aid
    print("exports are kept in pytest's tmp_path")
