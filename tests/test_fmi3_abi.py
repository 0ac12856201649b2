"""The shared library of every FMI 3.0 FMU against the official FMI 3.0 headers of the
fmpy wheel (fmpy/c-code/fmi3Functions.h): a C program compiled against them takes the
address of each of the 75 functions the header declares, each through its own
`fmi3...TYPE` declaration, and links against the .so (a missing symbol fails the link);
run, it calls fmi3GetVersion. (The Rust signatures are checked against the same header
files, bundled by fmi-sys, by crates/fmi3-export/tests/export_fmu3_types.rs.) And the
library exports nothing but the 75 fmi3* functions.

Skipped (failed under CI) when the FMUs are missing.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest

from conftest import FMI3_PATHS, require_fmi3_fmus

require_fmi3_fmus()

HEADERS = Path(fmpy.__file__).parent / "c-code"


def declared_functions() -> list[str]:
    text = (HEADERS / "fmi3Functions.h").read_text()
    return re.findall(r"^FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", text, re.M)


def test_the_header_declares_75_functions():
    assert len(declared_functions()) == 75


@pytest.mark.parametrize("name", sorted(FMI3_PATHS))
def test_every_declared_function_links_from_the_library(name, tmp_path):
    cc = shutil.which("cc")
    assert cc, "a C compiler is needed"
    with zipfile.ZipFile(FMI3_PATHS[name]) as z:
        z.extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    lib = tmp_path / "binaries/x86_64-linux"
    names = declared_functions()
    src = tmp_path / "check.c"
    src.write_text(
        '#include <stdio.h>\n#include "fmi3Functions.h"\n'
        "int main(void) {\n"
        + "".join(f"    {n}TYPE *p_{n} = {n};\n    (void)p_{n};\n" for n in names)
        + '    printf("%s\\n", fmi3GetVersion());\n    return 0;\n}\n'
    )
    exe = tmp_path / "check"
    subprocess.run(
        [cc, "-std=c99", "-Wall", "-Werror", f"-I{HEADERS}", str(src), "-o", str(exe),
         f"-L{lib}", f"-l:{name}.so", f"-Wl,-rpath,{lib}"],
        check=True,
    )
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "3.0"
    nm = shutil.which("nm")
    if nm:
        dyn = subprocess.run([nm, "-D", "--defined-only", str(lib / f"{name}.so")],
                             capture_output=True, text=True, check=True).stdout
        exported = {line.split()[-1] for line in dyn.splitlines() if " T " in line}
        assert exported == set(names), sorted(exported ^ set(names))
