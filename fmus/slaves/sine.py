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

    def setup_experiment(self, start_time: float, *args) -> None:
        self.t = start_time

    def initialize(self) -> None:
        self.r, self.dr = sine(self.t, self.A, self.omega, self.offset)

    def step(self, t: float, h: float) -> None:
        self.t = t + h
        self.r, self.dr = sine(self.t, self.A, self.omega, self.offset)
