"""How a law obtains its Riccati solution P and its feed-forward z: the four modes.

The controller FMUs' Integer parameter ``mode`` takes the values of :class:`Mode`.
"""
from __future__ import annotations

from enum import IntEnum


class Mode(IntEnum):
    """How P and z of u = -R^-1 B(x)^T (P x - z) (thesis eq. 3.7) are obtained.

    ONLINE
        P and z are states integrated forward in time (eq. 3.8-3.9, the thesis's way).
    ALGEBRAIC
        P solves the algebraic Riccati equation at every evaluation, z is its steady state.
    LQR
        A, B frozen at the operating point x = 0: the linear baseline.
    PREVIEW
        P algebraic, z the bounded solution of eq. 3.9 for a reference of known frequency.
    """

    ONLINE = 0
    ALGEBRAIC = 1
    LQR = 2
    PREVIEW = 3

    @property
    def label(self) -> str:
        """The mode's name in lower case, as the FMUs and the reports print it."""
        return self.name.lower()

    @classmethod
    def parse(cls, value: int | str) -> Mode:
        """The mode named by an integer (0..3) or a label (``"online"``, ...).

        Raises
        ------
        ValueError
            If ``value`` names no mode; the message lists the modes.
        """
        if isinstance(value, str):
            for mode in cls:
                if mode.label == value:
                    return mode
        elif isinstance(value, int) and not isinstance(value, bool) and value in cls._value2member_map_:
            return cls(value)
        choices = ", ".join(f"{m.value} ({m.label})" for m in cls)
        raise ValueError(f"mode {value!r}: expected one of {choices}")
