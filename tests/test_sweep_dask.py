"""The Dask route of `jointdf sweep` (python/jointdf_dask) against the local command.

A 2 x 3 sweep (decoupled flexible joint 2 under the SOM-VSC, 2 s runs) is run
- locally: `jointdf sweep SWEEP --out A --jobs 2`;
- through a Dask LocalCluster of two worker processes started here, by address
  (`python -m jointdf_dask SWEEP --out B --scheduler tcp://...`, binary and FMUs
  uploaded to the workers), and in-process with `ship="shared"` (paths used in place);
- with no address (`python -m jointdf_dask` starts its own LocalCluster);
and every table (sweep.csv) and heat map is identical, byte for byte. A Dask run resumes
from a journal that already holds some points and computes only the others, and the task
code travels by value (workers need `distributed`, not jointdf_dask).

The binary is the `jointdf` fixture of conftest.py (target/release/jointdf, built by
`cargo test --release`, which scripts/test.sh runs first; built if missing); the FMUs
and the missing-FMU skip (a failure under CI) are conftest.py's too.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import FMU_DIR, REPO, require_fmus

require_fmus()

import cloudpickle  # noqa: E402
from distributed import Client, LocalCluster  # noqa: E402

import jointdf_dask  # noqa: E402
from jointdf_dask import _remote  # noqa: E402

SWEEP = f"""
description = "Dask test: flexible joint 2, SOM-VSC"
scenario = "{REPO / 'scenarios' / 'flexible_som_vsc.toml'}"
joint = 2
[set]
stop_time = 2.0
"robot.decoupled" = true
"robot.q2_0" = 0.05
"joint2.reference" = {{ type = "constant", value = 0.0 }}
[[axis]]
key = "joint2.parameters.K"
values = [1.0, 100.0]
[[axis]]
key = "joint2.parameters.omega_n"
log = {{ from = 2.0, to = 200.0, count = 3 }}
"""
POINTS = 6
OUTPUTS = ("sweep.csv", "heatmap.svg", "heatmap-df.svg")


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    f = tmp_path_factory.mktemp("sweep") / "dask.toml"
    f.write_text(SWEEP)
    return f


@pytest.fixture(scope="module")
def local(jointdf, sweep_file, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local")
    r = subprocess.run(
        [jointdf, "sweep", sweep_file, "--out", out, "--jobs", "2", "--fmu-dir", FMU_DIR, "--json"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["computed"] == POINTS
    return out


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


def _same_outputs(a: Path, b: Path) -> None:
    for name in OUTPUTS:
        assert (a / name).read_bytes() == (b / name).read_bytes(), f"{name} differs"


def _env(jointdf: Path) -> dict:
    return {**os.environ, "JOINTDF_BIN": str(jointdf)}


def test_the_local_table_has_one_row_per_point(local):
    rows = (local / "sweep.csv").read_text().splitlines()
    assert len(rows) == POINTS + 1
    assert rows[0].startswith("point,joint2.parameters.K,joint2.parameters.omega_n,class,")
    assert [r.split(",")[0] for r in rows[1:]] == [str(k) for k in range(POINTS)]


def test_dask_by_address_uploads_and_writes_the_same_table(jointdf, sweep_file, local, cluster, tmp_path):
    out = tmp_path / "dask"
    r = subprocess.run(
        [sys.executable, "-m", "jointdf_dask", sweep_file, "--out", out, "--scheduler",
         cluster.scheduler_address, "--fmu-dir", FMU_DIR, "--json"],
        capture_output=True,
        text=True,
        env=_env(jointdf),
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["dask"]["points"] == POINTS and s["dask"]["workers"] == 2, s
    assert s["dask"]["ship"] == "upload"
    assert s["computed"] == 0, "the final local pass computed points itself"
    _same_outputs(local, out)
    # Both workers unpacked the bundle (binary, FMUs, resolved sweep) into their own
    # local directories.
    def bundles(dask_worker):
        root = Path(dask_worker.local_directory)
        return sorted(
            str(p.relative_to(root)) for p in root.glob("jointdf-*/**/*") if p.is_file()
        )

    with Client(cluster) as client:
        found = client.run(bundles)
    assert len(found) == 2
    for files in found.values():
        names = {f.split("/", 1)[1] for f in files}
        assert {".complete", "jointdf", "sweep.toml", "fmu/Robot2R.fmu", "fmu/VSC.fmu"} <= names, files


def test_dask_shared_paths_and_resume(jointdf, sweep_file, local, cluster, tmp_path):
    out = tmp_path / "shared"
    out.mkdir()
    # Three points already done (from the local journal): only the other three run.
    lines = (local / "sweep.jsonl").read_text().splitlines()
    kept = [ln for ln in lines if json.loads(ln)["point"] in (0, 2, 4)]
    (out / "sweep.jsonl").write_text("\n".join(kept) + "\n")
    with Client(cluster) as client:
        s = jointdf_dask.run_sweep(
            sweep_file, out, client=client, binary=jointdf, fmu_dir=FMU_DIR, ship="shared", log=None
        )
    assert s["dask"]["points"] == 3 and s["computed"] == 0, s
    entries = [json.loads(ln) for ln in (out / "sweep.jsonl").read_text().splitlines()]
    assert sorted(e["point"] for e in entries) == list(range(POINTS)), "a point twice or missing"
    _same_outputs(local, out)


def test_dask_without_an_address_starts_a_local_cluster(jointdf, sweep_file, local, tmp_path):
    out = tmp_path / "auto"
    r = subprocess.run(
        [sys.executable, "-m", "jointdf_dask", sweep_file, "--out", out, "--workers", "2",
         "--fmu-dir", FMU_DIR, "--batch", "3"],
        capture_output=True,
        text=True,
        env=_env(jointdf),
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "2 tasks on 2 workers" in r.stderr, r.stderr
    _same_outputs(local, out)


def test_a_failing_task_stops_the_run_and_keeps_what_finished(jointdf, sweep_file, cluster, tmp_path):
    # A binary whose single-point runs fail for point 4 (on the workers).
    wrapper = tmp_path / "jointdf"
    wrapper.write_text(
        "#!/bin/sh\n"
        'case " $* " in *" --point 4 "*) echo "point 4 broke" >&2; exit 1;; esac\n'
        f'exec "{jointdf}" "$@"\n'
    )
    wrapper.chmod(0o755)
    out = tmp_path / "failing"
    with Client(cluster) as client, pytest.raises(jointdf_dask.SweepError, match="point 4 broke"):
        jointdf_dask.run_sweep(
            sweep_file, out, client=client, binary=wrapper, fmu_dir=FMU_DIR, ship="shared",
            batch=1, log=None,
        )
    done = [json.loads(ln)["point"] for ln in (out / "sweep.jsonl").read_text().splitlines()]
    assert 4 not in done and len(done) == len(set(done))
    assert not (out / "sweep.csv").exists()


def test_errors_are_one_line_with_the_binarys_message(jointdf, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SWEEP.replace("parameters.omega_n", "parameters.omegaa"))
    r = subprocess.run(
        [sys.executable, "-m", "jointdf_dask", bad, "--out", tmp_path / "o"],
        capture_output=True,
        text=True,
        env=_env(jointdf),
        timeout=60,
    )
    assert r.returncode == 2
    assert "VSC: omegaa = 2: no such parameter" in r.stderr and "omega_n" in r.stderr, r.stderr


def test_task_code_travels_by_value():
    cloudpickle.register_pickle_by_value(_remote)
    blob = cloudpickle.dumps((_remote.run_points, _remote.ShipJointdf("x", {"jointdf": b"\0"})))
    # Unpickled where jointdf_dask cannot be imported, as on a bare Dask worker.
    code = (
        "import sys, pickle; sys.modules['jointdf_dask'] = None; "
        "f, p = pickle.loads(sys.stdin.buffer.read()); print(f.__name__, p.name)"
    )
    r = subprocess.run([sys.executable, "-c", code], input=blob, capture_output=True)
    assert r.returncode == 0, r.stderr.decode()
    assert r.stdout.decode().split() == ["run_points", "x"]
    assert pickle.loads(blob)[1].files  # compressed content kept
