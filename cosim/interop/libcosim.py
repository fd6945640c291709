"""Run scenarios and SSP files in libcosim (libcosimpy), the second, independent master.

Used to check our master against libcosim and to compare their speed. libcosim's fixed-step
algorithm is a Jacobi scheme; :func:`run_in_libcosim` builds the execution from one of our
scenarios at one step for all instances and without unit conversions,
:func:`run_ssp_in_libcosim` loads an SSP file (ours or another tool's) as libcosim reads it.
"""
from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path

import numpy as np

from ..errors import InputError, RunError
from ..fmu_archive import fmu_file
from ..fmu_info import read_fmu, start_value
from ..scenario import Scenario, check_experiment, multiple


def quiet_libcosim() -> None:
    """Lower libcosim's logging (verbose by default) to errors."""
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)


def step_and_observe(execution, observer, record: list[tuple[int, list[int]]], steps: int,
                     step: float, every: int = 1) -> np.ndarray:
    """Step ``execution`` ``steps`` times; rows (t, recorded values...) after every ``every``-th.

    libcosim initialises on its first step and makes that step too, so the row after step k
    is the state at t = k * step, as in our master (there is no row for the start time).
    """
    from libcosimpy.CosimEnums import CosimExecutionState
    from libcosimpy._internal import get_last_error_message

    width = 1 + sum(len(refs) for _, refs in record)
    rows = np.empty((steps // every, width))
    for k in range(steps):
        if not execution.step(1):
            raise RunError(f"libcosim step {k + 1} failed: {get_last_error_message()}")
        if (k + 1) % every:
            continue
        row = [(k + 1) * step]
        for index, refs in record:
            row.extend(observer.last_real_values(index, refs))
        rows[(k + 1) // every - 1] = row
    if CosimExecutionState(execution.status().state) == CosimExecutionState.ERROR:
        raise RunError(f"libcosim stopped with an error: {get_last_error_message()}")
    return rows


def run_in_libcosim(scenario: Scenario) -> np.ndarray:
    """Rows (t, recorded variables...) at t = step, 2 step, ... for ``scenario`` in libcosim.

    libcosim loads FMUs from files: an instance whose FMU is an entry of an SSP archive
    (``Instance.member``) runs from a private temporary copy, removed after the run.

    Raises
    ------
    InputError
        Per-instance steps, declared conversions, an unknown variable or a bad FMU.
    RunError
        A libcosim step failed.
    """
    with ExitStack() as copies:
        files: dict[tuple[Path, str | None], Path] = {}
        for inst in scenario.instances:
            key = (Path(inst.fmu), inst.member)
            if key not in files:
                files[key] = copies.enter_context(fmu_file(*key))
        return _run_files(scenario, {i.name: files[(Path(i.fmu), i.member)] for i in scenario.instances})


def _run_files(scenario: Scenario, files: dict[str, Path]) -> np.ndarray:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    quiet_libcosim()
    step_ns = round(scenario.step * 1e9)
    execution = CosimExecution.from_step_size(step_ns)
    set_initial = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
                   "Boolean": execution.boolean_initial_value}
    infos, index = {}, {}
    for inst in scenario.instances:
        if inst.step not in (None, scenario.step):
            raise InputError(f"{scenario.source}: instance {inst.name}: per-instance steps "
                             "are not supported by this libcosim runner")
        infos[inst.name] = read_fmu(inst.fmu, inst.member)
        index[inst.name] = execution.add_local_slave(CosimLocalSlave(str(files[inst.name]), inst.name))
        for name, value in inst.parameters.items():
            var, typed = start_value(infos[inst.name], name, value,
                                     f"{scenario.source}: instance {inst.name}")
            set_initial[var.type](index[inst.name], var.valueReference, typed)
    for conn in scenario.connections:
        if conn.converts:
            raise InputError(f"{scenario.source}: connection {conn}: libcosim connections "
                             "take no factor/offset")
        (a, x), (b, y) = conn.source, conn.target
        execution.connect_real_variables(index[a], infos[a].variable(x).valueReference,
                                         index[b], infos[b].variable(y).valueReference)
    record: dict[str, list[int]] = {}
    for text in scenario.record:
        inst, _, var = text.partition(".")
        record.setdefault(inst, []).append(infos[inst].variable(var).valueReference)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    timing = check_experiment(scenario)
    return step_and_observe(execution, observer, [(index[n], refs) for n, refs in record.items()],
                            timing.n_steps, scenario.step, timing.record_every)


def run_ssp_in_libcosim(ssp_path: Path, step: float, stop_time: float,
                        record: list[tuple[str, str]]) -> np.ndarray:
    """Run an .ssp (or .ssd) in libcosim; rows (t, recorded values...) after each base step.

    Rows are at t = start + step, start + 2 step, ..., stop_time (libcosim shows no values
    before its first step, which is also when it initialises). ``step`` [s] must be a whole
    number of nanoseconds; it replaces the file's OSP base step, while each component's
    ``osp:StepSizeHint`` still sets its own step (decimation factor).

    What libcosim does, read from its sources (ssp_loader.cpp, ssp_parser.cpp,
    fixed_step_algorithm.cpp, slave_simulator.cpp) and checked against our master:

    * Start values from the first parameter set of each component are set in the
      instantiated state, before fmi2SetupExperiment/fmi2EnterInitializationMode (ours set
      them in initialisation mode; our FMUs give the same result either way).
    * Initialisation: in initialisation mode it runs N rounds (N = number of FMUs plus
      functions) of "set inputs, get outputs, transfer along every connection", then sets
      the inputs once more, calls fmi2ExitInitializationMode, gets the outputs and transfers
      them. Our master makes one Gauss-Seidel pass in initialisation mode and another after
      leaving it; for FMUs whose initial outputs settle within those passes (no algebraic
      loop, as the master requires) both hand the same inputs to the first step.
    * Stepping is Jacobi: every due FMU receives the values transferred after the previous
      step (inputs are cached and set just before fmi2DoStep), all step in parallel, then the
      outputs are read and transferred. A linear transformation is a libcosim function
      computed right after the transfer, in the same step, so it adds no delay. With equal
      steps this is our master's "jacobi", call for call.
    * Times are integer nanoseconds, and fmi2DoStep gets ``currentCommunicationPoint =
      double(t_k)`` and ``communicationStepSize = double(t_k + h) - double(t_k)``: a
      difference of two rounded times, not h. From t = 8 ms on (at h = 1 ms) this step size
      is h +- 1 ulp of t (e.g. 0.0009999999999999992), whereas our master passes h itself.
      That is the only difference from our master: the results are bit-identical up to the
      first step where the two step sizes differ and then agree to ~1e-15 (the RK4 plants
      integrate over a step size 1e-16 off).
    * Multi-rate (StepSizeHint = m base steps): an FMU steps once every m base steps with
      step m h; a connection is transferred only at multiples of lcm(m_source, m_target)
      base steps, and only from an FMU that has finished its step. When the periods divide
      one another (1 and 2, 2 and 4) this equals our master, which publishes a slow FMU's
      outputs at the end of its step. When they do not (2 and 3), libcosim holds the value
      until the lcm (6 base steps) although the target steps at 3, while our master hands it
      over at the target's next step; the results then differ from the first lcm on.
    * Seconds in the SSD are converted to ns with truncation (see the module docstring).
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    ssp_path = Path(ssp_path)
    if not ssp_path.exists():
        raise InputError(f"{ssp_path}: SSP file not found")
    step_ns = round(step * 1e9)
    if step_ns < 1 or abs(step_ns * 1e-9 - step) > 1e-15 * max(1.0, step):
        raise InputError(f"{ssp_path}: step {step!r} s is not a whole number of nanoseconds "
                         "(libcosim counts time in ns)")
    quiet_libcosim()
    try:
        execution = CosimExecution.from_ssp_file(str(ssp_path), step_ns)
    except AssertionError:
        raise InputError(f"{ssp_path}: libcosim could not load it: "
                         f"{get_last_error_message()}") from None
    start = execution.status().current_time * 1e-9
    n_steps = multiple(str(ssp_path), "stop_time - start time", stop_time - start, step)
    plan: list[tuple[int, list[int]]] = []
    for inst, var in record:
        index = execution.slave_index_from_instance_name(inst)
        if index is None:
            raise InputError(f"{ssp_path}: record {inst}.{var}: libcosim has no component {inst!r}")
        refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        if var not in refs:
            raise InputError(f"{ssp_path}: record {inst}.{var}: component {inst} has no "
                             f"variable {var!r}")
        if plan and plan[-1][0] == index:
            plan[-1][1].append(refs[var])
        else:
            plan.append((index, [refs[var]]))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = step_and_observe(execution, observer, plan, n_steps, step)
    rows[:, 0] += start
    return rows
