"""Small signal blocks placed between a controller and a plant."""
from __future__ import annotations

import math


def first_order_lag_step(y: float, u: float, h: float, T: float) -> float:
    """Exact zero-order-hold step of T y' = u - y: y(t+h) = u + (y(t) - u) exp(-h/T)."""
    return u + (y - u) * math.exp(-h / T)
