"""ecos (ecospy's EcosSimulation, a fixed-step co-simulation master) runs the FMI 3.0
Co-Simulation FMUs: Robot2R with backlash joints under constant torques, and the
closed loop of Robot2R with a VSC on each joint (the torques the controllers' outputs,
the measurements the arm's), each bit for bit the same as with the FMI 2.0 FMUs.

Skipped (failed under CI) when the FMUs are missing, skipped when ecospy's library
cannot load.
"""

from __future__ import annotations

import pytest

from conftest import FMI3_PATHS, FMU_PATHS, require_fmi3_fmus, under_ci

require_fmi3_fmus()

try:
    import ecospy.lib  # noqa: F401  (loads libecosc.so, which needs libtbb.so.12)
except OSError as e:  # pragma: no cover - depends on the machine
    if under_ci():
        raise
    pytest.skip(f"ecospy cannot load its library ({e})", allow_module_level=True)

from ecospy.EcosSimulation import EcosSimulation  # noqa: E402
from ecospy.EcosSimulationStructure import EcosSimulationStructure  # noqa: E402

STEPS = 500


def run(paths, loop):
    ss = EcosSimulationStructure()
    ss.add_model("robot", str(paths["Robot2R"]))
    params = {"robot::model1": 2, "robot::model2": 2}
    if loop:
        for j in ("1", "2"):
            ss.add_model(f"vsc{j}", str(paths["VSC"]))
            ss.make_real_connection(f"robot::q{j}", f"vsc{j}::q")
            ss.make_real_connection(f"robot::dq{j}", f"vsc{j}::dq")
            ss.make_real_connection(f"vsc{j}::tau", f"robot::tau{j}")
            params[f"vsc{j}::q_ref"] = 0.3
    else:
        params.update({"robot::tau1": 3.0, "robot::tau2": -2.0})
    ss.add_parameter_set("init", params)
    sim = EcosSimulation(step_size=1e-3, structure=ss)
    try:
        sim.init(0.0, "init")
        rows = []
        for _ in range(STEPS):
            sim.step(1)
            rows.append(tuple(sim.get_real(f"robot::{v}") for v in ("q1", "q2", "qm1", "qm2"))
                        + (sim.get_integer("robot::impacts1"), sim.get_integer("robot::impacts2")))
        assert abs(sim.get_time() - STEPS * 1e-3) < 1e-9
    finally:
        sim.terminate()
    return rows


@pytest.mark.parametrize("loop", [False, True], ids=["constant torques", "VSC loop"])
def test_ecos_runs_fmi3_as_fmi2(loop):
    fmi2, fmi3 = run(FMU_PATHS, loop), run(FMI3_PATHS, loop)
    assert fmi3 == fmi2
    assert fmi3[-1][4] >= 1, "no impact in the run"
