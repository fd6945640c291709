"""Optimal sliding-mode tracking of the Pendubot (fmus.models.control.sliding_mode), FMI-free:
the regular form (fmus.models.regular_form) and its SDC factorization against the plant model, and the closed loop (plant
integrated with RK4, 1 ms control step, thesis section 4.1.6 scenario) against the SDRE
tracker on the full state, with and without a 0.1 N m disturbance on tau."""
from __future__ import annotations

import cmath
import functools
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pytest

from fmus.models import designs, metrics, sdc
from fmus.models import pendubot as pb
from fmus.models import regular_form as rf
from fmus.models.control import sliding_mode as sm
from fmus.models.control.catalog import LAWS
from fmus.models.control.modes import Mode
from fmus.models.control.riccati import ControllerFailure, algebraic_riccati
from fmus.models.integration import integrate

P = pb.PendubotParameters.appendix_f()
X0 = pb.X0_4_1_3  # (q1, q2, q1', q2'), section 4.1.6
H, T_END, AMPLITUDE, OMEGA = 1e-3, 20.0, 1.2, 0.2
DISTURBANCES = {
    "none": lambda t: 0.0,
    "step": lambda t: 0.1 if t >= 8.0 else 0.0,
    "sine": lambda t: 0.1 * math.sin(t),
}


# --- regular form and factorization -------------------------------------------------------

def _states(rng, n, x2_max=2.3):
    """Random (q1 - pi/2, q2, q1', q2') in the admissible region |x2| < 2.57 rad, with exact
    zeros and tiny values where the sin(x)/x terms meet 0."""
    x = np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-x2_max, x2_max, n),
                         rng.uniform(-8, 8, (n, 2))])
    x[::5, 0] = 0.0
    x[1::5, 1] = 0.0
    x[2::5, :2] = rng.choice([0.0, 1e-9, -1e-12, 1e-5], size=(len(x[2::5]), 2))
    x[3::5, 0] = -x[3::5, 1]  # x1 + x2 = 0: link 2 upright
    x[4::7] = 0.0
    return x


def _kappa_c(z, p=P):
    """-D22/D12 written independently of the module, complex-valued for the complex step."""
    return -p.theta2 / (p.theta2 + p.theta3 * cmath.cos(z))


def _dkappa(x2: float, p=P) -> float:
    """kappa'(x2) by the complex step: exact to rounding."""
    return _kappa_c(complex(x2, 1e-30), p).imag / 1e-30


def _first_block_rate(x, u: float, p=P) -> np.ndarray:
    """d/dt (x1, x2, x3 - kappa x4) from the plant model's accelerations."""
    q = sdc.sdc_state_to_pendubot(x)
    _, _, dd1, dd2 = pb.derivative(p, q, u, 0.0)
    _, d12, d22 = pb.mass_matrix(p, x[1])
    return np.array([x[2], x[3], dd1 + d22 / d12 * dd2 - _dkappa(x[1], p) * x[3] ** 2])


def _close(got, want, rel=1e-12):
    scale = max(1.0, float(np.max(np.abs(want))))
    return float(np.max(np.abs(np.asarray(got) - want))) <= rel * scale


def test_transformation_and_its_inverse():
    rng = np.random.default_rng(11)
    for x in _states(rng, 2000):
        xr = rf.to_regular(P, x)
        assert xr[:2] == tuple(x[:2]) and xr[3] == x[3]
        assert _close(rf.from_regular(P, xr), x, 1e-15)
        # kappa = g3/g4 of eq. 4.5 from the model's own input column: (D22, -D12)/det
        g3, g4 = rf.input_gains(P, x[1])
        assert rf.kappa(P, x[1]) == pytest.approx(g3 / g4, rel=1e-14)
        assert rf.kappa(P, x[1]) == pytest.approx(_kappa_c(x[1]).real, rel=1e-14)
        assert rf.dkappa(P, x[1]) == pytest.approx(_dkappa(x[1]), rel=1e-12, abs=1e-15)


def test_regular_form_first_block_does_not_depend_on_u_and_matches_the_plant():
    rng = np.random.default_rng(12)
    for x, u, d in zip(_states(rng, 10_000), rng.uniform(-3, 3, 10_000), rng.uniform(-1, 1, 10_000)):
        want = _first_block_rate(x, 0.0)
        assert _close(_first_block_rate(x, u), want)          # eq. 2.15 holds: no u in x1'
        got = rf.regular_derivative(P, x, u, d)
        assert _close(got[:3], want)
        q = sdc.sdc_state_to_pendubot(x)
        assert _close([got[3]], [pb.derivative(P, q, u + d, 0.0)[3]])  # second block


@pytest.mark.parametrize("params", [pb.PendubotParameters.appendix_f(), pb.PendubotParameters.table_4_1()],
                         ids=["theta", "table"])
def test_first_block_factorization_is_exact(params):
    rng = np.random.default_rng(13)
    for x, u in zip(_states(rng, 10_000), rng.uniform(-3, 3, 10_000)):
        a1, b1 = rf.first_block_sdc(params, x)
        assert np.all(np.isfinite(a1)) and np.all(np.isfinite(b1))
        got = a1 @ np.array(rf.to_regular(params, x)[:3]) + b1[:, 0] * x[3]
        assert _close(got, _first_block_rate(x, u, params)), x


def test_first_block_factorization_at_the_origin_is_the_linearisation():
    a1, b1 = rf.first_block_sdc(P, np.zeros(4))
    eps = 1e-6

    def rate(xr, v):  # first-block rate at regular-form state xr and pseudo-control v
        return _first_block_rate(rf.from_regular(P, (*xr, v)), 0.0)

    jac = np.column_stack([(rate(eps * e, 0.0) - rate(-eps * e, 0.0)) / (2 * eps) for e in np.eye(3)])
    jb = (rate(np.zeros(3), eps) - rate(np.zeros(3), -eps)) / (2 * eps)
    assert np.allclose(a1, jac, rtol=1e-7, atol=1e-7)
    assert np.allclose(b1[:, 0], jb, rtol=1e-7, atol=1e-9)


def test_first_block_reference_is_the_upright_state_in_regular_coordinates():
    for chi, dchi in [(0.0, 0.24), (1.2, 0.0), (-0.7, 0.19), (0.3, -0.1)]:
        want = rf.to_regular(P, sdc.pendubot_reference(chi, dchi))[:3]
        assert np.allclose(rf.first_block_reference(P, chi, dchi), want, rtol=0, atol=1e-15)


# --- closed loop --------------------------------------------------------------------------

@dataclass(frozen=True)
class Run:
    t: np.ndarray
    q: np.ndarray        # (q1, q2, q1', q2')
    u: np.ndarray
    sigma: np.ndarray
    chi: np.ndarray

    def after(self, t0: float) -> np.ndarray:
        return self.t >= t0

    @property
    def error(self) -> np.ndarray:
        return self.q[:, 1] - self.chi

    def rms(self, t0: float = 5.0) -> float:
        m = self.after(t0)
        return metrics.rms_error(self.chi[m], self.q[m, 1])

    def upright_deviation(self, t0: float = 5.0) -> float:
        m = self.after(t0)
        return metrics.upright_deviation(self.q[m, 0], self.q[m, 1])


def _simulate(controller: str, disturbance: str) -> Run:
    """20 s of the section 4.1.6 scenario; d is added to tau (the matched input)."""
    d_of_t = DISTURBANCES[disturbance]
    # the sliding mode, or the SDRE alone with the eq. 4.3 weights
    c = LAWS["pendubot_sliding_mode" if controller == "smc" else "pendubot_sdre"].build(Mode.ONLINE, P)
    n = int(round(T_END / H))
    t, q, u, sig, ref = np.arange(n) * H, np.zeros((n, 4)), np.zeros(n), np.zeros(n), np.zeros(n)
    state = X0
    for i in range(n):
        chi, dchi = AMPLITUDE * math.sin(OMEGA * t[i]), AMPLITUDE * OMEGA * math.cos(OMEGA * t[i])
        x = np.array(sdc.pendubot_to_sdc_state(state))
        e = c.evaluate(x, sdc.pendubot_reference(chi, dchi))
        if controller == "smc":
            sig[i] = e.sigma
        q[i], u[i], ref[i] = state, e.u, chi
        tau = e.u + d_of_t(t[i])
        state = integrate(lambda s: pb.derivative(P, s, tau, 0.0), state, H, H)
        c.advance(e, H)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(u))
    return Run(t, q, u, sig, ref)


@functools.lru_cache(maxsize=None)
def _all_runs() -> dict[tuple[str, str], Run]:
    """The six runs the closed-loop tests share (3.5 s each), on as many cores as there are."""
    keys = [(c, d) for c in ("smc", "sdre") for d in DISTURBANCES]
    workers = min(len(keys), os.cpu_count() or 1)
    if workers == 1:
        return {k: _simulate(*k) for k in keys}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(zip(keys, pool.map(_simulate, *zip(*keys))))


def simulate(controller: str, disturbance: str) -> Run:
    return _all_runs()[controller, disturbance]


def _linear_prediction_rms() -> float:
    """rms of q2 - chi predicted by the linearised first block under ideal sliding (x4 = v*),
    with the online z of eq. 3.9 (z' = (A - B K)^T z + Q r) and P at its algebraic value."""
    a, b = rf.first_block_sdc(P, np.zeros(4))
    design = designs.PENDUBOT_FIRST_BLOCK
    k = b.T @ algebraic_riccati(a, b, design) / design.r
    closed, jw = a - b @ k, 1j * OMEGA * np.eye(3)
    r = np.array([-1.0, 1.0, -(1.0 + rf.kappa(P, 0.0)) * 1j * OMEGA])  # per unit of chi
    z = np.linalg.solve(jw - closed.T, np.diag(design.q) @ r)
    x = np.linalg.solve(jw - closed, b @ (b.T @ z) / design.r)
    return abs(x[1] - 1.0) * AMPLITUDE / math.sqrt(2.0)


def test_tracks_q2_with_link_2_upright():
    run = simulate("smc", "none")
    m = run.after(5.0)
    assert run.upright_deviation() < 0.05  # the brief's bound
    # Link 2 is not held exactly upright: the FIB steady state (eq. 4.14) needs the offset
    # delta of quasi_static_offset, whatever the controller; in the sliding mode the first
    # block reproduces it, so the deviation is of its size (measured 1.12e-3 vs 1.11e-3).
    delta = max(abs(rf.quasi_static_offset(P, AMPLITUDE * math.sin(w), AMPLITUDE * OMEGA * math.cos(w),
                                           -AMPLITUDE * OMEGA ** 2 * math.sin(w)))
                for w in np.linspace(0, 2 * math.pi, 400))
    assert 5e-4 < delta < 1.2e-3
    assert run.upright_deviation() < 1.5 * delta
    # Tracking: the frozen-reference tracker (3.7-3.9) lags a moving reference. Its linearised
    # prediction (0.1053 rad rms) is the oracle; the sliding band (|sigma| ~ 3e-4 rad/s) adds
    # nothing visible, the 1.2 rad swing's nonlinearity is allowed 15 %. Measured: 0.1046.
    predicted = _linear_prediction_rms()
    assert 0.09 < predicted < 0.12
    assert abs(run.rms() - predicted) < 0.15 * predicted
    assert np.corrcoef(run.chi[m], run.q[m, 1])[0, 1] > 0.99


@pytest.mark.parametrize("disturbance", ["step", "sine"])
def test_rejects_a_matched_disturbance_better_than_the_sdre_tracker(disturbance):
    smc, smc0 = simulate("smc", disturbance), simulate("smc", "none")
    ref, ref0 = simulate("sdre", disturbance), simulate("sdre", "none")
    m = smc.after(5.0)
    # bounded: link 2 upright and the error no larger than the undisturbed one plus 10 %
    assert smc.upright_deviation() < 0.05
    assert metrics.max_error(smc.chi[m], smc.q[m, 1]) < 1.1 * metrics.max_error(smc0.chi[m], smc0.q[m, 1])
    # smaller than the SDRE tracker's under the same disturbance (measured 0.105 vs 0.12)
    assert smc.rms() < ref.rms()
    # The disturbance is felt by the SDRE tracker (2.2e-3 rad for both, a static offset of
    # its closed loop); in the sliding mode it is matched and cancelled by w: for the sine
    # only the O(h^2) sampling band is left (measured 4e-6 rad), for the step the re-reaching
    # after the jump, about 0.03 s (w moves b * 0.1 N m at k2), ends with a small residue
    # (measured 1.3e-4 rad).
    dev_smc = np.max(np.abs(smc.error - smc0.error)[m])
    dev_ref = np.max(np.abs(ref.error - ref0.error)[m])
    assert dev_ref > 1e-3
    assert dev_smc < (0.25 if disturbance == "step" else 0.02) * dev_ref


def test_sigma_reaches_a_small_neighbourhood_of_zero():
    run = simulate("smc", "none")
    assert abs(run.sigma[0]) > 0.02  # there is a reaching phase (sigma(0) = 0.05 rad/s)
    # Sampled super-twisting: |sigma| of order k2 h^2 = 1.2e-4 rad/s once reached (Levant's
    # second-order sliding accuracy); we allow 8 k2 h^2 (measured 2.6e-4 after 0.05 s).
    bound = 8 * sm.DEFAULT_K2 * H ** 2
    assert np.max(np.abs(run.sigma[run.after(0.5)])) < bound
    # a continuous torque: per step u moves by at most (2 k1 |sigma|^1/2 + k2 h) / b_min
    # (the root term can change sign), b_min = 37.4 at |x2| = 1.2 rad; the smooth part of u
    # changes by ~5e-4 N m per step
    b_min = -rf.input_gains(P, AMPLITUDE)[1]
    du = np.abs(np.diff(run.u))[run.after(0.5)[1:]]
    assert np.max(du) < (2 * sm.DEFAULT_K1 * math.sqrt(bound) + sm.DEFAULT_K2 * H) / b_min + 1e-3
    # after the step disturbance at 8 s, sigma leaves the band and comes back
    step = simulate("smc", "step")
    assert np.max(np.abs(step.sigma[(step.t >= 8.0) & (step.t < 8.1)])) > bound
    assert np.max(np.abs(step.sigma[step.after(8.3)])) < bound


def test_sign_conventions_and_admissible_region():
    # sigma' = b u + phi with b = -g4 = D12/det > 0 on the admissible region |x2| < 2.57 rad
    for x2 in np.linspace(-2.5, 2.5, 51):
        assert -rf.input_gains(P, x2)[1] > 0
    c = sm.OptimalSlidingMode(P)
    # x4 below v* (sigma > 0) must rise; x4' = f4 + g4 u with g4 < 0, so that takes u < 0
    x = np.array([0.0, 0.0, 0.0, -0.5])
    still = sdc.pendubot_reference(0.0, 0.0)
    e = c.evaluate(x, still)
    assert e.sigma > 0 and e.u < 0
    q = sdc.sdc_state_to_pendubot(x)
    assert pb.derivative(P, q, e.u, 0.0)[3] > pb.derivative(P, q, 0.0, 0.0)[3]
    with pytest.raises(ValueError):
        sm.OptimalSlidingMode(P, k1=-1.0)
    with pytest.raises(ControllerFailure, match="admissible"):
        c.evaluate(np.array([0.0, 2.8, 0.0, 0.0]), still)
