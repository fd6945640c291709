"""Sine reference source FMU (model: :func:`fmus.models.references.sine`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import sine
from ..models.validation import FINITE

from .reference import ReferenceSlave


class Sine(ReferenceSlave):
    """r = offset + A sin(omega t) and dr/dt at the end of each communication step
    (defaults: the thesis's Pendubot reference 1.2 sin(0.2 t))."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_parameter("A", 1.2, "rad", "amplitude", FINITE)
        self.real_parameter("omega", 0.2, "rad/s", "angular frequency", FINITE)
        self.real_parameter("offset", 0.0, "rad", "offset", FINITE)

    def signal(self, t: float) -> tuple[float, float]:
        return sine(t, self.A, self.omega, self.offset)
