"""The scenarios a report needs, run through :func:`cosim.master.run` into a cache folder.

Each scenario runs into ``<cache>/<name>/`` (a result folder of :mod:`cosim.run_folder`). A
run is reused when its key matches and it ended ``completed`` or ``stopped by FMU``; a run
that failed, was interrupted, or whose key differs (stale) is run again. The key
(:func:`run_key`) is the SHA-256 of the resolved scenario (:func:`cosim.results.scenario_dict`
with each FMU path replaced by the FMU file's SHA-256), of every FMU file's SHA-256, and of
the package's version and commit; it is written to ``<cache>/<name>/report-key.txt`` once the
run ended well. A change to uncommitted code leaves the commit as it was: ``--rerun`` then.
"""
from __future__ import annotations

import hashlib
import json
import time
import tomllib
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Callable

from cosim import scenario as scenarios
from cosim.errors import CosimError, InputError
from cosim.results import Result, load_results, scenario_dict, sha256

from .provenance import commit

KEY_FILE = "report-key.txt"
#: Statuses of a run that can be shown (and reused).
REUSABLE = ("completed", "stopped by FMU")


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


def _reusable(folder: Path, key: str) -> Result | None:
    key_file = folder / KEY_FILE
    if not key_file.is_file() or key_file.read_text().strip() != key:
        return None
    try:
        result = load_results(folder)
    except (CosimError, OSError, ValueError):
        return None
    return result if result.metadata.get("status") in REUSABLE else None


def run_scenario(name: str, cache: Path, fmu_dir: Path, rerun: bool = False,
                 progress: Callable[[int, int], None] | None = None) -> ScenarioRun:
    """Run scenario ``name`` (a shipped name or a path) into ``cache/<stem>``, or reuse it.

    Parameters
    ----------
    name : str
        What :func:`cosim.scenario.find` accepts.
    cache : Path
        The cache folder; the run goes to ``cache/<scenario file stem>``.
    fmu_dir : Path
        Where FMUs named without a path are.
    rerun : bool
        Run even when an up-to-date result is there.
    progress : callable, optional
        ``progress(done, total)`` in base steps (:func:`cosim.master.run`).

    Returns
    -------
    ScenarioRun
        Its ``error`` names what failed (a bad scenario, a failed run); not raised, so the
        other sections still build. :class:`cosim.errors.Interrupted` is raised.
    """
    from cosim import master
    from cosim.errors import Interrupted

    clock = time.perf_counter()
    folder = cache / Path(name).stem
    try:
        loaded = scenarios.load(scenarios.find(name), fmu_dir)
        key = run_key(loaded)
        if not rerun and (reused := _reusable(folder, key)) is not None:
            return ScenarioRun(name, folder, reused, True, float(reused.metadata["wall_time_s"]))
        (folder / KEY_FILE).unlink(missing_ok=True)
        result = master.run(loaded, folder, progress=progress)
    except Interrupted:
        raise
    except CosimError as err:
        return ScenarioRun(name, folder, None, False, time.perf_counter() - clock,
                           f"{type(err).__name__}: {err}")
    (folder / KEY_FILE).write_text(key + "\n")
    return ScenarioRun(name, folder, load_results(folder), False,
                       float(result.metadata["wall_time_s"]))
