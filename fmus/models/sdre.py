"""Nonlinear optimal tracking from an SDC factorization (thesis Theorem 3, eq. 3.7-3.9).

    u = -R^-1 B(x)^T (P x - z)                                                     (3.7)

P and z come from one of three modes:

* ``online`` (the thesis's way, appendix F): P and z are states integrated forward in time,
  at the measured state held over the step, with the time-reversed equations (3.8)-(3.9)::

      P' = C^T Q C - P B R^-1 B^T P + A^T P + P A
      z' = (A - B R^-1 B^T P)^T z + C^T Q r

  For frozen A, B these converge to the stabilising Riccati solution and to the steady-state
  z; classical RK4 on sub-steps of at most ``max_substep`` integrates them.
* ``algebraic``: the algebraic Riccati equation solved at every evaluation (the SDRE
  literature before the thesis), z = -(A - B K)^-T C^T Q r its steady state.
* ``lqr``: the baseline: A, B frozen at the operating point x = 0 (the linearisation), P the
  algebraic solution there, z its steady state.

The weights are Q = diag(q) on e = r - C x and a scalar R (one input).

Integral action (Theorem 4, eq. 3.38-3.44) is the same computation on the augmented state
x_a = (Phi, x) with Phi' = C_i x - r_i, whose known input D = (-r_i, 0) enters z:
z' = (A_a - B_a R^-1 B_a^T P)^T z - P D + C_a^T Q r (time-reversed, as above).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sl

Factorization = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
MODES = ("online", "algebraic", "lqr")


class ControllerFailure(RuntimeError):
    """The controller cannot produce a meaningful input (message says which condition)."""


@dataclass(frozen=True)
class Design:
    """Weights Q = diag(q) [on e = r - C x], R [on u], output matrix C."""

    q: tuple[float, ...]
    r: float
    c: np.ndarray

    @property
    def ctqc(self) -> np.ndarray:
        return self.c.T @ np.diag(self.q) @ self.c

    @property
    def ctq(self) -> np.ndarray:
        return self.c.T @ np.diag(self.q)


def controllability(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest singular value of the controllability matrix [B AB ... A^(n-1)B] with its
    columns scaled to unit length: 0 for an uncontrollable pair, at most 1."""
    cols = [b[:, 0]]
    for _ in range(a.shape[0] - 1):
        cols.append(a @ cols[-1])
    m = np.column_stack([c / max(np.linalg.norm(c), 1e-300) for c in cols])
    return float(np.linalg.svd(m, compute_uv=False)[-1])


def algebraic_riccati(a: np.ndarray, b: np.ndarray, design: Design) -> np.ndarray:
    """Stabilising solution of A^T P + P A - P B R^-1 B^T P + C^T Q C = 0."""
    try:
        p = sl.solve_continuous_are(a, b, design.ctqc, np.array([[design.r]]))
    except (np.linalg.LinAlgError, ValueError) as err:
        raise ControllerFailure(f"the algebraic Riccati equation has no stabilising solution: {err}") from None
    if not np.all(np.isfinite(p)):
        raise ControllerFailure("the algebraic Riccati solution is not finite")
    return p


def steady_z(a: np.ndarray, b: np.ndarray, p: np.ndarray, design: Design, ref: np.ndarray,
             known: np.ndarray | None = None) -> np.ndarray:
    """z with z' = 0 in (3.9), or in (3.44) with the known input D:
    -(A - B R^-1 B^T P)^-T (C^T Q r - P D)."""
    closed = a - b @ b.T @ p / design.r
    forcing = design.ctq @ ref if known is None else design.ctq @ ref - p @ known
    return -np.linalg.solve(closed.T, forcing)


def control(p: np.ndarray, z: np.ndarray, x: np.ndarray, b: np.ndarray, design: Design) -> float:
    """u = -R^-1 B^T (P x - z), eq. 3.7."""
    return float(-(b[:, 0] @ (p @ x - z)) / design.r)


def _rates(p, z, a, b, design, ref, known):
    brb = b @ b.T / design.r
    dp = design.ctqc - p @ brb @ p + a.T @ p + p @ a
    dz = (a - brb @ p).T @ z + design.ctq @ ref
    if known is not None:
        dz = dz - p @ known
    return dp, dz


def advance_online(p: np.ndarray, z: np.ndarray, a: np.ndarray, b: np.ndarray, design: Design,
                   ref: np.ndarray, h: float, max_substep: float,
                   known: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Integrate (P, z) over h with A, B, r held: RK4 on equal sub-steps.

    The sub-step is at most ``max_substep`` and short enough for RK4 to stay stable: the
    linearised (P, z) flow has the eigenvalues lambda_i + lambda_j (P) and lambda_i (z) of
    the closed loop A - B R^-1 B^T P, so with rho its spectral radius the sub-step keeps
    2 rho dt <= 2.5, inside RK4's stability interval (2.78 on the real axis). Far from the
    Riccati solution (after a jump of the state, say) this takes more sub-steps instead of
    diverging.
    """
    rho = float(np.max(np.abs(np.linalg.eigvals(a - b @ b.T @ p / design.r))))
    n = max(1, int(np.ceil(h / max_substep - 1e-9)), int(np.ceil(2.0 * rho * h / 2.5)))
    dt = h / n
    for _ in range(n):
        k1 = _rates(p, z, a, b, design, ref, known)
        k2 = _rates(p + 0.5 * dt * k1[0], z + 0.5 * dt * k1[1], a, b, design, ref, known)
        k3 = _rates(p + 0.5 * dt * k2[0], z + 0.5 * dt * k2[1], a, b, design, ref, known)
        k4 = _rates(p + dt * k3[0], z + dt * k3[1], a, b, design, ref, known)
        p = p + dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        z = z + dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        p = 0.5 * (p + p.T)  # keep P symmetric against round-off
    return p, z


class Tracker:
    """The controller's state (P, z, accumulated cost) and its evaluation (module docstring).

    ``factorize(x)`` gives A(x), B(x); ``min_controllability`` is the threshold of
    :func:`controllability` below which the pair counts as uncontrollable; ``p_max`` bounds
    |P| (a larger entry means the Riccati state diverged).
    """

    def __init__(self, factorize: Factorization, design: Design, mode: str = "online",
                 max_substep: float = 1e-3, min_controllability: float = 1e-9,
                 p_max: float = 1e9):
        if mode not in MODES:
            raise ValueError(f"mode {mode!r}: expected one of {MODES}")
        self.factorize, self.design, self.mode = factorize, design, mode
        self.max_substep, self.min_controllability, self.p_max = max_substep, min_controllability, p_max
        n = design.c.shape[1]
        self.a0, self.b0 = factorize(np.zeros(n))
        self.p0 = algebraic_riccati(self.a0, self.b0, design)
        self.p, self.z, self.cost = self.p0.copy(), np.zeros(n), 0.0

    def evaluate(self, x: np.ndarray, ref: np.ndarray, known: np.ndarray | None = None) -> dict[str, float]:
        """u and the diagnostics at the measured state x and reference (state coordinates);
        ``known`` is the known input D of eq. 3.37 (the integrator's -r with integral action)."""
        if self.mode == "lqr":
            a, b = self.a0, self.b0
        else:
            a, b = self.factorize(x)
        measure = controllability(a, b)
        if measure < self.min_controllability:
            raise ControllerFailure(f"(A(x), B(x)) is not controllable at x = {np.round(x, 6).tolist()}: "
                                    f"controllability measure {measure:.3g} < {self.min_controllability:g}")
        if self.mode == "online":
            p, z = self.p, self.z
        else:
            p = self.p0 if self.mode == "lqr" else algebraic_riccati(a, b, self.design)
            z = steady_z(a, b, p, self.design, ref, known)
        u = control(p, z, x, b, self.design)
        if not np.isfinite(u):
            raise ControllerFailure(f"the control input is {u!r} at x = {np.round(x, 6).tolist()}")
        e = ref - self.design.c @ x
        return {"u": u, "controllability": measure, "error_norm": float(np.linalg.norm(e)),
                "stage_cost": 0.5 * float(e @ (np.array(self.design.q) * e) + self.design.r * u * u),
                "_a": a, "_b": b, "_known": known}

    def advance(self, x: np.ndarray, ref: np.ndarray, h: float, evaluated: dict) -> None:
        """Accumulate the cost J (eq. 3.4) and, online, integrate P and z over h."""
        self.cost += h * evaluated["stage_cost"]
        if self.mode != "online":
            return
        p, z = advance_online(self.p, self.z, evaluated["_a"], evaluated["_b"], self.design,
                              ref, h, self.max_substep, evaluated["_known"])
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(z))) or np.max(np.abs(p)) > self.p_max:
            raise ControllerFailure(f"the Riccati state diverged (max |P| = {np.max(np.abs(p)):.3g} "
                                    f"> {self.p_max:g}) at x = {np.round(x, 6).tolist()}")
        self.p, self.z = p, z
