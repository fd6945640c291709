"""State-dependent coefficient factorizations f(x) = A(x) x, g(x) = B(x) (thesis eq. 2.7).

Two factorizations of each plant, both exact, giving different SDRE controllers:

* the project's own (``pendubot``, ``rotary_pendulum``; the *improved* configuration),
  described below;
* the thesis's (``pendubot_thesis``: eq. 2.42 with the corrected alpha, the same as the
  appendix F.1.2 code; ``rotary_pendulum_thesis``: eq. 2.49 / the appendix F.3 code with the
  typos of errata entries 4 and 36 fixed; the *thesis* configuration), written entry by entry as the
  thesis prints them, in their docstrings.

The project's own: both plants are written D(q) q'' + H(x) x = [u_1, 0]^T with the bias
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


def pendubot_thesis(p: PendubotParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A(x), B(x) of the Pendubot as the thesis factors it: eq. 2.42, alpha corrected (errata 3),
    in the form of the appendix F.1.2 code (its ``det`` is the corrected alpha).

    With c = cos x2, s1 = sin(x1)/x1, s2 = sin(x2)/x2 (1 at 0), th1..th5, mu1, mu2 and g of
    ``p``, x = (q1 - pi/2, q2, q1', q2') (errata 2)::

        alpha = 1 / (th2 (th1 + th2 + 2 th3 c) - (th2 + th3 c)^2) = 1 / (th1 th2 - th3^2 c^2)
        a31 = alpha s1 (g th2 th4 - g th3 th5 c^2)
        a32 = alpha s2 (th2 th3 x3^2 + 2 th2 th3 x3 x4 + th2 th3 x4^2 + th3^2 x3^2 c
                        - g th3 th5 cos(x1) c)
        a33 = -alpha mu1 th2                  a34 = alpha (mu2 th2 + mu2 th3 c)
        a41 = alpha s1 (-g th2 th4 - g th3 th4 c + g th1 th5 c + g th3 th5 c^2)
        a42 = alpha s2 (-th1 th3 x3^2 - th2 th3 x3^2 - 2 th2 th3 x3 x4 - th2 th3 x4^2
                        + g th1 th5 cos(x1) - 2 th3^2 x3^2 c - 2 th3^2 x3 x4 c - th3^2 x4^2 c
                        + g th3 th5 cos(x1) c)
        a43 = alpha (mu1 th2 + mu1 th3 c)     a44 = alpha (-mu2 th1 - mu2 th2 - 2 mu2 th3 c)
        b3 = th2 / (th1 th2 - th3^2 c^2)      b4 = -(th2 + th3 c) / (th1 th2 - th3^2 c^2)

    Gravity sin(x1 + x2) is split as sin x1 cos x2 (column 1) + cos x1 sin x2 (column 2), and
    every Coriolis term is put in column 2 by sin(x2)/x2: A differs from :func:`pendubot`,
    f(x) = A(x) x does not.

    Parameters
    ----------
    p : PendubotParameters
        The controller's model.
    x : sequence of 4 floats
        The state (rad, rad, rad/s, rad/s).

    Returns
    -------
    tuple of numpy.ndarray
        A (4 x 4) [1/s, 1/s^2] and B (4 x 1) [rad/(s^2 N m)].
    """
    x1, x2, x3, x4 = x
    th1, th2, th3, th4, th5 = p.theta1, p.theta2, p.theta3, p.theta4, p.theta5
    g, mu1, mu2 = p.g, p.mu1, p.mu2
    c, c1 = math.cos(x2), math.cos(x1)
    s1, s2 = sinc(x1), sinc(x2)
    alpha = 1.0 / (-(th2 + th3 * c) ** 2 + th2 * (th1 + th2 + 2.0 * th3 * c))
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2, 0] = alpha * s1 * (g * th2 * th4 - g * th3 * th5 * c ** 2)
    a[2, 1] = alpha * s2 * (th2 * th3 * x3 ** 2 + 2.0 * th2 * th3 * x3 * x4 + th2 * th3 * x4 ** 2
                            + th3 ** 2 * x3 ** 2 * c - g * th3 * th5 * c1 * c)
    a[2, 2] = alpha * (-mu1 * th2)
    a[2, 3] = alpha * (mu2 * th2 + mu2 * th3 * c)
    a[3, 0] = s1 * alpha * (-g * th2 * th4 - g * th3 * th4 * c + g * th1 * th5 * c
                            + g * th3 * th5 * c ** 2)
    a[3, 1] = s2 * alpha * (-th1 * th3 * x3 ** 2 - th2 * th3 * x3 ** 2 - 2.0 * th2 * th3 * x3 * x4
                            - th2 * th3 * x4 ** 2 + g * th1 * th5 * c1
                            - 2.0 * th3 ** 2 * x3 ** 2 * c - 2.0 * th3 ** 2 * x3 * x4 * c
                            - th3 ** 2 * x4 ** 2 * c + g * th3 * th5 * c1 * c)
    a[3, 2] = alpha * (mu1 * th2 + mu1 * th3 * c)
    a[3, 3] = alpha * (-mu2 * th1 - mu2 * th2 - 2.0 * mu2 * th3 * c)
    den = th1 * th2 - th3 ** 2 * c ** 2
    return a, np.array([[0.0], [0.0], [th2 / den], [-(th2 + th3 * c) / den]])


def rotary_pendulum_thesis(p: RotaryPendulumParameters, m: MotorGearboxParameters,
                           x) -> tuple[np.ndarray, np.ndarray]:
    """A(x), B(x) of the rotary pendulum driven by the voltage as the thesis factors it:
    eq. 2.49, in the form of the appendix F.3 code, with the typos of errata entries 4 and 36
    fixed.

    With c = cos x2, s2 = sin(x2)/x2 (1 at 0), th1..th5 = Delta1..Delta5 of ``p`` (section
    2.4.4), B_eq = B_r + eta_g eta_m Kg^2 kt km / Rm, Lambda = eta_g Kg eta_m kt / Rm
    (eq. 2.48) of ``m`` and B_p of ``p``::

        Gamma = 1 / ((th1 + th2) th4 - (th3^2 + th2 th4) c^2)
        a31 = 0     a32 = Gamma s2 (-th3 th4 x4^2 + g th3 th5 c - 2 th2 th4 x3 x4 c
                                    + th2 th3 x3^2 c^2)
        a33 = -Gamma B_eq th4                 a34 = -Gamma B_p th3 c
        a41 = 0     a42 = Gamma s2 (g th1 th5 + g th2 th5 + th1 th2 x3^2 c + th2^2 x3^2 c
                                    - th3^2 x4^2 c - g th2 th5 c^2 - 2 th2 th3 x3 x4 c^2
                                    - th2^2 x3^2 c^3)
        a43 = -Gamma B_eq th3 c               a44 = Gamma (-B_p th1 - B_p th2 + B_p th2 c^2)
        b3 = Lambda Gamma th4                 b4 = Lambda Gamma th3 c

    Errata 4 and 36 fixed as the F.3 code has it: a42 without the printed trailing
    ``- th3^2 x4^2 cos(x2) + g th3 th5 cos(x1) cos(x2))`` (a repeated term and an x1 the
    dynamics do not contain), and a44 with B_p where eq. 2.49 prints B_eq in two of its terms.
    The F.3 code adds the back-emf part of B_eq and Lambda after building A and B
    (``A(3,3) -= Kg^2 kt km / Rm B(3)``, ``B = Kg kt B / Rm``): the same entries with
    eta_g = eta_m = 1 and B_r = its mu1.

    Parameters
    ----------
    p : RotaryPendulumParameters
        The controller's mechanical model.
    m : MotorGearboxParameters
        The controller's motor-gearbox model.
    x : sequence of 4 floats
        The state (theta, alpha, theta', alpha') [rad, rad, rad/s, rad/s].

    Returns
    -------
    tuple of numpy.ndarray
        A (4 x 4) [1/s, 1/s^2] and B (4 x 1) [rad/(s^2 V)].
    """
    _, x2, x3, x4 = x
    th1, th2, th3, th4, th5 = p.deltas
    g, b_p = p.g, p.Bp
    b_eq = p.Br + m.back_emf_damping
    c, s2 = math.cos(x2), sinc(x2)
    gamma = 1.0 / ((th1 + th2) * th4 - (th3 ** 2 + th2 * th4) * c ** 2)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2, 1] = gamma * s2 * (-th3 * th4 * x4 ** 2 + g * th3 * th5 * c - 2.0 * th2 * th4 * x3 * x4 * c
                            + th2 * th3 * x3 ** 2 * c ** 2)
    a[2, 2] = -gamma * b_eq * th4
    a[2, 3] = -gamma * b_p * th3 * c
    a[3, 1] = gamma * s2 * (g * th1 * th5 + g * th2 * th5 + th1 * th2 * x3 ** 2 * c
                            + th2 ** 2 * x3 ** 2 * c - th3 ** 2 * x4 ** 2 * c - g * th2 * th5 * c ** 2
                            - 2.0 * th2 * th3 * x3 * x4 * c ** 2 - th2 ** 2 * x3 ** 2 * c ** 3)
    a[3, 2] = -gamma * b_eq * th3 * c
    a[3, 3] = gamma * (-b_p * th1 - b_p * th2 + b_p * th2 * c ** 2)
    lam = m.voltage_gain
    return a, np.array([[0.0], [0.0], [lam * gamma * th4], [lam * gamma * th3 * c]])
