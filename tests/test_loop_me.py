"""The closed loop as Model Exchange FMUs (tests/me_master.py: Robot2R, VSC and PID all
instantiated as ME, one variable-step integration with the state events) against the
harness's co-simulation of the same loop (`jointdf simulate`) as the communication step
goes to 0: the co-simulation holds each torque over a step, so it differs from the
continuous-time loop by O(h); the distance must shrink with h, like h.
"""

from __future__ import annotations

import csv
import io
import subprocess

import numpy as np
import pytest

from conftest import require_fmus

require_fmus()

from me_master import Joint, MeLoop  # noqa: E402

T_END = 2.0
T_OUT = np.round(np.arange(0.0, T_END + 1e-12, 0.01), 12)

FOM = {"order": 1, "K": 10.0, "tau_max": 10.0, "c": 2.5}
PID = {"Kp": 50.0, "Ki": 10.0, "Kd": 20.0, "tau_max": 10.0}

CASES = {
    "rigid-fom": ({"model1": 0, "model2": 0}, ("VSC", FOM), ("VSC", FOM)),
    "flexible-pid": ({"model1": 0, "model2": 3}, ("PID", PID), ("PID", PID)),
    # eps = 0: impacts the ME integration resolves as the CS one does. Not eps = 0.8 (the
    # tail of an accumulating sequence is below DOP853's resolution of the play, so the
    # ME loop ends it in contact earlier: the distance stalls at 4e-5 rad for h -> 0;
    # docs/fmus.md, "Model Exchange"), nor eps = 1 (the elastic loop is so sensitive that the
    # distance falls irregularly: 3.3e-2, 1.4e-2, 4.5e-4 rad at h = 1e-3, 1e-4, 1e-5).
    "backlash-eps0-fom": (
        {"model1": 2, "model2": 2, "eps1": 0.0, "eps2": 0.0}, ("VSC", FOM), ("VSC", FOM)),
    "friction-fom": ({"model1": 1, "model2": 1}, ("VSC", FOM), ("VSC", FOM)),
}
REFS = (0.2, -0.3)


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)


def scenario(robot: dict, joints, h: float) -> str:
    lines = [
        f"stop_time = {T_END}",
        f"step = {h!r}",
        'master = "gauss_seidel"',
        "",
        "[robot]",
        "decoupled = false",
    ]
    lines += [f"{k} = {toml_value(v)}" for k, v in robot.items()]
    for i, ((ctrl, params), ref) in enumerate(zip(joints, REFS), start=1):
        p = ", ".join(f"{k} = {toml_value(v)}" for k, v in params.items())
        lines += [
            "",
            f"[joint{i}]",
            f'controller = "{ctrl}"',
            f"parameters = {{ {p} }}",
            f'reference = {{ type = "constant", value = {ref!r} }}',
        ]
    return "\n".join(lines) + "\n"


def cosim(jointdf, tmp_path, robot, joints, h):
    """q1, q2 at T_OUT and the final impact counts of `jointdf simulate` at step h."""
    path = tmp_path / f"loop-{h:g}.toml"
    path.write_text(scenario(robot, joints, h))
    out = subprocess.run(
        [str(jointdf), "simulate", str(path), "--csv", "-", "-q"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    t = np.array([float(r["time"]) for r in rows])
    q = np.array([[float(r["q1"]), float(r["q2"])] for r in rows])
    idx = np.searchsorted(t, T_OUT - 0.5 * h)
    assert np.allclose(t[idx], T_OUT, atol=1e-9)
    impacts = (int(rows[-1]["impacts1"]), int(rows[-1]["impacts2"]))
    return q[idx], impacts


def me_run(robot, joints):
    loop = MeLoop(
        robot,
        tuple(Joint(c, p, ref) for (c, p), ref in zip(joints, REFS)),
    )
    try:
        traj = loop.run(T_END, t_out=T_OUT)
        impacts = (loop.robot.get_int("impacts1"), loop.robot.get_int("impacts2"))
    finally:
        loop.free()
    return np.array(traj.q), traj, impacts


@pytest.mark.parametrize("case", sorted(CASES))
def test_me_loop_is_the_limit_of_the_cosimulation(case, jointdf, tmp_path):
    robot, *joints = CASES[case]
    q_me, traj, impacts_me = me_run(robot, joints)
    assert q_me.shape == (len(T_OUT), 2)
    # The loop moves (the references are 0.2 and -0.3 from rest at 0).
    assert np.max(np.abs(q_me[-1] - q_me[0])) > 0.05
    errs = {}
    for h in (1e-3, 1e-4, 1e-5):
        q_cs, impacts_cs = cosim(jointdf, tmp_path, robot, joints, h)
        errs[h] = float(np.max(np.abs(q_cs - q_me)))
    print(case, errs, "ME steps", traj.steps, "events", traj.events, "impacts", impacts_me)
    # O(h): each decade of h takes the co-simulation at least 4x closer to the ME loop,
    # down to 1e-4 rad at h = 10 us.
    assert errs[1e-4] < errs[1e-3] / 4, errs
    assert errs[1e-5] < errs[1e-4] / 4 or errs[1e-5] < 1e-6, errs
    assert errs[1e-5] < 1e-4, errs
    if case.startswith("backlash"):
        assert traj.events > 0 and sum(impacts_me) > 0
