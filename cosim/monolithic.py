"""The rotary-pendulum loop of cosim/scenarios/rip_state_feedback.toml written as one plain
Python loop over the same model functions, without FMI.

It follows the same sampled-data schedule as the master's Gauss-Seidel algorithm at one
step for every block (reference, plant, controller, motor), so the two must agree to
rounding; the benchmark uses it as the cost floor of the FMI layer and the master.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fmus.models import motor_gearbox as mg
from fmus.models import rotary_pendulum as rp
from fmus.models.integration import advance
from fmus.models.linear import state_feedback
from fmus.models.references import sine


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
