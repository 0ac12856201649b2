#!/usr/bin/env bash
# The benchmark of jointdf against the alternatives: bash bench/run.sh [OPTIONS]
#
#   --quick        3 runs per variant instead of 7, the DF map without its position
#                  maps, the quick study only (about 2 minutes instead of 6)
#   --repeat N     N runs per closed-loop variant
#   --skip-df      no DF map;  --skip-study  no study
#   --out DIR      where results.md / results.json go (default bench/out)
#
# 1. checks the prerequisites (as scripts/test.sh: cargo, cc, libclang, Python >= 3.11)
#    and creates .venv from tests/requirements.txt if it is missing or lacks fmpy,
#    numpy, scipy or pythonfmu (scripts/test.sh keeps it up to date);
# 2. builds the FMUs (cargo run --release -p fmu-build), the jointdf CLI, the race
#    example (bench/race.rs) and the DF-map bench (bench/df_map.rs);
# 3. runs bench/run.py, which starts every variant as its own child process (one
#    process tree) and prints the tables (also written to bench/out/results.md).
# Respects CARGO_TARGET_DIR (the FMUs are then in $CARGO_TARGET_DIR/fmu) and PYTHON.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
repo=$(pwd)

script=bench/run.sh
# shellcheck source=scripts/prereq.sh
. scripts/prereq.sh
need rust
need cc
need libclang
need python "the benchmark needs"

# ------------------------------------------------------------------------- venv
# The venv of scripts/test.sh (.venv, from tests/requirements.txt). Its stamp belongs to
# scripts/test.sh: here the venv is only created when missing and completed when it
# cannot import what the benchmark needs (pip install -r is idempotent).
venv="$repo/.venv"
if ! "$venv/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1; then
    need venv
    echo "==> creating .venv with $python"
    rm -rf "$venv"
    "$python" -m venv "$venv" || die "could not create .venv with $python -m venv"
fi
if "$venv/bin/python" -c 'import fmpy, numpy, scipy, pythonfmu' >/dev/null 2>&1; then
    echo "==> .venv has fmpy, numpy, scipy and pythonfmu"
else
    echo "==> installing tests/requirements.txt into .venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        --no-input -r tests/requirements.txt \
        || die "pip could not install tests/requirements.txt into .venv (see the pip output above)"
fi
py="$venv/bin/python"

# ------------------------------------------------------------------------ build
target=${CARGO_TARGET_DIR:-$repo/target}
case "$target" in /*) ;; *) target="$repo/$target" ;; esac
echo "==> building the FMUs, the jointdf CLI, bench/race.rs and bench/df_map.rs (release)"
cargo run --quiet --release -p fmu-build >/dev/null || die "the FMU build failed"
cargo build --quiet --release -p jointdf --bin jointdf --example bench_race \
    || die "cargo build of the jointdf CLI or the bench_race example failed"
df_map=$(cargo bench --quiet -p jointdf --bench df_map --no-run --message-format=json \
    | "$py" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "df_map":
        print(m["executable"])') || df_map=""
df_args=(--df-map "$df_map")
if [ -z "$df_map" ]; then
    echo "bench/run.sh: WARNING: bench/df_map.rs did not build: the DF map is left out" >&2
    df_args=()
fi

# -------------------------------------------------------------------------- run
exec "$py" bench/run.py --race "$target/release/examples/bench_race" \
    --jointdf "$target/release/jointdf" "${df_args[@]}" --fmu-dir "$target/fmu" "$@"
