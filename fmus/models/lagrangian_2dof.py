"""The parts common to both two-degree-of-freedom plants, D(q) q'' + h(q, q') = tau.

D is symmetric and given by its entries (D11, D12, D22).
"""
from __future__ import annotations


def accelerations(d11: float, d12: float, d22: float, r1: float, r2: float) -> tuple[float, float]:
    """Solve D q'' = r for q'' (Cramer's rule; D positive definite)."""
    det = d11 * d22 - d12 * d12
    return (d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det


def kinetic_energy(d11: float, d12: float, d22: float, v1: float, v2: float) -> float:
    """0.5 v^T D v [J]."""
    return 0.5 * (d11 * v1 * v1 + 2.0 * d12 * v1 * v2 + d22 * v2 * v2)
