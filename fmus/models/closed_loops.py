"""Closed loops written as plain Python loops over the same model functions, without FMI:
the rotary-pendulum loop of the shipped scenario rip_state_feedback, and the Pendubot under
a tracking law (the unit of the reports' sweeps).

The first follows the same sampled-data schedule as the master's Gauss-Seidel algorithm at one
step for every block (reference, plant, controller, motor), so the two must agree to
rounding; the benchmark uses it as the cost floor of the FMI layer and the master.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import motor_gearbox as mg
from . import pendubot as pb
from . import rotary_pendulum as rp
from . import sdc
from .integration import advance
from .linear import state_feedback
from .references import sine
from .sdre import ControllerFailure


@dataclass(frozen=True)
class RipLoop:
    """Gains, reference and initial state of the loop (defaults as the scenario file)."""

    gains: tuple[float, float, float, float]
    amplitude: float = 1.1
    omega: float = 0.2
    u_max: float = 10.0
    x0: tuple[float, float, float, float] = (-0.01, 0.01, -0.01, 0.01)
    max_substep: float = 1e-3


def run_rip_loop(loop: RipLoop, step: float, steps: int) -> np.ndarray:
    """Rows (t, r, theta, alpha, u, tau) at t = 0, step, ..., steps * step."""
    plant = rp.RotaryPendulumParameters.table_4_3()
    motor = mg.MotorGearboxParameters.table_4_3()
    x = loop.x0
    r, dr = sine(0.0, loop.amplitude, loop.omega)
    u = state_feedback(loop.gains, x, (r, 0.0, dr, 0.0), 0.0, loop.u_max)
    tau = mg.load_torque(motor, u, x[2])
    rows = np.empty((steps + 1, 6))
    rows[0] = (0.0, r, x[0], x[1], u, tau)
    for k in range(steps):
        t = (k + 1) * step
        r, dr = sine(t, loop.amplitude, loop.omega)
        x = advance(lambda s, tau=tau: rp.derivative(plant, s, tau, 0.0), x, step, loop.max_substep)
        u = state_feedback(loop.gains, x, (r, 0.0, dr, 0.0), 0.0, loop.u_max)
        tau = mg.load_torque(motor, u, x[2])
        rows[k + 1] = (t, r, x[0], x[1], u, tau)
    return rows


def run_pendubot_sdre(tracker, amplitude: float, stop_time: float, step: float = 1e-3,
                      omega: float = 0.2, plant: pb.PendubotParameters | None = None,
                      x0: tuple[float, float, float, float] = pb.X0_4_1_3,
                      disturbance=lambda t: 0.0) -> np.ndarray:
    """The Pendubot under a tracking law (evaluate/advance of fmus.models.sdre.Tracker on the
    4-state SDC model) with chi = A sin(omega t), as one plain loop. Rows (t, chi, q1, q2, u);
    stops early (and returns the rows so far) when the state leaves the finite numbers or the
    law fails."""
    plant = plant or pb.PendubotParameters.appendix_f()
    q = tuple(x0)
    steps = round(stop_time / step)
    rows = np.empty((steps, 5))
    for k in range(steps):
        t = k * step
        chi, dchi = sine(t, amplitude, omega)
        ref = sdc.pendubot_reference(chi, dchi)
        ref_rate = sdc.pendubot_reference_rate(chi, dchi, omega)
        x = np.array(sdc.pendubot_to_sdc_state(q))
        try:
            ev = tracker.evaluate(x, ref, ref_rate)
            tracker.advance(x, ref, step, ev)
        except ControllerFailure:
            return rows[:k]
        u = ev["u"]
        rows[k] = (t, chi, q[0], q[1], u)
        q = advance(lambda s, u=u + disturbance(t): pb.derivative(plant, s, u, 0.0), q, step, step)
        if not all(np.isfinite(q)):
            return rows[:k + 1]
    return rows


def tracking_metrics(rows: np.ndarray, after: float = 5.0) -> tuple[float, float]:
    """(rms of q2 - chi, largest |q1 + q2 - pi/2|) over the rows of :func:`run_pendubot_sdre`
    with t > ``after`` [rad]."""
    m = rows[:, 0] > after
    rms = float(np.sqrt(np.mean((rows[m, 3] - rows[m, 1]) ** 2)))
    return rms, float(np.max(np.abs(rows[m, 2] + rows[m, 3] - math.pi / 2)))
