"""The documentation tested as a new user reads it: README.md and docs/*.md.

- every relative link (and image) points at a file that exists, and an anchor `#x` at an
  `id="x"` or a heading of that file;
- every repository path the pages name (`crates/...`, `tests/...`, `scripts/...`, ...,
  globs included) exists;
- every quick start of the README (its fenced blocks marked `quickstart`: ```bash
  quickstart, ```python quickstart) runs on the built FMUs and exits 0, in the order of the
  README, from the repository root: bash blocks with bash, Python blocks with this
  interpreter (the venv's). Their outputs go to out/qs/, removed first. `target/` in them
  is $CARGO_TARGET_DIR when that is set.
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO, require_fmus, target_dir

PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
# Top-level entries a path may start with: what is in the repository, not what a build or
# a run writes (target/, out/, .venv/).
TOP = sorted(
    p.name for p in REPO.iterdir() if p.name not in {"target", "out", ".venv", ".git"}
)
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
PATH = re.compile(
    r"(?<![\w./-])((?:" + "|".join(re.escape(t) for t in TOP if "." not in t) + r")/[\w./*-]*)"
)
FENCE = re.compile(r"^```([^\n]*)\n(.*?)^```", re.M | re.S)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    text = page.read_text()
    ids = set(re.findall(r'id="([^"]+)"', text))
    heads = {slug(h) for h in re.findall(r"^#+ (.*)$", text, re.M)}
    return ids | heads


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_exists(page: Path) -> None:
    broken = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"^[a-z]+:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target}: no {dest}")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(f"{target}: no anchor #{anchor} in {dest.name}")
    assert not broken, f"{page.name}: " + "; ".join(broken)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_path_named_exists(page: Path) -> None:
    missing = []
    for path in sorted(set(PATH.findall(page.read_text()))):
        path = path.rstrip(".,:;")
        if "<" in path or "/out/" in path or not path:  # a placeholder, or what a run writes
            continue
        if not glob.glob(str(REPO / path)):
            missing.append(path)
    assert not missing, f"{page.name} names paths that do not exist: {missing}"


def quick_starts() -> list[tuple[str, str]]:
    """The README's quick starts, (language, code), in order."""
    blocks = []
    for info, code in FENCE.findall((REPO / "README.md").read_text()):
        words = info.split()
        if "quickstart" in words:
            blocks.append((words[0], code))
    return blocks


def test_the_readme_has_its_quick_starts() -> None:
    langs = [lang for lang, _ in quick_starts()]
    assert langs.count("python") >= 2 and langs.count("bash") >= 3, langs


def in_target(code: str) -> str:
    """The code with target/ replaced by $CARGO_TARGET_DIR where that is set."""
    if not os.environ.get("CARGO_TARGET_DIR"):
        return code
    return re.sub(r"(?<![\w./-])target/", str(target_dir()) + "/", code)


def test_every_quick_start_runs(jointdf: Path) -> None:
    require_fmus()
    shutil.rmtree(REPO / "out" / "qs", ignore_errors=True)
    (REPO / "out" / "qs").mkdir(parents=True)
    for lang, code in quick_starts():
        code = in_target(code)
        cmd = ["bash", "-euo", "pipefail", "-c", code] if lang == "bash" else [sys.executable, "-c", code]
        r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, (
            f"quick start ({lang}) exited {r.returncode}:\n{code}\n"
            f"stdout:\n{r.stdout[-2000:]}\nstderr:\n{r.stderr[-2000:]}"
        )
