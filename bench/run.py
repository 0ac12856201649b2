"""The closed-loop benchmark (the race), run by bench/run.sh (which builds everything first).

One process tree: this script starts every variant as a child process, R times each,
the repetitions interleaved (round robin, so that the load of a shared machine falls on
all variants alike), and measures each child's wall time from spawn to exit and its peak
resident memory (ru_maxrss of os.wait4). Each child reports its own phases as a JSON
line (`setup_s`: imports, unzipping, instantiation; `loop_s`: the 10 000 communication
steps) and writes its trajectory (q1 q2 dq1 dq2 tau1 tau2 at every communication point),
which is checked against jointdf's before any time is reported.

The closed loop (every variant the same): coupled 2R arm, flexible joints on both (Table
IV), first-order VSC on each joint at the Fig. 5 gains, references 0, initial
displacement q1_0 = 0.2, q2_0 = -0.3 rad, 10 s at 1 ms, Gauss-Seidel with a zero-order
hold on the torque:

  jointdf       the harness (Rust) through the FMUs       bench/race.rs --variant harness
  fmpy          fmpy driving the same three FMUs          bench/fmpy_master.py
                                                          bench/race.toml
  scipy         pure Python: numpy + solve_ivp (RK45)     bench/scipy_loop.py
  PythonFMU     the plant as a PythonFMU export, run by   bench/robot2r_pyfmu.py +
                fmpy with the Rust VSC FMUs               bench/fmpy_master.py --robot
and, for reference (not in the race): jointdf with loop = "resolve", and the physics
crate without FMI (bench/race.rs --variant physics), the floor of the FMU path.

Then the DF map (bench/df_map.rs, the DF-map bench against scipy, run as it is) and the
whole study (`jointdf study --quick` and `jointdf study`).

usage: python bench/run.py --race BIN --jointdf BIN --df-map BIN --fmu-dir DIR
       [--repeat R] [--quick] [--skip-df] [--skip-study] [--out DIR]
Writes DIR/results.json and DIR/results.md (the tables of docs/performance.md).
"""

import argparse
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
PY = sys.executable

# Agreement of the trajectories (q1, q2; rad). The loop ends in the FOM-VSC's limit cycle
# on the flexible arm (the torque switches between the saturation levels every step),
# which amplifies any difference of the integrators: over the first 5 s the variants
# agree to ~1e-8 rad, at 10 s to ~1e-5 rad, the size of each integrator's own error at
# rtol 1e-8 (measured against jointdf at rtol 1e-12, printed). FMU variants that run the
# same compiled code through another master must agree bit for bit.
TOL_Q = 1e-4
TOL_Q_HALF = 1e-6


def spawn(cmd, env=None):
    """Runs cmd and waits with os.wait4: (wall_s, maxrss_kB, stdout, stderr, rc)."""
    with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        return wall, ru.ru_maxrss, fo.read(), fe.read(), p.returncode


def last_json(text):
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise ValueError("no JSON line in the output")


def med(xs):
    return statistics.median(xs)


def fmt_s(xs):
    m = med(xs)
    if m < 1:
        return f"{m * 1e3:.1f} ms [{min(xs) * 1e3:.1f}-{max(xs) * 1e3:.1f}]"
    return f"{m:.2f} s [{min(xs):.2f}-{max(xs):.2f}]"


class Variant:
    def __init__(self, key, label, cmd, race=True):
        self.key, self.label, self.cmd, self.race = key, label, cmd, race
        self.wall, self.rss, self.loop, self.setup, self.reports = [], [], [], [], []
        self.traj = None
        self.error = None
        self.same_every_run = True


def build_pythonfmu(out_dir):
    """pythonfmu build of bench/robot2r_pyfmu.py; returns (path, None) or (None, why)."""
    try:
        import pythonfmu  # noqa: F401
    except ImportError as e:
        return None, f"pythonfmu is not installed in {PY} ({e}); tests/requirements.txt pins it"
    d = out_dir / "pythonfmu"
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    cmd = [PY, "-m", "pythonfmu", "build", "-f", str(HERE / "robot2r_pyfmu.py"),
           str(HERE / "plant.py"), "-d", str(d)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    fmu = d / "Robot2RPy.fmu"
    if r.returncode != 0 or not fmu.is_file():
        why = (r.stderr.strip().splitlines() or ["no message"])[-1]
        return None, f"pythonfmu build failed: {why}"
    return fmu, None


def closed_loop(a, out_dir):
    tdir = out_dir / "traj"
    tdir.mkdir(parents=True, exist_ok=True)
    fmu = Path(a.fmu_dir)
    pyfmu, pyfmu_why = build_pythonfmu(out_dir)
    race = [a.race, "--fmu-dir", str(fmu)]
    fmpy_master = [PY, str(HERE / "fmpy_master.py"), str(HERE / "race.toml"), "--fmu-dir",
                   str(fmu)]
    variants = [
        Variant("jointdf", "jointdf harness (Rust, FMUs)", race + ["--variant", "harness"]),
        Variant("fmpy", "fmpy + the same FMUs", fmpy_master),
        Variant("scipy", "Python + scipy solve_ivp RK45", [PY, str(HERE / "scipy_loop.py")]),
    ]
    if pyfmu:
        variants.append(Variant("pythonfmu", "PythonFMU plant + Rust VSC FMUs, fmpy",
                                fmpy_master + ["--robot", str(pyfmu)]))
    variants += [
        Variant("resolve", "jointdf, loop = resolve", race + ["--variant", "harness", "--loop",
                "resolve"], race=False),
        Variant("physics", "physics crate, no FMI (floor)", race + ["--variant", "physics"],
                race=False),
    ]
    # The do-step share of the harness, and a tight reference of the trajectory.
    extra = {}
    for rep in range(a.repeat):
        for v in variants:
            if v.error:
                continue
            traj = tdir / f"{v.key}_{rep}.f64"
            wall, rss, out, err, rc = spawn(v.cmd + ["--traj", str(traj)])
            if rc != 0:
                v.error = (err.strip().splitlines() or ["exit code %d" % rc])[-1]
                continue
            rep_json = last_json(out)
            v.wall.append(wall)
            v.rss.append(rss)
            v.loop.append(rep_json["loop_s"])
            v.setup.append(rep_json["setup_s"])
            v.reports.append(rep_json)
            t = np.fromfile(traj).reshape(-1, 6)
            if v.traj is None:
                v.traj = t
            elif not np.array_equal(t.view(np.uint64), v.traj.view(np.uint64)):
                v.same_every_run = False
            traj.unlink()
        print(f"  round {rep + 1}/{a.repeat} done", file=sys.stderr, flush=True)
    # profiled harness run (time inside fmi2DoStep), and a tight reference
    for name, args in [("profile", ["--variant", "harness", "--profile", "--repeat", "5"]),
                       ("tight", ["--variant", "harness", "--rtol", "1e-12", "--atol", "1e-14"])]:
        traj = tdir / f"{name}.f64"
        wall, rss, out, err, rc = spawn(race + args + ["--traj", str(traj)])
        if rc == 0:
            extra[name] = last_json(out)
            extra[name + "_traj"] = np.fromfile(traj).reshape(-1, 6)
            traj.unlink()
    return variants, extra, pyfmu_why


def check_agreement(variants, extra):
    base = next(v for v in variants if v.key == "jointdf")
    n = base.traj.shape[0]
    half = n // 2 + 1
    tight = extra.get("tight_traj")
    rows, ok = [], True
    for v in variants:
        if v.traj is None:
            continue
        if v.traj.shape != base.traj.shape:
            rows.append((v, None, None, None, False))
            ok = False
            continue
        d = np.abs(v.traj[:, :2] - base.traj[:, :2])
        full, first = float(d.max()), float(d[:half].max())
        vs_tight = float(np.abs(v.traj[:, :2] - tight[:, :2]).max()) if tight is not None \
            else None
        exact = v.key in ("fmpy", "resolve", "physics")
        good = (full == 0.0) if exact else (full <= TOL_Q and first <= TOL_Q_HALF)
        good = good and v.same_every_run
        ok &= good
        rows.append((v, full, first, vs_tight, good))
    return rows, ok


def parse_df_map(text):
    got = {}
    m = re.search(r"Rust, 64 x 64 over torque[^:]*: ([0-9.]+) s", text)
    if m:
        got["rust_s"] = float(m.group(1))
    m = re.search(r"scipy EXTRAPOLATED to \d+ x \d+: ([0-9.]+) s", text)
    if m:
        got["scipy_extrapolated_s"] = float(m.group(1))
    m = re.search(r"scipy \(solve_ivp[^)]*\), (\d+) points[^:]*: ([0-9.]+) s, ([0-9.]+) s per point",
                  text)
    if m:
        got["scipy_points"] = int(m.group(1))
        got["scipy_subset_s"] = float(m.group(2))
    m = re.search(r"same (\d+) points, Rust on one thread: ([0-9.]+) s.*?one core each: ([0-9.]+)x",
                  text)
    if m:
        got["rust_subset_s"] = float(m.group(2))
        got["ratio_one_core"] = float(m.group(3))
    m = re.search(r"ratio scipy \(extrapolated\) / Rust: ([0-9.]+)x", text)
    if m:
        got["ratio"] = float(m.group(1))
    m = re.search(r"cold torque searches \(plant_map\): ([0-9.]+) s", text)
    if m:
        got["rust_position_cold_s"] = float(m.group(1))
    m = re.search(r"\(plant_map_warm\): ([0-9.]+) s", text)
    if m:
        got["rust_position_warm_s"] = float(m.group(1))
    got["checks_ok"] = "OUTSIDE tolerance" not in text and "FAILED" not in text
    return got


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--race", required=True)
    ap.add_argument("--jointdf", required=True)
    ap.add_argument("--df-map", dest="df_map")
    ap.add_argument("--fmu-dir", required=True)
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--skip-df", action="store_true")
    ap.add_argument("--skip-study", action="store_true")
    ap.add_argument("--out", default=str(HERE / "out"))
    a = ap.parse_args()
    if a.repeat is None:
        a.repeat = 3 if a.quick else 7
    out_dir = Path(a.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    results = {"machine": machine(), "repeat": a.repeat}
    md = []

    print(f"== closed loop: {a.repeat} runs of each variant, interleaved", flush=True)
    variants, extra, pyfmu_why = closed_loop(a, out_dir)
    rows, agree = check_agreement(variants, extra)
    base = next(v for v in variants if v.key == "jointdf")
    if base.error:
        raise SystemExit(f"bench/run.py: the jointdf variant failed: {base.error}")
    steps = base.reports[0]["steps"]
    hdr = ("| variant | loop (10 000 steps) | per step | process, end to end | peak RSS "
           "| loop / jointdf | end to end / jointdf |")
    md += ["### Closed loop: flexible coupled arm, two FOM-VSCs, 10 s at 1 ms", "",
           f"Median [min-max] of {a.repeat} runs, each a fresh process.", "", hdr,
           "| --- | --- | --- | --- | --- | --- | --- |"]
    res_cl = {}
    for v in variants:
        if v.error:
            md.append(f"| {v.label} | failed: {v.error} | | | | | |")
            res_cl[v.key] = {"error": v.error}
            continue
        r_loop = med(v.loop) / med(base.loop)
        r_wall = med(v.wall) / med(base.wall)
        ratio = (f"{r_loop:.0f}x" if r_loop >= 10 else f"{r_loop:.2f}x")
        ratio_w = (f"{r_wall:.0f}x" if r_wall >= 10 else f"{r_wall:.2f}x")
        if v.key == "jointdf":
            ratio = ratio_w = "1"
        label = v.label if v.race else f"*{v.label}*"
        md.append(f"| {label} | {fmt_s(v.loop)} | {med(v.loop) / steps * 1e6:.2f} us "
                  f"| {fmt_s(v.wall)} | {med(v.rss) / 1024:.0f} MB | {ratio} | {ratio_w} |")
        res_cl[v.key] = {"label": v.label, "loop_s": v.loop, "wall_s": v.wall,
                         "setup_s": v.setup, "peak_rss_kB": v.rss, "ratio_loop": r_loop,
                         "ratio_wall": r_wall, "same_every_run": v.same_every_run}
    if pyfmu_why:
        md.append(f"| PythonFMU | not run: {pyfmu_why} | | | | | |")
    md.append("")
    prof = extra.get("profile")
    if prof:
        ds = med(prof["do_step_s"])
        lp = med(prof["loops_s"])
        md.append(f"Inside the jointdf loop (profiled run, 5 loops in one process): "
                  f"{ds / steps * 1e6:.2f} us/step in the three FMUs' fmi2DoStep, "
                  f"{(lp - ds) / steps * 1e6:.2f} us/step for the rest (get/set, master, "
                  f"recording).")
        results["profile"] = prof
    md.append("")
    md += ["Agreement of the trajectories (max |q - q_jointdf| over q1, q2; tolerance "
           f"{TOL_Q:g} rad over 10 s and {TOL_Q_HALF:g} rad over the first 5 s; FMU variants "
           "with the same binaries: bit-identical):", "",
           "| variant | max diff, 10 s | max diff, first 5 s | vs jointdf at rtol 1e-12 "
           "| identical every run | check |", "| --- | --- | --- | --- | --- | --- |"]
    for v, full, first, vt, good in rows:
        md.append(f"| {v.label} | {full:.2e} | {first:.2e} | "
                  f"{'n/a' if vt is None else f'{vt:.2e}'} | "
                  f"{'yes' if v.same_every_run else 'NO'} | {'ok' if good else 'FAILED'} |")
    results["closed_loop"] = res_cl
    results["agreement_ok"] = agree
    md.append("")
    fast = {k: res_cl[k]["ratio_loop"] for k in ("fmpy", "scipy") if "ratio_loop" in
            res_cl.get(k, {})}
    tgt = []
    if "scipy" in fast:
        tgt.append(f"scipy / jointdf = {fast['scipy']:.0f}x (target >= 100x: "
                   f"{'MET' if fast['scipy'] >= 100 else 'MISSED'})")
    if "fmpy" in fast:
        tgt.append(f"fmpy / jointdf = {fast['fmpy']:.1f}x (target >= 20x: "
                   f"{'MET' if fast['fmpy'] >= 20 else 'MISSED'})")
    md.append("Targets (loop time): " + "; ".join(tgt) + ".")
    md.append("")
    print("\n".join(md), flush=True)

    if not a.skip_df and a.df_map:
        print("== DF map: bench/df_map.rs (64 x 64 backlash map, Rust vs scipy)", flush=True)
        env = dict(os.environ, DF_MAP_PYTHON=PY)
        if a.quick:
            env["DF_MAP_SKIP_POSITION"] = "1"
        wall, rss, out, err, rc = spawn([a.df_map, "--bench"], env=env)
        print(out.rstrip(), flush=True)
        if rc != 0:
            print(f"  DF map bench FAILED (exit {rc}): {err.strip()[-300:]}")
            results["df_map"] = {"error": err.strip()[-300:]}
        else:
            got = parse_df_map(out)
            got.update({"wall_s": wall, "peak_rss_kB": rss, "output": out})
            results["df_map"] = got
            dm = ["### DF map: 64 x 64 backlash map at rel_tol 1e-4 (bench/df_map.rs)", "",
                  "| | time | |", "| --- | --- | --- |"]
            if "rust_s" in got:
                dm.append(f"| jointdf, 64 x 64 over torque x frequency, rayon on "
                          f"{os.cpu_count()} cores | {got['rust_s']:.2f} s | 1 |")
            if "rust_position_cold_s" in got:
                dm.append(f"| jointdf, 64 x 64 over amplitude x frequency (torque searched), "
                          f"cold / warm-started | {got['rust_position_cold_s']:.2f} s / "
                          f"{got['rust_position_warm_s']:.2f} s | |")
            if "scipy_extrapolated_s" in got:
                dm.append(f"| scipy, {got.get('scipy_points', '?')} points timed, extrapolated "
                          f"to 64 x 64, one process | {got['scipy_extrapolated_s']:.0f} s "
                          f"| {got.get('ratio', float('nan')):.0f}x |")
            if "ratio_one_core" in got:
                dm.append(f"| same points, one core each (Rust {got['rust_subset_s']:.3f} s, "
                          f"scipy {got['scipy_subset_s']:.1f} s) | | "
                          f"{got['ratio_one_core']:.0f}x |")
            dm.append(f"| the bench process tree (incl. the scipy runs), wall / peak RSS "
                      f"| {wall:.0f} s / {rss / 1024:.0f} MB | |")
            dm += ["", "DF map checks (Rust vs scipy on the subset): "
                   + ("within tolerance" if got["checks_ok"] else "SEE THE OUTPUT ABOVE"), ""]
            md += dm
            print("\n".join(dm), flush=True)

    if not a.skip_study:
        print("== study: jointdf study --quick, jointdf study", flush=True)
        sm = ["### The whole study (`jointdf study`)", "",
              "| run | wall | peak RSS | what | runs |", "| --- | --- | --- | --- | --- |"]
        res_st = {}
        for name, args, reps in [("quick", ["--quick"], 1 if a.quick else 3), ("full", [], 1)]:
            if a.quick and name == "full":
                continue
            walls, rsss, summary, rc = [], [], "", 0
            for _ in range(reps):
                with tempfile.TemporaryDirectory() as tmp:
                    wall, rss, out, err, rc = spawn([a.jointdf, "study", "--out", tmp,
                                                     "--fmu-dir", a.fmu_dir] + args)
                if rc != 0:
                    summary = f"FAILED (exit {rc}): {err.strip()[-200:]}"
                    break
                walls.append(wall)
                rsss.append(rss)
                summary = next((ln for ln in (out + "\n" + err).splitlines()
                                if ln.startswith("jointdf study")), "")
            m = re.search(r"study: (.*?) in [0-9.]+ s", summary)
            res_st[name] = {"wall_s": walls, "peak_rss_kB": rsss, "summary": summary, "rc": rc}
            cmd = " ".join(["jointdf study"] + args)
            wall_txt = (fmt_s(walls) if len(walls) > 1 else f"{walls[0]:.1f} s") if walls \
                else "failed"
            rss_txt = f"{med(rsss) / 1024:.0f} MB" if rsss else ""
            sm.append(f"| `{cmd}` | {wall_txt} | {rss_txt} "
                      f"| {m.group(1) if m else summary} | {len(walls)} |")
        sm += ["", f"{os.cpu_count()} cores (rayon); median [min-max] where several runs.", ""]
        results["study"] = res_st
        md += sm
        print("\n".join(sm), flush=True)

    md += [f"Machine: {results['machine']}.", ""]
    (out_dir / "results.md").write_text("\n".join(md) + "\n")
    (out_dir / "results.json").write_text(json.dumps(results, indent=1, default=str) + "\n")
    print(f"wrote {out_dir / 'results.md'} and {out_dir / 'results.json'}")
    if not agree:
        print("bench/run.py: the variants do NOT agree on the trajectory (see the table)")
        sys.exit(1)


def machine():
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu}, {os.cpu_count()} cores, Linux {platform.release()}, Python "
            f"{platform.python_version()}, load average {load:.1f} at the start")


if __name__ == "__main__":
    main()
