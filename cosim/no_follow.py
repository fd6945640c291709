"""Reading and writing one file by name without following a symbolic link at that name.

:func:`replacing` writes a file the way every folder of ours is written: under a private
temporary name (``.<name>.<random>.partial``, created ``O_CREAT | O_EXCL | O_NOFOLLOW``, so no
planted file or link is written through), renamed over ``name`` when the writing ended
without an error (a link at ``name`` is replaced, never its target; a reader never sees half
a file). :func:`open_regular` and :func:`read_regular` read a regular file only (not a link,
a FIFO or a device, opened non-blocking so a FIFO cannot hang the read), within a stated
size. Names are relative to an open folder (``dir_fd``) when one is given.
"""
from __future__ import annotations

import os
import secrets
import stat
from contextlib import contextmanager
from typing import BinaryIO, Iterator

#: The flags creating a new file of ours: never an existing file, never through a link.
NEW_FILE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
_READ = os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC


def temp_name(name: str) -> str:
    """A private temporary name for ``name`` in its folder: ``.<name>.<16 hex>.partial``."""
    return f".{name}.{secrets.token_hex(8)}.partial"


@contextmanager
def replacing(name: str, dir_fd: int, mode: int = 0o644) -> Iterator[BinaryIO]:
    """A binary file, new and private to the caller, that becomes ``name`` in the folder
    ``dir_fd`` when the block ends without an error; on any error or interruption it is
    removed and ``name`` stays as it was.

    Raises
    ------
    OSError
        The file cannot be created, written or renamed (anything raised in the block is
        raised as it is).
    """
    temp = temp_name(name)
    fd = os.open(temp, NEW_FILE, mode, dir_fd=dir_fd)
    try:
        with os.fdopen(fd, "wb") as file:
            yield file
        os.replace(temp, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
    except BaseException:
        try:
            os.unlink(temp, dir_fd=dir_fd)
        except OSError:
            pass  # already gone; the error being raised says what failed
        raise


@contextmanager
def replacing_path(path: str | os.PathLike, mode: int = 0o644) -> Iterator[BinaryIO]:
    """:func:`replacing` for the file ``path``: its folder (the caller's path, links in it
    followed as the caller chose them) opened once for both the temporary name and the rename.

    Raises
    ------
    OSError
        The folder is missing or not a folder, or as :func:`replacing`.
    """
    folder, name = os.path.split(os.fspath(path))
    fd = os.open(folder or ".", os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        with replacing(name, fd, mode) as file:
            yield file
    finally:
        os.close(fd)


def open_regular(name: str | os.PathLike, dir_fd: int | None = None) -> int:
    """A descriptor of the regular file ``name``, open for reading.

    Raises
    ------
    OSError
        It is missing (FileNotFoundError), a link (ELOOP), not a regular file or unreadable.
    """
    fd = os.open(name, _READ, dir_fd=dir_fd)
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise OSError(0, "not a regular file")
    return fd


def read_regular(name: str | os.PathLike, limit: int, dir_fd: int | None = None) -> bytes:
    """The content of the regular file ``name``, of at most ``limit`` bytes (at most
    ``limit + 1`` bytes are read, whatever the file says its size is).

    Raises
    ------
    OSError
        As :func:`open_regular`, or it is larger than ``limit``.
    """
    with os.fdopen(open_regular(name, dir_fd), "rb") as file:
        data = file.read(limit + 1)
    if len(data) > limit:
        raise OSError(0, f"larger than {limit} bytes")
    return data
