"""Thesis eq. 4.29 reference source FMU (model: :func:`fmus.models.references.schedule_4_29`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.references import SCHEDULE_4_29_PARAMETERS, schedule_4_29

from .reference import ReferenceSlave


class Schedule429(ReferenceSlave):
    """The rotary pendulum's arm reference of the thesis, eq. 4.29: 0, 1, 0, -1, 0 rad
    levels changing at 21, 43, 52 and 62.6 s, 1.1 sin(0.2 t) from 63 s (errata item 11)
    to 111.67 s, then 0. Outputs r = scale r429(t - time_shift) and its derivative dr
    (0 at a jump) at the end of each communication step."""

    description = __doc__
    dr_description = "time derivative of the reference (0 at a jump)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=120.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameters_from(SCHEDULE_4_29_PARAMETERS)

    def signal(self, t: float) -> tuple[float, float]:
        r, dr = schedule_4_29(t - self.time_shift)
        return self.scale * r, self.scale * dr
