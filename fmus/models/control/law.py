"""The interface every control law implements: an output function and an update function.

A law is evaluated at the measured state and the reference (:meth:`Law.evaluate`, the output
u and its diagnostics, no change of the law's state) and then advanced over the step with
what that evaluation found (:meth:`Law.advance`, the update of the law's state: the cost J,
P and z in the online mode, the integral Phi, the super-twisting term w).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np


class HeldProblem(NamedTuple):
    """The Riccati problem at an evaluation, held over the following step by the online flow
    (an immutable named tuple: built at every evaluation, it costs less than a dataclass).

    All in the coordinates of the Riccati problem (the augmented state (Phi, x) with integral
    action, the first block's (x1, x2, x3') in the sliding mode).

    Attributes
    ----------
    x : numpy.ndarray
        The state the law was evaluated at.
    ref : numpy.ndarray
        The reference r (units of C x).
    a, b : numpy.ndarray
        A(x), B(x) (A and B at the operating point in the LQR mode).
    known : numpy.ndarray or None
        The known input D of eq. 3.37 (integral action's (-r_i, 0)), None without one.
    """

    x: np.ndarray
    ref: np.ndarray
    a: np.ndarray
    b: np.ndarray
    known: np.ndarray | None


@dataclass(frozen=True, slots=True)
class Evaluation:
    """What a law's evaluation gives, and what its :meth:`Law.advance` needs.

    Attributes
    ----------
    u : float
        The control input (the plant's input unit: N m for the Pendubot, V for the rotary
        pendulum on the SRV02).
    e : numpy.ndarray
        The tracking error r - C x of the Riccati problem (its coordinates, see
        :class:`HeldProblem`).
    controllability : float
        Controllability measure of (A(x), B(x)), see
        :func:`fmus.models.control.riccati.controllability`.
    stage_cost : float
        The integrand 1/2 (e^T Q e + R u^2) of the cost J (eq. 3.4) at this evaluation; for
        the sliding mode, the first block's (with its pseudo-control for u).
    held : HeldProblem
        The Riccati problem at this evaluation.
    sigma : float or None
        The sliding variable sigma = v* - x4 [rad/s] (eq. 3.59) of the sliding mode, None for
        the other laws.
    pseudo_control : float or None
        The sliding mode's pseudo-control v* = x4* [rad/s] (eq. 3.55, Fig. 4.9), the first
        block's optimal input that sigma compares x4 with; None for the other laws.
    """

    u: float
    e: np.ndarray
    controllability: float
    stage_cost: float
    held: HeldProblem
    sigma: float | None = None
    pseudo_control: float | None = None


class Law(Protocol):
    """A tracking law: its output at a state (evaluate) and its update over a step (advance)."""

    @property
    def cost(self) -> float:
        """The accumulated cost J of eq. 3.4."""

    def evaluate(self, x: np.ndarray, ref: np.ndarray, ref_rate: np.ndarray | None = None) -> Evaluation:
        """u and its diagnostics at the measured state x and the reference ref (the plant's
        state coordinates) and its rate ref_rate (needed by the preview mode only)."""

    def advance(self, evaluation: Evaluation, h: float) -> None:
        """Update the law's state over the step h [s] that follows ``evaluation``."""
