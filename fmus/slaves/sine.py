"""Sine reference source FMU (model: :func:`fmus.models.references.sine`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import SINE_PARAMETERS, sine

from .reference import ReferenceSlave


class Sine(ReferenceSlave):
    """r = offset + A sin(omega t) and dr/dt at the end of each communication step
    (defaults: the thesis's Pendubot reference 1.2 sin(0.2 t))."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameters_from(SINE_PARAMETERS)

    def signal(self, t: float) -> tuple[float, float]:
        return sine(t, self.A, self.omega, self.offset)
