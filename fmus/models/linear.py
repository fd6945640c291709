"""Linear state feedback and numeric linearisation (the LQR baseline builds on these).

State feedback: u = u0 - sum_i k_i (x_i - r_i), clipped to +-u_max when u_max > 0.
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from .params import Param, table
from .validation import FINITE, NON_NEGATIVE

#: Number of state components of the state-feedback controller.
STATE_FEEDBACK_SIZE = 4

#: Parameters of :func:`state_feedback` for :data:`STATE_FEEDBACK_SIZE` states: gains k1..k4,
#: feed-forward u0 and saturation u_max (in the units of the plant's input and state).
STATE_FEEDBACK_PARAMETERS: dict[str, Param] = table(
    *(Param(f"k{i}", 0.0, None, FINITE, f"gain on state component {i}")
      for i in range(1, STATE_FEEDBACK_SIZE + 1)),
    Param("u0", 0.0, None, FINITE, "feed-forward input"),
    Param("u_max", 0.0, None, NON_NEGATIVE, "saturation |u| <= u_max (0: none)"),
)


def state_feedback(gains: Sequence[float], x: Sequence[float], r: Sequence[float],
                   u0: float = 0.0, u_max: float = 0.0) -> float:
    """u = u0 - K (x - r), saturated at +-u_max if u_max > 0."""
    u = u0 - sum(k * (xi - ri) for k, xi, ri in zip(gains, x, r))
    if u_max > 0.0:
        u = min(max(u, -u_max), u_max)
    return u


def linearise(f: Callable[[np.ndarray, float], Sequence[float]], x0: Sequence[float],
              u0: float = 0.0, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of dx/dt = f(x, u) at (x0, u0) by central differences."""
    x0 = np.asarray(x0, dtype=float)
    n = x0.size
    a = np.empty((n, n))
    for j in range(n):
        dx = np.zeros(n)
        dx[j] = eps
        a[:, j] = (np.asarray(f(x0 + dx, u0)) - np.asarray(f(x0 - dx, u0))) / (2 * eps)
    b = (np.asarray(f(x0, u0 + eps)) - np.asarray(f(x0, u0 - eps))) / (2 * eps)
    return a, b.reshape(n, 1)
