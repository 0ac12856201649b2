"""The FMUs and the exported closed loop in OMSimulator (`$OMSIMULATOR`, see
fmi_tools.py), run as its users run it, against the harness (`jointdf simulate`).

What OMSimulator computes (its source, OMSimulatorLib/SystemWC.cpp and SystemSC.cpp, and
the measurements below):

- **`wc` system, the exported SSP** (`OMSimulator loop.ssp --stopTime=T`; the SSD's
  DefaultExperiment is ignored for an .ssp, its stop time is the flag's, 1 s by default):
  the fixed-step master `oms-ma` steps every component from the inputs of the last
  communication point, then propagates the outputs to the inputs in the connections'
  topological order, solving each algebraic loop (robot `ddq` -> VSC `tau` -> robot) by
  KINSOL with the FMUs' directional derivatives, to its `--tolerance` (1e-4 by
  default). For these loops that is the harness's Gauss-Seidel master with the loop
  resolved. Two differences remain: OMSimulator's time is a running sum (`t + h`, so
  its step `fl(t + h) - t` differs from `h` in the last bits), and its loop is solved to
  the tolerance. With a step that is a power of 2 (exact sums) and `--tolerance=1e-12`
  every scenario equals `jointdf simulate` to 1e-11 rad (measured: 0 without a loop to
  solve, at most 5e-13 with the SOM's). At 1 ms
  and the defaults q agrees to 1e-8 rad (the loop's tolerance, measured 2e-9), except
  with backlash, where the impacts amplify last-bit differences of the step: 1e-4 rad
  over 5 s (measured 1e-5).
- **`sc` system** (Model Exchange, CVODE): the right-hand side sets the FMUs' states
  and reads their derivatives, without propagating the connections; the connections are
  propagated after each return of CVODE at an output point (every maximum step) and at
  events. So the connected inputs (the torques) are held between output points, as the
  harness holds them over a communication step; but CVODE is not re-initialized when
  they change (only at events), so its BDF history spans each jump of the torque. A
  replica of that algorithm (fmpy's CVODE, `oms_like_loop`) gives OMSimulator's loop to
  1e-5 rad; the same replica re-initialized at every output point gives the harness's
  loop to 1e-5 rad. That is the whole distance between OMSimulator's `sc` loop and the
  harness's (1.2e-4 rad on `rigid_fom_vsc` at 1 ms).
"""

from __future__ import annotations

import ctypes
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from conftest import FMU_PATHS, REPO, require_fmus

require_fmus()

from fmi_tools import bad_lines, load_csv, load_mat, on_grid, run, signal, tool  # noqa: E402

SCENARIOS = sorted(p.stem for p in (REPO / "scenarios").glob("*.toml"))
DYADIC_STEP = 2.0**-10  # 0.9765625 ms: t + h is exact


def scenario(name: str) -> dict:
    return tomllib.loads((REPO / "scenarios" / f"{name}.toml").read_text())


def harness(jointdf, tmp_path: Path, name: str, *extra) -> dict:
    """`jointdf simulate` of a scenario (its CSV), with the SSP export among `extra`."""
    out = tmp_path / f"{name}.jdf.csv"
    run(
        [jointdf, "simulate", REPO / "scenarios" / f"{name}.toml", "--fmu-dir",
         FMU_PATHS["Robot2R"].parent, "--csv", out, "-q", *extra],
        tmp_path,
    )
    return load_csv(out)


def q_distance(jdf: dict, mat: Path, step: float) -> float:
    """max |q_OMSimulator - q_harness| over both joints at the harness's output times."""
    t, sig = load_mat(mat)
    return max(
        float(np.max(np.abs(on_grid(t, sig[signal(sig, f".robot.q{j}")], jdf["time"], step)
                            - jdf[f"q{j}"])))
        for j in (1, 2)
    )


def oms_ssp(tmp_path: Path, ssp: Path, stop: float, *flags) -> tuple:
    """`OMSimulator loop.ssp --stopTime=T --resultFile=out.mat [flags]`: the log, the file."""
    mat = tmp_path / f"{ssp.stem}.mat"
    log = run([tool("OMSIMULATOR"), ssp.name, f"--stopTime={stop}",
               f"--resultFile={mat.name}", *flags], tmp_path)
    return log, mat


@pytest.mark.parametrize("name", SCENARIOS)
def test_exported_ssp_runs_in_omsimulator_as_a_user_starts_it(name, jointdf, tmp_path):
    tool("OMSIMULATOR")
    sc = scenario(name)
    ssp = tmp_path / f"{name}.ssp"
    jdf = harness(jointdf, tmp_path, name, "--export-ssp", ssp)
    log, mat = oms_ssp(tmp_path, ssp, sc["stop_time"])
    assert not bad_lines(log), "\n".join(bad_lines(log))
    d = q_distance(jdf, mat, sc["step"])
    tol = 1e-4 if sc["robot"].get("model1") == 2 or sc["robot"].get("model2") == 2 else 1e-8
    print(f"{name}: max |q_oms - q_jointdf| = {d:.3e} rad over {sc['stop_time']} s")
    assert d <= tol


@pytest.mark.parametrize("name", SCENARIOS)
def test_exported_ssp_equals_the_harness_with_exact_times(name, jointdf, tmp_path):
    """The two differences named in the module docstring removed: the same loop."""
    tool("OMSIMULATOR")
    sc = scenario(name)
    ssp = tmp_path / f"{name}.ssp"
    jdf = harness(jointdf, tmp_path, name, "--step", str(DYADIC_STEP), "--export-ssp", ssp)
    log, mat = oms_ssp(tmp_path, ssp, sc["stop_time"], "--tolerance=1e-12")
    assert not bad_lines(log), "\n".join(bad_lines(log))
    d = q_distance(jdf, mat, DYADIC_STEP)
    print(f"{name}: max |q_oms - q_jointdf| = {d:.3e} rad (h = 2^-10 s, tolerance 1e-12)")
    assert d <= 1e-11


# --------------------------------------------------------------- Lua scripts


def lua_model(tmp_path: Path, system: str, parts: dict, connections: list, values: dict,
              stop: float, step: float, tolerance: float, result: str) -> str:
    """An OMSimulator Lua script: one system (`oms_system_sc` or `oms_system_wc`) of the
    FMUs `parts` (instance name -> FMU name), connected, parameterized and run."""
    lines = ['oms_setCommandLineOption("--suppressPath=true")',
             f'oms_setTempDirectory("{tmp_path / "oms-temp"}")',
             'oms_newModel("m")', f'oms_addSystem("m.root", {system})']
    for inst, fmu in parts.items():
        lines.append(f'oms_addSubModel("m.root.{inst}", "{FMU_PATHS[fmu]}")')
    for a, b in connections:
        lines.append(f'oms_addConnection("m.root.{a}", "m.root.{b}")')
    for var, v in values.items():
        if isinstance(v, bool):
            lines.append(f'oms_setBoolean("m.root.{var}", {str(v).lower()})')
        elif isinstance(v, int):
            lines.append(f'oms_setInteger("m.root.{var}", {v})')
        else:
            lines.append(f'oms_setReal("m.root.{var}", {v!r})')
    if system == "oms_system_sc":
        lines.append(f'oms_setVariableStepSize("m.root", 1e-6, 1e-12, {step!r})')
    else:
        lines.append(f'oms_setFixedStepSize("m.root", {step!r})')
    lines += [f'oms_setTolerance("m.root", {tolerance!r})',
              f'oms_setResultFile("m", "{result}")', f'oms_setStopTime("m", {stop!r})',
              'oms_instantiate("m")', 'oms_initialize("m")', 'oms_simulate("m")',
              'oms_terminate("m")', 'oms_delete("m")']
    return "\n".join(lines) + "\n"


def run_lua(tmp_path: Path, name: str, script: str) -> tuple:
    """Runs a Lua script; its log must hold no error or warning. The log, the result."""
    path = tmp_path / f"{name}.lua"
    path.write_text(script)
    log = run([tool("OMSIMULATOR"), path.name], tmp_path)
    assert not bad_lines(log), "\n".join(bad_lines(log))
    return log, load_mat(tmp_path / f"{name}.mat")


def loop_parts(controller: str) -> tuple:
    """The closed loop's instances and connections (as the harness wires them)."""
    parts = {"robot": "Robot2R", "joint1": controller, "joint2": controller}
    conns = []
    for j in (1, 2):
        conns += [(f"robot.q{j}", f"joint{j}.q"), (f"robot.dq{j}", f"joint{j}.dq"),
                  (f"joint{j}.tau", f"robot.tau{j}")]
        if controller == "VSC":
            conns.append((f"robot.ddq{j}", f"joint{j}.ddq"))
    return parts, conns


def loop_values(name: str) -> dict:
    """A scenario's robot and controller parameters and constant references, as the
    values of the Lua model's instances."""
    sc = scenario(name)
    values = {f"robot.{k}": v for k, v in sc.get("robot", {}).items()}
    for j in (1, 2):
        joint = sc[f"joint{j}"]
        values.update({f"joint{j}.{k}": v for k, v in joint.get("parameters", {}).items()})
        values[f"joint{j}.q_ref"] = float(joint["reference"]["value"])
    return values


# ---------------------------------------------- Model Exchange in an sc system


def cs_reference(params: dict, stop: float, step: float) -> dict:
    """Robot2R as Co-Simulation in fmpy, the same start values, outputs every step."""
    import fmpy

    res = fmpy.simulate_fmu(
        str(FMU_PATHS["Robot2R"]), fmi_type="CoSimulation", start_values=params,
        stop_time=stop, output_interval=step,
        output=["q1", "q2", "dq1", "dq2", "energy", "impacts1", "impacts2"],
    )
    return {n: res[n] for n in res.dtype.names}


def robot_alone(tmp_path, name, params, stop, step=1e-3):
    """Robot2R alone as Model Exchange in an sc system (CVODE, tolerance 1e-10), its
    torques the constant start values of `params`."""
    script = lua_model(tmp_path, "oms_system_sc", {"robot": "Robot2R"}, [],
                       {f"robot.{k}": v for k, v in params.items()}, stop, step, 1e-10,
                       f"{name}.mat")
    _, (t, sig) = run_lua(tmp_path, name, script)
    grid = np.round(np.arange(0.0, stop + step / 2, step), 12)
    return grid, {k.rsplit(".", 1)[-1]: on_grid(t, v, grid, step) for k, v in sig.items()
                  if ".robot." in k}


def test_robot2r_me_free_swing_in_omsimulator(tmp_path):
    """Rigid coupled arm, no torque, no gravity: the energy is conserved, and the ME run
    (CVODE) equals the Co-Simulation one (Robot2R's own integrator)."""
    params = {"model1": 0, "model2": 0, "dq1_0": 1.0, "dq2_0": -2.0, "q2_0": 0.5}
    grid, me = robot_alone(tmp_path, "swing", params, 5.0)
    cs = cs_reference(params, 5.0, 1e-3)
    assert np.allclose(cs["time"], grid, atol=1e-9)
    e0 = me["energy"][0]
    print(f"energy drift {np.max(np.abs(me['energy'] - e0)) / e0:.2e}; max |x_me - x_cs| "
          f"{max(np.max(np.abs(me[q] - cs[q])) for q in ('q1', 'q2', 'dq1', 'dq2')):.2e}")
    assert e0 > 1.0
    assert np.max(np.abs(me["energy"] - e0)) <= 1e-7 * e0
    for q in ("q1", "q2", "dq1", "dq2"):
        assert np.max(np.abs(me[q] - cs[q])) <= 1e-6, q


def test_robot2r_me_backlash_in_omsimulator(tmp_path):
    """Backlash on both joints under constant torques: the impact sequences, accumulation
    and contact as ME events in OMSimulator, against Co-Simulation."""
    params = {"model1": 2, "model2": 2, "tau1": 2.0, "tau2": -1.0}
    grid, me = robot_alone(tmp_path, "backlash", params, 2.0)
    cs = cs_reference(params, 2.0, 1e-3)
    print(f"impacts ME {me['impacts1'][-1]:.0f}/{me['impacts2'][-1]:.0f}, CS "
          f"{cs['impacts1'][-1]:.0f}/{cs['impacts2'][-1]:.0f}; max |q_me - q_cs| "
          f"{max(np.max(np.abs(me[q] - cs[q])) for q in ('q1', 'q2')):.2e} rad")
    for j in ("impacts1", "impacts2"):
        assert me[j][-1] > 3, (j, me[j][-1])
        assert me[j][-1] == cs[j][-1], (j, me[j][-1], cs[j][-1])
    for q in ("q1", "q2"):
        assert np.max(np.abs(me[q] - cs[q])) <= 1e-6, q


class _NoInput:
    """fmpy's CVodeSolver calls `input.apply(t)` in its root function: the loop's
    inputs are set by the master here, not from a signal table."""

    def apply(self, t):
        pass


def oms_like_loop(name: str, stop: float, step: float, reinit: bool) -> np.ndarray:
    """The closed loop of ME FMUs as OMSimulator's sc system computes it (module
    docstring), rebuilt on fmpy's CVODE: the FMUs' states integrated together, the
    connections propagated only after each return at an output point (every `step`);
    `reinit`: CVODE re-initialized there, which OMSimulator does not do. Rigid joints
    only (no events). Returns q1, q2 at the output points."""
    from fmpy.sundials import CVodeSolver
    from me_master import MeInstance

    values = loop_values(name)
    robot = MeInstance("Robot2R", {k[6:]: v for k, v in values.items() if k[:6] == "robot."})
    kind = scenario(name)["joint1"]["controller"]
    ctrl = [MeInstance(kind, {k.split(".", 1)[1]: v for k, v in values.items()
                              if k.startswith(f"joint{j}.")}) for j in (1, 2)]
    parts = [p for p in (robot, *ctrl) if p.nx]
    offsets = np.cumsum([0] + [p.nx for p in parts])

    def propagate():
        q1, q2, dq1, dq2, ddq1, ddq2 = robot.get("q1", "q2", "dq1", "dq2", "ddq1", "ddq2")
        taus = []
        for c, q, dq, ddq in zip(ctrl, (q1, q2), (dq1, dq2), (ddq1, ddq2)):
            c.set(q=q, dq=dq, **({"ddq": ddq} if kind == "VSC" else {}))
            taus.append(c.get("tau")[0])
        robot.set(tau1=taus[0], tau2=taus[1])

    def each(fn):
        def cb(ptr, n):
            for p, a in zip(parts, offsets):
                fn(p, ctypes.cast(ctypes.addressof(ptr.contents) + 8 * int(a),
                                  ctypes.POINTER(ctypes.c_double)))
        return cb

    propagate()
    for p in (robot, *ctrl):
        p.event_iteration()
        p.fmu.enterContinuousTimeMode()
    solver = CVodeSolver(
        nx=int(offsets[-1]), nz=0,
        get_x=each(lambda p, b: p.fmu.getContinuousStates(b, p.nx)),
        set_x=each(lambda p, b: p.fmu.setContinuousStates(b, p.nx)),
        get_dx=each(lambda p, b: p.fmu.getDerivatives(b, p.nx)),
        get_z=lambda b, n: None,
        get_nominals=each(lambda p, b: p.fmu.getNominalsOfContinuousStates(b, p.nx)),
        set_time=lambda t: [p.fmu.setTime(t) for p in (robot, *ctrl)],
        input=_NoInput(), startTime=0.0, maxStep=step, relativeTolerance=1e-10,
        maxNumSteps=100000,
    )
    q = [robot.get("q1", "q2")]
    for k in range(1, int(round(stop / step)) + 1):
        _, _, t = solver.step(0.0, k * step)
        for p in (robot, *ctrl):
            p.fmu.setTime(t)
            p.fmu.completedIntegratorStep(True)
        propagate()
        if reinit:
            solver.reset(t)
        q.append(robot.get("q1", "q2"))
    for p in (robot, *ctrl):
        p.free()
    return np.array(q)


@pytest.mark.parametrize("name", ["rigid_fom_vsc", "rigid_pid"])
def test_me_closed_loop_in_omsimulator_sc_system(name, jointdf, tmp_path):
    """Robot2R and two controllers (VSC or PID) as Model Exchange FMUs in one sc system
    (CVODE, OMSimulator's default directional derivatives for the declared loop), and
    the distance to the harness's loop explained (module docstring)."""
    stop, step = 5.0, 1e-3
    parts, conns = loop_parts(scenario(name)["joint1"]["controller"])
    script = lua_model(tmp_path, "oms_system_sc", parts, conns, loop_values(name), stop,
                       step, 1e-10, f"{name}.mat")
    _, (t, sig) = run_lua(tmp_path, name, script)
    jdf = harness(jointdf, tmp_path, name)
    oms = np.stack([on_grid(t, sig[signal(sig, f".robot.q{j}")], jdf["time"], step)
                    for j in (1, 2)], axis=1)
    sampled = np.stack([jdf["q1"], jdf["q2"]], axis=1)
    to_harness = np.max(np.abs(oms - sampled))
    to_replica = np.max(np.abs(oms - oms_like_loop(name, stop, step, reinit=False)))
    replica_reinit = np.max(np.abs(oms_like_loop(name, stop, step, reinit=True) - sampled))
    print(f"{name}: |oms - harness| {to_harness:.2e}, |oms - replica| {to_replica:.2e}, "
          f"|replica re-initialized - harness| {replica_reinit:.2e} rad")
    assert to_replica <= 1e-5 and replica_reinit <= 1e-5
    assert to_harness >= 10 * max(to_replica, replica_reinit)


@pytest.mark.parametrize("name", ["rigid_som_vsc", "friction_som_vsc"])
def test_som_loop_assembled_in_lua_solved_by_omsimulator(name, jointdf, tmp_path):
    """The SOM loop built from the three Co-Simulation FMUs in a Lua script (wc system):
    OMSimulator finds the algebraic loop from the declared direct feedthrough and solves
    it (KINSOL); against the harness's resolved loop, and far from the loop left open."""
    stop = 5.0
    parts, conns = loop_parts("VSC")
    script = lua_model(tmp_path, "oms_system_wc", parts, conns, loop_values(name), stop,
                       DYADIC_STEP, 1e-12, f"{name}.mat")
    log, (t, sig) = run_lua(tmp_path, name, script)
    assert "Alg. loop" in log, log[-2000:]
    step = ["--step", str(DYADIC_STEP)]
    resolved = harness(jointdf, tmp_path, name, *step)
    open_loop = harness(jointdf, tmp_path, name, *step, "--loop", "none")
    d = {}
    for label, jdf in (("resolved", resolved), ("open", open_loop)):
        d[label] = max(float(np.max(np.abs(
            on_grid(t, sig[signal(sig, f".robot.q{j}")], jdf["time"], DYADIC_STEP)
            - jdf[f"q{j}"]))) for j in (1, 2))
    print(f"{name}: |oms - resolved| {d['resolved']:.2e}, |oms - open| {d['open']:.2e} rad")
    assert d["resolved"] <= 1e-11
    assert d["open"] >= 1e-6
