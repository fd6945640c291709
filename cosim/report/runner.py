"""The scenarios a report needs, run through :func:`cosim.master.run` into a cache folder.

Each scenario runs into ``<cache>/<name>/`` (a result folder of :mod:`cosim.run_folder`;
:func:`folder_name`). A run is reused when its record holds (:mod:`cosim.report.cache_entry`:
its key, the SHA-256 of its ``results.csv`` and ``run.json``, their content) and it ended
``completed`` or ``stopped by FMU``; otherwise it is run again, and the caller is told why in
one line. The key (:func:`run_key`) is the SHA-256 of the resolved scenario
(:func:`cosim.results.scenario_dict` with each FMU path replaced by the FMU file's SHA-256), of
every FMU file's SHA-256, and of the package's version and commit; it is recorded once the run
ended well. A change to uncommitted code leaves the commit as it was: ``--rerun`` then.
"""
from __future__ import annotations

import hashlib
import json
import os
import stat
import time
import tomllib
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Callable

from cosim import scenario as scenarios
from cosim.errors import CosimError, InputError
from cosim.results import Result, load_results, scenario_dict, sha256
from cosim.run_folder import METADATA, RESULTS

from .cache_entry import RECORD, Stale, reusable, write_record
from .folders import Folder
from .provenance import commit


@dataclass(frozen=True)
class ScenarioRun:
    """How a scenario's run went: its result (None if it failed), whether it was reused,
    the run's wall time [s] (from its run.json, or until it failed) and the error message."""

    name: str
    folder: Path
    result: Result | None
    reused: bool
    wall_time_s: float
    error: str | None = None


def folder_name(name: str) -> str:
    """The cache folder of scenario ``name``: a shipped scenario's name, or for a path its
    file's stem and the start of the SHA-256 of its absolute path (two files of one stem in
    different folders do not share a folder)."""
    path = Path(name)
    if not path.suffix and not path.exists():
        return name
    return f"{path.stem}-{hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:8]}"


def run_key(loaded: scenarios.Scenario) -> str:
    """The cache key of a loaded scenario (module docstring)."""
    data = scenario_dict(loaded)
    fmus = {}
    for inst, entry in zip(loaded.instances, data["instances"]):
        fmus[inst.name] = sha256(inst.fmu, inst.member)
        entry["fmu"] = fmus[inst.name]
    try:
        version = metadata.version("uams-cosim")
    except metadata.PackageNotFoundError:
        version = "not installed"
    text = json.dumps({"scenario": data, "fmus": fmus, "version": version,
                       "commit": commit().sha}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def missing_fmus(name: str, fmu_dir: Path) -> list[str]:
    """The built FMUs (named without a path) scenario ``name`` uses that ``fmu_dir`` lacks.

    A scenario that cannot be read gives [] here: its run reports what is wrong with it.
    """
    try:
        path = scenarios.find(name)
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        texts = [entry["fmu"] for entry in data["instances"].values()]
    except (CosimError, OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError,
            TypeError, AttributeError):
        return []
    missing = []
    for text in texts:
        try:
            scenarios.resolve_fmu(text, path.parent, fmu_dir, str(path))
        except InputError:
            if isinstance(text, str) and "/" not in text and not text.endswith(".fmu"):
                missing.append(text)
    return missing


def _cached(cache: Folder, name: str, key: str) -> tuple[Result | None, str | None]:
    """The reusable run in ``cache/name``, or None and why not (None: nothing is cached)."""
    folder = cache.child(name, "cache folder", create=False)
    if folder is None:
        return None, None
    with folder:
        try:
            return reusable(folder, key), None
        except Stale as why:
            return None, str(why)


def _forget(cache: Folder, name: str) -> None:
    """Remove the record of ``cache/name`` (the run there is about to be replaced), and a
    ``results.csv`` or ``run.json`` there that is not a regular file or folder (a FIFO, a
    link: the cache is the report's own, where a result folder would refuse them)."""
    folder = cache.child(name, "cache folder", create=False)
    if folder is not None:
        with folder:
            folder.remove_file(RECORD)
            for entry in (RESULTS, METADATA):
                try:
                    mode = os.stat(entry, dir_fd=folder.fd, follow_symlinks=False).st_mode
                except FileNotFoundError:
                    continue
                if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
                    folder.remove_file(entry)


def _remember(cache: Folder, name: str, key: str) -> None:
    with cache.child(name, "cache folder") as folder:
        write_record(folder, key)


def run_scenario(name: str, cache: Folder, fmu_dir: Path, rerun: bool = False,
                 progress: Callable[[float, float], None] | None = None,
                 notice: Callable[[str], None] | None = None) -> ScenarioRun:
    """Run scenario ``name`` (a shipped name or a path) into its cache folder, or reuse it.

    Parameters
    ----------
    name : str
        What :func:`cosim.scenario.find` accepts.
    cache : Folder
        The cache folder (:func:`cosim.report.folders.open_folder`); the run goes to
        ``cache/<folder_name(name)>``.
    fmu_dir : Path
        Where FMUs named without a path are.
    rerun : bool
        Run even when an up-to-date result is there.
    progress : callable, optional
        ``progress(t, stop_time)`` in simulated seconds: at the start of a run (``t`` the
        start time), every 1000 base steps (:func:`cosim.master.run`) and at its end (the
        time reached). Not called for a reused run.
    notice : callable, optional
        Given one line when a cached run is there but cannot be reused: its folder, why, and
        that the scenario runs again.

    Returns
    -------
    ScenarioRun
        Its ``error`` names what failed (a bad scenario, a failed run); not raised, so the
        other sections still build. :class:`cosim.errors.Interrupted` is raised.

    Raises
    ------
    InputError
        The run ended well but its record cannot be written in the cache.
    """
    from cosim import master
    from cosim.errors import Interrupted

    clock = time.perf_counter()
    folder_of = folder_name(name)
    folder = cache.path / folder_of
    try:
        loaded = scenarios.load(scenarios.find(name), fmu_dir)
        key = run_key(loaded)
        if not rerun:
            reused, why = _cached(cache, folder_of, key)
            if reused is not None:
                return ScenarioRun(name, folder, reused, True, float(reused.metadata["wall_time_s"]))
            if why is not None and notice is not None:
                notice(f"cosim report: cached run {folder}: {why}; running {Path(name).stem} again")
        _forget(cache, folder_of)
        start, stop = loaded.start_time, loaded.stop_time
        if progress is not None:
            progress(start, stop)
        result = master.run(loaded, folder, progress=None if progress is None else (
            lambda done, total: progress(start + (stop - start) * done / total, stop)))
    except Interrupted:
        raise
    except CosimError as err:
        return ScenarioRun(name, folder, None, False, time.perf_counter() - clock,
                           f"{type(err).__name__}: {err}")
    _remember(cache, folder_of, key)
    if progress is not None:
        progress(float(result.metadata["time_reached"]), stop)
    return ScenarioRun(name, folder, load_results(folder), False,
                       float(result.metadata["wall_time_s"]))
