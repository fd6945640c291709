"""Run one FMU on its own with fixed communication steps, in FMPy or in libcosim.

Inputs and parameters are held at the given start values; the chosen outputs are sampled
after every step. The same run in the two importers must give the same numbers: this is how
our FMUs are checked against a second, independent FMI implementation (libcosim).
"""
from __future__ import annotations

from contextlib import suppress
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from fmpy.fmi1 import FMICallException

from .errors import RunError
from .fmu_archive import BinaryLoadError, load_binary, open_fmu, remove_extracted
from .fmu_info import FmuInfo, start_value
from .fmu_logging import LogSink, callbacks_for


@dataclass(frozen=True)
class SingleRun:
    """What to run: the FMU, start values by name, step [s], number of steps, outputs."""

    fmu: FmuInfo
    outputs: tuple[str, ...]
    step: float = 1e-3
    steps: int = 1000
    start_values: dict[str, float | bool] = field(default_factory=dict)


def _typed_start_values(run: SingleRun) -> dict[str, dict[int, float | int | bool]]:
    """The start values checked and converted (see :func:`cosim.fmu_info.start_value`), by
    type ("Real", "Integer", "Boolean") and value reference."""
    typed: dict[str, dict[int, float | int | bool]] = {"Real": {}, "Integer": {}, "Boolean": {}}
    where = f"{run.fmu.path}: FMU {run.fmu.name}"
    for name, value in run.start_values.items():
        var, converted = start_value(run.fmu, name, value, where)
        typed[var.type][var.valueReference] = converted
    return typed


def run_with_fmpy(run: SingleRun, instance_name: str = "single", sink: LogSink | None = None,
                  on_row: Callable[[np.ndarray], None] | None = None) -> np.ndarray:
    """Rows (t, outputs...) at t = 0, h, ..., steps*h, stepped through FMPy's FMU2Slave.

    ``on_row`` receives each row as soon as it is computed (a recorder writes it out), so a
    failure loses nothing already computed. A failing FMI call raises RunError with the
    FMU's logged errors (also kept in ``sink``).
    """
    on_row = on_row or (lambda row: None)
    sink = sink if sink is not None else LogSink()
    callbacks = callbacks_for(sink)
    typed = _typed_start_values(run)
    out_refs = [run.fmu.variable(n).valueReference for n in run.outputs]
    _, unzipdir = open_fmu(run.fmu.path)
    try:
        try:
            slave = load_binary(run.fmu, unzipdir, instance_name)
        except BinaryLoadError as err:
            raise RunError(f"{run.fmu.path}: FMU {run.fmu.name}: cannot load its binary: "
                           f"{err}") from None
        try:
            slave.instantiate(callbacks=callbacks)
        except Exception:
            with suppress(Exception):  # unloading must not hide the instantiation error
                slave.freeLibrary()
            raise RunError(f"{run.fmu.path}: FMU {run.fmu.name} could not be instantiated: "
                           f"{'; '.join(sink.errors()) or 'no message'}") from None
        try:
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            for setter, values in ((slave.setReal, typed["Real"]), (slave.setInteger, typed["Integer"]),
                                   (slave.setBoolean, typed["Boolean"])):
                if values:
                    setter(list(values), list(values.values()))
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
            raise RunError(f"{run.fmu.path}: FMU {run.fmu.name}: {err}: "
                           f"{'; '.join(sink.errors()) or 'no message'}") from None
        finally:
            slave.freeInstance()
    finally:
        remove_extracted(unzipdir)
    return rows


def run_with_libcosim(run: SingleRun, instance_name: str = "single") -> np.ndarray:
    """The same rows as :func:`run_with_fmpy`, computed by libcosim (libcosimpy).

    libcosim exposes no values before its first step (when it initialises): row 0 is NaN.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    from .libcosim_run import quiet_libcosim, step_and_observe

    quiet_libcosim()
    step_ns = round(run.step * 1e9)
    if abs(step_ns * 1e-9 - run.step) > 1e-15:
        raise ValueError(f"step {run.step!r} s is not a whole number of nanoseconds (libcosim)")
    typed = _typed_start_values(run)
    out_refs = [run.fmu.variable(n).valueReference for n in run.outputs]
    execution = CosimExecution.from_step_size(step_ns)
    index = execution.add_local_slave(CosimLocalSlave(str(run.fmu.path), instance_name))
    for kind, set_initial in (("Real", execution.real_initial_value),
                              ("Integer", execution.integer_initial_value),
                              ("Boolean", execution.boolean_initial_value)):
        for ref, value in typed[kind].items():
            set_initial(index, ref, value)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = np.empty((run.steps + 1, len(out_refs) + 1))
    rows[0] = np.nan
    rows[1:] = step_and_observe(execution, observer, [(index, out_refs)], run.steps, run.step)
    return rows
