"""fmpy driving the robot FMU and two controller FMUs through a jointdf scenario.

usage: python bench/fmpy_master.py SCENARIO.toml [--fmu-dir DIR] [--robot ROBOT.fmu]
       [--traj FILE] [--stop T] [--step H]

The one fmpy master of the benchmarks:
- bench/run.py, variants fmpy and PythonFMU: bench/race.toml (flexible arm, Fig. 5
  FOM-VSCs), with `--robot` the PythonFMU export of bench/robot2r_pyfmu.py for the latter;
- bench/harness.rs (`cargo bench -p jointdf --bench harness`): its rigid-arm scenario,
  written to a temporary file (the same file it runs `jointdf simulate` on).

SCENARIO is a jointdf scenario file (src/harness/scenario.rs), of which this master
reads what the benchmarks use: `stop_time`, `step`, the `[robot]` parameters, and per
joint the `controller` (VSC or PID), its `parameters` and a constant `reference`; the
master must be `gauss_seidel`, and `loop = "resolve"` is refused for a second-order VSC
(it reads the robot's acceleration; plain stepping is what is implemented here). FMUs:
`--fmu-dir` (default: the scenario's `fmu_dir`, $JOINTDF_FMU_DIR, $CARGO_TARGET_DIR/fmu,
target/fmu), `--robot` replaces Robot2R.fmu. Parameters are set by the type the
modelDescription declares.

The master is the jointdf harness's Gauss-Seidel step with plain stepping
(src/harness/master.rs; for the first-order VSC it is bit-identical to `loop =
"resolve"`), call for call: read the robot's q, dq, ddq; set each controller's inputs
(its reference and the measured values) and read its outputs (tau, and sigma for the
VSC); set the torques on the robot; read the robot's recorded outputs (ddq, qm, dqm,
energy, impacts); step the robot and both controllers. Lean Python: value references
resolved once, each .fmu extracted once (as the harness does), fmpy's FMU2Slave
(ctypes), rows kept as tuples; the extracted files are deleted at the end (timed).

Writes rows t_k: q1 q2 dq1 dq2 tau1 tau2 (float64) to --traj, if given, and prints one
JSON line: setup_s (imports, reading the scenario, extracting, instantiating,
initializing), loop_s, total_s (from the start of the script to the end, deletion of
the extracted files included), steps, loop_us_per_step and q_end (q1, q2 at the stop
time, exactly).
"""

import time

t_start = time.perf_counter()

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def fail(msg):
    sys.exit(f"bench/fmpy_master.py: {msg}")


def default_fmu_dir(scenario_path, sc):
    if "fmu_dir" in sc:
        return (scenario_path.parent / sc["fmu_dir"]).resolve()
    if os.environ.get("JOINTDF_FMU_DIR"):
        return Path(os.environ["JOINTDF_FMU_DIR"])
    return REPO / os.environ.get("CARGO_TARGET_DIR", "target") / "fmu"


class Fmus:
    """Each .fmu read and extracted once; instances of it on demand."""

    def __init__(self):
        self.loaded = {}

    def instance(self, path, name, params):
        path = str(path)
        if path not in self.loaded:
            self.loaded[path] = (read_model_description(path), extract(path))
        md, where = self.loaded[path]
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=where,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate()
        variables = {v.name: v for v in md.modelVariables}
        for key, value in params.items():
            v = variables.get(key)
            if v is None:
                fail(f"{name}: {Path(path).name} has no variable {key}")
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                fail(f"{name}.{key}: type {v.type} is not supported")
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return fmu, {n: v.valueReference for n, v in variables.items()}

    def remove(self):
        for _, where in self.loaded.values():
            shutil.rmtree(where, ignore_errors=True)


def joint_spec(sc, j):
    joint = sc.get(f"joint{j}", {})
    controller = joint.get("controller", "VSC")
    params = dict(joint.get("parameters", {}))
    if controller == "VSC":
        params.setdefault("order", 1)
    elif controller != "PID":
        fail(f"joint{j}.controller: VSC or PID, not {controller}")
    ref = joint.get("reference", {"type": "constant", "value": 0.0})
    if ref.get("type") != "constant":
        fail(f"joint{j}.reference: only constant references are implemented here, "
             f"not {ref.get('type')}")
    return controller, params, float(ref.get("value", 0.0))


def main():
    ap = argparse.ArgumentParser(description="fmpy master of a jointdf scenario (benchmarks)")
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--fmu-dir", type=Path)
    ap.add_argument("--robot", type=Path, help="the robot FMU (default FMU_DIR/Robot2R.fmu)")
    ap.add_argument("--traj", type=Path)
    ap.add_argument("--stop", type=float, help="override the scenario's stop_time")
    ap.add_argument("--step", type=float, help="override the scenario's step")
    a = ap.parse_args()
    with open(a.scenario, "rb") as f:
        sc = tomllib.load(f)
    if sc.get("master", "gauss_seidel") != "gauss_seidel":
        fail(f"master = {sc['master']!r}: only gauss_seidel is implemented here")
    stop = a.stop if a.stop is not None else float(sc.get("stop_time", 1.0))
    step = a.step if a.step is not None else float(sc.get("step", 1e-3))
    if float(sc.get("start_time", 0.0)) != 0.0:
        fail("start_time must be 0")
    joints = [joint_spec(sc, j) for j in (1, 2)]
    if sc.get("loop", "resolve") == "resolve" and any(
            c == "VSC" and int(p["order"]) == 2 for c, p, _ in joints):
        fail('loop = "resolve" with a second-order VSC: only plain stepping is implemented')
    fmu_dir = a.fmu_dir or default_fmu_dir(a.scenario, sc)
    fmus = Fmus()

    robot, rv = fmus.instance(a.robot or fmu_dir / "Robot2R.fmu", "robot", sc.get("robot", {}))
    ctrls = []
    for j, (controller, params, ref) in enumerate(joints, start=1):
        c, cv = fmus.instance(fmu_dir / f"{controller}.fmu", f"joint{j}", params)
        vsc = controller == "VSC"
        names = ("q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq") if vsc else \
            ("q_ref", "dq_ref", "q", "dq")
        outs = ("tau", "sigma") if vsc else ("tau",)
        ctrls.append((c, [cv[n] for n in names], [cv[n] for n in outs], vsc, ref))

    measured = [rv[n] for n in ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2")]
    after = [rv[n] for n in ("ddq1", "ddq2", "qm1", "qm2", "dqm1", "dqm2", "energy")]
    taus = [rv["tau1"], rv["tau2"]]
    impacts = [rv["impacts1"], rv["impacts2"]]
    (c1, in1, out1, vsc1, r1), (c2, in2, out2, vsc2, r2) = ctrls
    n = round(stop / step)
    rows = []

    t_setup = time.perf_counter()
    for k in range(n + 1):
        t = k * step
        y = robot.getReal(measured)
        c1.setReal(in1, [r1, 0.0, 0.0, y[0], y[2], y[4]] if vsc1 else [r1, 0.0, y[0], y[2]])
        o1 = c1.getReal(out1)
        c2.setReal(in2, [r2, 0.0, 0.0, y[1], y[3], y[5]] if vsc2 else [r2, 0.0, y[1], y[3]])
        o2 = c2.getReal(out2)
        tau = [o1[0], o2[0]]
        robot.setReal(taus, tau)
        rec = robot.getReal(after)
        imp = robot.getInteger(impacts)
        rows.append((t, *y, *tau, *o1[1:], *o2[1:], *rec, *imp))
        if k < n:
            robot.doStep(t, step)
            c1.doStep(t, step)
            c2.doStep(t, step)
    t_loop = time.perf_counter()
    for f in [robot, c1, c2]:
        f.terminate()
        f.freeInstance()
    if a.traj:
        # rows are (t, q1 q2 dq1 dq2 ddq1 ddq2, tau1 tau2, ...)
        np.array([(r[1], r[2], r[3], r[4], r[7], r[8]) for r in rows]).tofile(a.traj)
    fmus.remove()
    print(json.dumps({
        "setup_s": t_setup - t_start,
        "loop_s": t_loop - t_setup,
        "total_s": time.perf_counter() - t_start,
        "steps": n,
        "loop_us_per_step": (t_loop - t_setup) / max(n, 1) * 1e6,
        "q_end": [rows[-1][1], rows[-1][2]],
    }))


main()
