"""Plants integrate accurately inside fmi2DoStep whatever the communication step."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.single_runs import rows
from fmus.models import pendubot as pb
from fmus.models import rotary_pendulum as rp

# Uncontrolled swings about the hanging position (regular, not chaotic, motion).
CASES = {
    "Pendubot": (("q1", "q2"), dict(q1_0=-math.pi / 2 + 0.4, q2_0=0.3, dq1_0=0.0, dq2_0=0.5),
                 lambda x: pb.derivative(pb.PendubotParameters.table_4_1(), x, 0.0, 0.0)),
    "RotaryPendulum": (("theta", "alpha"), dict(theta_0=0.0, alpha_0=math.pi - 0.4, dtheta_0=0.3, dalpha_0=0.0),
                       lambda x: rp.derivative(rp.RotaryPendulumParameters.table_4_3(), x, 0.0)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_same_trajectory_at_1ms_and_10ms_and_equal_to_a_monolithic_solution(fmu_paths, name):
    positions, start, rhs = CASES[name]
    fine = rows(fmu_paths[name], positions, 1e-3, 5000, start)
    coarse = rows(fmu_paths[name], positions, 1e-2, 500, start)
    assert np.max(np.abs(fine[::10, 1:] - coarse[:, 1:])) < 1e-6
    x0 = [start[f"{n}_0"] for n in (*positions, *("d" + p for p in positions))]
    ref = solve_ivp(lambda t, x: rhs(x), (0.0, 5.0), x0, method="DOP853", rtol=1e-12,
                    atol=1e-12, t_eval=coarse[:, 0])
    assert np.max(np.abs(coarse[:, 1:] - ref.y[:2].T)) < 1e-6
    assert np.ptp(coarse[:, 1]) > 0.3  # the run really swings
