"""A result folder owned by one run at a time, whose results are replaced whole.

Layout of a result folder ``out/``::

    out/results.csv, out/run.json     the last finished run (a matching pair)
    out/previous/                     the completed run before it, when a later run did not
                                      complete (nothing finished is lost)
    out/.lock                         held (flock) by the run writing here: pid, start time
    out/.run-<pid>/                   that run's results while it runs

A run takes the lock (a second run at the same time is refused, naming the holder), writes
into its own ``.run-<pid>/`` folder, and when it ends -- completed, failed, interrupted or
stopped by an FMU -- moves its results into place: first the old ``run.json`` goes (moved to
``previous/`` with its CSV when the old run completed and the new one did not, deleted
otherwise), then the new ``results.csv``, then the new ``run.json``. A reader who finds a
``run.json`` therefore finds the CSV of that run beside it; ``run.json`` records its row count,
which :func:`cosim.results.load_results` checks. A run that fails before its first step
(bad input) leaves the folder as it was (a folder it created for the run is removed again).
Any other ``.run-*`` folder found by the run that holds the lock belongs to a run that no
longer holds it (one killed with SIGKILL, whatever its pid is now used for): it is removed.
"""
from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
from pathlib import Path

from .errors import InputError

RESULTS = "results.csv"
METADATA = "run.json"
PREVIOUS = "previous"
LOCK = ".lock"
STAGING_PREFIX = ".run-"


class RunFolder:
    """The result folder of one run: lock, staging folder and the final move (module doc)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.staging = self.path / f"{STAGING_PREFIX}{os.getpid()}"
        self._lock_fd: int | None = None
        self._created = False  # the folder did not exist before acquire

    def acquire(self, started: str) -> None:
        """Create the folder if needed, take its lock and make a fresh staging folder.

        Raises
        ------
        InputError
            The path is not a folder or not writable, or another run holds the lock.
        """
        where = f"result folder {self.path}"
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"{where}: exists and is not a folder; expected a folder (or a new name)")
        try:
            self._created = not self.path.exists()
            self.path.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise InputError(f"{where}: cannot be created or written ({err.strerror}); expected "
                             "a writable folder") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            holder = _read_holder(fd)
            os.close(fd)
            if err.errno in (errno.EAGAIN, errno.EACCES):
                raise InputError(f"{where}: in use by another run ({holder}); wait for it to "
                                 "end or choose another --out") from None
            raise InputError(f"{where}: cannot lock {LOCK} ({err.strerror})") from None
        self._lock_fd = fd
        try:
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps({"pid": os.getpid(), "started": started}).encode())
            self._remove_other_staging()
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging.mkdir()
        except OSError as err:
            self.release()
            raise InputError(f"{where}: cannot write in it ({err.strerror}); expected a "
                             "writable folder") from None

    def _remove_other_staging(self) -> None:
        """Remove the staging folders of runs that no longer hold the lock (we hold it)."""
        for folder in self.path.glob(f"{STAGING_PREFIX}*"):
            if folder != self.staging and folder.is_dir() and not folder.is_symlink():
                shutil.rmtree(folder, ignore_errors=True)

    def publish(self, completed: bool) -> None:
        """Move the staging folder's results into place (see the module docstring)."""
        new_csv, new_meta = self.staging / RESULTS, self.staging / METADATA
        old_csv, old_meta = self.path / RESULTS, self.path / METADATA
        if old_meta.exists():
            if not completed and _status(old_meta) == "completed":
                keep = self.path / PREVIOUS
                _remove(keep)
                keep.mkdir()
                old_meta.replace(keep / METADATA)
                if old_csv.exists():
                    old_csv.replace(keep / RESULTS)
            else:
                old_meta.unlink()  # a folder of that name is not ours: an error, not removed
        if new_csv.exists():
            new_csv.replace(old_csv)
        else:
            old_csv.unlink(missing_ok=True)
        if new_meta.exists():
            new_meta.replace(old_meta)

    def discard(self) -> None:
        """Remove the staging folder (the folder's results stay as they were)."""
        shutil.rmtree(self.staging, ignore_errors=True)

    def release(self, keep_staging: bool = False) -> None:
        """Remove the staging folder (unless ``keep_staging``: results that could not be
        published) and give up the lock."""
        if not keep_staging:
            self.discard()
        if self._lock_fd is not None:
            try:
                os.ftruncate(self._lock_fd, 0)
                if self._created and [p.name for p in self.path.iterdir()] == [LOCK]:
                    (self.path / LOCK).unlink()  # while still locked: nobody else holds it
                    self.path.rmdir()
            finally:
                os.close(self._lock_fd)  # closing releases the flock
                self._lock_fd = None


def _remove(path: Path) -> None:
    """Remove a file, link or folder at ``path`` if there is one."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def _read_holder(fd: int) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        holder = json.loads(os.read(fd, 4096).decode() or "{}")
        return f"pid {holder['pid']}, started {holder['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "a run that did not say which"


def _status(meta: Path) -> str | None:
    try:
        return json.loads(meta.read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return None
