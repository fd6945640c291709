"""Optimal sliding-mode tracking control of the Pendubot (thesis sections 3.3 and 4.1.5).

State x = (x1, x2, x3, x4) = (q1 - pi/2, q2, q1', q2') (upright at x = 0), u = tau [N m],
D(q) q'' + h(x) = [u + d, 0]^T (eq. 2.40-2.41, ``fmus.models.pendubot``).

Regular form (eq. 2.13, 4.6-4.9; our derivation, the printed one has errata)
---------------------------------------------------------------------------
q'' = (g3, g4) (u + d) + drift with g3 = D22/det, g4 = -D12/det (eq. 4.5), det = D11 D22 - D12^2.
With ``kappa(x2) = g3/g4 = -D22/D12 = -th2/(th2 + th3 cos x2)`` the diffeomorphism (4.7)::

    x1' = (x1, x2, x3' = x3 - kappa(x2) x4),      x4' = x4

removes u from the third row (it solves eq. 2.15): the second row of D q'' = [.., 0] - h reads
q1'' + (D22/D12) q2'' = -h2/D12, so with kappa'(x2) = -th2 th3 sin x2 / D12^2::

    d/dt x1  = x3' + kappa(x2) v                          v = x4, the pseudo-control
    d/dt x2  = v
    d/dt x3' = -h2(x)/D12 - kappa'(x2) v^2                (first block, no u)
    d/dt x4  = f4(x) + g4(x2) (u + d)                     (second block)

    h2 = th3 sin x2 x3^2 - g th5 sin(x1 + x2) + mu2 x4.

kappa is singular where D12 = th2 + th3 cos x2 = 0 (|x2| = 2.57 rad with the appendix F
parameters; never with Table 4.1's, th2 > th3): the controller refuses to run there.

SDC factorization of the first block (eq. 3.54, cf. 4.24), with s12 = sinc(x1 + x2) and
kappa' = kappa th3 sin x2 / D12::

    A1 = [[0, 0, 1],                          B1 = [kappa(x2),
          [0, 0, 0],                                1,
          [a, a - th3 sinc(x2) (x3^2 + kappa x4^2) / D12, 0]]      -mu2 / D12]
    a = g th5 s12 / D12

A1 uses the measured velocities x3 = q1', x4 = q2' of the full state; B1 depends on x2 only.
That choice matters: v* = -R^-1 B1^T (P x1' - z) then depends on the state only through
x1', whose derivative contains no u, and through B1(x2); so sigma = v* - x4 has relative
degree one with exactly the input gain -g4(x2) (a B1 containing x3 or x4 would add
u-dependent terms to d(v*)/dt and change that gain).

Reference (section 4.1.5, eq. 4.10-4.23): the output x2 follows chi(t) with link 2 upright,
x1 + x2 = 0, so x1 = -chi, x2 = chi, x3 = -chi', x4 = chi', hence
x3' = -(1 + kappa(chi)) chi' (:func:`first_block_reference`). This is the FIB steady state up
to the small offset of :func:`quasi_static_offset` (below 2.5e-3 rad for 1.2 sin(0.2 t)).

Super-twisting on sigma (eq. 3.53, 3.59)
----------------------------------------
sigma = v* - x4 (3.59); sigma' = b(x2) u + phi(t) with b = -g4 = D12/det > 0 in the
admissible region (so the sign of u is the usual one) and phi = d(v*)/dt - f4 - g4 d. We
divide by the known input gain, u = nu / b(x2), so that sigma' = nu + phi with unit gain, and::

    nu = -k1 |sigma|^(1/2) sign(sigma) + w,       w' = -k2 sign(sigma).

Levant (1993): sigma and sigma' reach 0 in finite time if |phi'| <= L and
k2 > L, k1^2 >= 4 L (k2 + L) / (k2 - L). The bound L (rad/s^3) for 1.2 sin(0.2 t):

* steady state: u_eq = tau_ss - d with tau_ss = -(th1 + th3 cos chi) chi'' + h1 the FIB torque,
  phi = -b u_eq; max |phi'| = 12.6 (no disturbance) along the reference;
* disturbance 0.1 sin(t) N m: |d(b d)/dt| <= 82.4 * 0.1 + small = 8.3;
* the transient of the first block (v* moving while P, z converge and the error decays): measured
  along the closed loop from x(0) = (1.5607, 0.01, 0.01, 0.01), max |phi'| = 25 after the first
  0.3 s (the initial jump of v* is a reaching phase, not a perturbation bound).

Hence L = 40 with margin; k2 = 1.5 L = 60 and k1 = sqrt(4 L (k2 + L) / (k2 - L)) = 28.3 -> 30.
A step of d is not Lipschitz (phi' is a Dirac at the jump): it is not covered by L; we treat it
as a new initial condition (sigma, w - w_eq) from which the algorithm reconverges in finite
time (w moves 0.1 N m * b = 8.2 rad/s^2 at the rate k2, about 0.14 s).

The thesis's gains (M1 = 10, M2 = 0.8 in the text, swapped in the F.1.1 code) act on the torque
without dividing by b; in our units that is k = b M, e.g. k1 = 824, k2 = 66 (text).

Discretisation: ``advance`` holds u over the step h and integrates w with Euler. The sampled
super-twisting does not keep sigma at 0 but in a band |sigma| = O(h^2 k2) (second-order
sliding accuracy, Levant) plus the zero-order-hold effect; at h = 1 ms, |sigma| stays below
about 1e-3 rad/s and u chatters by about (k1 |sigma|^(1/2) + k2 h)/b ~ 1e-2 N m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .pendubot import PendubotParameters, mass_matrix
from .sdc import sinc
from .sdre import ControllerFailure, Design, Tracker

#: First-block weights Q on e = r - x1' = (x1, x2, x3') errors, and R on v: the thesis's
#: eq. 4.26 / F.1.1 (q1 = 1e5, q3 = 10 in the text, 1 in the code) with its state-dependent
#: q2 = 1/(0.5 |chi - x2| + 1) replaced by its value at zero error, 1 (Design is constant).
DEFAULT_Q: tuple[float, float, float] = (1e5, 1.0, 10.0)
DEFAULT_R: float = 1.0
#: Super-twisting gains (module docstring: L = 40 rad/s^3).
DEFAULT_K1: float = 30.0
DEFAULT_K2: float = 60.0


def kappa(p: PendubotParameters, x2: float) -> float:
    """kappa = g3/g4 = -D22/D12 (eq. 4.7 prints +D22/D12)."""
    return -p.theta2 / (p.theta2 + p.theta3 * math.cos(x2))


def dkappa(p: PendubotParameters, x2: float) -> float:
    """d kappa / d x2 = -th2 th3 sin x2 / D12^2."""
    d12 = p.theta2 + p.theta3 * math.cos(x2)
    return -p.theta2 * p.theta3 * math.sin(x2) / (d12 * d12)


def input_gains(p: PendubotParameters, x2: float) -> tuple[float, float]:
    """(g3, g4) = (D22, -D12)/det of eq. 4.5: the columns of g(x) on q1'', q2''."""
    d11, d12, d22 = mass_matrix(p, x2)
    det = d11 * d22 - d12 * d12
    return d22 / det, -d12 / det


def _check_admissible(p: PendubotParameters, x2: float) -> None:
    if p.theta2 + p.theta3 * math.cos(x2) <= 1e-3 * p.theta2:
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
    x1, x2, x3, x4 = x
    d11, d12, d22 = mass_matrix(p, x2)
    det = d11 * d22 - d12 * d12
    s2 = math.sin(x2)
    h1 = (-p.theta3 * s2 * (2.0 * x3 * x4 + x4 * x4) - p.g * p.theta4 * math.sin(x1)
          - p.g * p.theta5 * math.sin(x1 + x2) + p.mu1 * x3)
    h2 = p.theta3 * s2 * x3 * x3 - p.g * p.theta5 * math.sin(x1 + x2) + p.mu2 * x4
    f4 = (d12 * h1 - d11 * h2) / det
    k = kappa(p, x2)
    return x3, x4, -h2 / d12 - dkappa(p, x2) * x4 * x4, f4 - d12 / det * (u + d)


def first_block_sdc(p: PendubotParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A1(x), B1(x2) with d/dt x1' = A1 x1' + B1 x4 exactly (module docstring; cf. eq. 4.24)."""
    x1, x2, x3, x4 = x
    d12 = p.theta2 + p.theta3 * math.cos(x2)
    k = kappa(p, x2)
    a = p.g * p.theta5 * sinc(x1 + x2) / d12
    a1 = np.array([[0.0, 0.0, 1.0],
                   [0.0, 0.0, 0.0],
                   [a, a - p.theta3 * sinc(x2) * (x3 * x3 + k * x4 * x4) / d12, 0.0]])
    b1 = np.array([[k], [1.0], [-p.mu2 / d12]])
    return a1, b1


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


def _sign(v: float) -> float:
    return math.copysign(1.0, v) if v != 0.0 else 0.0


class OptimalSlidingMode:
    """SDRE tracker on the first block (pseudo-control v* = x4*, eq. 3.55) and super-twisting on
    sigma = v* - x4 (eq. 3.53, 3.59) for the second; module docstring for the derivation.

    ``x`` is the measured state (q1 - pi/2, q2, q1', q2'); ``mode`` as in
    :class:`fmus.models.sdre.Tracker` (``online``: the thesis's forward-integrated P, z).
    """

    def __init__(self, p: PendubotParameters, q: tuple[float, float, float] = DEFAULT_Q,
                 r: float = DEFAULT_R, k1: float = DEFAULT_K1, k2: float = DEFAULT_K2,
                 mode: str = "online", w0: float = 0.0, max_substep: float = 1e-3):
        if not (k1 > 0 and k2 > 0):
            raise ValueError(f"super-twisting gains must be positive, got k1={k1!r}, k2={k2!r}")
        self.p, self.k1, self.k2, self.w = p, float(k1), float(k2), float(w0)
        self._x = np.zeros(4)
        self.tracker = Tracker(self._factorize, Design(tuple(q), r, np.eye(3)), mode=mode,
                               max_substep=max_substep)

    def _factorize(self, xr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # the first block's state x1' plus the measured x4 give the full state
        return first_block_sdc(self.p, from_regular(self.p, (*xr, self._x[3])))

    def evaluate(self, x, chi: float, dchi: float) -> dict:
        """u [N m] and diagnostics: sigma [rad/s], v (= v*), w, ref, b, the tracker's dict."""
        x = np.asarray(x, dtype=float)
        _check_admissible(self.p, x[1])
        self._x = x
        xr = np.array(to_regular(self.p, x)[:3])
        ref = first_block_reference(self.p, chi, dchi)
        inner = self.tracker.evaluate(xr, ref)
        v = inner["u"]
        sigma = float(v - x[3])
        b = -input_gains(self.p, x[1])[1]  # sigma' = b u + phi, b = D12/det > 0
        nu = -self.k1 * math.sqrt(abs(sigma)) * _sign(sigma) + self.w
        u = nu / b
        if not math.isfinite(u):
            raise ControllerFailure(f"the control input is {u!r} at x = {np.round(x, 6).tolist()}")
        return {"u": u, "sigma": sigma, "v": v, "w": self.w, "nu": nu, "b": b, "ref": ref,
                "x_regular": xr, "_tracker": inner}

    def advance(self, x, chi: float, dchi: float, h: float, evaluated: dict) -> None:
        """Integrate the tracker's (P, z) and w' = -k2 sign(sigma) (Euler) over h."""
        self._x = np.asarray(x, dtype=float)
        self.tracker.advance(evaluated["x_regular"], evaluated["ref"], h, evaluated["_tracker"])
        self.w -= h * self.k2 * _sign(evaluated["sigma"])
