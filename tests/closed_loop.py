"""Closed-loop scenarios used by the master's tests, built in code (test helper)."""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sl

from cosim.scenario import from_dict
from fmus.models import pendubot as pb
from fmus.models.linear import linearise

PLANT = pb.PendubotParameters.table_4_1()
X0 = (math.pi / 2 - 0.05, 0.05, 0.0, 0.0)
STATE = ("q1", "q2", "dq1", "dq2")


def pendubot_lqr() -> np.ndarray:
    """LQR gain about the upright equilibrium (Q = diag(10, 10, 1, 1), R = 1)."""
    a, b = linearise(lambda x, u: pb.derivative(PLANT, x, u, 0.0), pb.UPRIGHT)
    p = sl.solve_continuous_are(a, b, np.diag([10.0, 10.0, 1.0, 1.0]), np.eye(1))
    return (b.T @ p).ravel()


def pendubot_loop(paths, step=1e-3, algorithm="gauss-seidel", stop_time=2.0, lag=None,
                  record_interval=0.01, **extra_controller):
    """Pendubot + StateFeedback (LQR), optionally with a lag FMU between u and tau."""
    k = pendubot_lqr()
    controller = {f"k{i + 1}": float(k[i]) for i in range(4)} | {"r1": math.pi / 2} | extra_controller
    instances = {
        "plant": {"fmu": str(paths["Pendubot"]), "parameters": dict(zip((f"{s}_0" for s in STATE), X0))},
        "controller": {"fmu": str(paths["StateFeedback"]), "parameters": controller},
    }
    connections = [{"from": f"plant.{s}", "to": f"controller.x{i + 1}"} for i, s in enumerate(STATE)]
    if lag is None:
        connections.append({"from": "controller.u", "to": "plant.tau"})
    else:
        instances["lag"] = {"fmu": str(lag), "parameters": {"T": 0.01}}
        connections += [{"from": "controller.u", "to": "lag.u"}, {"from": "lag.y", "to": "plant.tau"}]
    return from_dict({
        "experiment": {"stop_time": stop_time, "step": step, "algorithm": algorithm},
        "instances": instances, "connections": connections,
        "record": {"interval": record_interval, "variables": [f"plant.{s}" for s in STATE] + ["controller.u"]},
    }, source="<pendubot loop>")
