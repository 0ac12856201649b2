"""What runs on the Dask workers: the plugin that unpacks the shipped bundle, and the task
that runs points with the jointdf binary.

This module is pickled by value (cloudpickle.register_pickle_by_value), so the workers
need `distributed`, not jointdf-dask. It imports nothing from the package.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import tempfile
import zlib
from pathlib import Path

from distributed import WorkerPlugin, get_worker

BINARY = "jointdf"
FMU_DIR = "fmu"
SWEEP = "sweep.toml"


class ShipJointdf(WorkerPlugin):
    """Unpacks the jointdf binary, the FMUs and the resolved sweep into
    `<worker local directory>/<name>/` (once per worker: the name is a hash of the
    content, and an unpacked bundle is reused)."""

    idempotent = True

    def __init__(self, name: str, files: dict[str, bytes]):
        self.name = name
        # zlib: the binary compresses about threefold, and it crosses the network to the
        # scheduler and to every worker.
        self.files = {rel: zlib.compress(data, 1) for rel, data in files.items()}

    def setup(self, worker):
        root = Path(worker.local_directory) / self.name
        if (root / ".complete").exists():
            return
        tmp = Path(tempfile.mkdtemp(prefix=f"{self.name}.", dir=worker.local_directory))
        for rel, data in self.files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(zlib.decompress(data))
        os.chmod(tmp / BINARY, 0o755)
        (tmp / ".complete").write_text("")
        try:
            os.rename(tmp, root)
        except OSError:  # another plugin instance got there first
            shutil.rmtree(tmp, ignore_errors=True)


def run_points(
    points: list[int],
    *,
    bundle: str | None = None,
    binary: str | None = None,
    fmu_dir: str | None = None,
    sweep: str | None = None,
    jobs: int = 1,
) -> list[str]:
    """Runs `jointdf sweep SWEEP --point K1,K2,... --json` and returns its JSON lines (one
    journal entry per point). With `bundle`, the binary, FMUs and sweep are the unpacked
    bundle of that name; otherwise the given paths (a shared filesystem)."""
    if bundle is not None:
        root = Path(get_worker().local_directory) / bundle
        binary, fmu_dir, sweep = str(root / BINARY), str(root / FMU_DIR), str(root / SWEEP)
    cmd = [
        binary,
        "sweep",
        sweep,
        "--point",
        ",".join(str(k) for k in points),
        "--json",
        "--jobs",
        str(jobs),
        "--fmu-dir",
        fmu_dir,
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    if r.returncode != 0:
        raise RuntimeError(
            f"on {socket.gethostname()}: `jointdf sweep --point {cmd[4]}` exited with "
            f"{r.returncode}: {r.stderr.strip()}"
        )
    return [line for line in r.stdout.splitlines() if line.strip()]
