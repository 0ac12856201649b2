#!/usr/bin/env bash
# The main job of jointdf: builds the FMUs, then runs `jointdf study` (arguments are
# passed on, e.g. `bash scripts/study.sh --out out/`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
command -v cargo >/dev/null 2>&1 || { echo "scripts/study.sh: cargo not found: install Rust >= 1.88 (https://rustup.rs)" >&2; exit 2; }
command -v cc >/dev/null 2>&1 || { echo "scripts/study.sh: no C compiler (cc): apt-get install -y gcc libc6-dev" >&2; exit 2; }
cargo run --release -q -p fmu-build
exec cargo run --release -q -p jointdf -- study "$@"
