"""The result folder of a sweep: one Parquet file per finished run, one table at the end.

Layout of a sweep folder ``out/``::

    out/runs/<key>.parquet     one row per finished run, written (to a temporary name, then
                               renamed) as soon as the result of the run's task (one or more
                               runs, cosim.sweep_batches) reaches the client
    out/results.parquet        every run of the sweep's design, sorted by its design index;
                               rewritten when the sweep ends (also when it is interrupted)
    out/series/<key>.parquet   the run's time series, when the sweep keeps them
    out/.lock                  held (flock) by the sweep writing here

``key`` is the SHA-256 of the run's full scenario (FMUs by their SHA-256) and of the metrics
asked of it (:func:`cosim.sweep.run_key`). A run is therefore recorded under one name only: a
run repeated after a lost worker, or by a resumed sweep, replaces its own file, never adds a
row. A resumed sweep reads ``runs/`` to know which runs are done.
"""
from __future__ import annotations

import errno
import fcntl
import os
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .errors import InputError

RUNS, TABLE, SERIES, LOCK = "runs", "results.parquet", "series", ".lock"


def _write(table: pa.Table, path: Path, small: bool = False) -> None:
    """Write ``table`` to ``path`` through a temporary name; ``small``: a file of one row,
    written without compression, dictionaries or statistics (none helps one row, and the
    client writes one such file per run while the workers run)."""
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    if small:
        pq.write_table(table, partial, compression="none", use_dictionary=False, write_statistics=False)
    else:
        pq.write_table(table, partial)
    partial.replace(path)


class SweepStore:
    """A sweep folder (module docstring), locked while a sweep writes it."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self._lock: int | None = None

    def __enter__(self) -> "SweepStore":
        """Create the folder and take its lock.

        Raises
        ------
        InputError
            The folder cannot be created or written, or another sweep holds it.
        """
        try:
            (self.folder / RUNS).mkdir(parents=True, exist_ok=True)
            fd = os.open(self.folder / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise InputError(f"{self.folder}: cannot use as a sweep folder: {err.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise InputError(f"{self.folder}: another sweep is writing this folder; "
                                 "wait for it or give another --out") from None
            raise
        self._lock = fd
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def recorded(self) -> dict[str, dict[str, Any]]:
        """The rows of the runs recorded so far, by key."""
        rows = {}
        for part in sorted((self.folder / RUNS).glob("*.parquet")):
            for row in pq.read_table(part).to_pylist():
                rows[row["key"]] = row
        return rows

    def add(self, row: dict[str, Any]) -> None:
        """Record one run's row (and its series, if the row carries one)."""
        series = row.pop("series", None)
        if series is not None:
            (self.folder / SERIES).mkdir(exist_ok=True)
            _write(pa.table({name: np.asarray(series[name]) for name in series.dtype.names}),
                   self.folder / SERIES / f"{row['key']}.parquet")
        _write(pa.Table.from_pylist([row]), self.folder / RUNS / f"{row['key']}.parquet", small=True)

    def write_table(self, rows: list[dict[str, Any]], columns: list[str]) -> pa.Table:
        """Write ``results.parquet`` from ``rows`` (already in design order); return it."""
        table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
        if not rows:
            table = pa.table({c: pa.array([], pa.null()) for c in columns})
        _write(table, self.folder / TABLE)
        return table
