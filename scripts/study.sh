#!/usr/bin/env bash
# The main job of jointdf: builds the FMUs, then runs `jointdf study` (arguments are
# passed on, e.g. `bash scripts/study.sh --out out/` or `--quick`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
die() { echo "scripts/study.sh: $*" >&2; exit 2; }
command -v cargo >/dev/null 2>&1 || die "cargo not found: install Rust >= 1.89 (https://rustup.rs)"
command -v cc >/dev/null 2>&1 || die "no C compiler (cc): apt-get install -y gcc libc6-dev"
have_libclang() {
    [ -n "${LIBCLANG_PATH:-}" ] && compgen -G "${LIBCLANG_PATH}/libclang*.so*" >/dev/null && return 0
    ldconfig -p 2>/dev/null | grep -q 'libclang[-.0-9]*\.so' && return 0
    compgen -G '/usr/lib/llvm-*/lib/libclang*.so*' >/dev/null && return 0
    return 1
}
have_libclang || die "libclang not found (bindgen of the fmi crate needs it): apt-get install -y libclang-dev"
cargo run --release -q -p fmu-build
exec cargo run --release -q -p jointdf -- study "$@"
