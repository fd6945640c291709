"""Co-simulation scenarios: what to run, as plain data, read from TOML.

A scenario names FMU instances (an .fmu path, relative to the scenario file, or the name of
one of our built FMUs), their parameter values and communication steps, the connections
``instance.variable -> instance.variable``, the experiment (start, stop, base step,
algorithm) and what to record at which interval. Example::

    [experiment]
    stop_time = 5.0
    step = 0.001                 # base step [s]
    algorithm = "gauss-seidel"   # or "jacobi"

    [instances.plant]
    fmu = "Pendubot"
    parameters = { q1_0 = 1.5607 }

    [instances.reference]
    fmu = "Sine"
    step = 0.01                  # an integer multiple of the base step

    [[connections]]
    from = "controller.u"
    to = "plant.tau"
    # factor = 57.29577951308232 # declare a unit conversion: to = factor * from + offset

    [record]
    interval = 0.01
    variables = ["plant.q1", "plant.q2"]

A scenario is frozen data (picklable), so a worker process can run it with one call.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from builders import FMU_DIR as DEFAULT_FMU_DIR

from .errors import InputError

ALGORITHMS = ("jacobi", "gauss-seidel")


@dataclass(frozen=True)
class Instance:
    """One FMU instance: name, FMU file, start values, communication step (None: base step).

    ``member`` names the FMU's entry inside ``fmu`` when ``fmu`` is an SSP archive holding it
    (``resources/plant.fmu``); None when ``fmu`` is the .fmu file itself.
    """

    name: str
    fmu: Path
    parameters: dict[str, float | bool] = field(default_factory=dict)
    step: float | None = None
    member: str | None = None


@dataclass(frozen=True)
class Connection:
    """``target = factor * source + offset``; ``converts`` says the scenario declared it."""

    source: tuple[str, str]
    target: tuple[str, str]
    factor: float = 1.0
    offset: float = 0.0
    converts: bool = False

    def __str__(self) -> str:
        return f"{'.'.join(self.source)} -> {'.'.join(self.target)}"


@dataclass(frozen=True)
class Scenario:
    """A whole co-simulation: instances, connections, experiment and recording."""

    instances: tuple[Instance, ...]
    connections: tuple[Connection, ...] = ()
    stop_time: float = 1.0
    step: float = 1e-3
    start_time: float = 0.0
    algorithm: str = "gauss-seidel"
    record_interval: float | None = None
    record: tuple[str, ...] = ()
    source: str = "<scenario>"

    def instance(self, name: str) -> Instance:
        for inst in self.instances:
            if inst.name == name:
                return inst
        raise InputError(f"{self.source}: unknown instance {name!r}; instances are "
                            f"{', '.join(i.name for i in self.instances)}")

    def with_overrides(self, stop_time: float | None = None, step: float | None = None,
                       algorithm: str | None = None,
                       parameters: dict[str, float | bool] | None = None) -> "Scenario":
        """A copy with the experiment or ``instance.parameter`` values replaced."""
        instances = list(self.instances)
        for key, value in (parameters or {}).items():
            inst_name, _, var = key.partition(".")
            if not var:
                raise InputError(f"--set {key}: expected INSTANCE.PARAMETER=VALUE")
            self.instance(inst_name)  # InputError for an unknown instance
            k = next(i for i, x in enumerate(instances) if x.name == inst_name)
            instances[k] = replace(instances[k], parameters={**instances[k].parameters, var: value})
        new = replace(self, instances=tuple(instances),
                      stop_time=self.stop_time if stop_time is None else stop_time,
                      step=self.step if step is None else step,
                      algorithm=self.algorithm if algorithm is None else algorithm)
        check_experiment(new)
        return new


def check_experiment(s: Scenario) -> None:
    """InputError unless times and steps are positive and steps are base-step multiples."""
    for label, value in (("stop_time", s.stop_time), ("step", s.step)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError(f"{s.source}: experiment {label} = {value!r}: expected a "
                                "finite number > 0 s")
    if not s.stop_time > s.start_time:
        raise InputError(f"{s.source}: stop_time {s.stop_time} must exceed start_time {s.start_time}")
    if s.algorithm not in ALGORITHMS:
        raise InputError(f"{s.source}: algorithm {s.algorithm!r}: expected one of {ALGORITHMS}")
    multiple(s.source, "experiment stop_time", s.stop_time - s.start_time, s.step)
    for inst in s.instances:
        if inst.step is not None:
            if not (math.isfinite(inst.step) and inst.step > 0):
                raise InputError(f"{s.source}: instance {inst.name}: step {inst.step!r}: "
                                    "expected a finite number > 0 s")
            multiple(s.source, f"instance {inst.name}: step", inst.step, s.step)
            multiple(s.source, "experiment stop_time - start_time", s.stop_time - s.start_time,
                     inst.step, f"instance {inst.name}'s step")
    if s.record_interval is not None:
        if not (math.isfinite(s.record_interval) and s.record_interval > 0):
            raise InputError(f"{s.source}: record interval {s.record_interval!r}: expected > 0 s")
        multiple(s.source, "record interval", s.record_interval, s.step)


def multiple(source: str, label: str, value: float, base: float,
             base_label: str = "the base step") -> int:
    """``value / base`` as an int, or InputError when it is not a whole number."""
    n = round(value / base)
    if n < 1 or abs(n * base - value) > 1e-9 * max(abs(value), base):
        raise InputError(f"{source}: {label} = {value!r} s is not an integer multiple of "
                            f"{base_label} {base!r} s")
    return n


def _port(source: str, text: Any, where: str) -> tuple[str, str]:
    if not isinstance(text, str) or text.count(".") < 1:
        raise InputError(f"{source}: {where} = {text!r}: expected 'instance.variable'")
    inst, _, var = text.partition(".")
    return inst, var


def _resolve_fmu(source_dir: Path, text: Any, where: str, fmu_dir: Path) -> Path:
    if not isinstance(text, str) or not text:
        raise InputError(f"{where}: fmu = {text!r}: expected a path or an FMU name")
    path = Path(text)
    if path.suffix.lower() == ".fmu" or "/" in text:
        return path if path.is_absolute() else source_dir / path
    return fmu_dir / f"{text}.fmu"


def from_dict(data: dict, source: str = "<scenario>", base_dir: Path = Path("."),
              fmu_dir: Path = DEFAULT_FMU_DIR) -> Scenario:
    """Build and check a Scenario from parsed TOML (see the module docstring)."""
    exp = data.get("experiment", {})
    unknown = set(data) - {"experiment", "instances", "connections", "record"}
    if unknown:
        raise InputError(f"{source}: unknown section(s) {sorted(unknown)}; expected "
                            "experiment, instances, connections, record")
    if not isinstance(data.get("instances"), dict) or not data["instances"]:
        raise InputError(f"{source}: no [instances.NAME] table: a scenario needs at least one FMU")
    instances = []
    for name, spec in data["instances"].items():
        where = f"{source}: instance {name}"
        if not isinstance(spec, dict) or "fmu" not in spec:
            raise InputError(f"{where}: expected a table with an 'fmu' entry")
        params = spec.get("parameters", {})
        if not isinstance(params, dict) or not all(
                isinstance(v, (int, float, bool)) for v in params.values()):
            raise InputError(f"{where}: parameters must be a table of numbers or booleans")
        step = spec.get("step")
        instances.append(Instance(name, _resolve_fmu(base_dir, spec["fmu"], where, fmu_dir),
                                  {k: (v if isinstance(v, bool) else float(v)) for k, v in params.items()},
                                  None if step is None else float(step)))
    connections = []
    for k, spec in enumerate(data.get("connections", [])):
        where = f"connection {k + 1}"
        if not isinstance(spec, dict) or "from" not in spec or "to" not in spec:
            raise InputError(f"{source}: {where}: expected 'from' and 'to'")
        converts = "factor" in spec or "offset" in spec
        connections.append(Connection(_port(source, spec["from"], f"{where} from"),
                                      _port(source, spec["to"], f"{where} to"),
                                      float(spec.get("factor", 1.0)), float(spec.get("offset", 0.0)),
                                      converts))
    rec = data.get("record", {})
    try:
        scenario = Scenario(
            instances=tuple(instances), connections=tuple(connections),
            stop_time=float(exp.get("stop_time", 1.0)), step=float(exp.get("step", 1e-3)),
            start_time=float(exp.get("start_time", 0.0)),
            algorithm=str(exp.get("algorithm", "gauss-seidel")),
            record_interval=None if rec.get("interval") is None else float(rec["interval"]),
            record=tuple(rec.get("variables", ())), source=source)
    except (TypeError, ValueError) as err:
        raise InputError(f"{source}: {err}") from None
    for text in scenario.record:
        _port(source, text, "record variable")
    check_experiment(scenario)
    return scenario


def load(path: str | Path, fmu_dir: Path = DEFAULT_FMU_DIR) -> Scenario:
    """Read a TOML scenario; InputError names the file and what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: scenario file not found")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{path}: malformed TOML: {err}") from None
    return from_dict(data, str(path), path.parent, fmu_dir)
