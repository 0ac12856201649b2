"""The exported closed loop (`jointdf simulate SCENARIO --export-ssp FILE.ssp`) in the SSP
tools that install here from the registries, each started as its users start it, and
compared with `jointdf simulate`.

What each tool's master computes, and so the tolerance of each comparison:

- **libcosim** (libcosimpy, `CosimExecution.from_ssp_file`, the step from the SSP's
  `com.opensimulationplatform` annotation) and **ecos** (ecospy: the `ecos simulate` CLI
  and `EcosSimulation`) are fixed-step Jacobi masters: every component steps from the
  values of the previous communication point, the connections being set once before the
  first step from the components' initial outputs. That is `jointdf simulate --master
  jacobi` call for call: q agrees to 1e-10 (measured: ~1e-14, the last bits of the
  floating-point sums, not bit for bit). The scenarios' own master is Gauss-Seidel (the
  robot steps first, the controllers see its new outputs): against it a Jacobi master
  lags one step in the torque, and q differs by a few 1e-4 rad over 5 s (checked below
  1e-3, the measured value printed).
  The ecos CLI writes its CSV with 6 decimals, so its comparison is at 1e-6.
- **fmpy's SSP master** (`fmpy.ssp.simulation.simulate_ssp`) is Jacobi too, but starts
  every connection at 0 (the robot gets no torque over the first step) and labels each
  row with the time before the step: row k holds q at t_{k+1}. Compared with jointdf's
  Jacobi at the matching time, within 1e-3 rad (the first step's missing torque).
- **OMSimulator** (not on the registries; `../shared/tools`): tests/test_omsimulator.py
  runs the export of every scenario; its annotation's structure and values are checked
  here by `test_annotations_of_each_tool`.

Every SSD (and nothing else in the archive is XML) validates against the SSP 1.0 schemas
that fmpy ships (fmpy/ssp/schema), with lxml.
"""

from __future__ import annotations

import csv
import os
import stat
import subprocess
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import FMU_DIR, REPO, require_fmus, under_ci

require_fmus()

from lxml import etree  # noqa: E402

SSD_NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
SCENARIOS_DIR = REPO / "scenarios"
PARAMETER_SET = "scenario"  # the name of every component's parameter set (README)
TOOL_SCENARIOS = ["rigid_fom_vsc", "flexible_fom_vsc"]
JACOBI_TOL = 1e-10  # the same Jacobi master
ECOS_CSV_TOL = 1e-6  # ecos's CSV: 6 decimals
LAG_TOL = 1e-3  # a Jacobi master against the scenario's Gauss-Seidel: one step of lag


def export(jointdf: Path, name: str, tmp_path: Path) -> Path:
    ssp = tmp_path / f"{name}.ssp"
    subprocess.run([str(jointdf), "simulate", str(SCENARIOS_DIR / f"{name}.toml"), "--fmu-dir",
                    str(FMU_DIR), "--export-ssp", str(ssp), "-q"], check=True, capture_output=True)
    return ssp


def harness(jointdf: Path, name: str, tmp_path: Path, master: str) -> np.ndarray:
    out = tmp_path / f"{name}-{master}.csv"
    subprocess.run([str(jointdf), "simulate", str(SCENARIOS_DIR / f"{name}.toml"), "--fmu-dir",
                    str(FMU_DIR), "--master", master, "--csv", str(out), "-q"],
                   check=True, capture_output=True)
    return np.genfromtxt(out, delimiter=",", names=True)


def q_of(run: np.ndarray) -> np.ndarray:
    return np.column_stack([run["q1"], run["q2"]])


def ssd_root(ssp: Path):
    with zipfile.ZipFile(ssp) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def report(tool: str, name: str, q: np.ndarray, jacobi: np.ndarray, gauss_seidel: np.ndarray,
           tol: float) -> None:
    n = len(q)
    dj = float(np.max(np.abs(q - q_of(jacobi)[:n])))
    dg = float(np.max(np.abs(q - q_of(gauss_seidel)[:n])))
    print(f"{tool} {name}: max |q - q_jointdf| = {dj:.3e} (jacobi), {dg:.3e} (gauss-seidel, "
          f"the scenario's master), over {n} points")
    assert dj <= tol, (tool, name, dj)
    assert dg <= LAG_TOL, (tool, name, dg)


# ------------------------------------------------------------------------- the file


def test_ssd_validates_against_the_ssp_1_0_schemas(jointdf, tmp_path):
    import fmpy

    schema_dir = Path(fmpy.__file__).parent / "ssp" / "schema"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureDescription.xsd")))
    for name in TOOL_SCENARIOS + ["friction_pid", "rigid_som_vsc"]:
        root = ssd_root(export(jointdf, name, tmp_path))
        assert schema.validate(root), (name, [str(e) for e in schema.error_log])
        # the inline parameter sets against the SSV schema too
        ssv = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureParameterValues.xsd")))
        for ps in root.iterfind(".//ssv:ParameterSet", SSD_NS):
            assert ssv.validate(etree.fromstring(etree.tostring(ps))), name


def test_one_parameter_set_with_every_value(jointdf, tmp_path):
    scen = tomllib.loads((SCENARIOS_DIR / "flexible_fom_vsc.toml").read_text())
    root = ssd_root(export(jointdf, "flexible_fom_vsc", tmp_path))
    sets = {}
    for comp in root.iterfind(".//ssd:Component", SSD_NS):
        (ps,) = comp.iterfind(".//ssv:ParameterSet", SSD_NS)
        assert ps.get("name") == PARAMETER_SET
        sets[comp.get("name")] = {p.get("name"): p[0].get("value") for p in ps.iterfind(".//ssv:Parameter", SSD_NS)}
    for key, value in scen["robot"].items():
        if value is not False:  # false Booleans are the FMU's default, left out
            assert float(sets["robot"][key]) == float(value), key
    for j in (1, 2):
        joint = scen[f"joint{j}"]
        for key, value in joint["parameters"].items():
            assert float(sets[f"joint{j}"][key]) == float(value), (j, key)
        assert float(sets[f"joint{j}"]["q_ref"]) == joint["reference"]["value"]
        assert float(sets[f"joint{j}"]["dq_ref"]) == 0.0 and float(sets[f"joint{j}"]["ddq_ref"]) == 0.0


def test_annotations_of_each_tool(jointdf, tmp_path):
    scen = tomllib.loads((SCENARIOS_DIR / "rigid_fom_vsc.toml").read_text())
    root = ssd_root(export(jointdf, "rigid_fom_vsc", tmp_path))
    # OMSimulator: under the root only what its reader accepts ("wrong xml schema
    # detected" otherwise), and the system's first annotation (the only one it reads)
    # org.openmodelica, with its fixed-step master; jointdf's own after it
    assert {etree.QName(el).localname for el in root} <= {
        "System", "Units", "Enumerations", "DefaultExperiment"}
    (system,) = root.iterfind("ssd:System", SSD_NS)
    ann, own = system.iterfind("ssd:Annotations/ssc:Annotation", SSD_NS)
    assert ann.get("type") == "org.openmodelica"
    assert own.get("type") == "org.jointdf.master"
    (mine,) = own
    assert float(mine.get("step")) == scen["step"] and mine.get("algorithm") == scen["master"]
    (master,) = ann.iterfind("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", SSD_NS)
    assert master.get("description") == "oms-ma"
    assert float(master.get("stepSize")) == scen["step"]
    assert float(master.get("absoluteTolerance")) > 0 and float(master.get("relativeTolerance")) > 0
    # libcosim: the DefaultExperiment's com.opensimulationplatform annotation
    (exp,) = root.iterfind("ssd:DefaultExperiment", SSD_NS)
    assert float(exp.get("startTime")) == 0.0 and float(exp.get("stopTime")) == scen["stop_time"]
    (ann,) = exp.iterfind("ssd:Annotations/ssc:Annotation", SSD_NS)
    assert ann.get("type") == "com.opensimulationplatform"
    (algo,) = ann.iterfind("osp:Algorithm/osp:FixedStepAlgorithm", SSD_NS)
    assert float(algo.get("baseStepSize")) == scen["step"]
    # both parsers read prefixed names literally (libcosim takes an xmlns attribute inside
    # an annotation for a child element): every namespace is declared on the root, with
    # the prefixes the tools expect
    for el in root.iter():
        if el is not root:
            assert el.nsmap == root.nsmap, el.tag
    for prefix, uri in SSD_NS.items():
        assert root.nsmap[prefix] == uri


# ------------------------------------------------------------------------- libcosim


@pytest.mark.parametrize("name", TOOL_SCENARIOS)
def test_libcosim_runs_the_export(jointdf, tmp_path, name):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ssp = export(jointdf, name, tmp_path)
    jacobi = harness(jointdf, name, tmp_path, "jacobi")
    gauss_seidel = harness(jointdf, name, tmp_path, "gauss-seidel")
    # as its users start it: the .ssp archive, the step from its annotation
    execution = CosimExecution.from_ssp_file(str(ssp))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    robot = execution.slave_index_from_instance_name("robot")
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(robot)}
    q = [(0.0, 0.0)]  # the initial state (q1_0 = q2_0 = 0 in both scenarios)
    for _ in range(len(jacobi) - 1):
        assert execution.step(1)
        q.append(tuple(observer.last_real_values(robot, [refs["q1"], refs["q2"]])))
    assert execution.status().current_time == round((len(jacobi) - 1) * 1e-3 * 1e9)
    report("libcosim", name, np.array(q), jacobi, gauss_seidel, JACOBI_TOL)


# ----------------------------------------------------------------------------- ecos


def ecos_binary() -> Path:
    """The `ecos` executable of the ecospy wheel (installed without its exec bit)."""
    try:
        import ecospy.lib  # noqa: F401  (loads libecosc.so, which needs libtbb.so.12)
    except OSError as e:
        if under_ci():
            raise
        pytest.skip(f"ecospy cannot load its library ({e}): apt-get install -y libtbb12")
    exe = Path(ecospy.lib.__file__).parent / "binaries" / "ecos"
    if not os.access(exe, os.X_OK):
        exe.chmod(exe.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return exe


@pytest.mark.parametrize("name", TOOL_SCENARIOS)
def test_ecos_cli_runs_the_export(jointdf, tmp_path, name):
    exe = ecos_binary()
    ssp = export(jointdf, name, tmp_path)
    jacobi = harness(jointdf, name, tmp_path, "jacobi")
    gauss_seidel = harness(jointdf, name, tmp_path, "gauss-seidel")
    stop = float(jacobi["time"][-1])
    p = subprocess.run([str(exe), "simulate", "--path", str(ssp), "--stepSize", "1e-3", "--stopTime",
                        str(stop), "--parameterSet", PARAMETER_SET], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    with open(tmp_path / f"{name}.csv", newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip() for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    k = data[:, header.index("iterations")].astype(int)
    assert np.array_equal(k, np.arange(len(k))) and len(k) >= len(jacobi) - 1
    q = data[:, [header.index("robot::q1[REAL]"), header.index("robot::q2[REAL]")]]
    report("ecos (CLI)", name, q, jacobi, gauss_seidel, ECOS_CSV_TOL)
    # the references were applied: the parameter set reached the controllers
    assert data[0, header.index("joint1::q_ref[REAL]")] != 0.0


@pytest.mark.parametrize("name", TOOL_SCENARIOS)
def test_ecos_library_runs_the_export(jointdf, tmp_path, name):
    ecos_binary()
    from ecospy.EcosSimulation import EcosSimulation

    ssp = export(jointdf, name, tmp_path)
    jacobi = harness(jointdf, name, tmp_path, "jacobi")
    gauss_seidel = harness(jointdf, name, tmp_path, "gauss-seidel")
    sim = EcosSimulation(step_size=1e-3, ssp_path=str(ssp))
    try:
        sim.init(0.0, PARAMETER_SET)
        q = [(sim.get_real("robot::q1"), sim.get_real("robot::q2"))]
        for _ in range(len(jacobi) - 1):
            sim.step(1)
            q.append((sim.get_real("robot::q1"), sim.get_real("robot::q2")))
        assert abs(sim.get_time() - jacobi["time"][-1]) < 1e-9
        assert sim.get_real("joint2::q_ref") == tomllib.loads(
            (SCENARIOS_DIR / f"{name}.toml").read_text())["joint2"]["reference"]["value"]
    finally:
        sim.terminate()
    report("ecos (library)", name, np.array(q), jacobi, gauss_seidel, JACOBI_TOL)


# ----------------------------------------------------------------------------- fmpy


@pytest.mark.parametrize("name", TOOL_SCENARIOS)
def test_fmpy_simulate_ssp_runs_the_export(jointdf, tmp_path, name):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssp = export(jointdf, name, tmp_path)
    jacobi = harness(jointdf, name, tmp_path, "jacobi")
    gauss_seidel = harness(jointdf, name, tmp_path, "gauss-seidel")
    # fmpy takes the parameters as an argument, with hierarchical names
    ps = ParameterSet(name=PARAMETER_SET)
    for element in read_ssd(str(ssp)).system.elements:
        for binding in element.parameterBindings:
            for values in binding.parameterValues:
                assert values.name == PARAMETER_SET
                for p in values.parameters:
                    q = Parameter(name=f"{element.name}.{p.name}")
                    q.type, q.value = p.type, p.value
                    ps.parameters.append(q)
    result = simulate_ssp(str(ssp), stop_time=float(jacobi["time"][-1]), step_size=1e-3, parameter_set=ps)
    # row k holds the values after the step from t_k: compare with t_{k+1}
    q = np.column_stack([result["robot.q1"], result["robot.q2"]])
    n = min(len(q), len(jacobi) - 1)
    shifted = jacobi[1:n + 1]
    report("fmpy simulate_ssp", name, q[:n], shifted, gauss_seidel[1:n + 1], LAG_TOL)
