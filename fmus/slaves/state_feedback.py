"""Linear state-feedback controller FMU (baseline; model: :mod:`fmus.models.linear`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models.linear import state_feedback
from ..models.validation import FINITE, NON_NEGATIVE

from .base import UamsSlave, computed

_N = 4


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
        for i in range(1, _N + 1):
            self.real_parameter(f"k{i}", 0.0, None, f"gain on state component {i}", FINITE)
        self.real_parameter("u0", 0.0, None, "feed-forward input", FINITE)
        self.real_parameter("u_max", 0.0, None, "saturation |u| <= u_max (0: none)", NON_NEGATIVE)

    u = computed(lambda self: state_feedback([self.k1, self.k2, self.k3, self.k4],
                                             [self.x1, self.x2, self.x3, self.x4],
                                             [self.r1, self.r2, self.r3, self.r4], self.u0, self.u_max))

    def step(self, t: float, h: float) -> None:
        """No state: u follows the inputs."""
