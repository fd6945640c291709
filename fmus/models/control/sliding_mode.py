"""Optimal sliding-mode tracking of the Pendubot (thesis sections 3.3 and 4.1.5).

The SDRE tracker on the first block of the regular form (:mod:`fmus.models.regular_form`)
gives the pseudo-control v* = x4* (eq. 3.55); super-twisting on sigma = v* - x4 (eq. 3.53,
3.59), whose input gain b(x2) = -g4 = D12/det > 0 is divided out (u = nu / b), drives sigma
to zero::

    sigma' = b u + phi,   nu = -k1 |sigma|^(1/2) sign(sigma) + w,   w' = -k2 sign(sigma).

With |phi'| <= L, sigma = sigma' = 0 in finite time if k2 > L and
k1^2 >= 4 L (k2 + L) / (k2 - L) (Levant, 1993). The controller is sampled: u held over the
step, w integrated by Euler. The choice of the weights and gains is in
reports/sliding_mode_design.md.
"""
from __future__ import annotations

import math

import numpy as np

from .. import regular_form as rf
from ..designs import PENDUBOT_FIRST_BLOCK
from ..pendubot import PendubotParameters
from .law import Evaluation
from .modes import Mode
from .riccati import ControllerFailure, Design, state_text
from .tracker import Tracker

#: Super-twisting gains [rad^(1/2)/s^(3/2)], [rad/s^3] (reports/sliding_mode_design.md).
DEFAULT_K1: float = 30.0
DEFAULT_K2: float = 120.0
#: The modes of the first block's tracker: no PREVIEW (the first block's reference
#: (-chi, chi, -(1 + kappa(chi)) chi') is not an exosystem output, and no preview of it is
#: designed).
MODES: tuple[Mode, ...] = (Mode.ONLINE, Mode.ALGEBRAIC, Mode.LQR)


def _sign(v: float) -> float:
    return math.copysign(1.0, v) if v != 0.0 else 0.0


class OptimalSlidingMode:
    """The optimal sliding-mode law (module docstring) on the Pendubot's state.

    Parameters
    ----------
    p : PendubotParameters
        The controller's plant model.
    design : Design
        First-block weights Q (on e = r - (x1, x2, x3')) and R (on v), C = I (3 x 3).
    k1 : float
        Super-twisting gain on |sigma|^(1/2) sign(sigma) [rad^(1/2)/s^(3/2)].
    k2 : float
        Super-twisting integral gain on sign(sigma) [rad/s^3].
    w0 : float
        The integral term's initial value w(0) [rad/s^2].
    **options
        The first block's :class:`~fmus.models.control.tracker.Tracker`'s (``mode``: one of
        :data:`MODES`, ``max_substep``, ...).

    Raises
    ------
    ValueError
        If a gain is not positive, the mode is PREVIEW, the design is not on the 3 first-block
        states, or as the tracker does.
    ControllerFailure
        If the first block's Riccati equation has no stabilising solution at the origin.
    """

    def __init__(self, p: PendubotParameters, design: Design = PENDUBOT_FIRST_BLOCK,
                 k1: float = DEFAULT_K1, k2: float = DEFAULT_K2, w0: float = 0.0, **options):
        if not (k1 > 0 and k2 > 0):
            raise ValueError(f"super-twisting gains must be positive, got k1={k1!r}, k2={k2!r}")
        if Mode.parse(options.get("mode", Mode.ONLINE)) not in MODES:
            raise ValueError("the sliding mode's first block has no preview mode")
        if design.c.shape[1] != 3:
            raise ValueError(f"the first block has 3 states, the design has {design.c.shape[1]}")
        self.p, self.k1, self.k2, self.w = p, float(k1), float(k2), float(w0)
        # A1 needs the full state: the first block's x1' and the measured x4
        self.tracker = Tracker(lambda xr: rf.first_block_sdc(p, rf.from_regular(p, xr)), design,
                               operating_point=np.zeros(4), **options)

    @property
    def cost(self) -> float:
        """J of eq. 3.4 on the first block (the tracker accumulates it)."""
        return self.tracker.cost

    def evaluate(self, x: np.ndarray, ref: np.ndarray, ref_rate: np.ndarray | None = None) -> Evaluation:
        """u = nu / b(x2) [N m] and sigma [rad/s], with the first block's diagnostics.

        Parameters
        ----------
        x : numpy.ndarray
            The measured state (q1 - pi/2, q2, q1', q2') [rad, rad, rad/s, rad/s].
        ref : numpy.ndarray
            The Pendubot's reference vector (-chi, chi, -chi', chi') of eq. 4.2: q2 follows
            chi = ref[1] with rate chi' = ref[3].
        ref_rate : numpy.ndarray, optional
            Not used (no preview).

        Returns
        -------
        Evaluation
            u, sigma, and the first block's e, controllability, stage cost and held problem.

        Raises
        ------
        ControllerFailure
            If x2 is outside the admissible region, u is not finite, or as
            :meth:`Tracker.evaluate`.
        """
        x = np.asarray(x, dtype=float)
        rf.check_admissible(self.p, x[1])
        regular = np.array(rf.to_regular(self.p, x))
        first = self.tracker.evaluate(regular[:3], rf.first_block_reference(self.p, ref[1], ref[3]),
                                      factorize_at=regular)
        sigma = float(first.u - x[3])
        b = -rf.input_gains(self.p, x[1])[1]  # sigma' = b u + phi with b = D12/det > 0
        nu = -self.k1 * math.sqrt(abs(sigma)) * _sign(sigma) + self.w
        u = nu / b
        if not math.isfinite(u):
            raise ControllerFailure(f"the control input is {u!r} at x = {state_text(x)}")
        return Evaluation(u, first.e, first.controllability, first.stage_cost, first.held, sigma)

    def advance(self, evaluation: Evaluation, h: float) -> None:
        """Integrate the first block's tracker (A1, B1 and its reference held) and
        w' = -k2 sign(sigma) (Euler) over h [s].

        Raises
        ------
        ControllerFailure, TooManySubsteps
            As :meth:`Tracker.advance`.
        """
        self.tracker.advance(evaluation, h)
        self.w -= h * self.k2 * _sign(evaluation.sigma)
