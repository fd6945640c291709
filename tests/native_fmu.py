"""Compile a plain C model on the tests' fmi2 frame into a linux64 FMI 2.0 co-simulation FMU.

Used by the tests' own C FMUs (``tests/c_fmu``, ``tests/foreign_fmus``): each is one model
file compiled together with ``tests/c_frame/frame.c`` (every fmi2 function, see
``frame.h``) by the system C compiler against the FMI 2.0 headers that FMPy ships, and the
shared library is zipped with the hand-written modelDescription.xml.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import fmpy

PLATFORM = "linux64"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
FRAME = Path(__file__).resolve().parent / "c_frame"
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-O2",
          "-fvisibility=hidden")


def _compiler(model_identifier: str) -> str:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise RuntimeError(f"no C compiler (cc or gcc) on PATH: it is needed to build "
                           f"{model_identifier}.fmu")
    return compiler


def pack_c_fmu(model_identifier: str, model_source: Path, model_description: Path,
               out_dir: Path) -> Path:
    """Compile ``model_source`` with the frame and zip it with ``model_description`` into an FMU.

    Parameters
    ----------
    model_identifier
        The ``modelIdentifier`` of the modelDescription.xml: the FMU is
        ``out_dir/<model_identifier>.fmu`` with ``binaries/linux64/<model_identifier>.so``.
    model_source
        The model's C file (it defines ``MODEL``, see ``tests/c_frame/frame.h``), compiled
        with ``frame.c`` into that shared library (linked with libm only).
    model_description
        The modelDescription.xml stored at the archive's root.
    out_dir
        Folder of the FMU, created if missing.

    Returns
    -------
    Path
        The FMU written.

    Raises
    ------
    RuntimeError
        If there is no C compiler, or it fails (the message holds the command and its stderr).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu_path = out_dir / f"{model_identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix=f"{model_identifier}_", dir=out_dir) as work:
        library = Path(work) / f"{model_identifier}.so"
        cmd = [_compiler(model_identifier), *CFLAGS, f"-I{FMI_HEADERS}", f"-I{FRAME}", "-o",
               str(library), str(FRAME / "frame.c"), str(model_source), "-lm"]
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"compiling {model_identifier}.fmu failed (exit code "
                               f"{result.returncode}):\n$ {' '.join(cmd)}\n{result.stderr}")
        with zipfile.ZipFile(fmu_path, "w", compression=zipfile.ZIP_DEFLATED) as fmu:
            fmu.write(model_description, "modelDescription.xml")
            fmu.write(library, f"binaries/{PLATFORM}/{model_identifier}.so")
    return fmu_path
