"""Run one FMU on its own with fixed communication steps, in FMPy or in libcosim.

Inputs and parameters are held at the given start values; the chosen outputs are sampled
after every step. The same run in the two importers must give the same numbers: this is how
our FMUs are checked against a second, independent FMI implementation (libcosim).
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from .fmu_info import FmuInfo
from .fmu_logging import LogSink, callbacks_for


class FmuRunError(RuntimeError):
    """An FMI call failed; the message carries the FMU's own error messages."""


@dataclass(frozen=True)
class SingleRun:
    """What to run: the FMU, start values by name, step [s], number of steps, outputs."""

    fmu: FmuInfo
    outputs: tuple[str, ...]
    step: float = 1e-3
    steps: int = 1000
    start_values: dict[str, float | bool] = field(default_factory=dict)


def _split(run: SingleRun):
    reals, bools = {}, {}
    for name, value in run.start_values.items():
        var = run.fmu.variable(name)
        (bools if var.type == "Boolean" else reals)[var.valueReference] = value
    return reals, bools


def run_with_fmpy(run: SingleRun, instance_name: str = "single", sink: LogSink | None = None,
                  on_row: Callable[[np.ndarray], None] | None = None) -> np.ndarray:
    """Rows (t, outputs...) at t = 0, h, ..., steps*h, stepped through FMPy's FMU2Slave.

    ``on_row`` receives each row as soon as it is computed (a recorder writes it out), so a
    failure loses nothing already computed. A failing FMI call raises FmuRunError with the
    FMU's logged errors (also kept in ``sink``).
    """
    on_row = on_row or (lambda row: None)
    md = run.fmu.description
    sink = sink if sink is not None else LogSink()
    callbacks = callbacks_for(sink)
    reals, bools = _split(run)
    out_refs = [run.fmu.variable(n).valueReference for n in run.outputs]
    unzipdir = extract(str(run.fmu.path))
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=instance_name)
        try:
            slave.instantiate(callbacks=callbacks)
        except Exception:
            raise FmuRunError(f"{run.fmu.path}: FMU {run.fmu.name} could not be instantiated: "
                              f"{'; '.join(sink.errors()) or 'no message'}") from None
        try:
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            if reals:
                slave.setReal(list(reals), list(reals.values()))
            if bools:
                slave.setBoolean(list(bools), list(bools.values()))
            slave.exitInitializationMode()
            rows = np.empty((run.steps + 1, len(out_refs) + 1))
            rows[0] = [0.0, *slave.getReal(out_refs)]
            on_row(rows[0])
            for k in range(run.steps):
                slave.doStep(currentCommunicationPoint=k * run.step,
                             communicationStepSize=run.step)
                rows[k + 1] = [(k + 1) * run.step, *slave.getReal(out_refs)]
                on_row(rows[k + 1])
            slave.terminate()
        except FMICallException as err:
            raise FmuRunError(f"{run.fmu.path}: FMU {run.fmu.name}: {err}: "
                              f"{'; '.join(sink.errors()) or 'no message'}") from None
        finally:
            slave.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return rows


def run_with_libcosim(run: SingleRun, instance_name: str = "single") -> np.ndarray:
    """The same rows as :func:`run_with_fmpy`, computed by libcosim (libcosimpy)."""
    from libcosimpy.CosimEnums import CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    step_ns = round(run.step * 1e9)
    if abs(step_ns * 1e-9 - run.step) > 1e-15:
        raise ValueError(f"step {run.step!r} s is not a whole number of nanoseconds (libcosim)")
    reals, bools = _split(run)
    out_refs = [run.fmu.variable(n).valueReference for n in run.outputs]
    execution = CosimExecution.from_step_size(step_ns)
    index = execution.add_local_slave(CosimLocalSlave(str(run.fmu.path), instance_name))
    for ref, value in reals.items():
        execution.real_initial_value(index, ref, float(value))
    for ref, value in bools.items():
        execution.boolean_initial_value(index, ref, bool(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = np.empty((run.steps + 1, len(out_refs) + 1))
    execution.step(1)  # libcosim initialises on its first step
    rows[1] = [run.step, *observer.last_real_values(index, out_refs)]
    for k in range(1, run.steps):
        execution.step(1)
        rows[k + 1] = [(k + 1) * run.step, *observer.last_real_values(index, out_refs)]
    if CosimExecutionState(execution.status().state) == CosimExecutionState.ERROR:
        raise RuntimeError(f"libcosim stopped with an error running {run.fmu.path}")
    rows[0] = np.nan  # libcosim exposes no values before its first step
    return rows
