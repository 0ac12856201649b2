"""What the Python tests share: where the FMUs and the jointdf binary are.

- `FMU_DIR`: $JOINTDF_FMU_DIR, else where fmu-build writes them: $CARGO_TARGET_DIR/fmu
  (relative to the repository root unless absolute), else <repo>/target/fmu; an empty
  variable counts as unset. `FMU_PATHS`: Robot2R.fmu, VSC.fmu and PID.fmu in it.
- `FMI3_DIR`, `FMI3_PATHS`: the FMI 3.0 FMUs fmu-build writes beside them (FMU_DIR/fmi3),
  and `require_fmi3_fmus()`, the same skip-or-fail for them (tests/test_fmi3_*.py).
- `require_fmus()`, called at the top of a test module that needs the FMUs, before it
  imports what loads them: if one is missing the module is skipped, unless the
  environment variable CI is set (and not 0/false/no): then it is a failure.
- the `jointdf` fixture: target/release/jointdf (built by `cargo test --release`, which
  scripts/test.sh runs first; built here if missing).

- one BLAS thread (OPENBLAS_NUM_THREADS, OMP_NUM_THREADS, unless set): the misuse tests
  fork, and a fork of a process with idle BLAS worker threads is safe, but nothing here
  needs them. Set here, before any test module imports numpy.

Test modules import the helpers with `from conftest import ...` (pytest puts tests/ on
sys.path, and the module imported is the one pytest loaded as conftest). The helpers of
the FMU tests are plain modules beside it: fmus_common.py (the logger, the instance
wrapper, the forked-child runner; test_fmus_*.py) and robot2r_common.py (the model and
the access to Robot2R.fmu; test_robot2r_*.py).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

REPO = Path(__file__).resolve().parents[1]
FMU_NAMES = ("Robot2R", "VSC", "PID")
BUILD_HINT = "build them with `cargo run --release -p fmu-build` (or run scripts/test.sh)"


def target_dir() -> Path:
    """$CARGO_TARGET_DIR (relative to the repository root unless absolute), else target/."""
    if os.environ.get("CARGO_TARGET_DIR"):
        return REPO / os.environ["CARGO_TARGET_DIR"]  # REPO / absolute = absolute
    return REPO / "target"


def fmu_dir() -> Path:
    """$JOINTDF_FMU_DIR, else where fmu-build writes: $CARGO_TARGET_DIR/fmu or target/fmu."""
    if os.environ.get("JOINTDF_FMU_DIR"):
        return Path(os.environ["JOINTDF_FMU_DIR"])
    return target_dir() / "fmu"


FMU_DIR = fmu_dir()
FMU_PATHS = {name: FMU_DIR / f"{name}.fmu" for name in FMU_NAMES}


FMI3_DIR = FMU_DIR / "fmi3"
FMI3_PATHS = {name: FMI3_DIR / f"{name}.fmu" for name in FMU_NAMES}


def under_ci() -> bool:
    """CI is set to something other than empty, 0, false or no."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require_fmus() -> None:
    """Skips the calling test module when an FMU is missing (fails it under CI)."""
    missing = [str(p) for p in FMU_PATHS.values() if not p.is_file()]
    if not missing:
        return
    reason = f"FMU file(s) missing: {', '.join(missing)}; {BUILD_HINT}"
    if under_ci():
        pytest.fail(f"{reason} [CI is set: a missing FMU is a failure]", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def require_fmi3_fmus() -> None:
    """Skips the calling module when an FMI 2.0 or FMI 3.0 FMU is missing (fails it under CI)."""
    require_fmus()
    missing = [str(p) for p in FMI3_PATHS.values() if not p.is_file()]
    if not missing:
        return
    reason = f"FMI 3.0 FMU file(s) missing: {', '.join(missing)}; {BUILD_HINT}"
    if under_ci():
        pytest.fail(f"{reason} [CI is set: a missing FMU is a failure]", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


@pytest.fixture(scope="session")
def jointdf() -> Path:
    """The release binary of the CLI, built if missing."""
    exe = target_dir() / "release" / "jointdf"
    if not exe.is_file():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "jointdf", "--bin", "jointdf"],
            cwd=REPO,
            check=True,
        )
    return exe
