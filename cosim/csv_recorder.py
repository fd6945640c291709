"""Write result rows to CSV as they are produced (a crash keeps what was recorded).

Real values are written with ``repr`` (the shortest text that reads back to the same double),
Integer and Boolean values as whole numbers (Boolean 0 or 1). Rows are written and flushed
one by one and not kept, so memory stays flat however long the run.
"""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Sequence

import numpy as np

_FORMAT = {"Real": lambda v: repr(float(v)), "Integer": lambda v: str(int(v)),
           "Boolean": lambda v: str(int(v))}


class CsvRecorder:
    """A CSV file with a ``name [unit]`` header; every row is flushed when written.

    ``kinds`` gives each column's FMI type (default: all Real); ``rows`` counts the rows.
    The file is created new (``"x"``: an existing file or a link at ``path`` is an error,
    FileExistsError, never written through).
    """

    def __init__(self, path: Path, names: Sequence[str], units: Sequence[str],
                 kinds: Sequence[str] | None = None):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.rows = 0
        self._format = [_FORMAT[k] for k in (kinds or ["Real"] * len(names))]
        self._file = path.open("x", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow([f"{n} [{u}]" if u else n for n, u in zip(names, units)])
        self._file.flush()

    def write(self, row: Sequence[float]) -> None:
        self._writer.writerow([f(v) for f, v in zip(self._format, row)])
        self._file.flush()
        self.rows += 1

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "CsvRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_csv(path: Path) -> np.ndarray:
    """Load a recorder's CSV as a structured array whose field names are the variable names."""
    with path.open() as f:
        header = next(csv.reader(f))
    names = [h.split(" [")[0] for h in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2).reshape(-1, len(names))
    return np.rec.fromarrays(data.T, names=names)
