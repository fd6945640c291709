"""How a law obtains its Riccati solution P and its feed-forward z: the four modes.

The controller FMUs' Integer parameter ``mode`` takes the values of :class:`Mode`.
"""
from __future__ import annotations

from .labelled import LabelledEnum


class Mode(LabelledEnum):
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
