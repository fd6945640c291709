"""Fixed-step integration of a plant over one communication step.

The plants hold their input constant over a communication step (zero-order hold, as an FMI
co-simulation master delivers it) and advance with the classical fourth-order Runge-Kutta
method on a sub-step no longer than ``max_substep``. The sub-step count is
``ceil(h / max_substep)``, so the accuracy does not depend on the communication step chosen by
the master.
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

State = tuple[float, ...]
Derivative = Callable[[Sequence[float]], State]


def rk4(f: Derivative, x: Sequence[float], h: float) -> State:
    """One classical Runge-Kutta step of the autonomous system ``dx/dt = f(x)``."""
    k1 = f(x)
    k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)])
    k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)])
    k4 = f([xi + h * ki for xi, ki in zip(x, k3)])
    return tuple(xi + h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
                 for xi, a, b, c, d in zip(x, k1, k2, k3, k4))


def substeps(h: float, max_substep: float) -> int:
    """Number of equal sub-steps of length at most ``max_substep`` that make up ``h``."""
    return max(1, math.ceil(h / max_substep - 1e-9))


def advance(f: Derivative, x: Sequence[float], h: float, max_substep: float) -> State:
    """Advance ``x`` by ``h`` seconds with RK4 on ``substeps(h, max_substep)`` equal sub-steps."""
    n = substeps(h, max_substep)
    dt = h / n
    state = tuple(x)
    for _ in range(n):
        state = rk4(f, state, dt)
    return state
