# The prerequisite checks of scripts/test.sh, scripts/study.sh and bench/run.sh, sourced
# by them (not run). Each check stops at once with one line saying what to install,
# prefixed by $script (the caller's name).
#
#   need_rust            cargo (Rust >= 1.89, the workspace's rust-version)
#   need_cc              a C compiler/linker
#   need_libclang        libclang (bindgen of the fmi crate)
#   need_python WHO      $PYTHON (default python3) >= 3.11; sets $python; WHO says who
#                        needs it ("the tests need", "the benchmark needs")
#   need_venv_module     $python can create a venv

die() {
    echo "$script: $*" >&2
    exit 2
}

need_rust() {
    command -v cargo >/dev/null 2>&1 \
        || die "cargo not found: install Rust >= 1.89 (https://rustup.rs)"
}

need_cc() {
    command -v cc >/dev/null 2>&1 \
        || die "no C compiler/linker (cc) found: apt-get install -y gcc libc6-dev"
}

have_libclang() {
    [ -n "${LIBCLANG_PATH:-}" ] && compgen -G "${LIBCLANG_PATH}/libclang*.so*" >/dev/null && return 0
    ldconfig -p 2>/dev/null | grep -q 'libclang[-.0-9]*\.so' && return 0
    compgen -G '/usr/lib/llvm-*/lib/libclang*.so*' >/dev/null && return 0
    compgen -G '/usr/lib/*/libclang*.so*' >/dev/null && return 0
    return 1
}

need_libclang() {
    have_libclang \
        || die "libclang not found (bindgen of the fmi crate needs it): apt-get install -y libclang-dev"
}

need_python() {
    python=${PYTHON:-python3}
    command -v "$python" >/dev/null 2>&1 \
        || die "$python not found: apt-get install -y python3 python3-venv (Python >= 3.11)"
    "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
        || die "$python is $("$python" -c 'import platform; print(platform.python_version())'), $1 Python >= 3.11"
}

need_venv_module() {
    "$python" -c 'import venv, ensurepip' >/dev/null 2>&1 \
        || die "$python cannot create a venv (no venv/ensurepip module): apt-get install -y python3-venv"
}
