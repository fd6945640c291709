"""Where the Pendubot loses controllability (thesis section 4.1.1, eq. 4.1, Figure 4.1): the
controllability measure of an SDC factorization over the configurations (x1, x2), and the
factorization-free test on the linearization at the equilibria.

State x = (q1 - pi/2, q2, q1', q2') (upright at x = 0, :mod:`fmus.models.sdc`).

* :func:`measure_map`: :func:`~fmus.models.control.riccati.controllability` (the smallest
  singular value of [B AB A^2B A^3B] with its columns scaled to unit length, the measure the
  SDRE controllers refuse to run below) of a factorization's (A(x), B(x)) on a grid of
  (x1, x2) at given velocities (x3, x4).
* :func:`determinant_sign_map` and :func:`sign_changes`: where det [B AB A^2B A^3B] changes
  sign between grid points: the curves of uncontrollable x that a grid's points miss.
* :func:`linearization`: the Jacobian of the Pendubot's f(x) + g(x) u by central differences
  of :func:`fmus.models.pendubot.derivative`, at zero velocity and the shoulder torque
  u* = G1(q) (:func:`holding_torque`). At an equilibrium (link 2 vertical, x1 + x2 = 0 or pi:
  :func:`equilibrium`) this is the plant's linearization, whatever the factorization; the
  uncontrollable configurations of the plant itself are where it loses rank.
* :func:`scaled_controllability`: a measure without the column scaling, the smallest
  singular value of [b, a b, a^2 b, a^3 b] with a = A / ||A||, b = B / ||B||. It is
  continuous in (A, B); the column-scaled measure is not where a column A^k B vanishes (it
  scales a column of rounding noise to unit length), which is the case at the frictionless
  plant's uncontrollable equilibria.

The thesis's positions a)-d) of Figure 4.1 are :data:`FIGURE_4_1_POSITIONS`; eq. 4.1 lists
x1 = +-pi and x2 = +-pi, x1 = +-pi/2 and x2 = +-pi/2 (:data:`EQ_4_1_POSITIONS`).
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from . import pendubot as pb
from .control.riccati import controllability
from .linear import linearise
from .sdc import sdc_state_to_pendubot

Factorization = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

#: The uncontrollable positions of Figure 4.1 (section 4.1.1's text), (x1, x2) [rad].
FIGURE_4_1_POSITIONS: dict[str, tuple[float, float]] = {
    "a": (-math.pi / 2, math.pi / 2), "b": (math.pi / 2, math.pi / 2),
    "c": (math.pi, math.pi), "d": (-math.pi, -math.pi)}

#: Every sign combination of eq. 4.1: x1 = +-pi and x2 = +-pi; x1 = +-pi/2 and x2 = +-pi/2.
EQ_4_1_POSITIONS: tuple[tuple[float, float], ...] = tuple(
    (s1 * v, s2 * v) for v in (math.pi, math.pi / 2) for s1 in (1, -1) for s2 in (1, -1))


def grid(points: int) -> np.ndarray:
    """``points`` equally spaced values over [-pi, pi] [rad] (odd ``points`` - 1 divisible by
    4 puts 0, +-pi/2 and +-pi on the grid)."""
    if points < 2:
        raise ValueError(f"points = {points!r}: expected at least 2")
    return np.linspace(-math.pi, math.pi, points)


def measure_map(factorize: Factorization, x1: np.ndarray, x2: np.ndarray,
                velocities: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """controllability(A(x), B(x)) [-] at x = (x1[j], x2[i], x3, x4): shape (len(x2), len(x1)).

    Parameters
    ----------
    factorize : callable
        x -> (A(x), B(x)), an SDC factorization of the Pendubot.
    x1, x2 : numpy.ndarray
        The grid's axes [rad].
    velocities : tuple of float
        (x3, x4) = (q1', q2') [rad/s] held over the grid.
    """
    out = np.empty((len(x2), len(x1)))
    for i, b in enumerate(x2):
        for j, a in enumerate(x1):
            out[i, j] = controllability(*factorize(np.array([a, b, *velocities])))
    return out


def determinant_sign_map(factorize: Factorization, x1: np.ndarray, x2: np.ndarray,
                         velocities: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """sign det [B AB A^2B A^3B] of (A(x), B(x)) on the grid of :func:`measure_map` (-1, 0 or
    1): the determinant is continuous in x, so a sign change between neighbouring grid points
    means a zero of it (an uncontrollable x) between them (:func:`sign_changes`)."""
    out = np.empty((len(x2), len(x1)))
    for i, b in enumerate(x2):
        for j, a in enumerate(x1):
            am, bm = factorize(np.array([a, b, *velocities]))
            cols = [bm[:, 0]]
            for _ in range(am.shape[0] - 1):
                cols.append(am @ cols[-1])
            out[i, j] = np.sign(np.linalg.det(np.column_stack(cols)))
    return out


def sign_changes(signs: np.ndarray, x1: np.ndarray, x2: np.ndarray) -> list[tuple[float, float]]:
    """Midpoints (x1, x2) [rad] of the grid edges (neighbours along x1 or x2) across which
    ``signs`` (from :func:`determinant_sign_map`) goes from -1 to 1 or back: points within
    half a grid step of the zero set of the determinant."""
    out = []
    rows, cols = np.nonzero(signs[:, :-1] * signs[:, 1:] < 0)
    out += [(float(0.5 * (x1[j] + x1[j + 1])), float(x2[i])) for i, j in zip(rows, cols)]
    rows, cols = np.nonzero(signs[:-1, :] * signs[1:, :] < 0)
    out += [(float(x1[j]), float(0.5 * (x2[i] + x2[i + 1]))) for i, j in zip(rows, cols)]
    return out


def holding_torque(p: pb.PendubotParameters, x: np.ndarray) -> float:
    """u* = G1(q) = g th4 cos q1 + g th5 cos(q1 + q2) [N m]: the shoulder torque that holds link
    1 at rest at zero velocity; with link 2 vertical (G2 = 0) the configuration is then an
    equilibrium."""
    q1, q2, _, _ = sdc_state_to_pendubot(x)
    return p.g * p.theta4 * math.cos(q1) + p.g * p.theta5 * math.cos(q1 + q2)


def linearization(p: pb.PendubotParameters, x: np.ndarray, u: float,
                  eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(df/dx + dg/dx u, g(x)) of the Pendubot at (x, u) by central differences of step eps
    (entries accurate to about 1e-9 of their scale)."""
    def rate(s: np.ndarray, torque: float):
        return pb.derivative(p, sdc_state_to_pendubot(s), torque, 0.0)

    return linearise(rate, x, u, eps)


def equilibrium(x1: float, link2_up: bool = True) -> np.ndarray:
    """The equilibrium x = (x1, x2, 0, 0) with link 2 vertical: x1 + x2 = 0 (up) or pi (down)
    (x2 wrapped into (-pi, pi])."""
    x2 = (0.0 if link2_up else math.pi) - x1
    x2 = math.atan2(math.sin(x2), math.cos(x2))
    return np.array([x1, x2, 0.0, 0.0])


def scaled_controllability(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest singular value of [b, a b, ..., a^(n-1) b] with a = A / ||A||_2 and
    b = B / ||B||_2 [-] (module docstring): 0 for an uncontrollable pair, continuous in (A, B)."""
    a = a / max(np.linalg.norm(a, 2), 1e-300)
    col = b[:, 0] / max(np.linalg.norm(b), 1e-300)
    cols = [col]
    for _ in range(a.shape[0] - 1):
        cols.append(a @ cols[-1])
    return float(np.linalg.svd(np.column_stack(cols), compute_uv=False)[-1])


def linearization_measures(p: pb.PendubotParameters, x: np.ndarray) -> tuple[float, float]:
    """(column-scaled, scaled) controllability measures [-] of the linearization at x with the
    holding torque u* (:func:`holding_torque`)."""
    a, b = linearization(p, x, holding_torque(p, x))
    return controllability(a, b), scaled_controllability(a, b)


def zero_positions(measure: np.ndarray, x1: np.ndarray, x2: np.ndarray,
                   below: float) -> list[tuple[float, float]]:
    """The grid points (x1, x2) [rad] where ``measure`` (from :func:`measure_map`) is below
    ``below``."""
    rows, cols = np.nonzero(measure < below)
    return [(float(x1[j]), float(x2[i])) for i, j in zip(rows, cols)]
