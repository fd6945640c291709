"""The master on real FMUs: accuracy against a monolithic solution, algorithms, multi-rate,
results on disk, and an FMU written in C in place of the same block in Python."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.master import run
from cosim.results import load_results
from cosim.scenario import from_dict
from cosim.wiring import check_links, gauss_seidel_order
from cosim.fmu_info import read_fmu
from fmus.models import pendubot as pb
from fmus.models.linear import state_feedback
from tests.c_fmu.build_c_fmu import build_first_order_lag
from tests.closed_loop import PLANT, STATE, X0, pendubot_loop, pendubot_lqr
from tests.loops import each_loop  # noqa: F401 (a fixture)

pytestmark = pytest.mark.usefixtures("each_loop")  # every test with both stepping loops


def _monolithic(t_eval):
    k = pendubot_lqr()
    sol = solve_ivp(lambda t, x: pb.derivative(PLANT, x, state_feedback(k, x, pb.UPRIGHT), 0.0),
                    (0.0, t_eval[-1]), X0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t_eval)
    assert sol.success
    return sol.y.T


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_cosimulation_converges_to_the_monolithic_solution(fmu_paths, algorithm):
    errors = []
    for step in (4e-3, 2e-3, 1e-3):
        result = run(pendubot_loop(fmu_paths, step=step, algorithm=algorithm, record_interval=0.02))
        states = np.column_stack([result.data[f"plant.{s}"] for s in STATE])
        errors.append(np.max(np.abs(states[:, :2] - _monolithic(result.data["time"])[:, :2])))
    # zero-order hold makes the error first order in the step: halving the step about
    # halves it (ratio 2 expected; at least 1.6 each time)
    assert errors[0] / errors[1] > 1.6 and errors[1] / errors[2] > 1.6, errors
    assert errors[2] < 5e-3, errors
    assert abs(result.data["plant.q1"][-1] - math.pi / 2) < 0.01  # and the loop is stable


def test_gauss_seidel_order_follows_feedthrough(fmu_paths):
    s = from_dict({
        "experiment": {"stop_time": 0.01, "step": 1e-3},
        "instances": {name: {"fmu": str(fmu_paths[fmu])} for name, fmu in
                      (("reference", "Sine"), ("controller", "StateFeedback"),
                       ("motor", "MotorGearbox"), ("plant", "RotaryPendulum"))},
        "connections": [{"from": "reference.r", "to": "controller.r1"},
                        {"from": "plant.alpha", "to": "controller.x2"},
                        {"from": "controller.u", "to": "motor.V"},
                        {"from": "plant.dtheta", "to": "motor.omega"},
                        {"from": "motor.tau", "to": "plant.tau"}],
    })
    infos = {i.name: read_fmu(i.fmu) for i in s.instances}
    links = check_links(s, infos)
    # the plant has no feedthrough, so the motor -> plant edge is where the loop breaks
    assert gauss_seidel_order(list(infos), links, "") == ["reference", "plant", "controller", "motor"]


def test_gauss_seidel_has_no_delay_through_feedthrough_and_jacobi_one_step(fmu_paths):
    gs = run(pendubot_loop(fmu_paths, algorithm="gauss-seidel", stop_time=0.05, record_interval=1e-3))
    ja = run(pendubot_loop(fmu_paths, algorithm="jacobi", stop_time=0.05, record_interval=1e-3))
    k = pendubot_lqr()
    for data, delay in ((gs.data, 0), (ja.data, 1)):
        x = np.column_stack([data[f"plant.{s}"] for s in STATE])
        u = np.array([state_feedback(k, xi, pb.UPRIGHT) for xi in x])
        # recorded u at t_k equals the feedback of the state at t_(k - delay)
        assert np.allclose(data["controller.u"][5:], u[5 - delay:len(u) - delay], rtol=0, atol=1e-12)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_multirate_reference_is_held_between_its_steps(fmu_paths, algorithm):
    s = from_dict({
        "experiment": {"stop_time": 0.1, "step": 1e-3, "algorithm": algorithm},
        "instances": {"reference": {"fmu": str(fmu_paths["Sine"]), "step": 0.01},
                      "lag": {"fmu": str(fmu_paths["FirstOrderLag"])}},
        "connections": [{"from": "reference.r", "to": "lag.u", "factor": 1.0}],
        "record": {"variables": ["reference.r", "lag.u"]},
    })
    data = run(s).data
    t = data["time"]
    held = 1.2 * np.sin(0.2 * np.floor(t / 0.01 + 1e-9) * 0.01)
    assert np.allclose(data["reference.r"], held, rtol=0, atol=1e-15)
    assert len(np.unique(data["reference.r"])) == 11
    # the lag (1 ms) holds the reference's last published value; Jacobi adds its one-step delay
    seen = data["lag.u"][1:]
    expected = held[1:] if algorithm == "gauss-seidel" else held[:-1]
    assert np.allclose(seen, expected, rtol=0, atol=1e-15)


def test_results_on_disk_and_loader(fmu_paths, tmp_path):
    result = run(pendubot_loop(fmu_paths, stop_time=0.2), out_dir=tmp_path / "run")
    loaded = load_results(tmp_path / "run")
    assert loaded.data.dtype.names == result.data.dtype.names
    assert loaded.data.dtype.names[0] == "time"
    for name in result.data.dtype.names:
        assert np.array_equal(loaded.data[name], result.data[name]), name
    header = (tmp_path / "run" / "results.csv").read_text().splitlines()[0]
    assert header.startswith("time [s],plant.q1 [rad],")
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["status"] == "completed" and meta["algorithm"] == "gauss-seidel"
    assert set(meta["fmus"]) == {"plant", "controller"}
    assert len(meta["fmus"]["plant"]["sha256"]) == 64 and meta["fmus"]["plant"]["guid"]
    assert meta["versions"]["fmpy"] and meta["wall_time_s"] > 0


def test_c_fmu_between_controller_and_plant_equals_the_python_block(fmu_paths, tmp_path):
    c_lag = build_first_order_lag(tmp_path)
    with_c = run(pendubot_loop(fmu_paths, lag=c_lag, stop_time=1.0)).data
    with_py = run(pendubot_loop(fmu_paths, lag=fmu_paths["FirstOrderLag"], stop_time=1.0)).data
    without = run(pendubot_loop(fmu_paths, stop_time=1.0)).data
    for name in with_c.dtype.names:
        assert np.allclose(with_c[name], with_py[name], rtol=0, atol=1e-12), name
    assert np.max(np.abs(with_c["plant.q1"] - without["plant.q1"])) > 1e-5  # the lag matters
