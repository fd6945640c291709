"""Compile and package the plain C FMU ``FirstOrderLagC`` (tests' "FMU made by another tool").

The C source and modelDescription.xml live next to this file; the binary is compiled at test
time with the system C compiler against the FMI 2.0 headers that FMPy ships.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "first_order_lag.c"
MODEL_DESCRIPTION = HERE / "modelDescription.xml"
MODEL_IDENTIFIER = "FirstOrderLagC"
PLATFORM = "linux64"


def _compiler() -> str:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise RuntimeError("no C compiler (cc or gcc) on PATH: it is needed to build "
                           f"{MODEL_IDENTIFIER}.fmu from {SOURCE}")
    return compiler


def build_first_order_lag(out_dir: Path) -> Path:
    """Compile ``first_order_lag.c`` and zip it with modelDescription.xml into
    ``out_dir/FirstOrderLagC.fmu``; return that path.

    Raises RuntimeError (with the compiler's stderr) if there is no compiler or it fails.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).parent / "c-code"
    binary_name = f"binaries/{PLATFORM}/{MODEL_IDENTIFIER}.so"
    fmu_path = out_dir / f"{MODEL_IDENTIFIER}.fmu"

    with tempfile.TemporaryDirectory(prefix="c_fmu_", dir=out_dir) as work:
        library = Path(work) / f"{MODEL_IDENTIFIER}.so"
        cmd = [_compiler(), "-std=c99", "-Wall", "-Wextra", "-shared", "-fPIC", "-O2",
               f"-I{headers}", "-o", str(library), str(SOURCE), "-lm"]
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"compiling {SOURCE} failed (exit code {result.returncode}):\n"
                               f"$ {' '.join(cmd)}\n{result.stderr}")
        with zipfile.ZipFile(fmu_path, "w", compression=zipfile.ZIP_DEFLATED) as fmu:
            fmu.write(MODEL_DESCRIPTION, "modelDescription.xml")
            fmu.write(library, binary_name)
    return fmu_path
