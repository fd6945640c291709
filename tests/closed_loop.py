"""Closed-loop scenarios used by the master's tests, built in code, and what the tests do
with scenarios: swap an FMU, compare with libcosim, measure tracking, run the CLI (test helper)."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import scipy.linalg as sl

from cosim.interop.libcosim import run_ssp_in_libcosim
from cosim.master import run
from cosim.scenario import Scenario, from_dict
from cosim.interop.ssp import export_ssp
from fmus.models import metrics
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
                  record_interval=0.01):
    """Pendubot + StateFeedback (LQR), optionally with a lag FMU between u and tau."""
    k = pendubot_lqr()
    controller = {f"k{i + 1}": float(k[i]) for i in range(4)} | {"r1": math.pi / 2}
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


def overflowing_loop(paths) -> Scenario:
    """StateFeedback with a huge gain (k1 = -1e7) on the Pendubot: the plant's step fails
    within the first second (a run that fails after it has recorded rows)."""
    return from_dict({
        "experiment": {"stop_time": 1.0, "step": 1e-3},
        "instances": {"reference": {"fmu": str(paths["Sine"])},
                      "controller": {"fmu": str(paths["StateFeedback"]), "parameters": {"k1": -1e7}},
                      "plant": {"fmu": str(paths["Pendubot"])}},
        "connections": [{"from": "reference.r", "to": "controller.r1"},
                        {"from": "controller.u", "to": "plant.tau"}],
        "record": {"variables": ["plant.q1"]}}, source="overflow.toml")


def with_fmu(scenario: Scenario, instance: str, fmu_stem: str, parameters: dict | None = None) -> Scenario:
    """``scenario`` with ``instance`` running ``<fmu_stem>.fmu`` from the same folder (and,
    if given, these parameters instead of its own)."""
    def swapped(i):
        i = replace(i, fmu=i.fmu.with_name(f"{fmu_stem}.fmu"))
        return i if parameters is None else replace(i, parameters=parameters)
    return replace(scenario, instances=tuple(swapped(i) if i.name == instance else i
                                             for i in scenario.instances))


def compare_with_libcosim(scenario: Scenario, ssp_path) -> tuple[np.ndarray, np.ndarray]:
    """Rows (time, *scenario.record) of our master and of libcosim running the scenario
    exported to ``ssp_path``; our row at t = 0 dropped (libcosim records none there)."""
    ssp = export_ssp(scenario, ssp_path)
    data = run(scenario).data
    theirs = run_ssp_in_libcosim(ssp, scenario.step, scenario.stop_time,
                                 [tuple(v.split(".")) for v in scenario.record])
    ours = np.column_stack([data[v] for v in ("time", *scenario.record)])[1:]
    assert ours.shape == theirs.shape
    return ours, theirs


def rms_after(d, t0: float, reference: str = "reference.r", output: str = "plant.q2") -> float:
    """rms of reference - output over the recorded rows with t > t0 (fmus.models.metrics)."""
    m = metrics.after(d["time"], t0)
    return metrics.rms_error(d[reference][m], d[output][m])


def upright_after(d, t0: float) -> float:
    """Largest |q1 + q2 - pi/2| (link 2's angle from upright) over the rows with t > t0."""
    m = metrics.after(d["time"], t0)
    return metrics.upright_deviation(d["plant.q1"][m], d["plant.q2"][m])


def cosim(*args, cwd=None, env=None):
    """The ``cosim`` command line in a subprocess (its exit code and output); ``env`` adds
    environment variables."""
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300,
                          env=None if env is None else {**os.environ, **env})
