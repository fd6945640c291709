"""Open an FMU file safely: checks before extraction, then FMPy's model description."""
from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from pathlib import Path, PurePosixPath

from fmpy.fmi2 import FMU2Slave

from builders import PLATFORM

from .errors import InputError, RunError
from .fmu_info import FmuInfo, read_fmu


class BinaryLoadError(RunError):
    """The FMU's shared library could not be loaded; the message is the loader's own."""


def check_entries(path: Path, names: list[str]) -> None:
    """InputError unless every zip entry of ``path`` stays inside the extraction folder."""
    for name in names:
        parts = PurePosixPath(name).parts
        if "\\" in name or name.startswith("/") or ":" in name or ".." in parts:
            raise InputError(f"{path}: zip entry {name!r} would escape the extraction folder; "
                                "expected relative paths inside the archive")


def check_archive(path: Path) -> None:
    """InputError unless ``path`` is a zip with a modelDescription.xml and safe entries."""
    if not path.is_file():
        raise InputError(f"{path}: FMU file not found")
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an FMU: the file is not a zip archive")
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    check_entries(path, names)
    if "modelDescription.xml" not in names:
        raise InputError(f"{path}: not an FMU: no modelDescription.xml at the archive's root")


def open_fmu(path: str | Path) -> tuple[FmuInfo, Path]:
    """Check, read and extract an FMI 2.0 co-simulation FMU; returns (info, unzip folder).

    The caller removes the folder (:func:`remove_extracted`) when the FMU is freed.
    """
    path = Path(path)
    check_archive(path)
    info = read_fmu(path)
    binary = f"binaries/{PLATFORM}/{info.description.coSimulation.modelIdentifier}.so"
    with zipfile.ZipFile(path) as z:
        if binary not in z.namelist():
            raise InputError(f"{path}: FMU {info.name} has no binary for {PLATFORM} ({binary})")
        unzipdir = Path(tempfile.mkdtemp(prefix=f"uams_{info.name}_"))
        z.extractall(unzipdir)
    return info, unzipdir


def remove_extracted(unzipdir: Path) -> None:
    shutil.rmtree(unzipdir, ignore_errors=True)


def load_binary(info: FmuInfo, unzipdir: Path, instance_name: str) -> FMU2Slave:
    """Load the FMU's shared library (not yet instantiated); BinaryLoadError if it fails.

    FMPy changes the working folder while it loads; it is restored.
    """
    cwd = os.getcwd()
    try:
        return FMU2Slave(guid=info.description.guid, unzipDirectory=str(unzipdir),
                         modelIdentifier=info.description.coSimulation.modelIdentifier,
                         instanceName=instance_name)
    except Exception as err:
        raise BinaryLoadError(str(err)) from None
    finally:
        os.chdir(cwd)
