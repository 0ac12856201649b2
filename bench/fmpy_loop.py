"""Variants (b) and (d) of bench/run.py: fmpy driving a robot FMU and two VSC FMUs.

usage: python bench/fmpy_loop.py --robot ROBOT.fmu --vsc VSC.fmu --traj FILE
       [--stop 10] [--step 1e-3] [--q0 0.2,-0.3]

(b) --robot target/fmu/Robot2R.fmu (the Rust FMU); (d) --robot the PythonFMU export of
bench/robot2r_pyfmu.py. The master is the jointdf harness's Gauss-Seidel step with plain
stepping (src/harness/master.rs; for the first-order VSC it is bit-identical to
`loop = "resolve"`), call for call: read the robot's q, dq, ddq; set each controller's
inputs (references 0 and the measured values) and read its tau and sigma; set the torques
on the robot; read the robot's recorded outputs (ddq, qm, dqm, energy, impacts); step the
robot and both controllers. Lean Python: value references resolved once, fmpy's
FMU2Slave (ctypes), rows kept as tuples. Writes rows t_k: q1 q2 dq1 dq2 tau1 tau2 (float64)
to --traj and prints one JSON line of timings.
"""

import time

t_start = time.perf_counter()

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402

import numpy as np  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402


def slave(path, instance, unzipped):
    md = read_model_description(path)
    where = extract(path)
    unzipped.append(where)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=where,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance)
    fmu.instantiate()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", required=True)
    ap.add_argument("--vsc", required=True)
    ap.add_argument("--traj", required=True)
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--q0", default="0.2,-0.3")
    a = ap.parse_args()
    q0 = [float(v) for v in a.q0.split(",")]
    unzipped = []

    robot, rv = slave(a.robot, "robot", unzipped)
    robot.setInteger([rv["model1"], rv["model2"]], [3, 3])  # flexible joints
    robot.setReal([rv["q1_0"], rv["q2_0"]], q0)
    robot.setupExperiment(startTime=0.0)
    robot.enterInitializationMode()
    robot.exitInitializationMode()
    ctrls = []
    for j in range(2):
        c, cv = slave(a.vsc, f"joint{j + 1}", unzipped)
        c.setInteger([cv["order"]], [1])
        c.setReal([cv["K"], cv["tau_max"], cv["c"]], [10.0, 10.0, 2.5])  # Fig. 5
        c.setupExperiment(startTime=0.0)
        c.enterInitializationMode()
        c.exitInitializationMode()
        ctrls.append(c)

    measured = [rv[n] for n in ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2")]
    after = [rv[n] for n in ("ddq1", "ddq2", "qm1", "qm2", "dqm1", "dqm2", "energy")]
    taus = [rv["tau1"], rv["tau2"]]
    impacts = [rv["impacts1"], rv["impacts2"]]
    inputs = [cv[n] for n in ("q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq")]
    outputs = [cv["tau"], cv["sigma"]]
    step = a.step
    n = round(a.stop / step)
    rows = []
    c1, c2 = ctrls

    t_setup = time.perf_counter()
    for k in range(n + 1):
        t = k * step
        y = robot.getReal(measured)
        c1.setReal(inputs, [0.0, 0.0, 0.0, y[0], y[2], y[4]])
        o1 = c1.getReal(outputs)
        c2.setReal(inputs, [0.0, 0.0, 0.0, y[1], y[3], y[5]])
        o2 = c2.getReal(outputs)
        tau = [o1[0], o2[0]]
        robot.setReal(taus, tau)
        rec = robot.getReal(after)
        imp = robot.getInteger(impacts)
        rows.append((t, *y, *tau, o1[1], o2[1], *rec, *imp))
        if k < n:
            robot.doStep(t, step)
            c1.doStep(t, step)
            c2.doStep(t, step)
    t_loop = time.perf_counter()
    for f in [robot, *ctrls]:
        f.terminate()
        f.freeInstance()
    traj = np.array([(r[1], r[2], r[3], r[4], r[7], r[8]) for r in rows])
    traj.tofile(a.traj)
    for where in unzipped:
        shutil.rmtree(where, ignore_errors=True)
    print(json.dumps({
        "setup_s": t_setup - t_start,
        "loop_s": t_loop - t_setup,
        "total_s": time.perf_counter() - t_start,
        "steps": n,
    }))


main()
