"""Linear state-feedback controller FMU (baseline; model: :mod:`fmus.models.linear`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.linear import STATE_FEEDBACK_PARAMETERS, STATE_FEEDBACK_SIZE, state_feedback

from .base import UamsSlave, computed

_N = STATE_FEEDBACK_SIZE


class StateFeedback(UamsSlave):
    """u = u0 - sum k_i (x_i - r_i) for a four-state plant, clipped to +-u_max if u_max > 0.
    Inputs x1..x4 (the plant's state) and r1..r4 (its reference); direct feedthrough."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)
    output_dependencies = {"u": tuple(f"x{i}" for i in range(1, _N + 1)) + tuple(
        f"r{i}" for i in range(1, _N + 1))}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range(1, _N + 1):
            self.real_input(f"x{i}", "", f"state component {i}")
        for i in range(1, _N + 1):
            self.real_input(f"r{i}", "", f"reference for state component {i}")
        self.real_output("u", "", "control input")
        self.parameters_from(STATE_FEEDBACK_PARAMETERS)

    u = computed(lambda self: state_feedback([self.k1, self.k2, self.k3, self.k4],
                                             [self.x1, self.x2, self.x3, self.x4],
                                             [self.r1, self.r2, self.r3, self.r4], self.u0, self.u_max))

    def step(self, t: float, h: float) -> None:
        """No state: u follows the inputs."""
