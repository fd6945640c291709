"""Compile the FMU's binary: the status adapter of ``status_shim.c`` (see that file).

It is compiled with the system C compiler against the FMI 2.0 headers that FMPy ships.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import fmpy

HERE = Path(__file__).parent
SOURCE = HERE / "status_shim.c"


class BuildError(RuntimeError):
    """A build step failed; the message says which and why."""


def compile_shim(output: Path) -> Path:
    """Compile the adapter into the shared library ``output`` and return its path."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise BuildError("no C compiler (cc or gcc) on PATH: it is needed to build the FMU "
                         "binary from builders/status_shim.c")
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = [compiler, "-shared", "-fPIC", "-O2", "-Wall", f"-I{headers}", f"-I{HERE}",
           "-o", str(output), str(SOURCE), "-ldl", "-lpthread"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"compiling {SOURCE} failed:\n{result.stderr}")
    return output
