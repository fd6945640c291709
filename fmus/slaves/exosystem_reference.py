"""Exosystem reference source FMU (model: :func:`fmus.models.references.exosystem`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import EXOSYSTEM_PARAMETERS, exosystem

from .reference import ReferenceSlave


class Exosystem(ReferenceSlave):
    """The thesis's linear exosystem, eqs. 4.11-4.12: w1' = alpha w2, w2' = -alpha w1 with
    w(0) = (w1_0, w2_0) at t = 0, solved in closed form. Outputs r = w2 and dr = -alpha w1
    at the end of each communication step; amplitude sqrt(w1_0^2 + w2_0^2), frequency alpha
    (defaults: 1.2 sin(0.2 t), the Pendubot reference)."""

    description = __doc__
    dr_description = "time derivative of the reference, -alpha w1"
    r_description = "reference r = w2"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameters_from(EXOSYSTEM_PARAMETERS)

    def signal(self, t: float) -> tuple[float, float]:
        return exosystem(t, self.w1_0, self.w2_0, self.alpha)
