"""fmu-manipulation-toolbox's FMU container (``fmucontainer``) of a scenario, driven by FMPy.

:func:`build_container` packs a one-rate scenario's FMUs into one container FMU with
``fmu_manipulation_toolbox.assembly.AssemblyNode`` (the API behind the ``fmucontainer``
command): the scenario's connections as links, its start values, its recorded variables as
the container's outputs, the container's own step = the base step. Its C runtime steps the
embedded FMUs inside the container's fmi2DoStep, all of them on the previous step's outputs
(its default, parallel scheduling: our Jacobi) or, with ``sequential``, one after the other in
the order given. :func:`run_container` steps it with FMPy's ``FMU2Slave`` from Python, reading
the outputs every record interval.
"""
from __future__ import annotations

import multiprocessing
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim.scenario import Scenario


def _port(text: str) -> str:
    return text.replace(".", "__")


def build_container(scenario: Scenario, folder: Path, sequential: bool = False) -> Path:
    """``folder/container.fmu`` embedding the FMUs of ``scenario`` (one rate, each FMU file
    used by one instance, no factor/offset); the instances in scenario order."""
    from fmu_manipulation_toolbox.assembly import AssemblyNode

    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for inst in scenario.instances:
        if inst.step not in (None, scenario.step):
            raise ValueError(f"instance {inst.name}: the container steps every FMU at its own step")
        files[inst.name] = Path(inst.fmu).name
        shutil.copy(inst.fmu, folder / files[inst.name])
    if len(set(files.values())) != len(files):
        raise ValueError("each instance needs an FMU file of its own here")
    node = AssemblyNode("container.fmu", step_size=scenario.step, sequential=sequential,
                        auto_link=False, auto_input=False, auto_output=False)
    for inst in scenario.instances:
        node.add_fmu(files[inst.name])
        for name, value in inst.parameters.items():
            node.add_start_value(files[inst.name], name, repr(value))
    for c in scenario.connections:
        if c.factor != 1.0 or c.offset != 0.0:
            raise ValueError(f"connection {c}: the container has no factor/offset")
        node.add_link(files[c.source[0]], c.source[1], files[c.target[0]], c.target[1])
    for text in scenario.record:
        instance, _, variable = text.partition(".")
        node.add_output(files[instance], variable, _port(text))
    node.make_fmu(folder)
    return folder / "container.fmu"


def run_container(container: Path, scenario: Scenario) -> dict[str, np.ndarray]:
    """Step ``container`` from the start to the stop time of ``scenario`` with FMPy; returns
    the recorded columns by name (``time`` and ``instance.variable``), a row at the start and
    one every record interval."""
    md = read_model_description(str(container))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    vrs = [refs[_port(text)] for text in scenario.record]
    unzipped = extract(str(container))
    try:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="container")
        fmu.instantiate()
        fmu.setupExperiment(startTime=scenario.start_time, stopTime=scenario.stop_time)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        h, t0 = scenario.step, scenario.start_time
        n_steps = round((scenario.stop_time - t0) / h)
        every = round(scenario.record_interval / h) if scenario.record_interval else 1
        rows = [[t0, *fmu.getReal(vrs)]]
        do_step, get_real = fmu.doStep, fmu.getReal
        for k in range(n_steps):
            do_step(t0 + k * h, h)
            if (k + 1) % every == 0:
                rows.append([t0 + (k + 1) * h, *get_real(vrs)])
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    data = np.array(rows)
    return {name: data[:, j] for j, name in enumerate(["time", *scenario.record])}


def _timed_runs(container: Path, scenario: Scenario, repeat: int):
    best, data = float("inf"), None
    for _ in range(repeat):
        started = time.perf_counter()
        data = run_container(container, scenario)
        best = min(best, time.perf_counter() - started)
    return best, data


def run_container_apart(container: Path, scenario: Scenario, repeat: int = 1):
    """:func:`run_container` ``repeat`` times in a fresh (spawned) process: (best wall time
    [s] measured there, recorded columns). In the benchmark's own process, after the other
    runs, the container's fmi2Instantiate crashed (a segmentation fault inside the container
    runtime, not investigated further), while it runs alone without fault."""
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        return pool.submit(_timed_runs, container, scenario, repeat).result()
