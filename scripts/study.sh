#!/usr/bin/env bash
# The main job of jointdf: builds the FMUs, then runs `jointdf study` (arguments are
# passed on, e.g. `bash scripts/study.sh --out out/` or `--quick`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
script=scripts/study.sh
# shellcheck source=scripts/prereq.sh
. scripts/prereq.sh
need rust
need cc
need libclang
# No -q: cargo shows its progress on a build (the first one takes minutes), and
# `jointdf study` reports its stages on stderr.
echo "==> building the FMUs (target/fmu/*.fmu)" >&2
cargo run --release -p fmu-build
echo "==> building jointdf and running the study" >&2
exec cargo run --release -p jointdf -- study "$@"
