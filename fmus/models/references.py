"""Reference signals r(t) and their derivatives."""
from __future__ import annotations

import math


def sine(t: float, amplitude: float, omega: float, offset: float = 0.0) -> tuple[float, float]:
    """r = offset + A sin(omega t), dr/dt = A omega cos(omega t) (thesis: 1.2 sin(0.2 t))."""
    return offset + amplitude * math.sin(omega * t), amplitude * omega * math.cos(omega * t)
