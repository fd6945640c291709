"""SDC factorizations, the project's and the thesis's: A(x) x + B(x) u = f(x) + g(x) u at
10 000 random states, with the right-hand side from the plant models (themselves checked
against a Lagrangian derivation); the two differ as SDRE designs (controllability along the
tracking path)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.models import designs
from fmus.models import motor_gearbox as mg
from fmus.models import pendubot as pb
from fmus.models import rotary_pendulum as rp
from fmus.models import sdc
from fmus.models.control.catalog import LAWS
from fmus.models.control.modes import Mode
from fmus.models.control.riccati import algebraic_riccati, controllability


def _states(rng, n):
    x = np.hstack([rng.uniform(-math.pi, math.pi, (n, 2)), rng.uniform(-8, 8, (n, 2))])
    # every fifth state has components exactly at 0 or tiny, where sin(x)/x terms meet x = 0
    x[::5, 0] = 0.0
    x[1::5, 1] = 0.0
    x[2::5, :2] = rng.choice([0.0, 1e-9, -1e-12, 1e-5], size=(len(x[2::5]), 2))
    x[3::5, 0] = -x[3::5, 1]  # x1 + x2 = 0: the sinc of the sum at 0
    return x


def _check(a, b, x, u, want):
    got = a @ x + b[:, 0] * u
    scale = max(1.0, float(np.max(np.abs(want))))
    assert np.max(np.abs(got - want)) <= 1e-12 * scale, (x, got, want)


@pytest.mark.parametrize("factorize", [sdc.pendubot, sdc.pendubot_thesis], ids=["improved", "thesis"])
@pytest.mark.parametrize("params", [pb.PendubotParameters.table_4_1(), pb.PendubotParameters.appendix_f()],
                         ids=["table", "theta"])
def test_pendubot_factorization_is_exact(factorize, params):
    rng = np.random.default_rng(7)
    for x, u in zip(_states(rng, 10_000), rng.uniform(-3, 3, 10_000)):
        q = sdc.sdc_state_to_pendubot(x)
        a, b = factorize(params, x)
        _check(a, b, x, u, np.array(pb.derivative(params, q, u, 0.0)))


@pytest.mark.parametrize("factorize", [sdc.rotary_pendulum, sdc.rotary_pendulum_thesis],
                         ids=["improved", "thesis"])
@pytest.mark.parametrize("set_name", ["Table 4.3", "appendix F.3"])
def test_rotary_pendulum_with_motor_factorization_is_exact(factorize, set_name):
    p = rp.RotaryPendulumParameters(**rp.PARAMETER_SETS[set_name].values)
    m = mg.MotorGearboxParameters(**{**mg.PARAMETER_SETS[set_name].values, "limit_voltage": False})
    rng = np.random.default_rng(8)
    for x, v in zip(_states(rng, 10_000), rng.uniform(-12, 12, 10_000)):
        a, b = factorize(p, m, x)
        _check(a, b, x, v, np.array(rp.derivative(p, x, mg.load_torque(m, v, x[2]))))


def test_the_thesis_rip_factorization_is_the_f3_code_on_its_constants():
    """On the F.3 constants, the entries the F.3 code computes (typed from its listing here:
    det, a32, a42, the friction entries, b; then A(3,3), A(4,3) less Kg^2 kt km / Rm B and
    B scaled by Kg kt / Rm) equal rotary_pendulum_thesis's."""
    th1, th2, th3, th4, th5 = 0.00692521, 0.00360582, 0.00462229, 0.00480772, 0.0213995
    mu1, mu2, g, kg, kt, km, rm = 0.5, 0.0005, 9.81, 70.0, 0.0077, 0.0077, 2.6
    p = rp.RotaryPendulumParameters(**rp.PARAMETER_SETS["appendix F.3"].values)
    m = mg.MotorGearboxParameters(**mg.PARAMETER_SETS["appendix F.3"].values)
    rng = np.random.default_rng(9)
    for x1, x2, x3, x4 in _states(rng, 1000):
        c = math.cos(x2)
        det = 1 / ((th1 + th2) * th4 - (th3 ** 2 + th2 * th4) * c ** 2)
        s = sdc.sinc(x2)
        a = np.zeros((4, 4))
        a[0, 2] = a[1, 3] = 1
        a[2, 1] = det * s * (-th3 * th4 * x4 ** 2 + g * th3 * th5 * c - 2 * th2 * th4 * x3 * x4 * c
                             + th2 * th3 * x3 ** 2 * c ** 2)
        a[2, 2], a[2, 3] = det * (-mu1 * th4), det * (-mu2 * th3 * c)
        a[3, 1] = det * s * (g * th1 * th5 + g * th2 * th5 + th1 * th2 * x3 ** 2 * c + th2 ** 2 * x3 ** 2 * c
                             - th3 ** 2 * x4 ** 2 * c - g * th2 * th5 * c ** 2
                             - 2 * th2 * th3 * x3 * x4 * c ** 2 - th2 ** 2 * x3 ** 2 * c ** 3)
        a[3, 2], a[3, 3] = det * (-mu1 * th3 * c), det * (-mu2 * th1 - mu2 * th2 + mu2 * th2 * c ** 2)
        b = np.array([0, 0, th4 * det, th3 * c * det])
        a[2, 2] -= kg ** 2 * kt * km / rm * b[2]
        a[3, 2] -= kg ** 2 * kt * km / rm * b[3]
        b = kg * kt * b / rm
        got_a, got_b = sdc.rotary_pendulum_thesis(p, m, (x1, x2, x3, x4))
        assert np.allclose(got_a, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))
        assert np.allclose(got_b[:, 0], b, rtol=1e-12, atol=0)


def _along_the_tracking_path(factorize, chi):
    """Controllability of (A, B) at x = (-chi, chi, 0, 0) (link 2 upright, at rest), appendix F."""
    return controllability(*factorize(pb.PendubotParameters.appendix_f(), np.array([-chi, chi, 0.0, 0.0])))


@pytest.mark.parametrize("chi, issue_value", [(0.0, 5.4e-2), (1.2, 3.2e-2), (1.4, 8.9e-3)])
def test_the_thesis_pendubot_factorization_loses_controllability_along_the_path(chi, issue_value):
    """Issue 12's figures for the thesis's A(x), to their two digits."""
    assert _along_the_tracking_path(sdc.pendubot_thesis, chi) == pytest.approx(issue_value, abs=0.051 * issue_value)


def test_the_project_factorization_keeps_more_controllability_along_the_path():
    """Ours equals the thesis's at chi = 0 (both are the Jacobian there), is above it on the
    whole path to 1.4 rad and ends at 6.6e-2 (issue 12: "ours stays above 6.6e-2", which the
    measure reaches only from chi = 0.53 rad on)."""
    chis = np.linspace(0.0, 1.4, 141)
    ours = np.array([_along_the_tracking_path(sdc.pendubot, c) for c in chis])
    theirs = np.array([_along_the_tracking_path(sdc.pendubot_thesis, c) for c in chis])
    assert ours[0] == pytest.approx(theirs[0], rel=1e-12)
    assert np.all(ours[1:] > theirs[1:])
    assert ours[-1] == pytest.approx(6.6e-2, abs=0.051 * 6.6e-2)
    assert np.min(ours) == pytest.approx(ours[0], rel=1e-12)


def test_sinc_is_accurate_near_zero():
    for v in (0.0, 1e-12, 1e-6, 9.9e-5, 1.01e-4, 0.3, -2.0):
        expected = 1.0 if v == 0 else math.sin(v) / v
        assert sdc.sinc(v) == pytest.approx(expected, rel=1e-15, abs=1e-16)


@pytest.mark.parametrize("q2", [0.0, 0.7, -2.0, 3.0])
def test_inverse_mass_is_the_inverse_of_the_mass_matrix(q2):
    for d11, d12, d22 in (pb.mass_matrix(pb.PendubotParameters.appendix_f(), q2),
                          rp.mass_matrix(rp.RotaryPendulumParameters.table_4_3(), q2)):
        i11, i12, i22 = sdc.inverse_mass(d11, d12, d22)
        product = np.array([[i11, i12], [i12, i22]]) @ np.array([[d11, d12], [d12, d22]])
        assert np.allclose(product, np.eye(2), rtol=0, atol=1e-12)


def test_factorization_at_the_origin_is_the_linearisation():
    """At x = 0 the SDC matrices are the Jacobian (all the terms are first-order exact)."""
    from fmus.models.linear import linearise

    p = pb.PendubotParameters.appendix_f()
    a, b = sdc.pendubot(p, (0.0, 0.0, 0.0, 0.0))
    a_lin, b_lin = linearise(lambda x, u: pb.derivative(p, sdc.sdc_state_to_pendubot(x), u, 0.0),
                             (0.0, 0.0, 0.0, 0.0))
    assert np.allclose(a, a_lin, atol=1e-6) and np.allclose(b, b_lin, atol=1e-6)


def test_online_riccati_integration_stays_stable_after_a_state_jump():
    """From P(0) at the origin, a state far away makes the closed loop fast (an eigenvalue
    near -4300 1/s): a fixed 1 ms RK4 step would diverge; the sub-stepping converges to the
    algebraic solution at that state instead."""
    p = pb.PendubotParameters.appendix_f()
    design = designs.PENDUBOT
    tracker = LAWS["pendubot_sdre"].build(Mode.ONLINE, p, design)
    x = np.array([-1.0, 1.01, -0.24, 0.24])
    ref = np.zeros(4)
    for _ in range(3000):
        tracker.advance(tracker.evaluate(x, ref), 1e-3)
    a, b = sdc.pendubot(p, x)
    target = algebraic_riccati(a, b, design)
    assert np.allclose(tracker.p, target, rtol=1e-6, atol=1e-6 * np.max(np.abs(target)))
