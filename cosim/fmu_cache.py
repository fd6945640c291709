"""FMUs extracted once and shared by the runs of one process (sweeps, studies).

Without it, :func:`cosim.master.run` checks, reads and extracts every FMU into a fresh private
folder and removes the folder after the run (:func:`cosim.fmu_archive.open_fmu`); for a short
closed loop of Python FMUs that is a large part of the run (reports/benchmarks.md). Given an
:class:`ExtractedFmus`, the master takes each FMU from it: the first run that names a file
checks and extracts it exactly as :func:`~cosim.fmu_archive.open_fmu` does (same limits, same
errors); later runs reuse the folder, the model description and the file's SHA-256 while the
file's size and modification time are unchanged (a changed file is extracted again). The
folders are removed when the cache is closed (the end of its ``with`` block); folders left by
a process that died are removed by the next :func:`~cosim.fmu_archive.open_fmu` of any process
(:func:`cosim.private_temp.remove_stale_extractions`).

Sharing a folder between runs, and between two instances of one FMU in a run, is what FMI 2.0
intends (one extracted FMU, many instantiations); it requires that the FMU does not change its
own extracted files, which a well-behaved FMU does not. Thread-safe: a Dask worker with
several threads shares one cache.
"""
from __future__ import annotations

import os
import threading
from pathlib import Path
from types import TracebackType

from .fmu_archive import open_fmu, remove_extracted
from .fmu_info import FmuInfo
from .results import sha256

#: What identifies one version of an FMU file: resolved path, archive member, size [bytes] and
#: modification time [ns].
_Key = tuple[str, str | None, int, int]


class ExtractedFmus:
    """A cache of extracted FMUs (module docstring); use it as a context manager.

    Raises
    ------
    RuntimeError
        :meth:`open` after :meth:`close`.
    """

    def __init__(self) -> None:
        self._opened: dict[_Key, tuple[FmuInfo, Path]] = {}
        self._digests: dict[_Key, str] = {}
        self._lock = threading.Lock()
        self._closed = False

    @staticmethod
    def _key(path: str | Path, member: str | None) -> _Key:
        resolved = Path(path).resolve()
        try:
            stat = os.stat(resolved)
        except OSError:  # open_fmu names the missing file
            return (str(resolved), member, -1, -1)
        return (str(resolved), member, stat.st_size, stat.st_mtime_ns)

    def open(self, path: str | Path, member: str | None = None) -> tuple[FmuInfo, Path]:
        """(info, unzip folder) of the FMU file ``path`` (or its archive entry ``member``),
        extracted on first use.

        Raises
        ------
        InputError, RunError
            As :func:`cosim.fmu_archive.open_fmu`, on the run that first names the file.
        """
        key = self._key(path, member)
        with self._lock:
            if self._closed:
                raise RuntimeError("ExtractedFmus.open after close")
            if key not in self._opened:
                self._opened[key] = open_fmu(path, member)
            return self._opened[key]

    def sha256(self, path: str | Path, member: str | None = None) -> str:
        """SHA-256 (hex) of the FMU file or archive entry, computed once per version."""
        key = self._key(path, member)
        with self._lock:
            if key not in self._digests:
                self._digests[key] = sha256(Path(path), member)
            return self._digests[key]

    def owns(self, unzipdir: Path) -> bool:
        """Whether ``unzipdir`` is one of this cache's folders (the master leaves those)."""
        with self._lock:
            return any(folder == unzipdir for _, folder in self._opened.values())

    def close(self) -> None:
        """Remove every folder; the cache can no longer be used."""
        with self._lock:
            self._closed = True
            for _, folder in self._opened.values():
                remove_extracted(folder)
            self._opened.clear()
            self._digests.clear()

    def __enter__(self) -> ExtractedFmus:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.close()
