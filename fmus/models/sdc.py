"""State-dependent coefficient factorizations f(x) = A(x) x, g(x) = B(x) (thesis eq. 2.7).

Our own derivations (the thesis's printed matrices, eq. 2.42 and 2.49, have errata: see
reports/errata.md). Both plants are written D(q) q'' + H(x) x = [u_1, 0]^T with the bias
torques h = C + G + F = H(x) x factored term by term; then rows 3-4 of A are -D^-1 H and
B = D^-1 [b, 0]^T. ``sinc(v) = sin(v)/v`` (1 at v = 0) keeps every entry bounded.

Pendubot, x = (q1 - pi/2, q2, q1', q2'), u = tau (upright is x = 0)::

    G1 = -g th4 sin x1 - g th5 sin(x1 + x2),  G2 = -g th5 sin(x1 + x2)
    H1 = [-g th4 sinc x1 - g th5 s12, -g th5 s12, mu1, -th3 sin x2 (2 x3 + x4)]
    H2 = [-g th5 s12, -g th5 s12, th3 sin x2 x3, mu2],      s12 = sinc(x1 + x2)

Rotary pendulum with the SRV02 folded in (the controller's view), x = (theta, alpha,
theta', alpha'), u = V: tau = Lambda V - B_e theta' (eq. 2.46-2.48)::

    H1 = [0, 0, 2 De2 sin a cos a alpha' + Br + B_e, De3 sin a alpha']
    H2 = [0, -De5 g sinc a, -De2 sin a cos a theta', Bp],    b = Lambda
"""
from __future__ import annotations

import math

import numpy as np

from .motor_gearbox import MotorGearboxParameters
from .pendubot import PendubotParameters, mass_matrix as pendubot_mass
from .rotary_pendulum import RotaryPendulumParameters, mass_matrix as rip_mass


def sinc(v: float) -> float:
    """sin(v)/v, 1 at v = 0 (unnormalised; numpy's sinc is sin(pi v)/(pi v))."""
    if abs(v) < 1e-4:
        return 1.0 - v * v / 6.0 + v ** 4 / 120.0
    return math.sin(v) / v


def inverse_mass(d11: float, d12: float, d22: float) -> tuple[float, float, float]:
    """(i11, i12, i22) of D^-1 for the symmetric 2 x 2 mass matrix D = [[d11, d12], [d12, d22]]
    (Cramer's rule: (d22, -d12, d11) / det, det = d11 d22 - d12^2)."""
    det = d11 * d22 - d12 * d12
    return d22 / det, -d12 / det, d11 / det


def _assemble(d11: float, d12: float, d22: float, h1: list[float], h2: list[float],
              b: float) -> tuple[np.ndarray, np.ndarray]:
    i11, i12, i22 = inverse_mass(d11, d12, d22)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    for j in range(4):
        a[2, j] = -(i11 * h1[j] + i12 * h2[j])
        a[3, j] = -(i12 * h1[j] + i22 * h2[j])
    return a, np.array([[0.0], [0.0], [i11 * b], [i12 * b]])


def pendubot_to_sdc_state(q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """(q1, q2, q1', q2') -> x with the origin upright."""
    return q[0] - math.pi / 2, q[1], q[2], q[3]


def sdc_state_to_pendubot(x) -> tuple[float, float, float, float]:
    """Inverse of :func:`pendubot_to_sdc_state`."""
    return x[0] + math.pi / 2, x[1], x[2], x[3]


def pendubot_reference(chi: float, dchi: float) -> np.ndarray:
    """Reference state for q2 = chi with link 2 upright (x1 + x2 = 0), eq. 4.2: (-chi, chi, -chi', chi')."""
    return np.array([-chi, chi, -dchi, dchi])


def pendubot_reference_rate(chi: float, dchi: float, omega: float) -> np.ndarray:
    """d/dt of :func:`pendubot_reference` for a reference of the exosystem (eq. 4.11-4.12) of
    frequency omega (chi'' = -omega^2 chi)."""
    w2 = omega * omega
    return np.array([-dchi, dchi, w2 * chi, -w2 * chi])


def pendubot(p: PendubotParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A(x), B(x) of the Pendubot (module docstring)."""
    x1, x2, x3, x4 = x
    s12, s2 = p.g * p.theta5 * sinc(x1 + x2), math.sin(x2)
    h1 = [-p.g * p.theta4 * sinc(x1) - s12, -s12, p.mu1, -p.theta3 * s2 * (2.0 * x3 + x4)]
    h2 = [-s12, -s12, p.theta3 * s2 * x3, p.mu2]
    return _assemble(*pendubot_mass(p, x2), h1, h2, 1.0)


def rotary_pendulum(p: RotaryPendulumParameters, m: MotorGearboxParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A(x), B(x) of the rotary pendulum driven through the SRV02 by the voltage (docstring)."""
    _, d2, d3, _, d5 = p.deltas
    _, alpha, dth, dal = x
    s, c = math.sin(alpha), math.cos(alpha)
    h1 = [0.0, 0.0, 2.0 * d2 * s * c * dal + p.Br + m.back_emf_damping, d3 * s * dal]
    h2 = [0.0, -d5 * p.g * sinc(alpha), -d2 * s * c * dth, p.Bp]
    return _assemble(*rip_mass(p, alpha), h1, h2, m.voltage_gain)
