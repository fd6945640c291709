"""The Pendubot's regular form (thesis eq. 2.13, 4.5-4.9) and the SDC factorization of its
first block (eq. 3.54, cf. 4.24), for the optimal sliding mode
(:mod:`fmus.models.control.sliding_mode`); the derivation and the design choices are in
reports/sliding_mode_design.md.

State x = (x1, x2, x3, x4) = (q1 - pi/2, q2, q1', q2') (upright at x = 0), u = tau [N m],
D(q) q'' + h(x) = [u + d, 0]^T (eq. 2.40-2.41, :mod:`fmus.models.pendubot`), d a torque
disturbance on tau (matched). With g3 = D22/det, g4 = -D12/det (eq. 4.5),
det = D11 D22 - D12^2, and kappa(x2) = g3/g4 = -D22/D12 = -th2/(th2 + th3 cos x2) (eq. 4.7
prints +D22/D12), the diffeomorphism (4.7)::

    (x1, x2, x3' = x3 - kappa(x2) x4, x4)

gives, with kappa'(x2) = -th2 th3 sin x2 / D12^2 and v = x4 the pseudo-control::

    d/dt x1  = x3' + kappa(x2) v
    d/dt x2  = v
    d/dt x3' = -h2(x)/D12 - kappa'(x2) v^2            (first block: no u, no d)
    d/dt x4  = f4(x) + g4(x2) (u + d)                 (second block), f4 = (D12 h1 - D11 h2)/det

kappa is singular where D12 = th2 + th3 cos x2 = 0: the law refuses to run there
(:func:`check_admissible`). The first block's factorization, the project's
(:func:`first_block_sdc`; the thesis's eq. 4.24 splits the gravity term otherwise:
:func:`first_block_sdc_eq_4_24`), with a = g th5 sinc(x1 + x2) / D12::

    A1(x) = [[0, 0, 1],                                                B1(x2) = [kappa,
             [0, 0, 0],                                                          1,
             [a, a - th3 sinc(x2) (x3^2 + kappa x4^2) / D12, 0]]                 -mu2 / D12]

A1 uses the measured velocities x3 = q1', x4 = q2' of the full state; B1 depends on x2 only.
"""
from __future__ import annotations

import math

import numpy as np

from .control.riccati import ControllerFailure
from .pendubot import PendubotParameters, bias_torques, mass_matrix
from .sdc import inverse_mass, sdc_state_to_pendubot, sinc


def _d12(p: PendubotParameters, x2: float) -> float:
    return mass_matrix(p, x2)[1]


def kappa(p: PendubotParameters, x2: float) -> float:
    """kappa = g3/g4 = -D22/D12 (eq. 4.7 prints +D22/D12)."""
    return -p.theta2 / _d12(p, x2)


def dkappa(p: PendubotParameters, x2: float) -> float:
    """d kappa / d x2 = -th2 th3 sin x2 / D12^2."""
    d12 = _d12(p, x2)
    return -p.theta2 * p.theta3 * math.sin(x2) / (d12 * d12)


def input_gains(p: PendubotParameters, x2: float) -> tuple[float, float]:
    """(g3, g4) = (D22, -D12)/det of eq. 4.5: the columns of g(x) on q1'', q2''."""
    i11, i12, _ = inverse_mass(*mass_matrix(p, x2))
    return i11, i12


def check_admissible(p: PendubotParameters, x2: float) -> None:
    """Refuse x2 [rad] where kappa is singular (D12 = th2 + th3 cos x2 <= 1e-3 th2).

    Raises
    ------
    ControllerFailure
        If x2 is outside the regular form's admissible region.
    """
    if _d12(p, x2) <= 1e-3 * p.theta2:
        raise ControllerFailure(f"x2 = {x2!r} is outside the regular form's admissible region "
                                "(D12 = th2 + th3 cos x2 <= 0: kappa is singular)")


def to_regular(p: PendubotParameters, x) -> tuple[float, float, float, float]:
    """x = (q1 - pi/2, q2, q1', q2') -> (x1, x2, x3', x4), eq. 4.7 (corrected)."""
    x1, x2, x3, x4 = x
    return x1, x2, x3 - kappa(p, x2) * x4, x4


def from_regular(p: PendubotParameters, xr) -> tuple[float, float, float, float]:
    """Inverse of :func:`to_regular`."""
    x1, x2, x3r, x4 = xr
    return x1, x2, x3r + kappa(p, x2) * x4, x4


def regular_derivative(p: PendubotParameters, x, u: float, d: float = 0.0
                       ) -> tuple[float, float, float, float]:
    """d/dt (x1, x2, x3', x4) from the regular form (module docstring), at state x (original
    coordinates) with input u and disturbance torque d on tau."""
    _, x2, x3, x4 = x
    d11, d12, d22 = mass_matrix(p, x2)
    _, i12, i22 = inverse_mass(d11, d12, d22)
    h1, h2 = bias_torques(p, sdc_state_to_pendubot(x))
    f4 = -(i12 * h1 + i22 * h2)
    return x3, x4, -h2 / d12 - dkappa(p, x2) * x4 * x4, f4 + i12 * (u + d)


def _first_block_sdc(p: PendubotParameters, x, gravity1: float, gravity2: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """A1, B1 with the gravity term g th5 sin(x1 + x2) / D12 of d/dt x3' split as
    gravity1 x1 + gravity2 x2 [1/s^2]; the rest is shared by both factorizations."""
    _, x2, x3, x4 = x
    d12 = _d12(p, x2)
    k = kappa(p, x2)
    coriolis = -p.theta3 * sinc(x2) * (x3 * x3 + k * x4 * x4) / d12
    a1 = np.array([[0.0, 0.0, 1.0],
                   [0.0, 0.0, 0.0],
                   [gravity1, gravity2 + coriolis, 0.0]])
    b1 = np.array([[k], [1.0], [-p.mu2 / d12]])
    return a1, b1


def first_block_sdc(p: PendubotParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A1(x), B1(x2) with d/dt x1' = A1 x1' + B1 x4 exactly, the project's factorization
    (module docstring): gravity as a = g th5 sinc(x1 + x2) / D12 in both a31 and a32."""
    x1, x2 = x[0], x[1]
    a = p.g * p.theta5 * sinc(x1 + x2) / _d12(p, x2)
    return _first_block_sdc(p, x, a, a)


def first_block_sdc_eq_4_24(p: PendubotParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A1(x), B1(x2) of the thesis's eq. 4.24, errata 25-26 fixed (the thesis's design; its
    appendix F.1.1 code has another A1, erratum 30): with
    sin(x1 + x2) = sinc(x1) cos(x2) x1 + cos(x1) sinc(x2) x2::

        a31 = g th5 sinc(x1) cos(x2) / D12
        a32 = (g th5 cos(x1) - th3 (x3^2 + kappa x4^2)) sinc(x2) / D12      (x3 = q1')
        a33 = 0,   B1 = (kappa, 1, -mu2 / D12)

    Exact, like :func:`first_block_sdc`, and equal to it at the origin.
    """
    x1, x2 = x[0], x[1]
    d12 = _d12(p, x2)
    return _first_block_sdc(p, x, p.g * p.theta5 * sinc(x1) * math.cos(x2) / d12,
                            p.g * p.theta5 * math.cos(x1) * sinc(x2) / d12)


def first_block_reference(p: PendubotParameters, chi: float, dchi: float) -> np.ndarray:
    """Reference for (x1, x2, x3'): link 2 upright while q2 = chi (eq. 4.25, geometric)."""
    return np.array([-chi, chi, -(1.0 + kappa(p, chi)) * dchi])


def quasi_static_offset(p: PendubotParameters, chi: float, dchi: float, ddchi: float) -> float:
    """Deviation delta = q1 + q2 - pi/2 of the exact FIB steady state (eq. 4.14) from upright.

    With q2 = chi, q1 = pi/2 - chi + delta the unactuated row of D q'' + h = 0 is
    D12 (delta'' - chi'') + th2 chi'' + th3 sin chi (delta' - chi')^2 - g th5 sin delta
    + mu2 chi' = 0; for a slow reference delta'', delta' are negligible and
    sin delta = (th3 (sin chi chi'^2 - cos chi chi'') + mu2 chi') / (g th5).
    """
    s = (p.theta3 * (math.sin(chi) * dchi * dchi - math.cos(chi) * ddchi)
         + p.mu2 * dchi) / (p.g * p.theta5)
    return math.asin(max(-1.0, min(1.0, s)))
