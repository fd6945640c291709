"""Sine reference source FMU (model: :func:`fmus.models.references.sine`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import sine
from ..models.validation import FINITE

from .base import UamsSlave


class Sine(UamsSlave):
    """r = offset + A sin(omega t) and dr/dt at the end of each communication step
    (defaults: the thesis's Pendubot reference 1.2 sin(0.2 t))."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t = 0.0
        self.real_output("r", "rad", "reference")
        self.real_output("dr", "rad/s", "time derivative of the reference")
        self.real_parameter("A", 1.2, "rad", "amplitude", FINITE)
        self.real_parameter("omega", 0.2, "rad/s", "angular frequency", FINITE)
        self.real_parameter("offset", 0.0, "rad", "offset", FINITE)

    # r and dr are computed from the present time and parameters, so they are right in
    # initialisation mode too (InitialUnknowns) and after every step
    @property
    def r(self) -> float:
        return sine(self.t, self.A, self.omega, self.offset)[0]

    @r.setter
    def r(self, value: float) -> None:  # the output is computed; its declared start is ignored
        pass

    @property
    def dr(self) -> float:
        return sine(self.t, self.A, self.omega, self.offset)[1]

    @dr.setter
    def dr(self, value: float) -> None:
        pass

    def setup_experiment(self, start_time: float, *args) -> None:
        self.t = start_time

    def step(self, t: float, h: float) -> None:
        self.t = t + h
