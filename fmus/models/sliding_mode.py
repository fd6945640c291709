"""Optimal sliding-mode tracking control of the Pendubot (thesis sections 3.3 and 4.1.5).

State x = (x1, x2, x3, x4) = (q1 - pi/2, q2, q1', q2') (upright at x = 0), u = tau [N m],
D(q) q'' + h(x) = [u + d, 0]^T (eq. 2.40-2.41, ``fmus.models.pendubot``), d a torque
disturbance on tau (matched).

Regular form (eq. 2.13, 4.6-4.9; our derivation, the printed one has sign errata)
--------------------------------------------------------------------------------
q'' = (g3, g4) (u + d) + drift with g3 = D22/det, g4 = -D12/det (eq. 4.5), det = D11 D22 - D12^2.
With ``kappa(x2) = g3/g4 = -D22/D12 = -th2/(th2 + th3 cos x2)`` (eq. 4.7 prints +D22/D12) the
diffeomorphism (4.7)::

    x1' = (x1, x2, x3' = x3 - kappa(x2) x4),      x4' = x4

solves eq. 2.15: the unactuated row of D q'' = [u + d, 0] - h reads
q1'' + (D22/D12) q2'' = -h2/D12, so with kappa'(x2) = -th2 th3 sin x2 / D12^2::

    d/dt x1  = x3' + kappa(x2) v                      v = x4, the pseudo-control
    d/dt x2  = v
    d/dt x3' = -h2(x)/D12 - kappa'(x2) v^2            (first block: no u, no d)
    d/dt x4  = f4(x) + g4(x2) (u + d)                 (second block), f4 = (D12 h1 - D11 h2)/det

    h1 = -th3 sin x2 (2 x3 x4 + x4^2) - g th4 sin x1 - g th5 sin(x1 + x2) + mu1 x3
    h2 = th3 sin x2 x3^2 - g th5 sin(x1 + x2) + mu2 x4

kappa is singular where D12 = th2 + th3 cos x2 = 0 (|x2| = 2.57 rad with the appendix F
parameters; never with Table 4.1's, where th2 > th3): the controller refuses to run there.

SDC factorization of the first block (eq. 3.54, cf. 4.24), a = g th5 sinc(x1 + x2) / D12,
using kappa' = kappa th3 sin x2 / D12 and x3 = x3' + kappa x4::

    A1(x) = [[0, 0, 1],                                                B1(x2) = [kappa,
             [0, 0, 0],                                                          1,
             [a, a - th3 sinc(x2) (x3^2 + kappa x4^2) / D12, 0]]                 -mu2 / D12]

A1 uses the measured velocities x3 = q1', x4 = q2' of the full state (so ``factorize`` of
the tracker rebuilds x from x1' and the measured x4); B1 depends on x2 only. The choice
matters twice. (i) With P, z states of the online tracker, v* = -R^-1 B1^T (P x1' - z)
depends on the measurement only through x1' (whose derivative has no u) and B1(x2), so
sigma = v* - x4 has relative degree one with exactly the input gain -g4(x2); a B1 with x3 or
x4 in it would put u into d(v*)/dt. (ii) lambda = P x1' - z does not vanish while tracking
(it grows with Q), and -(dB1/dx2)^T lambda is a feedback gain the Riccati design does not
see: with the thesis's q1 = 1e5 (eq. 4.26) lambda reaches 3e3, that gain 390 rad/s per rad
and the online loop diverges at t = 2.6 s even with ideal sliding (x4 = v*). Moving the
state dependence of B1 into A1 (constant B1) is worse: x4 then drives P' and z' through A1
with the same large lambda, and the loop diverges already with q1 = 2000.

Reference (eq. 4.10-4.25): x2 follows chi(t) with link 2 upright, x1 + x2 = 0:
x1 = -chi, x2 = chi, x3 = -chi', x4 = chi', hence x3' = -(1 + kappa(chi)) chi'
(:func:`first_block_reference`). The exact FIB steady state (eq. 4.14) differs from it only by
the non-minimum-phase offset delta = q1 + q2 - pi/2 of :func:`quasi_static_offset`
(max 1.1e-3 rad for 1.2 sin(0.2 t); the periodic solution of the unactuated row, found
spectrally, differs from the quasi-static one by 8e-6 rad).

Super-twisting on sigma (eq. 3.53, 3.59)
----------------------------------------
sigma = v* - x4 (3.59): sigma' = b(x2) u + phi with b = -g4 = D12/det > 0 in the admissible
region (37.4 at |x2| = 1.2, 82.4 at 0 with the appendix F parameters), phi = d(v*)/dt - f4 - g4 d.
Since b > 0 a positive sigma calls for a negative u: the usual signs. We divide by the known
gain, u = nu / b(x2), so that sigma' = nu + phi with unit gain and::

    nu = -k1 |sigma|^(1/2) sign(sigma) + w,       w' = -k2 sign(sigma).

Levant (1993): with |phi'| <= L, sigma = sigma' = 0 in finite time if k2 > L and
k1^2 >= 4 L (k2 + L) / (k2 - L). L [rad/s^3] for chi = 1.2 sin(0.2 t), appendix F plant:

* steady state: phi = -b(chi) (tau_ss - d), tau_ss = -(th1 + th3 cos chi) chi'' + h1 the FIB
  torque along the reference; max |phi'| = 38.4 (b changes with chi: max |db/dx2| = 48);
* d = 0.1 sin t N m: |d(b d)/dt| <= 82.4 * 0.1 + 48 * 0.24 * 0.1 = 9.4;
* transient of the first block: measured along the closed loop from x(0) = (1.5607, 0.01,
  0.01, 0.01), max |phi'| = 45 (no disturbance) and 53 (sine) once sigma has been reached
  (t > 0.05 s); the initial jump of v* (sigma(0) = 0.05 rad/s) is a reaching phase, not a bound.

So L = 60 (the 47.8 of the bound and the 53 measured, with margin); k2 = 2 L = 120 and
k1^2 >= 4 * 60 * 180 / 60 = 720, k1 >= 26.8: k1 = 30. A step of d is not Lipschitz (phi' is a
Dirac at the jump) and is not covered by any L: we treat it as a new initial condition
(sigma, w - w_eq) from which the algorithm reconverges in finite time; w must move by
b * 0.1 N m (3.7 rad/s^2 at x2 = 1.2) at the rate k2, about 0.03 s.

The thesis's gains act on the torque without dividing by b (M1 = 10 on the root term and
M2 = 0.8 on the integral in the text, the other way round in the F.1.1 code); in our units
that is k = b M, e.g. k1 = 824, k2 = 66 at x2 = 0 for the text's.

Discretisation: the controller is sampled (u held over the step h, w integrated by Euler), so
sigma does not stay at 0 but in a band of order k2 h^2 (the second-order sliding accuracy of
a sampled super-twisting): at h = 1 ms, |sigma| <= 2.6e-4 rad/s after 0.05 s, and u moves by at
most (2 k1 |sigma|^(1/2) + k2 h) / b ~ 0.02 N m per step: a continuous, slightly chattering
torque, where a first-order sliding mode would switch by its full gain.

Weights and modes: Q = diag(2000, 1, 10) on e = r - x1', R = 1 on v. q1 = 2000 is the F.1.2
SDRE's weight; the thesis's 1e5 (4.26, F.1.1) fails as said above and its state-dependent
q2 = 1/(0.5 |chi - x2| + 1) (at most 1) is replaced by 1 (a Design is constant). q2 - chi then
lags the reference: rms 0.105 rad after 5 s online (the linearised first block under ideal
sliding, with z from eq. 3.9, predicts 0.1053), 0.052 in ``algebraic`` mode (but there P
depends on x4 through A1, so (i) holds only approximately) and 0.048 in ``lqr`` mode.
"""
from __future__ import annotations

import math

import numpy as np

from .pendubot import PendubotParameters, bias_torques, mass_matrix
from .sdc import sdc_state_to_pendubot, sinc
from .sdre import ControllerFailure, Design, Tracker, state_text

#: First-block weights on e = r - (x1, x2, x3') and on v (module docstring, "Weights").
DEFAULT_Q: tuple[float, float, float] = (2000.0, 1.0, 10.0)
DEFAULT_R: float = 1.0
#: Super-twisting gains for L = 60 rad/s^3 (module docstring).
DEFAULT_K1: float = 30.0
DEFAULT_K2: float = 120.0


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
    d11, d12, d22 = mass_matrix(p, x2)
    det = d11 * d22 - d12 * d12
    return d22 / det, -d12 / det


def _check_admissible(p: PendubotParameters, x2: float) -> None:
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
    det = d11 * d22 - d12 * d12
    h1, h2 = bias_torques(p, sdc_state_to_pendubot(x))
    f4 = (d12 * h1 - d11 * h2) / det
    return x3, x4, -h2 / d12 - dkappa(p, x2) * x4 * x4, f4 - d12 / det * (u + d)


def first_block_sdc(p: PendubotParameters, x) -> tuple[np.ndarray, np.ndarray]:
    """A1(x), B1(x2) with d/dt x1' = A1 x1' + B1 x4 exactly (module docstring; cf. eq. 4.24)."""
    x1, x2, x3, x4 = x
    d12 = _d12(p, x2)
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

    ``x`` is the measured state (q1 - pi/2, q2, q1', q2'), ``chi``, ``dchi`` [rad, rad/s] the
    reference for q2 and its rate. ``q``, ``r``: first-block weights; ``options`` go to the
    first block's :class:`fmus.models.sdre.Tracker` (``mode``: ``online``, the thesis's
    forward-integrated P, z, by default, or ``algebraic``, ``lqr``; ``max_substep``, ...);
    ``k1`` [rad^(1/2)/s^(3/2)], ``k2`` [rad/s^3]: super-twisting gains on the normalised
    sigma' = nu + phi (u = nu / b, b = -g4 > 0), ``w0`` the integral term's initial value.
    """

    def __init__(self, p: PendubotParameters, q: tuple[float, float, float] = DEFAULT_Q,
                 r: float = DEFAULT_R, k1: float = DEFAULT_K1, k2: float = DEFAULT_K2,
                 w0: float = 0.0, **options):
        if not (k1 > 0 and k2 > 0):
            raise ValueError(f"super-twisting gains must be positive, got k1={k1!r}, k2={k2!r}")
        if options.get("mode") == "preview":
            raise ValueError("the sliding mode's first block has no preview mode (SlidingModeTracker)")
        self.p, self.k1, self.k2, self.w = p, float(k1), float(k2), float(w0)
        self._x4 = 0.0
        self.tracker = Tracker(self._factorize, Design(tuple(q), r, np.eye(3)), **options)

    def _factorize(self, xr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # A1 needs the full state: the first block's x1' and the measured x4
        return first_block_sdc(self.p, from_regular(self.p, (*xr, self._x4)))

    def evaluate(self, x, chi: float, dchi: float) -> dict:
        """u [N m] and diagnostics: sigma [rad/s], the first block's state and reference,
        controllability of (A1, B1) and the tracker's stage cost."""
        x = np.asarray(x, dtype=float)
        _check_admissible(self.p, x[1])
        self._x4 = float(x[3])
        xr = np.array(to_regular(self.p, x)[:3])
        ref = first_block_reference(self.p, chi, dchi)
        inner = self.tracker.evaluate(xr, ref)
        v = inner["u"]
        sigma = float(v - x[3])
        b = -input_gains(self.p, x[1])[1]  # sigma' = b u + phi with b = D12/det > 0
        nu = -self.k1 * math.sqrt(abs(sigma)) * _sign(sigma) + self.w
        u = nu / b
        if not math.isfinite(u):
            raise ControllerFailure(f"the control input is {u!r} at x = {state_text(x)}")
        return {"u": u, "sigma": sigma, "x_regular": xr, "ref": ref,
                "controllability": inner["controllability"], "stage_cost": inner["stage_cost"],
                "_tracker": inner}

    def advance(self, x, chi: float, dchi: float, h: float, evaluated: dict) -> None:
        """Integrate the tracker's (P, z) (A1, B1 and the reference held) and
        w' = -k2 sign(sigma) (Euler) over h, after ``evaluate(x, chi, dchi)`` gave ``evaluated``."""
        self.tracker.advance(evaluated["x_regular"], evaluated["ref"], h, evaluated["_tracker"])
        self.w -= h * self.k2 * _sign(evaluated["sigma"])


class SlidingModeTracker:
    """:class:`OptimalSlidingMode` behind the interface of :class:`fmus.models.sdre.Tracker`
    on the Pendubot's reference vector (-chi, chi, -chi', chi'). The reference's rate is not
    used: no ``preview`` mode here (the first block's reference (-chi, chi, -(1 + kappa(chi))
    chi') is not an exosystem output, and no preview of it is designed)."""

    def __init__(self, smc: OptimalSlidingMode):
        self.smc = smc

    @property
    def cost(self) -> float:
        """J of eq. 3.4 on the first block (the inner tracker accumulates it)."""
        return self.smc.tracker.cost

    def evaluate(self, x, ref: np.ndarray, ref_rate: np.ndarray | None = None) -> dict:
        return self.smc.evaluate(x, ref[1], ref[3])

    def advance(self, x, ref: np.ndarray, h: float, evaluated: dict) -> None:
        self.smc.advance(x, ref[1], ref[3], h, evaluated)
