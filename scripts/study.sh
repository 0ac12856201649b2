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
cargo run --release -q -p fmu-build
exec cargo run --release -q -p jointdf -- study "$@"
