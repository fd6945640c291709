"""The co-simulation master: fixed communication steps over FMPy's FMU2Slave.

``run(scenario)`` instantiates every FMU, sets its start values, initialises with values
propagated through the connections, then steps with the chosen algorithm:

* ``jacobi``: every due FMU takes its inputs from the outputs of the previous communication
  point, then all step;
* ``gauss-seidel``: FMUs step one after another in :func:`cosim.wiring.gauss_seidel_order`,
  each taking the outputs its producers have just computed.

Each instance steps every ``m`` base steps (``m`` = its step / the base step) with step ``m h``
and holds its inputs over that step (zero-order hold); its outputs reach the others when the
global time reaches the end of its step (see :func:`_execute`). The loop uses preallocated ctypes
arrays and the FMUs' own fmi2 functions: no allocation, name lookup or dict building per step.
A failing FMI call, an FMU error message or a non-finite output stops the run with a
RunError naming the instance (and variable); what was recorded stays on disk.
"""
from __future__ import annotations

import ctypes
import math
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from .csv_recorder import CsvRecorder
from .fmu_archive import BinaryLoadError, load_binary, open_fmu, remove_extracted
from .errors import InputError, RunError
from .fmu_info import FmuInfo, start_value
from .fmu_logging import STATUS, LogSink, callbacks_for
from .results import Result, scenario_dict, sha256, versions, write_metadata
from .scenario import Scenario, check_experiment, multiple
from .wiring import Link, check_links, gauss_seidel_order

FMI_OK_OR_WARNING = 1
Real = ctypes.c_double
VR = ctypes.c_uint


def _array(kind, values):
    return (kind * max(1, len(values)))(*values)


@dataclass
class Slave:
    """A running instance: its FMU, its due period and the arrays its loop reuses."""

    name: str
    info: FmuInfo
    fmu: FMU2Slave
    period: int
    out_names: list[str] = field(default_factory=list)
    # per input: (source slave, position in its outputs, factor, offset)
    sources: list[tuple["Slave", int, float, float]] = field(default_factory=list)
    in_refs: object = None
    in_values: object = None
    out_refs: object = None
    out_values: object = None

    def bind(self, inputs: list[int]) -> None:
        """Fix the arrays used in the loop."""
        self.n_in, self.n_out = len(inputs), len(self.out_names)
        self.in_refs, self.in_values = _array(VR, inputs), _array(Real, [0.0] * self.n_in)
        self.out_refs = _array(VR, [self.info.variable(n).valueReference for n in self.out_names])
        self.out_values = _array(Real, [0.0] * self.n_out)

    def bind_functions(self, sink: LogSink, h: float) -> None:
        """After instantiation: closures over the raw fmi2 functions and the arrays, so the
        loop does no attribute or name lookup: ``pull`` (inputs from the producers' outputs),
        ``advance`` (fmi2DoStep over this instance's step) and ``push`` (read the outputs)."""
        dll, c = self.fmu.dll, self.fmu.component
        set_real, get_real, do_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
        set_real.restype = get_real.restype = do_step.restype = ctypes.c_int
        do_step.argtypes = [ctypes.c_void_p, Real, Real, ctypes.c_int]
        self.c, self.get_real = c, get_real
        name, n_in, n_out, step = self.name, self.n_in, self.n_out, self.period * h
        in_refs, in_values, out_refs, out_values = self.in_refs, self.in_values, self.out_refs, self.out_values
        copies = [(j, src.out_values, pos) for j, (src, pos, f, o) in enumerate(self.sources)
                  if f == 1.0 and o == 0.0]
        scaled = [(j, src.out_values, pos, f, o) for j, (src, pos, f, o) in enumerate(self.sources)
                  if not (f == 1.0 and o == 0.0)]

        def pull(t):
            for j, values, pos in copies:
                in_values[j] = values[pos]
            for j, values, pos, factor, offset in scaled:
                in_values[j] = factor * values[pos] + offset
            if n_in and set_real(c, in_refs, n_in, in_values) > FMI_OK_OR_WARNING:
                raise RunError(_failure(sink, name, "fmi2SetReal", "Error", t))

        def advance(t):
            status = do_step(c, t, step, 1)
            if status > FMI_OK_OR_WARNING:
                raise RunError(_failure(sink, name, "fmi2DoStep", _status_name(status), t))

        def push(t):
            if not n_out:
                return
            if get_real(c, out_refs, n_out, out_values) > FMI_OK_OR_WARNING:
                raise RunError(_failure(sink, name, "fmi2GetReal", "Error", t))
            total = sum(out_values)
            if total - total != 0.0:  # some output is NaN or infinite (or the sum overflowed)
                bad = next((k for k in range(n_out) if not math.isfinite(out_values[k])), None)
                if bad is None:
                    return
                raise RunError(f"instance {name}: output {self.out_names[bad]} became "
                                  f"{out_values[bad]!r}" + ("" if t is None else f" at t = {t:.9g} s"))

        self.pull, self.advance, self.push = pull, advance, push


def run(scenario: Scenario, out_dir: str | Path | None = None,
        progress: Callable[[int, int], None] | None = None, echo_log: bool = False) -> Result:
    """Run ``scenario``; record to ``out_dir`` (results.csv, run.json) when given.

    Returns the recorded values as data. ``progress(done, total)`` is called every 1000 base
    steps. Raises InputError for a bad scenario or FMU, RunError when the run fails.
    """
    check_experiment(scenario)
    out = Path(out_dir) if out_dir is not None else None
    sink = LogSink(echo=echo_log)
    callbacks = callbacks_for(sink)
    slaves: dict[str, Slave] = {}
    opened: dict[str, tuple[FmuInfo, Path]] = {}
    meta = {"status": "starting", "scenario": scenario_dict(scenario), "versions": versions(),
            "algorithm": scenario.algorithm, "fmus": {}}
    recorder = None
    started = time.perf_counter()
    if out is not None:  # a new run never leaves an earlier run's results beside its own
        for stale in ("results.csv", "run.json"):
            (out / stale).unlink(missing_ok=True)
    try:
        for inst in scenario.instances:  # everything is checked before anything is instantiated
            opened[inst.name] = open_fmu(inst.fmu, inst.member)
        infos = {name: info for name, (info, _) in opened.items()}
        links = check_links(scenario, infos)
        order = gauss_seidel_order(list(infos), links, scenario.source)
        for inst in scenario.instances:
            info, unzipdir = opened[inst.name]
            period = 1 if inst.step is None else multiple(
                scenario.source, f"instance {inst.name}: step", inst.step, scenario.step)
            try:
                fmu = load_binary(info, unzipdir, inst.name)
            except BinaryLoadError as err:
                raise RunError(f"instance {inst.name}: {info.path}: FMU {info.name}: cannot load "
                                  f"its binary (fmi2Instantiate not reached): {err}") from None
            slaves[inst.name] = Slave(inst.name, info, fmu, period)
            meta["fmus"][inst.name] = {"path": str(inst.fmu), "guid": info.description.guid,
                                       "sha256": sha256(inst.fmu), "model": info.name}
        _wire(slaves, links)
        record, columns, units = _record_plan(scenario, slaves)
        for slave in slaves.values():
            _call(sink, slave.name, "fmi2Instantiate",
                  lambda: slave.fmu.instantiate(callbacks=callbacks))
            slave.bind_functions(sink, scenario.step)
        if out is not None:
            write_metadata(out / "run.json", meta | {"status": "running"})
            recorder = CsvRecorder(out / "results.csv", columns, units)
        rows = _execute(scenario, slaves, order, record, recorder, sink, progress)
        for slave in slaves.values():
            _call(sink, slave.name, "fmi2Terminate", slave.fmu.terminate)
        meta["status"] = "completed"
        return Result(np.rec.fromarrays(np.array(rows).T, names=columns), meta,
                      recorder.path if recorder else None)
    except (InputError, RunError) as err:
        meta["status"], meta["error"] = "failed", str(err)
        raise
    except BaseException as err:  # interrupted, or an unexpected fault: say so in run.json
        meta["status"], meta["error"] = "failed", f"{type(err).__name__}: {err}"
        raise
    finally:
        meta["wall_time_s"] = time.perf_counter() - started
        try:
            if recorder is not None:
                recorder.close()
            if out is not None:
                write_metadata(out / "run.json", meta)
        finally:
            _release(slaves, opened)


def _release(slaves: dict[str, Slave], opened: dict[str, tuple[FmuInfo, Path]]) -> None:
    """Free every instance (or unload a binary never instantiated) and remove the folders."""
    for slave in slaves.values():
        try:
            if getattr(slave.fmu, "component", None) is not None:
                slave.fmu.freeInstance()
            else:
                slave.fmu.freeLibrary()
        except Exception:  # freeing a failed instance must not hide the first error
            pass
    for _, unzipdir in opened.values():
        remove_extracted(unzipdir)


def _call(sink: LogSink, name: str, what: str, action: Callable, t: float | None = None):
    try:
        return action()
    except FMICallException as err:
        raise RunError(_failure(sink, name, what, _status_name(err.status), t)) from None
    except Exception as err:
        raise RunError(_failure(sink, name, what, str(err), t)) from None


def _failure(sink: LogSink, name: str, what: str, status: str, t: float | None) -> str:
    when = "" if t is None else f" at t = {t:.9g} s"
    messages = "; ".join(sink.errors(name)) or "the FMU logged no message"
    return f"instance {name}: {what} returned {status}{when}: {messages}"


def _wire(slaves: dict[str, Slave], links: list[Link]) -> None:
    for slave in slaves.values():
        slave.out_names = sorted({l.connection.source[1] for l in links
                                  if l.connection.source[0] == slave.name},
                                 key=lambda n: slave.info.variable(n).valueReference)
    for slave in slaves.values():
        inputs = []
        for link in links:
            if link.connection.target[0] != slave.name:
                continue
            src = slaves[link.connection.source[0]]
            inputs.append(link.target.valueReference)
            slave.sources.append((src, src.out_names.index(link.source.name),
                                  link.connection.factor, link.connection.offset))
        slave.bind(inputs)


@dataclass
class Recorded:
    """The recorded variables of one instance: names, and the ref/value arrays read into."""

    slave: Slave
    names: list[str]
    refs: object
    values: object
    n: int


def _record_plan(scenario: Scenario, slaves: dict[str, Slave]):
    """The recorded variables grouped per instance (in order of first mention), with the
    result's column names and units."""
    wanted = scenario.record or tuple(f"{n}.{v}" for n, s in slaves.items() for v in
                                      (x.name for x in s.info.description.modelVariables
                                       if x.causality == "output" and x.type == "Real"))
    counts = Counter(wanted)
    plan: dict[str, list[str]] = {}
    for text in counts:  # each text once, in order of first mention
        if counts[text] > 1:
            raise InputError(f"{scenario.source}: record variable {text!r} is listed twice")
        inst, _, var = text.partition(".")
        if inst not in slaves:
            raise InputError(f"{scenario.source}: record variable {text!r}: unknown instance {inst!r}")
        v = slaves[inst].info.variable(var)
        if v.type != "Real":
            raise InputError(f"{scenario.source}: record variable {text!r} is {v.type}; only Real is recorded")
        plan.setdefault(inst, []).append(var)
    record, columns, units = [], ["time"], ["s"]
    for inst, names in plan.items():
        info = slaves[inst].info
        refs = [info.variable(v).valueReference for v in names]
        record.append(Recorded(slaves[inst], names, _array(VR, refs), _array(Real, [0.0] * len(names)),
                               len(names)))
        columns += (f"{inst}.{v}" for v in names)
        units += (info.unit(v) for v in names)
    return record, columns, units


def _initialise(scenario: Scenario, slaves: dict[str, Slave], order: list[Slave], sink: LogSink) -> None:
    for inst in scenario.instances:
        s = slaves[inst.name]
        _call(sink, s.name, "fmi2SetupExperiment", lambda: s.fmu.setupExperiment(
            startTime=scenario.start_time, stopTime=scenario.stop_time))
        _call(sink, s.name, "fmi2EnterInitializationMode", s.fmu.enterInitializationMode)
        for name, value in inst.parameters.items():
            var, typed = start_value(s.info, name, value, f"{scenario.source}: instance {s.name}")
            setter = {"Real": s.fmu.setReal, "Boolean": s.fmu.setBoolean,
                      "Integer": s.fmu.setInteger}[var.type]
            _call(sink, s.name, f"setting {name} = {value!r}",
                  lambda: setter([var.valueReference], [typed]))
    _propagate(order, None)  # initial unknowns, in initialisation mode
    for s in order:
        _call(sink, s.name, "fmi2ExitInitializationMode", s.fmu.exitInitializationMode)
    _propagate(order, scenario.start_time)  # the values at the start time


def _propagate(order: list[Slave], t: float | None) -> None:
    for s in order:
        s.pull(t)
        s.push(t)


def _sample(t: float, record: list[Recorded], sink: LogSink, fresh: bool) -> list[float]:
    """One recorded row. An instance stepping slower than the base step is read when its
    outputs are published (see :func:`_execute`) and held in between, unless ``fresh``."""
    row = [t]
    for r in record:
        if fresh or r.slave.period == 1:
            _read_record(r, sink, t)
        row.extend(r.values[:r.n])
    return row


def _read_record(r: Recorded, sink: LogSink, t) -> None:
    s = r.slave
    if s.get_real(s.c, r.refs, r.n, r.values) > FMI_OK_OR_WARNING:
        raise RunError(_failure(sink, s.name, "fmi2GetReal (recording)", "Error", t))


def _publish(publish: list[tuple[Slave, Recorded | None]], sink: LogSink, t: float) -> None:
    for s, recorded in publish:
        s.push(t)
        if recorded is not None:
            _read_record(recorded, sink, t)


def _schedule(order: list[Slave], record: list[Recorded]):
    """Per phase k mod L of the base steps (L: lcm of the periods): the instances due (in
    ``order``), those of them with the base step (their outputs are read right after the
    step) and the slower instances whose step ends with this base step, each with its
    recorded variables (read when its outputs are published): a slave with period m steps
    at the base steps k with k % m == 0 and publishes at those with (k + 1) % m == 0."""
    cycle = math.lcm(*(s.period for s in order))
    recorded = {r.slave.name: r for r in record}
    phases = []
    for k in range(cycle):
        due = [s for s in order if k % s.period == 0]
        phases.append((due, [s for s in due if s.period == 1],
                       [(s, recorded.get(s.name)) for s in order
                        if s.period > 1 and (k + 1) % s.period == 0]))
    return phases


def _execute(scenario, slaves, order_names, record, recorder, sink, progress) -> list[list[float]]:
    """The stepping loop. Outputs of an instance become visible to the others when the
    global time reaches the end of its step: at once (Gauss-Seidel, to the instances after it
    in the order) or from the next communication point on (Jacobi). An instance with a longer
    step (period m > 1) is therefore published at the start (Gauss-Seidel) or the end
    (Jacobi) of the (m-1)-th base step after the one it stepped in; until then the others,
    and the recorder, see its previous values."""
    order = [slaves[n] for n in order_names]
    _initialise(scenario, slaves, order, sink)
    h, t0 = scenario.step, scenario.start_time
    n_steps = multiple(scenario.source, "experiment stop_time", scenario.stop_time - t0, h)
    every = 1 if scenario.record_interval is None else multiple(
        scenario.source, "record interval", scenario.record_interval, h)
    rows = [_sample(t0, record, sink, fresh=True)]
    if recorder:
        recorder.write(rows[0])
    jacobi = scenario.algorithm == "jacobi"
    schedule = _schedule(order, record)
    cycle = len(schedule)
    for k in range(n_steps):
        t = t0 + k * h
        due, fast, publish = schedule[k % cycle]
        if jacobi:
            for s in due:
                s.pull(t)
            for s in due:
                s.advance(t)
            for s in fast:
                s.push(t + h)
            _publish(publish, sink, t + h)
        else:
            _publish(publish, sink, t + h)  # values of the steps that end at t + h
            for s in due:
                s.pull(t)
                s.advance(t)
                if s.period == 1:
                    s.push(t + h)
        if (k + 1) % every == 0:
            row = _sample(t0 + (k + 1) * h, record, sink, fresh=False)
            rows.append(row)
            if recorder:
                recorder.write(row)
        if progress and (k + 1) % 1000 == 0:
            progress(k + 1, n_steps)
    return rows


def _status_name(status: int) -> str:
    return STATUS[status] if 0 <= status < len(STATUS) else f"illegal status {status}"
