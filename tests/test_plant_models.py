"""The plant models against an independent Lagrangian derivation, energy and equilibria."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmus.models import pendubot as pb
from fmus.models import rotary_pendulum as rp
from fmus.models.validation import ParameterError
from tests.lagrangian import pendubot_accelerations, rotary_pendulum_accelerations

RNG_SEED = 20261213


def _random_states(rng, n, speed=6.0):
    q = rng.uniform(-math.pi, math.pi, size=(n, 2))
    dq = rng.uniform(-speed, speed, size=(n, 2))
    return np.hstack([q, dq])


def _rel_close(a, b, rtol=1e-10):
    scale = max(1.0, abs(a), abs(b))
    return abs(a - b) <= rtol * scale


def test_pendubot_matches_lagrangian_at_1000_random_states():
    rng = np.random.default_rng(RNG_SEED)
    accel = pendubot_accelerations()
    base = dict(pb.TABLE_4_1)
    for x in _random_states(rng, 1000):
        # perturb the physical parameters too, so the theta grouping itself is checked
        phys = {k: v * rng.uniform(0.5, 1.5) for k, v in base.items()}
        phys["lc1"] = min(phys["lc1"], phys["l1"])
        phys["lc2"] = min(phys["lc2"], phys["l2"])
        tau1, tau2 = rng.uniform(-2, 2, size=2)
        p = pb.PendubotParameters.from_physical(**phys)
        got = pb.derivative(p, x, tau1, tau2)
        want = accel(x, phys["m1"], phys["m2"], phys["l1"], phys["lc1"], phys["lc2"],
                     phys["I1"], phys["I2"], phys["mu1"], phys["mu2"], phys["g"], tau1, tau2)
        assert got[0] == x[2] and got[1] == x[3]
        assert _rel_close(got[2], want[0]) and _rel_close(got[3], want[1]), (x, got, want)


def test_rotary_pendulum_matches_lagrangian_at_1000_random_states():
    rng = np.random.default_rng(RNG_SEED + 1)
    accel = rotary_pendulum_accelerations()
    for x in _random_states(rng, 1000):
        par = {k: v * rng.uniform(0.5, 1.5) for k, v in rp.TABLE_4_3.items()}
        tau1, tau2 = rng.uniform(-1, 1, size=2)
        p = rp.RotaryPendulumParameters(**par)
        got = rp.derivative(p, x, tau1, tau2)
        want = accel(x, *(par[k] for k in ("mp", "Lr", "Lp", "Jr", "Jp", "Br", "Bp", "g")),
                     tau1, tau2)
        assert _rel_close(got[2], want[0]) and _rel_close(got[3], want[1]), (x, got, want)


def _energy_drift(model, p, x0, t_end=10.0):
    sol = solve_ivp(lambda t, x: model.derivative(p, x, 0.0, 0.0), (0.0, t_end), x0,
                    method="DOP853", rtol=1e-13, atol=1e-13, dense_output=False,
                    t_eval=np.linspace(0.0, t_end, 501))
    assert sol.success
    e = np.array([model.energy(p, x) for x in sol.y.T])
    # relative to the energy scale of the motion: the kinetic energy range plus the
    # potential range the system can visit
    scale = max(model.kinetic_energy(p, x) for x in sol.y.T) + (
        np.ptp([model.potential_energy(p, x) for x in sol.y.T]))
    return float(np.max(np.abs(e - e[0])) / scale)


@pytest.mark.parametrize("params", [pb.PendubotParameters.table_4_1(),
                                    pb.PendubotParameters.appendix_f()], ids=["table", "theta"])
def test_pendubot_energy_conserved_without_friction_and_input(params):
    p = pb.PendubotParameters(**{**params.__dict__, "mu1": 0.0, "mu2": 0.0})
    drift = _energy_drift(pb, p, [0.3, -1.0, 2.0, -3.0])
    assert drift < 1e-8, drift


def test_rotary_pendulum_energy_conserved_without_friction_and_input():
    p = rp.RotaryPendulumParameters(**{**rp.TABLE_4_3, "Br": 0.0, "Bp": 0.0})
    drift = _energy_drift(rp, p, [0.0, 2.5, 3.0, -4.0])
    assert drift < 1e-8, drift


def test_friction_dissipates_energy():
    p = pb.PendubotParameters.table_4_1()
    x0 = [0.3, -1.0, 2.0, -3.0]
    sol = solve_ivp(lambda t, x: pb.derivative(p, x, 0.0, 0.0), (0, 5), x0, rtol=1e-10, atol=1e-10)
    assert pb.energy(p, sol.y[:, -1]) < pb.energy(p, x0) - 1e-3


@pytest.mark.parametrize("model,params,points", [
    (pb, pb.PendubotParameters.table_4_1(), [pb.UPRIGHT, pb.HANGING,
                                             (math.pi / 2, math.pi, 0, 0), (-math.pi / 2, math.pi, 0, 0)]),
    (rp, rp.RotaryPendulumParameters.table_4_3(), [rp.UPRIGHT, rp.HANGING, (1.3, 0.0, 0, 0)]),
])
def test_equilibria_are_equilibria(model, params, points):
    for x in points:
        assert max(abs(v) for v in model.derivative(params, x, 0.0, 0.0)) < 1e-12


def test_pendubot_off_equilibrium_is_not_an_equilibrium():
    d = pb.derivative(pb.PendubotParameters.table_4_1(), (0.0, 0.0, 0.0, 0.0), 0.0, 0.0)
    assert abs(d[2]) > 1.0  # both links horizontal: gravity accelerates them


def test_parameter_sets_disagree_on_theta2_as_documented():
    table = pb.PendubotParameters.table_4_1()
    code = pb.PendubotParameters.appendix_f()
    for name in ("theta1", "theta3", "theta4", "theta5"):
        assert getattr(table, name) == pytest.approx(getattr(code, name), rel=0.02), name
    assert table.theta2 / code.theta2 == pytest.approx(1.39, abs=0.01)


@pytest.mark.parametrize("change,name", [
    (dict(m1=-0.1), "m1"), (dict(l2=0.0), "l2"), (dict(lc2=0.5), "lc2"),
    (dict(I1=float("nan")), "I1"), (dict(g=float("inf")), "g"), (dict(mu1=-1e-3), "mu1"),
])
def test_pendubot_physical_parameters_rejected(change, name):
    with pytest.raises(ParameterError) as err:
        pb.PendubotParameters.from_physical(**{**pb.TABLE_4_1, **change})
    assert err.value.name == name and name in str(err.value)


def test_pendubot_theta_inertia_not_positive_definite_rejected():
    with pytest.raises(ParameterError, match="positive definite"):
        pb.PendubotParameters(**{**pb.APPENDIX_F_THETA, "theta3": 0.03})


def test_rotary_pendulum_singular_inertia_rejected():
    with pytest.raises(ParameterError, match="positive definite"):
        rp.RotaryPendulumParameters(**{**rp.TABLE_4_3, "Jr": 0.0, "Jp": 0.0})
