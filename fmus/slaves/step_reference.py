"""Steps-and-ramps reference source FMU (model: :func:`fmus.models.references.steps_and_ramps`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import steps_and_ramps
from ..models.validation import FINITE, NON_NEGATIVE, ParameterError

from .base import UamsSlave

_N = 4  # number of level changes


class StepsAndRamps(UamsSlave):
    """Piecewise-constant reference with four changes: r = v0 until t1, then moves to v1 at
    t1, v2 at t2, v3 at t3, v4 at t4 (t1 <= t2 <= t3 <= t4), each change a linear ramp of
    `ramp` seconds starting at its time (ramp = 0: steps, with dr = 0 at the jump). A
    change that starts before the previous ramp ends starts from the value reached. Outputs
    r and its derivative dr at the end of each communication step."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-2)
    _DEFAULTS = ((1.0, 1.0), (3.0, 0.0), (5.0, -1.0), (7.0, 0.0))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t = 0.0
        self.real_output("r", "rad", "reference")
        self.real_output("dr", "rad/s", "time derivative of the reference (0 at a jump)")
        self.real_parameter("v0", 0.0, "rad", "initial level, held until t1", FINITE)
        for i, (time, value) in enumerate(self._DEFAULTS, start=1):
            self.real_parameter(f"t{i}", time, "s", f"start of change {i} (t{i} >= t{i - 1})"
                                if i > 1 else "start of change 1", FINITE)
            self.real_parameter(f"v{i}", value, "rad", f"level reached after change {i}", FINITE)
        self.real_parameter("ramp", 0.5, "s", "duration of each change (0: steps)", NON_NEGATIVE)

    def _times(self) -> list[float]:
        times = [getattr(self, f"t{i}") for i in range(1, _N + 1)]
        for i in range(1, _N):
            if times[i] < times[i - 1]:
                raise ParameterError(f"t{i + 1}", times[i], f"a time >= t{i} = {times[i - 1]!r} s")
        return times

    def initialize(self) -> None:
        self._times()

    # r and dr are computed from the present time and parameters, so they are right in
    # initialisation mode too (InitialUnknowns) and after every step
    def _signal(self) -> tuple[float, float]:
        times = [-float("inf"), *self._times()]  # v0 holds before t1, whatever t1 is
        values = [getattr(self, f"v{i}") for i in range(_N + 1)]
        return steps_and_ramps(self.t, times, values, self.ramp)

    @property
    def r(self) -> float:
        return self._signal()[0]

    @r.setter
    def r(self, value: float) -> None:  # the output is computed; its declared start is ignored
        pass

    @property
    def dr(self) -> float:
        return self._signal()[1]

    @dr.setter
    def dr(self, value: float) -> None:
        pass

    def setup_experiment(self, start_time: float, *args) -> None:
        self.t = start_time

    def step(self, t: float, h: float) -> None:
        self.t = t + h
