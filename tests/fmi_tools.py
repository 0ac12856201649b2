"""OMSimulator and the FMU Compliance Checker for the tests: not a test module.

The tools are not on the package registries; `../shared/tools/install.sh` unpacks them
and prints `export OMSIMULATOR=...` and `export FMUCHECK=...` (scripts/test.sh evaluates
it when that folder exists). `tool(VAR)` returns the path of one, or skips the calling
test with a message naming the variable.

OMSimulator writes its results as MATLAB v4 files (`--resultFile=out.mat`, full double
precision; its CSV has 12 significant digits). At an event and at every step it emits
two rows at the same time (left and right limit): `on_grid` takes the last value at each
time of a grid.
"""

from __future__ import annotations

import csv
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.io

INSTALL_HINT = 'eval "$(bash ../shared/tools/install.sh)" (from the repository root)'


def tool(var: str) -> Path:
    """The executable named by the environment variable `var`, or a skip naming it."""
    path = os.environ.get(var, "")
    if not path:
        pytest.skip(f"{var} is not set: {INSTALL_HINT}")
    if not os.access(path, os.X_OK):
        pytest.fail(f"{var}={path} is not an executable file")
    return Path(path)


def run(cmd: list, cwd: Path, timeout: float = 600) -> str:
    """Runs a tool; its exit code must be 0. Returns stdout and stderr together."""
    p = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )
    log = p.stdout + p.stderr
    assert p.returncode == 0, f"{cmd[0]} exited {p.returncode}:\n{log[-4000:]}"
    return log


_BAD = re.compile(r"^\s*(error|warning)\b|fmi2Error|fmi2Warning|fmi2Fatal", re.I)


def bad_lines(log: str) -> list:
    """The lines of an OMSimulator log that report an error or a warning."""
    return [line for line in log.splitlines() if _BAD.search(line)]


def load_mat(path: Path) -> tuple:
    """OMSimulator's result file: (time, {variable name: values}) of its continuous
    signals (dataInfo kind 2; a negative column is a negated alias)."""
    m = scipy.io.loadmat(path)
    chars = np.array(m["name"])
    width = len(chars[0])
    rows = [s.ljust(width, "\0") for s in chars]
    names = ["".join(r[j] for r in rows).rstrip("\0 ").strip() for j in range(width)]
    info, data = m["dataInfo"], m["data_2"]
    signals = {}
    for i, name in enumerate(names):
        if int(info[0, i]) == 2:
            col = int(info[1, i])
            signals[name] = np.sign(col) * data[abs(col) - 1]
    return data[0], signals


def signal(signals: dict, suffix: str) -> str:
    """The one signal name that ends with `suffix` (e.g. `.robot.q1`)."""
    found = [k for k in signals if k.endswith(suffix)]
    assert len(found) == 1, f"{suffix}: {found}"
    return found[0]


def on_grid(t: np.ndarray, values: np.ndarray, grid: np.ndarray, unit: float) -> np.ndarray:
    """The last value emitted at each time of `grid`, a multiple of `unit` (the step); the
    rows of events between grid points are left out."""
    last = {}
    for ti, v in zip(t, values):
        k = round(ti / unit)
        if abs(ti - k * unit) <= 1e-9 * unit:  # not an event between grid points
            last[k] = v
    missing = [g for g in grid if round(g / unit) not in last]
    assert not missing, f"no result at t = {missing[:5]}"
    return np.array([last[round(g / unit)] for g in grid])


def load_csv(path: Path) -> dict:
    """A CSV with a header row (jointdf simulate --csv, fmuCheck -o): column -> values."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = [h.strip().strip('"') for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:] if r])
    return {h: data[:, i] for i, h in enumerate(head)}


__all__ = ["bad_lines", "load_csv", "load_mat", "on_grid", "run", "signal", "tool"]
