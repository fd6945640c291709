"""Shared FMI part of the reference sources: outputs r [rad] and dr [rad/s] computed from the
present time, so they are right in initialisation mode (InitialUnknowns) and after each step
(at the step's end time)."""
from __future__ import annotations

from .base import UamsSlave, computed


class ReferenceSlave(UamsSlave):
    """Subclasses declare their parameters and implement :meth:`signal`."""

    r_description = "reference"
    dr_description = "time derivative of the reference"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._cached_t: float | None = None
        self._cached = (0.0, 0.0)
        self.real_output("r", "rad", self.r_description)
        self.real_output("dr", "rad/s", self.dr_description)

    def signal(self, t: float) -> tuple[float, float]:
        """(r, dr) at time t from the parameters."""
        raise NotImplementedError

    def _now(self) -> tuple[float, float]:
        """signal(t) at the present time, computed once per step (r and dr read together);
        before initialisation it follows parameter changes."""
        if not self.initialized or self._cached_t != self.time:
            self._cached = self.signal(self.time)
            self._cached_t = self.time
        return self._cached

    r = computed(lambda self: self._now()[0])
    dr = computed(lambda self: self._now()[1])

    def step(self, t: float, h: float) -> None:
        """No state: the outputs follow the present time (the base class advances it)."""
