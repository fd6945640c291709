"""Write result rows to CSV as they are produced (a crash keeps what was recorded)."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Sequence

import numpy as np


class CsvRecorder:
    """A CSV file with a ``name [unit]`` header; every row is flushed when written."""

    def __init__(self, path: Path, names: Sequence[str], units: Sequence[str]):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._file = path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow([f"{n} [{u}]" if u else n for n, u in zip(names, units)])
        self._file.flush()

    def write(self, row: np.ndarray) -> None:
        self._writer.writerow([repr(float(v)) for v in row])
        self._file.flush()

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
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return np.rec.fromarrays(data.T, names=names)
