# The prerequisite checks of jointdf, sourced (not run) by .ci/run, scripts/test.sh,
# scripts/study.sh and bench/run.sh: one implementation of each check.
#
# Each check tests for exactly what the build or the tests load, not for a look-alike:
#
#   have_rust       cargo and rustc at least $RUST_MIN (the workspace's rust-version)
#   have_cc         cc compiles and links a C program (compiler, linker, crt files, libc)
#   have_libclang   the libclang that clang-sys 1.9 (bindgen's loader, `runtime` feature)
#                   picks exists and parses <stdlib.h> (scripts/libclang_probe.c)
#   have_python     $PYTHON (default python3) is at least Python 3.11
#   have_venv       $PYTHON creates a venv that has pip (venv + ensurepip + its wheels)
#   have_valgrind   valgrind runs a program under memcheck
#   have_libtbb     the dynamic loader loads libtbb.so.12 (oneTBB), which the ecos
#                   binaries of the ecospy wheel need (tests/test_ssp_tools.py)
#
# `need NAME [WHO]` runs have_NAME and stops at once with one line saying what to
# install (prefixed by $script, the caller's name); `apt_packages NAME` prints the Debian
# packages that provide NAME (.ci/run installs those of the checks that fail).
#
# PREREQ_ROOT (default empty) is prepended to the system directories that the libclang
# search globs (not to LIBCLANG_PATH, LD_LIBRARY_PATH, LIBRARY_PATH or llvm-config's
# prefix): scripts/test_prereq.sh runs the search on fake directory trees with it, as
# clang-sys's own tests do.

# The workspace's rust-version (Cargo.toml), the one place it is written.
RUST_MIN=$(sed -n 's/^rust-version = "\(.*\)"$/\1/p' \
    "$(dirname "${BASH_SOURCE[0]}")/../Cargo.toml" 2>/dev/null | head -n1)
RUST_MIN=${RUST_MIN:-1.89}

die() {
    echo "${script:-prereq}: $*" >&2
    exit 2
}

# ------------------------------------------------------------------------- rust
# version_ge A B: dotted version A >= B
version_ge() {
    [ "$(printf '%s\n%s\n' "$2" "$1" | sort -V | head -n1)" = "$2" ]
}

have_rust() {
    local v
    command -v cargo >/dev/null 2>&1 || return 1
    v=$(rustc --version 2>/dev/null | awk '{print $2}') || return 1
    [ -n "$v" ] && version_ge "${v%%-*}" "$RUST_MIN"
}

# --------------------------------------------------------------------------- cc
# What cargo needs to link (and the cc crate to compile fmi-sys's logger.c): a compiler
# that builds and links an executable against libc, not just a `cc` on the PATH.
have_cc() {
    local dir rc=0
    command -v cc >/dev/null 2>&1 || return 1
    dir=$(mktemp -d) || return 1
    printf '#include <stdlib.h>\nint main(void) { return abs(0); }\n' >"$dir/t.c"
    cc "$dir/t.c" -o "$dir/t" >/dev/null 2>&1 && "$dir/t" >/dev/null 2>&1 || rc=1
    rm -rf "$dir"
    return "$rc"
}

# --------------------------------------------------------------------- libclang
# clang-sys 1.9 with the `runtime` feature (bindgen's default, which fmi-sys uses), on
# Linux (build/common.rs and build/dynamic.rs of clang-sys):
# - file names libclang.so, libclang-*.so, libclang.so.*, libclang-*.so.*, where `*`
#   never crosses a `/` and any name containing "-cpp." is skipped (libclang-cpp.so.N
#   is the C++ library, which bindgen cannot use);
# - a candidate must be an ELF file of the target's class (64-bit here);
# - LIBCLANG_PATH, if set, is the only place searched (a matching file, or a directory);
# - otherwise: llvm-config --prefix's bin, lib and lib64 (LLVM_CONFIG_PATH or the PATH),
#   the directories of LD_LIBRARY_PATH and LIBRARY_PATH, then the directories matching
#   /usr/local/llvm*/lib*, /usr/local/lib*/*/*, /usr/local/lib*/*, /usr/local/lib*,
#   /usr/lib*/*/*, /usr/lib*/*, /usr/lib* (matched case-insensitively).

libclang_elf64() { # FILE: an ELF file of class 64 (clang-sys's validate_library)
    [ -f "$1" ] && [ -r "$1" ] || return 1
    [ "$(head -c 5 "$1" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = "7f454c4602" ]
}

libclang_name_ok() { # FILE NAME: one of clang-sys's patterns, not libclang-cpp
    case $1 in
        *-cpp.*) return 1 ;;
        libclang.so | libclang-*.so | libclang.so.* | libclang-*.so.*) ;;
        *) return 1 ;;
    esac
    case $1 in */*) return 1 ;; esac
    return 0
}

libclang_in_dir() { # DIR: print the valid candidates of DIR
    local f
    [ -d "$1" ] || return 0
    for f in "$1"/libclang*; do
        [ -e "$f" ] || continue
        libclang_name_ok "${f##*/}" && libclang_elf64 "$f" && printf '%s\n' "$f"
    done
    return 0
}

# Every libclang clang-sys would accept, one path a line, in its order of search.
find_libclang() {
    local d prefix llvm_config pattern
    if [ -n "${LIBCLANG_PATH+set}" ]; then
        if [ -f "$LIBCLANG_PATH" ] && libclang_name_ok "${LIBCLANG_PATH##*/}" \
            && libclang_elf64 "$LIBCLANG_PATH"; then
            printf '%s\n' "$LIBCLANG_PATH"
            return 0
        fi
        libclang_in_dir "$LIBCLANG_PATH"
        return 0
    fi
    llvm_config=${LLVM_CONFIG_PATH:-llvm-config}
    if prefix=$("$llvm_config" --prefix 2>/dev/null) && [ -n "$prefix" ]; then
        prefix=${prefix%%$'\n'*}
        for d in "$prefix/bin" "$prefix/lib" "$prefix/lib64"; do libclang_in_dir "$d"; done
    fi
    local IFS=:
    for d in ${LD_LIBRARY_PATH:-}; do [ -n "$d" ] && libclang_in_dir "$d"; done
    for d in ${LIBRARY_PATH:-}; do [ -n "$d" ] && libclang_in_dir "$d"; done
    unset IFS
    local restore
    restore=$(shopt -p nullglob nocaseglob || true)
    shopt -s nullglob nocaseglob
    for pattern in '/usr/local/llvm*/lib*' '/usr/local/lib*/*/*' '/usr/local/lib*/*' \
        '/usr/local/lib*' '/usr/lib*/*/*' '/usr/lib*/*' '/usr/lib*'; do
        for d in ${PREREQ_ROOT:-}$pattern; do
            [ -d "$d" ] && libclang_in_dir "$d"
        done
    done
    eval "$restore"
    return 0
}

# clang-sys's parse_version: "libclang.so.X" -> X; "libclang-..." -> the name's bytes 9 to
# len-3 ("libclang-14.so.1" -> "14.s"); each dot-separated part a number, else 0.
libclang_version() { # FILENAME: the dotted version clang-sys ranks it by ("" if none)
    local name=$1 v
    case $name in
        libclang.so.*) v=${name#libclang.so.} ;;
        libclang-*) v=${name:9:${#name}-12} ;;
        *) return 0 ;;
    esac
    # awk keeps empty parts ("14.so.14." has four), as Rust's split does
    printf '%s\n' "$v" | awk -F. '{ out = ""
        for (i = 1; i <= NF; i++) { p = ($i ~ /^[0-9]+$/) ? $i + 0 : 0; out = out (i > 1 ? "." : "") p }
        print (NF ? out : "0") }'
}

# The libclang clang-sys picks: the highest version, the first found among equals.
choose_libclang() {
    local f
    # an empty version ([] in clang-sys) ranks below any other
    find_libclang | while IFS= read -r f; do
        printf '%s\t%s\n' "$(libclang_version "${f##*/}")" "$f"
    done | sort -s -r -V -t "$(printf '\t')" -k1,1 | head -n1 | cut -f2-
}

# Whether LIBCLANG parses what bindgen parses (scripts/libclang_probe.c, compiled with cc
# into a temporary directory): a library without its clang resource headers (Debian's
# libclang1-N without libclang-common-N-dev) fails as bindgen does, on <stddef.h>.
libclang_works() { # LIBCLANG
    local dir rc=0 here
    here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
    dir=$(mktemp -d) || return 1
    if cc -std=c99 -D_GNU_SOURCE -O0 "$here/libclang_probe.c" -o "$dir/probe" -ldl         >/dev/null 2>&1; then
        libclang_problem=$("$dir/probe" "$1" 2>&1) || rc=1
    else
        libclang_problem="cannot compile scripts/libclang_probe.c with cc"
        rc=1
    fi
    rm -rf "$dir"
    return "$rc"
}

have_libclang() {
    local lib
    libclang_problem=
    lib=$(choose_libclang)
    [ -n "$lib" ] || return 1
    libclang_works "$lib"
}

# ------------------------------------------------------------------------ python
have_python() {
    python=${PYTHON:-python3}
    command -v "$python" >/dev/null 2>&1 || return 1
    "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1
}

# What scripts/test.sh does with it: a venv with a working pip. Debian's python3 has the
# venv and ensurepip modules without python3-venv, but no pip wheel for ensurepip to
# install, so importing the modules proves nothing: make a venv and ask its pip.
have_venv() {
    local dir rc=0
    python=${PYTHON:-python3}
    dir=$(mktemp -d) || return 1
    "$python" -m venv "$dir/v" >/dev/null 2>&1 \
        && "$dir/v/bin/python" -m pip --version >/dev/null 2>&1 || rc=1
    rm -rf "$dir"
    return "$rc"
}

# ---------------------------------------------------------------------- valgrind
have_valgrind() {
    command -v valgrind >/dev/null 2>&1 || return 1
    valgrind -q --error-exitcode=1 true >/dev/null 2>&1
}

# ------------------------------------------------------------------------ libtbb
# ecospy's libecosc.so and its `ecos` CLI are linked against libtbb.so.12 (no RUNPATH):
# what they load is what dlopen finds by that name. $PYTHON's ctypes asks the loader.
have_libtbb() {
    python=${PYTHON:-python3}
    "$python" -c 'import ctypes; ctypes.CDLL("libtbb.so.12")' >/dev/null 2>&1
}

# ------------------------------------------------------------------- messages
apt_packages() { # NAME: the Debian packages that provide it
    case $1 in
        cc) echo "gcc libc6-dev" ;;
        libclang) echo "libclang-dev" ;;
        python) echo "python3 python3-venv" ;;
        venv) echo "python3-venv" ;;
        valgrind) echo "valgrind" ;;
        libtbb) echo "libtbb12" ;;
        *) return 1 ;;
    esac
}

need() { # need NAME [WHO]: have_NAME, or stop with one line saying what to install
    "have_$1" && return 0
    local py=${PYTHON:-python3}
    case $1 in
        rust) die "cargo/rustc $RUST_MIN or newer not found: install Rust >= $RUST_MIN (https://rustup.rs)" ;;
        cc) die "no C compiler/linker (cc) that links a C program: apt-get install -y gcc libc6-dev" ;;
        libclang) die "no usable libclang (bindgen of the fmi crate needs libclang.so and its headers; libclang-cpp does not do${libclang_problem:+; $libclang_problem}): apt-get install -y libclang-dev" ;;
        python) die "$py is missing or older than 3.11 (${2:-jointdf needs} Python >= 3.11): apt-get install -y python3 python3-venv" ;;
        venv) die "$py cannot create a venv with pip: apt-get install -y python3-venv" ;;
        libtbb) die "libtbb.so.12 not found (${2:-ecos, an SSP tool of the tests, needs it}): apt-get install -y libtbb12" ;;
        valgrind) die "valgrind not found or not working (${2:-CI runs the C importer under memcheck}): apt-get install -y valgrind" ;;
    esac
    die "unknown prerequisite $1"
}
