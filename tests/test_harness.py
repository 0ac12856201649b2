"""The Rust co-simulation harness (`jointdf simulate`) against independent masters in fmpy.

- For one scenario per plant model (rigid, friction, backlash, flexible; first-order
  VSC, so no algebraic loop), a master written here with fmpy's FMU2Slave steps the same
  FMUs with the same step and the same algorithm (Gauss-Seidel, and Jacobi for one
  case); the trajectories agree with the harness's CSV to 1e-9.
- The closed loop exported by `jointdf simulate --export-ssp` (SSP 1.0) is read by
  fmpy's SSP reader; fmpy's own SSP master runs it; the same system converted by fmpy's
  container-FMU tool runs in fmpy.simulate_fmu and matches the harness to 1e-9 (see
  test_harness_ssp.py for why the container route carries the exact comparison).

The harness binary is the `jointdf` fixture of conftest.py (target/release/jointdf, built
by `cargo test --release`, which scripts/test.sh runs first; built if missing). The FMUs
are looked for as conftest.py says: $JOINTDF_FMU_DIR, $CARGO_TARGET_DIR/fmu or
target/fmu; missing FMUs skip the module, or fail it when CI is set.
"""

from __future__ import annotations

import math
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

from conftest import FMU_DIR, REPO, require_fmus

require_fmus()

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

TOL = 1e-9
SCENARIOS = REPO / "scenarios"


def run_harness(jointdf: Path, scenario: Path, tmp_path: Path, *args: str) -> np.ndarray:
    csv = tmp_path / (scenario.stem + "_".join(a.strip("-") for a in args) + ".csv")
    subprocess.run(
        [str(jointdf), "simulate", str(scenario), "--fmu-dir", str(FMU_DIR), "--csv", str(csv),
         "-q", *args],
        check=True,
        capture_output=True,
        text=True,
    )
    return np.genfromtxt(csv, delimiter=",", names=True)


# --------------------------------------------------------------------- references
def reference(spec: dict | None, t: float) -> tuple[float, float, float]:
    """(q_ref, dq_ref, ddq_ref) at t, as documented in jointdf::harness (scenario.rs)."""
    spec = spec or {"type": "constant", "value": 0.0}
    kind = spec["type"]
    if kind == "constant":
        return float(spec["value"]), 0.0, 0.0
    if kind == "step":
        return (float(spec["final"]) if t >= spec.get("time", 0.0) else float(spec.get("initial", 0.0))), 0.0, 0.0
    if kind == "ramp":
        q0, slope, t0 = spec.get("initial", 0.0), spec["slope"], spec.get("start", 0.0)
        t1 = spec.get("stop", math.inf)
        if t < t0:
            return q0, 0.0, 0.0
        if t < t1:
            return q0 + slope * (t - t0), slope, 0.0
        return q0 + slope * (t1 - t0), 0.0, 0.0
    if kind == "sinusoid":
        a, w = spec["amplitude"], spec["frequency"]
        x = w * t + spec.get("phase", 0.0)
        s, c = math.sin(x), math.cos(x)
        return spec.get("offset", 0.0) + a * s, a * w * c, -a * w * w * s
    raise ValueError(kind)


# ------------------------------------------------------------------- fmpy master
class Slave:
    """One FMU instance in fmpy, with its variables by name."""

    def __init__(self, name: str, instance: str, params: dict):
        path = FMU_DIR / f"{name}.fmu"
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(path))
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance,
        )
        self.fmu.instantiate()
        for key, value in params.items():
            v = self.vars[key]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
        self.fmu.setupExperiment(startTime=self.t0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    t0 = 0.0

    def vr(self, *names: str) -> list[int]:
        return [self.vars[n].valueReference for n in names]


def fmpy_master(scenario: dict, master: str = "gauss_seidel") -> dict[str, np.ndarray]:
    """The harness's master (jointdf::harness docs), loop = none, written with fmpy."""
    t0 = float(scenario.get("start_time", 0.0))
    h = float(scenario["step"])
    n = round((float(scenario["stop_time"]) - t0) / h)
    Slave.t0 = t0
    robot = Slave("Robot2R", "robot", scenario.get("robot", {}))
    joints = [scenario["joint1"], scenario["joint2"]]
    ctrls = [Slave(j["controller"], f"joint{i + 1}", j.get("parameters", {})) for i, j in enumerate(joints)]
    vsc = [j["controller"] == "VSC" for j in joints]
    measured = robot.vr("q1", "q2", "dq1", "dq2", "ddq1", "ddq2")
    after = robot.vr("ddq1", "ddq2", "qm1", "qm2", "dqm1", "dqm2", "energy")
    taus = robot.vr("tau1", "tau2")
    impacts = robot.vr("impacts1", "impacts2")
    c_in = [c.vr("q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq") if v else c.vr("q_ref", "dq_ref", "q", "dq")
            for c, v in zip(ctrls, vsc)]
    c_out = [c.vr("tau", "sigma") if v else c.vr("tau") for c, v in zip(ctrls, vsc)]

    def set_inputs(j, r, y):
        vals = [r[0], r[1], r[2], y[j], y[2 + j], y[4 + j]] if vsc[j] else [r[0], r[1], y[j], y[2 + j]]
        ctrls[j].fmu.setReal(c_in[j], vals)

    out: dict[str, list[float]] = {}

    def put(name, value):
        out.setdefault(name, []).append(float(value))

    y = robot.fmu.getReal(measured)
    for j in range(2):
        set_inputs(j, reference(joints[j].get("reference"), t0), y)
    for k in range(n + 1):
        t = t0 + k * h
        refs = [reference(joints[j].get("reference"), t) for j in range(2)]
        y = robot.fmu.getReal(measured)
        tau = [0.0, 0.0]
        sigma = [math.nan, math.nan]
        if master == "gauss_seidel":
            for j in range(2):
                set_inputs(j, refs[j], y)
                o = ctrls[j].fmu.getReal(c_out[j])
                tau[j] = o[0]
                if vsc[j]:
                    sigma[j] = o[1]
        else:
            for j in range(2):
                tau[j] = ctrls[j].fmu.getReal(c_out[j])[0]
            for j in range(2):
                set_inputs(j, refs[j], y)
                if vsc[j]:
                    sigma[j] = ctrls[j].fmu.getReal(c_out[j])[1]
        robot.fmu.setReal(taus, tau)
        a = robot.fmu.getReal(after)
        imp = robot.fmu.getInteger(impacts)
        put("time", t)
        for j in range(2):
            i = str(j + 1)
            put("q" + i, y[j])
            put("dq" + i, y[2 + j])
            put("ddq" + i, a[j])
            put("tau" + i, tau[j])
            put("qm" + i, a[2 + j])
            put("dqm" + i, a[4 + j])
            put("e" + i, refs[j][0] - y[j])
            put("de" + i, refs[j][1] - y[2 + j])
            put("impacts" + i, imp[j])
            if vsc[j]:
                put("sigma" + i, sigma[j])
        put("energy", a[6])
        if k < n:
            robot.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            for c in ctrls:
                c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    for s in [robot, *ctrls]:
        s.fmu.terminate()
        s.fmu.freeInstance()
    return {k: np.array(v) for k, v in out.items()}


def compare(harness: np.ndarray, reference_run: dict[str, np.ndarray]) -> dict[str, float]:
    assert len(harness) == len(reference_run["time"])
    diffs = {}
    for name, values in reference_run.items():
        diffs[name] = float(np.max(np.abs(harness[name] - values)))
    return diffs


PLANTS = ["rigid", "friction", "backlash", "flexible"]


@pytest.mark.parametrize("plant", PLANTS)
def test_harness_matches_an_fmpy_master_per_plant(jointdf, tmp_path, plant):
    path = SCENARIOS / f"{plant}_fom_vsc.toml"
    scenario = tomllib.loads(path.read_text())
    ours = run_harness(jointdf, path, tmp_path)
    theirs = fmpy_master(scenario)
    diffs = compare(ours, theirs)
    worst = max(diffs, key=diffs.get)
    print(f"{plant}: {len(ours)} points, max difference {diffs[worst]:.3e} ({worst})")
    assert diffs[worst] <= TOL, diffs
    # the run did something: both joints moved towards their references (friction
    # stops them short, within |e| <= Fs / (K c) = 0.2 rad)
    assert 0.0 < ours["q1"][-1] <= 0.2 + 0.05 and -0.3 - 0.05 <= ours["q2"][-1] < 0.0


@pytest.mark.parametrize("name,master", [("rigid_pid", "jacobi"), ("friction_pid", "gauss_seidel"),
                                         ("backlash_fom_vsc", "jacobi")])
def test_harness_matches_fmpy_with_pid_and_jacobi(jointdf, tmp_path, name, master):
    path = SCENARIOS / f"{name}.toml"
    scenario = tomllib.loads(path.read_text())
    ours = run_harness(jointdf, path, tmp_path, "--master", master.replace("_", "-"))
    theirs = fmpy_master(scenario, master)
    diffs = compare(ours, theirs)
    worst = max(diffs, key=diffs.get)
    print(f"{name} ({master}): max difference {diffs[worst]:.3e} ({worst})")
    assert diffs[worst] <= TOL, diffs


def test_harness_matches_fmpy_with_time_varying_references(jointdf, tmp_path):
    text = (SCENARIOS / "rigid_pid.toml").read_text()
    text = text.replace('reference = { type = "constant", value = 0.2 }',
                        'reference = { type = "sinusoid", amplitude = 0.2, frequency = 3.0, phase = 0.1 }')
    text = text.replace('reference = { type = "constant", value = -0.3 }',
                        'reference = { type = "ramp", initial = 0.1, slope = -0.2, start = 0.5, stop = 2.5 }')
    text = text.replace("stop_time = 5.0", "stop_time = 3.0")
    path = tmp_path / "refs.toml"
    path.write_text(text)
    ours = run_harness(jointdf, path, tmp_path)
    theirs = fmpy_master(tomllib.loads(text))
    diffs = compare(ours, theirs)
    assert max(diffs.values()) <= TOL, diffs
    t = ours["time"]
    assert np.allclose(ours["q_ref1"], 0.2 * np.sin(3.0 * t + 0.1), atol=1e-15)
    assert np.allclose(ours["dq_ref1"], 0.6 * np.cos(3.0 * t + 0.1), atol=1e-15)
    assert ours["dq_ref2"][t < 0.5].max() == 0.0 and np.all(ours["dq_ref2"][(t >= 0.5) & (t < 2.5)] == -0.2)
