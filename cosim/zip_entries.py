"""Entries of the zip archives we write (FMUs, SSPs), stored with fixed Unix modes.

``ZipFile.writestr`` with a bare name stores mode 0600 (unreadable to other users after
``unzip``) and ``ZipFile.write`` copies the mode of the file on disk (the builder's umask,
0755 for a compiled library). Every entry of every archive we write goes through this module
instead: files are stored as 0644, folders as 0755, whatever wrote them. (A shared library
needs no execute bit to be loaded.)
"""
from __future__ import annotations

import shutil
import stat
import time
import zipfile
from pathlib import Path
from typing import IO

FILE_MODE = 0o644
FOLDER_MODE = 0o755
_MSDOS_DIRECTORY = 0x10
_CHUNK = 1 << 20


def entry_info(archive: zipfile.ZipFile, arcname: str,
               date_time: tuple[int, int, int, int, int, int] | None = None) -> zipfile.ZipInfo:
    """The header of a new entry ``arcname`` of ``archive``: its mode (0644, or 0755 for a
    name ending in ``/``), the archive's compression and ``date_time`` (default: now)."""
    info = zipfile.ZipInfo(arcname, date_time or time.localtime()[:6])
    info.compress_type = archive.compression
    if arcname.endswith("/"):
        info.external_attr = (stat.S_IFDIR | FOLDER_MODE) << 16 | _MSDOS_DIRECTORY
    else:
        info.external_attr = (stat.S_IFREG | FILE_MODE) << 16
    return info


def write_bytes(archive: zipfile.ZipFile, arcname: str, data: bytes | str) -> None:
    """Store ``data`` as the entry ``arcname`` of ``archive`` (a folder if it ends in ``/``)."""
    archive.writestr(entry_info(archive, arcname), data,
                     compress_type=archive.compression, compresslevel=archive.compresslevel)


def write_file(archive: zipfile.ZipFile, path: Path, arcname: str) -> None:
    """Copy the file ``path`` into ``archive`` as ``arcname`` (its modification time kept,
    its mode not)."""
    path = Path(path)
    status = path.stat()
    info = entry_info(archive, arcname, time.localtime(status.st_mtime)[:6])
    info.file_size = status.st_size
    with path.open("rb") as source, archive.open(info, "w") as entry:
        shutil.copyfileobj(source, entry, _CHUNK)


def open_entry(archive: zipfile.ZipFile, arcname: str) -> IO[bytes]:
    """A writable stream for the new entry ``arcname`` of ``archive``."""
    return archive.open(entry_info(archive, arcname), "w")
