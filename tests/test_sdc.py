"""SDC factorizations: A(x) x + B(x) u = f(x) + g(x) u at 10 000 random states, with the
right-hand side from the plant models (themselves checked against a Lagrangian derivation)."""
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
from fmus.models.control.riccati import algebraic_riccati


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


@pytest.mark.parametrize("params", [pb.PendubotParameters.table_4_1(), pb.PendubotParameters.appendix_f()],
                         ids=["table", "theta"])
def test_pendubot_factorization_is_exact(params):
    rng = np.random.default_rng(7)
    for x, u in zip(_states(rng, 10_000), rng.uniform(-3, 3, 10_000)):
        q = sdc.sdc_state_to_pendubot(x)
        a, b = sdc.pendubot(params, x)
        _check(a, b, x, u, np.array(pb.derivative(params, q, u, 0.0)))


def test_rotary_pendulum_with_motor_factorization_is_exact():
    p, m = rp.RotaryPendulumParameters.table_4_3(), mg.MotorGearboxParameters(
        **{**mg.TABLE_4_3_MOTOR, "limit_voltage": False})
    rng = np.random.default_rng(8)
    for x, v in zip(_states(rng, 10_000), rng.uniform(-12, 12, 10_000)):
        a, b = sdc.rotary_pendulum(p, m, x)
        _check(a, b, x, v, np.array(rp.derivative(p, x, mg.load_torque(m, v, x[2]))))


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
