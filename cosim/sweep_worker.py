"""What a Dask worker does for a sweep: receive the FMU files, run one scenario, measure it.

FMU files reach the workers by a Dask worker plugin (:class:`FmuFiles`) that the client
registers with the FMUs' bytes (the sweep's FMUs, read once on the client). Dask runs the
plugin's ``setup`` on every worker of the cluster, including workers that join or are
restarted later; it writes each FMU into a private temporary folder of that worker process
(``$TMPDIR/uams-sweep-fmus-*``, mode 0700), one file per SHA-256, checked after writing, and
removes the folder at teardown. The plugin also holds the worker's cache of extracted FMUs
(:class:`cosim.fmu_cache.ExtractedFmus`): each FMU is extracted once per worker process, not
once per run, and the extracted folders go at teardown too. A task carries the scenario with each instance's FMU given by
its SHA-256 (:class:`RunSpec`); the worker swaps in its local copy. No worker reads the
client's files or needs the project checkout: only the installed package.

Time limit: the run's wall-clock limit is the master's ``deadline``, checked between two
steps, so the master ends the run (FMUs freed, extracted folders removed) and the worker is
free for the next run at once; a single FMU call that never returns is not interrupted.

BLAS: Dask's nanny starts workers with ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS`` and
``MKL_NUM_THREADS`` set to 1 (its ``distributed.nanny.pre-spawn-environ``), and the local
cluster passes the same variables explicitly (:mod:`cosim.sweep_cluster`).
"""
from __future__ import annotations

import hashlib
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from distributed import WorkerPlugin

from .errors import InputError, RunError, TimeLimit
from .fmu_cache import ExtractedFmus
from .metrics import Bound, Metric, passes
from .scenario import Scenario

#: Statuses of a sweep row.
COMPLETED, STOPPED, FAILED, TIME_LIMIT = "completed", "stopped by FMU", "failed", "time limit"
#: Statuses of runs that a resumed sweep keeps unless told ``--rerun-failed``.
FINISHED = (COMPLETED, STOPPED)

_local_fmus: dict[str, Path] = {}
#: This worker process's extracted FMUs, while an :class:`FmuFiles` plugin is set up.
_extracted: dict[str, ExtractedFmus] = {}


def plugin_name(digests) -> str:
    """The name of the :class:`FmuFiles` plugin carrying the FMU files of these SHA-256."""
    joined = "".join(sorted(set(digests))).encode()
    return f"uams-cosim-fmus-{hashlib.sha256(joined).hexdigest()[:16]}"


class FmuFiles(WorkerPlugin):
    """Worker plugin carrying FMU files: ``blobs`` maps SHA-256 to (file name, bytes).

    Its ``name`` is made of the files' SHA-256, so sweeps of other FMUs sharing a cluster
    register plugins of their own and none removes another's files.
    """

    def __init__(self, blobs: dict[str, tuple[str, bytes]]):
        self.blobs = blobs
        self.folder: Path | None = None
        self.name = plugin_name(blobs)

    def setup(self, worker: Any = None) -> None:
        """Write every FMU into this worker's private folder, keyed by its SHA-256."""
        self.folder = Path(tempfile.mkdtemp(prefix="uams-sweep-fmus-"))
        for digest, (name, data) in self.blobs.items():
            if hashlib.sha256(data).hexdigest() != digest:
                raise RunError(f"FMU {name}: the bytes received by the worker do not have "
                               f"SHA-256 {digest}")
            target = self.folder / digest / name
            target.parent.mkdir()
            target.write_bytes(data)
            _local_fmus[digest] = target
        _extracted[self.name] = ExtractedFmus()

    def teardown(self, worker: Any = None) -> None:
        """Remove the private folder and the extracted FMUs (and forget the copies)."""
        cache = _extracted.pop(self.name, None)
        if cache is not None:
            cache.close()
        for digest, path in list(_local_fmus.items()):
            if self.folder is not None and self.folder in path.parents:
                del _local_fmus[digest]
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its design position and key, varied values, the scenario (each
    instance's ``fmu`` the path on the client), the SHA-256 of each instance's FMU file, the
    metrics, criterion and wall-clock limit [s], and whether to return the series."""

    index: int
    key: str
    values: dict[str, Any]
    scenario: Scenario
    fmu_sha256: dict[str, str]
    metrics: tuple[Metric, ...]
    criterion: tuple[Bound, ...]
    time_limit: float
    keep_series: bool


def _localised(spec: RunSpec) -> Scenario:
    """The scenario with every instance's FMU replaced by this worker's copy."""
    instances = []
    for inst in spec.scenario.instances:
        digest = spec.fmu_sha256[inst.name]
        local = _local_fmus.get(digest)
        if local is None:  # a process that runs the task without the plugin: the client's file
            local = inst.fmu
        instances.append(replace(inst, fmu=local))
    return replace(spec.scenario, instances=tuple(instances))


def _worker_name() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except ValueError:  # not inside a Dask worker (a plain loop)
        return f"pid {os.getpid()}"


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` and return its row: ``index``, ``key``, the varied values, one value per
    metric, ``ok``, ``status`` (completed, stopped by FMU, failed, time limit), ``error``,
    ``wall_time_s`` [s], ``worker``; plus ``series`` (the record array) when asked.

    Every failure of the run is a row, not an exception: an FMU error or a non-finite value
    (``failed``, with the master's message), the wall-clock limit (``time limit``), or a
    non-finite metric (``ok`` false, the metric named in ``error``). ``ok`` is true only for
    a completed run whose metrics are all finite and within the criterion.
    """
    from .master import run

    clock = time.perf_counter()

    row: dict[str, Any] = {"index": spec.index, "key": spec.key, **spec.values}
    values = {m.name: math.nan for m in spec.metrics}
    status, error, series = FAILED, "", None
    try:
        result = run(_localised(spec), deadline=clock + spec.time_limit,
                     fmus=_extracted.get(plugin_name(spec.fmu_sha256.values())))
        status = COMPLETED if result.metadata["status"] == "completed" else STOPPED
        error = result.metadata.get("reason", "")
        series = result.data
        values = {m.name: m(series) for m in spec.metrics}
        bad = [f"{name} = {v!r}" for name, v in values.items() if not math.isfinite(v)]
        if bad:
            error = "; ".join(filter(None, [error, f"non-finite metric {', '.join(bad)}"]))
    except TimeLimit as err:
        status = TIME_LIMIT  # the master's "wall-clock deadline passed at t = ... s of ... s"
        error = (f"wall-clock limit of {spec.time_limit:g} s reached at "
                 f"{str(err).removeprefix('wall-clock deadline passed at ')}")
    except (InputError, RunError) as err:
        status, error = FAILED, str(err)
    row.update(values)
    row.update(ok=status == COMPLETED and passes(values, spec.criterion), status=status,
               error=error, wall_time_s=time.perf_counter() - clock, worker=_worker_name())
    if spec.keep_series and series is not None:
        row["series"] = series
    return row
