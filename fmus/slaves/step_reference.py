"""Steps-and-ramps reference source FMU (model: :func:`fmus.models.references.steps_and_ramps`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import STEPS_AND_RAMPS_CHANGES, STEPS_AND_RAMPS_PARAMETERS, steps_and_ramps
from ..models.validation import ParameterError

from .reference import ReferenceSlave

_N = len(STEPS_AND_RAMPS_CHANGES)  # number of level changes


class StepsAndRamps(ReferenceSlave):
    """Piecewise-constant reference with four changes: r = v0 until t1, then moves to v1 at
    t1, v2 at t2, v3 at t3, v4 at t4 (t1 <= t2 <= t3 <= t4), each change a linear ramp of
    `ramp` seconds starting at its time (ramp = 0: steps, with dr = 0 at the jump). A
    change that starts before the previous ramp ends starts from the value reached. Outputs
    r and its derivative dr at the end of each communication step."""

    description = __doc__
    dr_description = "time derivative of the reference (0 at a jump)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameters_from(STEPS_AND_RAMPS_PARAMETERS)

    def _times(self) -> list[float]:
        times = [getattr(self, f"t{i}") for i in range(1, _N + 1)]
        for i in range(1, _N):
            if times[i] < times[i - 1]:
                raise ParameterError(f"t{i + 1}", times[i], f"a time >= t{i} = {times[i - 1]!r} s")
        return times

    def initialize(self) -> None:
        self._times()

    def signal(self, t: float) -> tuple[float, float]:
        times = [-float("inf"), *self._times()]  # v0 holds before t1, whatever t1 is
        values = [getattr(self, f"v{i}") for i in range(_N + 1)]
        return steps_and_ramps(t, times, values, self.ramp)
