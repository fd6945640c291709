"""Independent derivation of the plants' equations of motion with sympy.

The equations come from the geometry and the energies alone (Euler-Lagrange, eq. 2.32-2.36),
never from the model code, so agreement with the numeric models checks both the thesis's
printed equations and our transcription of them.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

t = sp.symbols("t")


def _euler_lagrange(kinetic, potential, dissipation, q, forces):
    dq = [qi.diff(t) for qi in q]
    lag = kinetic - potential
    eqs = []
    for qi, dqi, Qi in zip(q, dq, forces):
        eqs.append(sp.diff(lag.diff(dqi), t) - lag.diff(qi) + dissipation.diff(dqi) - Qi)
    return eqs


def _solve_accelerations(eqs, q, symbols):
    """Write the equations as M(x) q'' + h(x) = 0 and return x, params -> q'' (numeric solve)."""
    qs = sp.symbols("x1 x2 x3 x4")
    dd = sp.symbols("a1 a2")
    subs = {}
    for i, qi in enumerate(q):
        subs[qi.diff(t, 2)] = dd[i]
    for i, qi in enumerate(q):
        subs[qi.diff(t)] = qs[2 + i]
    for i, qi in enumerate(q):
        subs[qi] = qs[i]
    plain = sp.Matrix([e.subs(subs) for e in eqs])
    mass = plain.jacobian(dd)
    rest = plain.subs({dd[0]: 0, dd[1]: 0})
    f = sp.lambdify((qs, *symbols), (mass.tolist(), list(rest)), "math")

    def accelerations(x, *params):
        m, h = f(list(x), *params)
        return np.linalg.solve(np.array(m, dtype=float), -np.array(h, dtype=float).ravel())

    return accelerations


@lru_cache(maxsize=None)
def pendubot_accelerations():
    """(x, m1, m2, l1, lc1, lc2, I1, I2, mu1, mu2, g, tau1, tau2) -> (q1'', q2'')."""
    m1, m2, l1, lc1, lc2, I1, I2, mu1, mu2, g, tau1, tau2 = sp.symbols(
        "m1 m2 l1 lc1 lc2 I1 I2 mu1 mu2 g tau1 tau2", real=True)
    q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
    # centres of mass; q1 from the horizontal, q2 relative to link 1
    p1 = sp.Matrix([lc1 * sp.cos(q1), lc1 * sp.sin(q1)])
    p2 = sp.Matrix([l1 * sp.cos(q1) + lc2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + lc2 * sp.sin(q1 + q2)])
    v1, v2 = p1.diff(t), p2.diff(t)
    kinetic = (m1 * v1.dot(v1) / 2 + m2 * v2.dot(v2) / 2 + I1 * q1.diff(t) ** 2 / 2
               + I2 * (q1.diff(t) + q2.diff(t)) ** 2 / 2)
    potential = g * (m1 * p1[1] + m2 * p2[1])
    rayleigh = (mu1 * q1.diff(t) ** 2 + mu2 * q2.diff(t) ** 2) / 2
    eqs = _euler_lagrange(kinetic, potential, rayleigh, [q1, q2], [tau1, tau2])
    return _solve_accelerations(eqs, [q1, q2], (m1, m2, l1, lc1, lc2, I1, I2, mu1, mu2, g, tau1, tau2))


@lru_cache(maxsize=None)
def rotary_pendulum_accelerations():
    """(x, mp, Lr, Lp, Jr, Jp, Br, Bp, g, tau1, tau2) -> (theta'', alpha'')."""
    mp, Lr, Lp, Jr, Jp, Br, Bp, g, tau1, tau2 = sp.symbols(
        "mp Lr Lp Jr Jp Br Bp g tau1 tau2", real=True)
    th, al = sp.Function("theta")(t), sp.Function("alpha")(t)
    # arm tip, then the pendulum's centre of mass at Lp/2 in the plane normal to the arm;
    # alpha = 0 upright
    tip = sp.Matrix([Lr * sp.cos(th), Lr * sp.sin(th), 0])
    normal = sp.Matrix([sp.sin(th), -sp.cos(th), 0])
    com = tip + Lp / 2 * (sp.sin(al) * normal + sp.cos(al) * sp.Matrix([0, 0, 1]))
    v = com.diff(t)
    # arm inertia Jr about the pivot; pendulum inertia Jp about its centre of mass for
    # rotation about the arm axis (the model's stated convention)
    kinetic = Jr * th.diff(t) ** 2 / 2 + mp * v.dot(v) / 2 + Jp * al.diff(t) ** 2 / 2
    potential = mp * g * com[2]
    rayleigh = (Br * th.diff(t) ** 2 + Bp * al.diff(t) ** 2) / 2
    eqs = _euler_lagrange(kinetic, potential, rayleigh, [th, al], [tau1, tau2])
    return _solve_accelerations(eqs, [th, al], (mp, Lr, Lp, Jr, Jp, Br, Bp, g, tau1, tau2))
