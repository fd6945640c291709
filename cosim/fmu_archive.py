"""Open an FMU file safely: checks before extraction, a private folder, then FMPy's loader.

An FMU (a plain ``.fmu`` file, or an entry of an SSP archive: ``member``) is extracted into a
fresh private temporary folder (:mod:`cosim.private_temp`) within the limits of
:mod:`cosim.safe_zip` (``COSIM_MAX_EXTRACT_BYTES``, ``COSIM_MAX_EXTRACT_ENTRIES``); a failed
extraction removes its folder. Folders left by processes that died are removed by the next
:func:`open_fmu`.
"""
from __future__ import annotations

import os
import shutil
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from fmpy.fmi2 import FMU2Slave

from fmpy import platform as PLATFORM

from .errors import InputError, RunError
from .fmu_info import FmuInfo, read_fmu
from .private_temp import private_folder, remove_stale_extractions
from .safe_zip import (ExtractLimits, check_directory, extract_all, extract_limits,
                       member_as_file, member_label, open_archive)


class BinaryLoadError(RunError):
    """The FMU's shared library could not be loaded; the message is the loader's own."""


def check_archive(path: Path, limits: ExtractLimits | None = None, label: str | None = None) -> None:
    """Check that ``path`` is a zip with a modelDescription.xml that passes the zip checks.

    Parameters
    ----------
    path
        The .fmu file.
    limits
        Extraction limits (default :func:`cosim.safe_zip.extract_limits`).
    label
        How messages name the FMU (default ``path``).

    Raises
    ------
    InputError
        Missing file, not a zip, no modelDescription.xml, or a failed check of
        :func:`cosim.safe_zip.check_directory`.
    """
    label = str(path) if label is None else label
    if not Path(path).is_file():
        raise InputError(f"{label}: FMU file not found")
    if not zipfile.is_zipfile(path):
        raise InputError(f"{label}: not an FMU: the file is not a zip archive")
    limits = limits or extract_limits()
    with open_archive(label, Path(path), limits) as z:
        names = [info.filename for info in check_directory(label, z, limits)]
    if "modelDescription.xml" not in names:
        raise InputError(f"{label}: not an FMU: no modelDescription.xml at the archive's root")


@contextmanager
def fmu_file(path: str | Path, member: str | None = None,
             limits: ExtractLimits | None = None) -> Iterator[Path]:
    """A real ``.fmu`` file for an FMU: ``path`` itself, or a private copy of ``member``.

    For another importer that takes a file name (libcosim). The copy is removed when the
    block ends.

    Raises
    ------
    InputError, RunError
        As :func:`cosim.safe_zip.member_as_file` (checked with :func:`check_archive`).
    """
    path = Path(path)
    limits = limits or extract_limits()
    if member is None:
        check_archive(path, limits)
        yield path
        return
    with member_as_file(path, member, limits) as copy:
        check_archive(copy, limits, member_label(path, member))
        yield copy


def _extract(fmu: Path, label: str, model: str, limits: ExtractLimits) -> Path:
    folder = private_folder(model)
    try:
        with zipfile.ZipFile(fmu) as z:
            extract_all(label, z, folder, limits)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder


def open_fmu(path: str | Path, member: str | None = None, *, max_bytes: int | None = None,
             max_entries: int | None = None) -> tuple[FmuInfo, Path]:
    """Check, read and extract an FMI 2.0 co-simulation FMU; returns (info, unzip folder).

    Parameters
    ----------
    path
        The .fmu file, or the SSP archive holding the FMU when ``member`` is given.
    member
        The FMU's entry in the archive ``path`` (``resources/plant.fmu``), or None.
    max_bytes, max_entries
        Extraction limits, applied to the SSP archive and to the FMU alike (default: the
        environment variables ``COSIM_MAX_EXTRACT_BYTES``, ``COSIM_MAX_EXTRACT_ENTRIES``, else
        1 GiB and 10000 entries; see :mod:`cosim.safe_zip`).

    The folder is new and private (``uams-<model>-<pid>-XXXXXXXX`` in the temporary folder);
    the caller removes it (:func:`remove_extracted`) when the FMU is freed. Before extracting,
    folders that dead processes of this user left behind are removed
    (:func:`cosim.private_temp.remove_stale_extractions`).

    Raises
    ------
    InputError
        A missing or malformed file, an FMU that is not FMI 2.0 co-simulation or has no
        binary for this platform, or an archive that breaks a limit or a zip check; names
        the file (and entry), what is wrong and what was expected.
    RunError
        Writing the extracted files failed (disk full, quota); the partial folder is removed.
    """
    remove_stale_extractions()
    limits = extract_limits(max_bytes, max_entries)
    path = Path(path)
    label = member_label(path, member)
    with fmu_file(path, member, limits) as fmu:
        info = read_fmu(path, member)
        binary = f"binaries/{PLATFORM}/{info.description.coSimulation.modelIdentifier}.so"
        with zipfile.ZipFile(fmu) as z:
            if binary not in z.namelist():
                raise InputError(f"{label}: FMU {info.name} has no binary for {PLATFORM} ({binary})")
        return info, _extract(fmu, label, info.name, limits)


def remove_extracted(unzipdir: Path) -> None:
    """Remove a folder made by :func:`open_fmu` (errors ignored: it may be gone already)."""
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
