"""jointdf sweeps on a Dask cluster: the same points, the same table as `jointdf sweep`.

The jointdf binary does all the jointdf work; this package only distributes it:

1. `jointdf sweep SWEEP --out DIR --plan --json` gives the sweep's hash, its points, the
   groups of points that share a DF prediction, the points already in DIR's journal, and
   the resolved, self-contained sweep file;
2. the binary, the FMUs and the resolved sweep are shipped to the workers (`ship =
   "upload"`: a WorkerPlugin unpacks them into each worker's local directory) or used in
   place (`ship = "shared"`: the workers see the client's filesystem);
3. every missing point runs on a worker as `jointdf sweep SWEEP --point K,... --json`
   (points of one prediction group batched together); each result line is appended to
   `DIR/sweep.jsonl` as soon as its task finishes, exactly as the binary writes it;
4. `jointdf sweep SWEEP --out DIR` then finds every point in the journal, computes
   nothing, and writes `DIR/sweep.csv` and the heat maps: the same bytes as a local run.

With no scheduler address, a LocalCluster is started (one worker process per core, one
thread each).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Iterator

__version__ = "0.1.0"
__all__ = ["SweepError", "find_binary", "plan", "run_sweep"]

FMUS = ("Robot2R", "VSC", "PID")


class SweepError(Exception):
    """A failed sweep; `code` is the exit status (1 a failed run, 2 a usage error)."""

    def __init__(self, message: str, code: int = 1):
        super().__init__(message)
        self.code = code


def find_binary(binary: str | os.PathLike | None = None) -> Path:
    """The jointdf binary: `binary`, else $JOINTDF_BIN, else `jointdf` on PATH, else
    target/release/jointdf of the repository around the current directory or this
    package."""
    if binary is not None:
        p = Path(binary)
        if not p.is_file():
            raise SweepError(f"jointdf binary not found: {p}", 2)
        return p.resolve()
    if os.environ.get("JOINTDF_BIN"):
        return find_binary(os.environ["JOINTDF_BIN"])
    on_path = shutil.which("jointdf")
    if on_path:
        return Path(on_path).resolve()
    target = os.environ.get("CARGO_TARGET_DIR")
    for start in (Path.cwd(), Path(__file__).resolve().parent):
        for d in (start, *start.parents):
            for t in ([Path(target)] if target else []) + [d / "target"]:
                cand = (t if t.is_absolute() else d / t) / "release" / "jointdf"
                if cand.is_file():
                    return cand.resolve()
    raise SweepError(
        "jointdf binary not found: build it with `cargo build --release -p jointdf`, or "
        "pass --binary PATH (or set JOINTDF_BIN)",
        2,
    )


def _jointdf(binary: Path, args: list) -> str:
    r = subprocess.run(
        [str(binary), *map(str, args)], capture_output=True, text=True, stdin=subprocess.DEVNULL
    )
    if r.returncode != 0:
        raise SweepError(r.stderr.strip() or f"jointdf exited with {r.returncode}", 2 if r.returncode == 2 else 1)
    return r.stdout


def plan(
    sweep: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    binary: str | os.PathLike | None = None,
    fmu_dir: str | os.PathLike | None = None,
    restart: bool = False,
) -> dict:
    """`jointdf sweep SWEEP --plan --json` (with `restart`, DIR's journal is discarded
    first)."""
    args: list = ["sweep", sweep, "--plan", "--json"]
    if out is not None:
        args += ["--out", out]
    if fmu_dir is not None:
        args += ["--fmu-dir", fmu_dir]
    if restart:
        args.append("--restart")
    return json.loads(_jointdf(find_binary(binary), args))


@contextlib.contextmanager
def _connect(scheduler, client, workers, threads_per_worker) -> Iterator:
    from distributed import Client, LocalCluster

    if client is not None:
        yield client
    elif scheduler is not None:
        with Client(scheduler, timeout="30s") as c:
            yield c
    else:
        n = workers or os.cpu_count() or 1
        with LocalCluster(
            n_workers=n,
            threads_per_worker=threads_per_worker,
            processes=True,
            dashboard_address=None,
        ) as cluster, Client(cluster) as c:
            yield c


def _bundle(binary: Path, fmu_dir: Path, resolved: str) -> tuple[str, dict[str, bytes]]:
    files = {"jointdf": binary.read_bytes(), "sweep.toml": resolved.encode()}
    for name in FMUS:
        f = fmu_dir / f"{name}.fmu"
        if f.is_file():
            files[f"fmu/{name}.fmu"] = f.read_bytes()
    h = hashlib.sha256()
    for rel in sorted(files):
        h.update(rel.encode() + b"\0" + hashlib.sha256(files[rel]).digest())
    return f"jointdf-{h.hexdigest()[:16]}", files


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_sweep(
    sweep: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    scheduler: str | None = None,
    client=None,
    workers: int | None = None,
    threads_per_worker: int = 1,
    binary: str | os.PathLike | None = None,
    fmu_dir: str | os.PathLike | None = None,
    ship: str = "upload",
    batch: int | None = None,
    restart: bool = False,
    log: Callable[[str], None] | None = _stderr,
) -> dict:
    """Runs the sweep file `sweep` on Dask and writes `out/sweep.csv` (default DIR as for
    `jointdf sweep`). `scheduler`: a `tcp://HOST:PORT` address; `client`: an existing
    `distributed.Client`; neither: a LocalCluster of `workers` processes (default: the
    cores) with `threads_per_worker` threads. `ship`: "upload" or "shared" (module
    docs). `batch`: points per task (default: a few tasks per worker thread, at most 64
    points each). Returns the summary of the final `jointdf sweep` (`points`,
    `from_journal`, `computed` (0: every point came from the workers), `csv`, ...) with
    `dask`: tasks, points run on the workers, `setup_seconds` (cluster start or connection,
    shipping), `seconds` (first submission to last result)."""
    if ship not in ("upload", "shared"):
        raise SweepError(f"ship = {ship!r}: 'upload' or 'shared'", 2)
    log = log or (lambda _m: None)
    binary = find_binary(binary)
    sweep = Path(sweep).resolve()
    p = plan(sweep, out, binary=binary, fmu_dir=fmu_dir, restart=restart)
    out_dir, journal, fmus = Path(p["out"]), Path(p["journal"]), Path(p["fmu_dir"])
    done = set(p["done"])
    missing_groups = [[k for k in g if k not in done] for g in p["groups"]]
    missing_groups = [g for g in missing_groups if g]
    n_missing = sum(map(len, missing_groups))
    stats = {"tasks": 0, "points": 0, "seconds": 0.0, "setup_seconds": 0.0, "ship": ship, "workers": 0}
    t0 = time.monotonic()
    if n_missing:
        out_dir.mkdir(parents=True, exist_ok=True)
        if not (fmus / "Robot2R.fmu").is_file():
            raise SweepError(
                f"FMU not found: {fmus / 'Robot2R.fmu'} (build the FMUs with: cargo run "
                "--release -p fmu-build)"
            )
        import cloudpickle
        from distributed import as_completed

        from . import _remote

        # The task code travels by value: the workers need distributed, not this package.
        cloudpickle.register_pickle_by_value(_remote)
        with _connect(scheduler, client, workers, threads_per_worker) as c:
            threads = sum(c.nthreads().values()) or 1
            stats["workers"] = len(c.nthreads())
            size = batch or max(1, min(64, n_missing // (4 * threads)))
            # Points of one prediction group stay together (one prediction per task).
            flat = [k for g in sorted(missing_groups) for k in g]
            batches = [flat[i : i + size] for i in range(0, len(flat), size)]
            if ship == "upload":
                name, files = _bundle(binary, fmus, p["resolved"])
                c.register_plugin(_remote.ShipJointdf(name, files), name=name)
                kw = {"bundle": name}
            else:
                kw = {"binary": str(binary), "fmu_dir": str(fmus), "sweep": str(sweep)}
            log(
                f"jointdf_dask: {n_missing} of {p['points']} points in {len(batches)} tasks on "
                f"{stats['workers']} workers ({threads} threads), shipping: {ship}"
            )
            t_submit = time.monotonic()
            stats["setup_seconds"] = t_submit - t0
            futures = [
                c.submit(_remote.run_points, b, pure=False, **kw)
                for b in batches
            ]
            stats["tasks"] = len(futures)
            finished = 0
            with open(journal, "a", encoding="utf-8") as j:
                for fut, lines in as_completed(futures, with_results=True, raise_errors=False):
                    if fut.status == "error" or isinstance(lines, BaseException):
                        for f in futures:
                            f.cancel()
                        raise SweepError(f"a task failed: {lines}")
                    for line in lines:
                        e = json.loads(line)
                        if e.get("sweep") != p["sweep"]:
                            raise SweepError(
                                f"a worker computed another sweep (hash {e.get('sweep')}, "
                                f"expected {p['sweep']}): a different jointdf binary?"
                            )
                        if e["point"] in done:
                            continue
                        done.add(e["point"])
                        j.write(line + "\n")
                        j.flush()
                        finished += 1
                    if sys.stderr.isatty():
                        print(f"\r{finished}/{n_missing} points", end="", file=sys.stderr, flush=True)
            if sys.stderr.isatty():
                print(file=sys.stderr)
            stats["points"] = finished
            stats["seconds"] = time.monotonic() - t_submit
    args: list = ["sweep", sweep, "--out", out_dir, "--json"]
    if fmu_dir is not None:
        args += ["--fmu-dir", fmu_dir]
    summary = json.loads(_jointdf(binary, args).strip().splitlines()[-1])
    summary["dask"] = stats
    log(
        f"jointdf_dask: {summary['points']} points ({summary['from_journal'] - stats['points']} "
        f"already done, {stats['points']} on Dask in {stats['seconds']:.1f} s after "
        f"{stats['setup_seconds']:.1f} s of set-up, "
        f"{summary['computed']} locally); wrote {summary['csv']}"
    )
    return summary
