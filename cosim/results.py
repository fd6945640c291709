"""Results of a run as data (a numpy structured array) and on disk (CSV + JSON metadata).

The CSV has a ``name [unit]`` header and is flushed row by row; the JSON beside it records the
scenario, each FMU's GUID and SHA-256, package versions, the algorithm, the wall time and the
run's status, and is written when the run starts and again when it ends or fails.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import platform
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np

from .csv_recorder import read_csv
from .errors import InputError

PACKAGES = ("uams-cosim", "fmpy", "pythonfmu", "numpy", "slycot", "libcosimpy")


class Result:
    """Recorded values (field ``time`` and one field per ``instance.variable``) and metadata.

    A run with a result folder keeps no rows in memory: ``data`` reads them from ``csv_path``
    when first asked for. ``previous`` is where the run moved the finished run it replaced
    (the result folder's ``previous/``), or None.
    """

    def __init__(self, data: np.ndarray | None, metadata: dict, csv_path: Path | None = None):
        if data is None and csv_path is None:
            raise ValueError("a Result needs its data or the CSV file holding them")
        self._data, self.metadata, self.csv_path = data, metadata, csv_path
        self.previous: Path | None = None

    @property
    def data(self) -> np.ndarray:
        if self._data is None:
            self._data = read_csv(self.csv_path)
        return self._data


def sha256(path: Path, member: str | None = None) -> str:
    """SHA-256 of a file, or of the entry ``member`` of the zip archive ``path``."""
    if member is None:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    with zipfile.ZipFile(path) as z:
        return hashlib.sha256(z.read(member)).hexdigest()


@functools.cache
def _versions(extra: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    out = {"python": platform.python_version()}
    for name in (*PACKAGES, *extra):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return tuple(out.items())


def versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    """Python's version and those of the packages a run uses (and of ``extra`` packages), as
    installed when this process first asked (the modules it has loaded are those)."""
    return dict(_versions(tuple(extra)))


def scenario_dict(scenario) -> dict:
    """The scenario as JSON-ready data."""
    return json.loads(json.dumps(dataclasses.asdict(scenario), default=str))


def write_metadata(path: Path, meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".json.partial")
    partial.write_text(json.dumps(meta, indent=2, default=str))
    partial.replace(path)


def load_results(folder: str | Path) -> Result:
    """Read a run folder (results.csv, run.json) back; ``data`` works with fmpy.util.plot_result.

    Raises
    ------
    InputError
        No results.csv there, or its row count differs from run.json's (a mixed folder).
    """
    folder = Path(folder)
    csv_path = folder / "results.csv"
    meta_path = folder / "run.json"
    if not csv_path.is_file():
        raise InputError(f"{folder}: no results.csv; expected a result folder of `cosim run`")
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    data = read_csv(csv_path)
    if "rows" in meta and meta["rows"] != len(data):
        raise InputError(f"{folder}: results.csv has {len(data)} rows but run.json says "
                         f"{meta['rows']}: the folder is being written by another run")
    return Result(data, meta, csv_path)
