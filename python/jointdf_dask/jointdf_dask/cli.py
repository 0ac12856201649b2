"""`python -m jointdf_dask SWEEP.toml --out DIR [--scheduler tcp://HOST:PORT]`."""

from __future__ import annotations

import argparse
import json
import sys

from . import SweepError, run_sweep


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m jointdf_dask",
        description="Run a jointdf sweep file on a Dask cluster (a LocalCluster when no "
        "scheduler is given) and write the same DIR/sweep.csv as `jointdf sweep`. "
        "Resumable: finished points are kept in DIR/sweep.jsonl.",
    )
    ap.add_argument("sweep", help="the sweep file (TOML; see `jointdf sweep --help`)")
    ap.add_argument("--out", metavar="DIR", help="output directory (default: as jointdf sweep)")
    ap.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a running Dask scheduler")
    ap.add_argument(
        "--workers", type=int, metavar="N", help="LocalCluster worker processes (default: the cores)"
    )
    ap.add_argument(
        "--threads-per-worker", type=int, default=1, metavar="N", help="LocalCluster threads per worker (default 1)"
    )
    ap.add_argument("--binary", metavar="PATH", help="the jointdf binary (default: $JOINTDF_BIN, PATH, target/release)")
    ap.add_argument("--fmu-dir", metavar="DIR", help="Robot2R.fmu, VSC.fmu, PID.fmu (default: as jointdf sweep)")
    ap.add_argument(
        "--ship",
        choices=("upload", "shared"),
        default="upload",
        help="upload: send the binary and FMUs to every worker (default); shared: the "
        "workers see this machine's paths (shared filesystem)",
    )
    ap.add_argument("--batch", type=int, metavar="N", help="points per task (default: automatic)")
    ap.add_argument("--restart", action="store_true", help="discard DIR's journal and start over")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    a = ap.parse_args(argv)
    try:
        summary = run_sweep(
            a.sweep,
            a.out,
            scheduler=a.scheduler,
            workers=a.workers,
            threads_per_worker=a.threads_per_worker,
            binary=a.binary,
            fmu_dir=a.fmu_dir,
            ship=a.ship,
            batch=a.batch,
            restart=a.restart,
        )
    except SweepError as e:
        print(f"jointdf_dask: {e}", file=sys.stderr)
        return e.code
    if a.json:
        print(json.dumps(summary))
    return 0
