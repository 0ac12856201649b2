#!/usr/bin/env bash
# Rewrites the study's committed findings: docs/results.json, docs/findings.md and the
# figures findings.md shows, from a fresh `jointdf study` (about a minute once built).
#   bash scripts/update_findings.sh              # run the study, copy its output to docs/
#   bash scripts/update_findings.sh --page-only  # only docs/findings.md, from docs/results.json
# The tests check docs/findings.md against docs/results.json (cargo test), and
# docs/results.json against what the study writes today (tests/docs_study.rs, run by
# scripts/test.sh).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [ "${1:-}" = --page-only ]; then
    exec cargo run --release -p jointdf -- study --findings-from docs/results.json --out docs
fi
cargo run --release -p fmu-build
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo run --release -p jointdf -- study --out "$out"
cp "$out/results.json" "$out/findings.md" docs/
# The figures the page links (every local .svg of findings.md).
grep -o '([a-z0-9.-]*\.svg)' "$out/findings.md" | tr -d '()' | sort -u \
    | while read -r fig; do cp "$out/$fig" docs/; done
echo "wrote docs/results.json, docs/findings.md and their figures"
