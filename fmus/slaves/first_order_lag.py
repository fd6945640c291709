"""First-order actuator lag FMU (model: :func:`fmus.models.blocks.first_order_lag_step`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import lag
from ..models.blocks import first_order_lag_step

from .base import UamsSlave


class FirstOrderLag(UamsSlave):
    """T y' = u - y with an exact zero-order-hold step, e.g. an actuator's torque lag.
    The output has no direct feedthrough."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_input("u", "N.m", "input of the lag")
        self.real_output("y", "N.m", "output of the lag, y0 at the start")
        self.parameters_from(lag.PARAMETERS)

    def initialize(self) -> None:
        self.y = self.y0

    def step(self, t: float, h: float) -> None:
        y = first_order_lag_step(self.y, self.u, h, self.T)
        self.check_finite(t + h, {"y": y})
        self.y = y
