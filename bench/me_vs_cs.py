"""Robot2R.fmu with backlash at both joints, driven by the same torques for 10 s, in fmpy
twice: as Model Exchange (fmpy's CVode, state events through the FMU's event
indicators) and as Co-Simulation (the FMU's own integrator, 1 ms communication steps).

usage: python bench/me_vs_cs.py [--fmu-dir DIR] [--stop T] [--rtol R] [--repeat N]

Prints one JSON line per interface (best wall time of --repeat runs of
fmpy.simulate_fmu, from the call to its return, extraction included), the number of
state events of the ME run (rows fmpy records at an event: a repeated time), its final
impact counts against the CS run's, and the largest |q2_ME - q2_CS| at the CS
communication points. README "Model Exchange" quotes it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

REPO = Path(__file__).resolve().parents[1]


def fmu_dir(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    if os.environ.get("JOINTDF_FMU_DIR"):
        return Path(os.environ["JOINTDF_FMU_DIR"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return (REPO / target) / "fmu"


def torques(stop: float) -> np.ndarray:
    """A torque that makes both backlash joints rattle: square-ish waves of different
    periods (sampled every 1 ms; fmpy interpolates linearly in ME and samples in CS)."""
    t = np.arange(0.0, stop + 1e-9, 1e-3)
    sig = np.zeros(len(t), dtype=[("time", np.float64), ("tau1", np.float64), ("tau2", np.float64)])
    sig["time"] = t
    sig["tau1"] = 6.0 * np.tanh(5.0 * np.sin(2.0 * t))
    sig["tau2"] = 3.0 * np.tanh(5.0 * np.sin(3.0 * t + 1.0))
    return sig


def run(path: Path, fmi_type: str, stop: float, rtol: float, repeat: int):
    sig = torques(stop)
    params = {"model1": 2, "model2": 2, "decoupled": False}
    best, res = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate_fmu(
            str(path),
            fmi_type=fmi_type,
            stop_time=stop,
            start_values=params,
            input=sig,
            output=["q1", "q2", "impacts1", "impacts2"],
            output_interval=1e-3,
            relative_tolerance=rtol,
            solver="CVode",
            validate=False,
        )
        best = min(best, time.perf_counter() - t0)
    return best, res


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu-dir")
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    path = fmu_dir(a.fmu_dir) / "Robot2R.fmu"
    if not path.is_file():
        print(f"{path} is missing: cargo run --release -p fmu-build", file=sys.stderr)
        return 2
    cs_s, cs = run(path, "CoSimulation", a.stop, a.rtol, a.repeat)
    me_s, me = run(path, "ModelExchange", a.stop, a.rtol, a.repeat)
    t = me["time"]
    events = int(np.sum(np.diff(t) == 0.0))
    # ME rows at the CS communication points (the last row of a repeated time).
    keep = np.append(np.diff(t) != 0.0, True)
    q2_me = np.interp(cs["time"], t[keep], me["q2"][keep])
    print(json.dumps({
        "interface": "CoSimulation", "wall_s": round(cs_s, 4), "rows": len(cs),
        "impacts": [int(cs["impacts1"][-1]), int(cs["impacts2"][-1])],
    }))
    print(json.dumps({
        "interface": "ModelExchange", "solver": "CVode", "rtol": a.rtol,
        "wall_s": round(me_s, 4), "rows": len(me), "state_events": events,
        "impacts": [int(me["impacts1"][-1]), int(me["impacts2"][-1])],
        "max_abs_q2_minus_cs": float(np.max(np.abs(q2_me - cs["q2"]))),
        "wall_ratio_me_over_cs": round(me_s / cs_s, 2),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
