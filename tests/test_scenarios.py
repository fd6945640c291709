"""The shipped scenarios: their constants are what their comments say, and they run."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.linalg as sl

from cosim import scenario as scenarios
from cosim.master import run
from fmus.models.closed_loops import RipLoop, run_rip_loop
from fmus.models import motor_gearbox as mg
from fmus.models import rotary_pendulum as rp
from fmus.models.linear import linearise
from tests.closed_loop import rms_after

SCENARIOS = scenarios.SHIPPED


def test_rip_gains_are_the_lqr_gains_of_eq_4_28(fmu_dir):
    s = scenarios.load(SCENARIOS / "rip_state_feedback.toml", fmu_dir)
    gains = [s.instance("controller").parameters[f"k{i}"] for i in range(1, 5)]
    plant, motor = rp.RotaryPendulumParameters.table_4_3(), mg.MotorGearboxParameters.table_4_3()
    a, b = linearise(lambda x, v: rp.derivative(plant, x, mg.load_torque(motor, v, x[2])), rp.UPRIGHT)
    r = np.array([[30.0]])
    k = np.linalg.solve(r, b.T @ sl.solve_continuous_are(a, b, np.diag([500.0, 1000.0, 10.0, 10.0]), r))
    assert np.allclose(gains, k.ravel(), rtol=1e-6)


def test_rip_scenario_balances_and_tracks(fmu_dir):
    data = run(scenarios.load(SCENARIOS / "rip_state_feedback.toml", fmu_dir)).data
    # a linear state feedback has no integral action: a small lag behind the slow sine remains
    # (0.2 rad/s reference, closed-loop bandwidth of a few rad/s: a few hundredths of a rad)
    assert rms_after(data, 5.0, output="plant.theta") < 0.05
    assert np.max(np.abs(data["plant.alpha"])) < 0.1  # upright throughout
    assert np.max(np.abs(data["motor.V_applied"])) <= 10.0


def test_master_equals_a_plain_loop_over_the_same_model_functions(fmu_dir):
    """Gauss-Seidel at one step for all blocks is exactly the sampled-data loop."""
    s = scenarios.load(SCENARIOS / "rip_state_feedback.toml", fmu_dir)
    s = replace(s, instances=tuple(replace(i, step=None) for i in s.instances), stop_time=3.0,
                record_interval=None,
                record=("reference.r", "plant.theta", "plant.alpha", "controller.u", "motor.tau"))
    data = run(s).data
    ours = np.column_stack([data[n] for n in data.dtype.names])
    gains = tuple(s.instance("controller").parameters[f"k{i}"] for i in range(1, 5))
    plain = run_rip_loop(RipLoop(gains), s.step, 3000)
    assert np.max(np.abs(ours - plain)) < 1e-12


def test_master_jacobi_equals_libcosim_on_the_four_fmu_loop(fmu_dir):
    """The same FMUs, connections and algorithm in libcosim give the same numbers (libcosim
    passes fmi2DoStep a step size that differs from h by an ulp now and then: 1e-12)."""
    from cosim.interop.libcosim import run_in_libcosim

    s = scenarios.load(SCENARIOS / "rip_state_feedback.toml", fmu_dir)
    s = replace(s, instances=tuple(replace(i, step=None) for i in s.instances), stop_time=3.0,
                algorithm="jacobi")
    data = run(s).data
    ours = np.column_stack([data[n] for n in data.dtype.names])[1:]
    theirs = run_in_libcosim(s)
    assert ours.shape == theirs.shape
    assert np.max(np.abs(ours - theirs)) < 1e-12


def test_cosimulation_schedule_is_the_sampled_data_loop(fmu_dir):
    """pendubot_sdre (online mode, Gauss-Seidel) steps the controller FMU after the plant; the
    FMU advances P and z over [t, t + h] with the evaluation whose tau the plant received (the
    state at t), not with the state at t + h it finds at fmi2DoStep. The FMI-free sampled-data
    loop (held = "start") equals the co-simulation to rounding (the controller's tau to the
    Riccati solve's conditioning); the loop whose update sees the step's end does not."""
    from dataclasses import replace

    from cosim.master import run
    from fmus.models.closed_loops import run_pendubot_law
    from fmus.models.control.catalog import LAWS
    from fmus.models.control.modes import Mode

    s = scenarios.load(SCENARIOS / "pendubot_sdre.toml", fmu_dir).with_overrides(stop_time=5.0)
    d = run(replace(s, record_interval=None, record=("plant.q1", "plant.q2", "controller.tau"))).data
    for held, close in (("start", True), ("end", False)):
        rows = run_pendubot_law(LAWS["pendubot_sdre"].build(Mode.ONLINE), 1.2, 5.0, held=held)
        q_err = max(np.max(np.abs(rows[:, 2] - d["plant.q1"][:-1])),
                    np.max(np.abs(rows[:, 3] - d["plant.q2"][:-1])))
        tau_err = np.max(np.abs(rows[:, 4] - d["controller.tau"][:-1]))
        if close:
            assert q_err < 1e-10 and tau_err < 1e-7, (q_err, tau_err)
        else:
            assert q_err > 1e-4, q_err
