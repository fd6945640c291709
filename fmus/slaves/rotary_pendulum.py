"""Rotary inverted pendulum co-simulation FMU (model: :mod:`fmus.models.rotary_pendulum`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import rotary_pendulum as model

from .plant import PlantSlave

PARAMETERS = dict(
    mp=("kg", "pendulum mass"), Lr=("m", "arm length (pivot to pendulum hinge)"),
    Lp=("m", "pendulum length (centre of mass at Lp/2)"),
    Jr=("kg.m2", "arm inertia about the pivot (motor) axis"),
    Jp=("kg.m2", "pendulum inertia about its centre of mass"),
    Br=("N.m.s/rad", "viscous friction at the arm pivot"),
    Bp=("N.m.s/rad", "viscous friction at the pendulum hinge"),
    g=("m/s2", "gravitational acceleration"),
)


class RotaryPendulum(PlantSlave):
    """Rotary inverted pendulum, Quanser ROTPEN (thesis eq. 2.44-2.45, Table 4.3).
    theta is the arm angle, alpha the pendulum angle with alpha = 0 upright. The motor is a
    separate FMU: connect its torque to tau and dtheta to its speed input."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)
    state_names = ("theta", "alpha", "dtheta", "dalpha")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_input("tau", "N.m", "torque applied to the arm at the pivot")
        self.real_input("tau_d", "N.m", "disturbance torque at the arm pivot")
        self.declare_state(("arm angle", "pendulum angle from upright", "arm angular velocity",
                            "pendulum angular velocity"),
                           (-0.01, 0.01, -0.01, 0.01))  # x(0) of thesis section 4.2.1
        for name, (unit, text) in PARAMETERS.items():
            self.real_parameter(name, model.TABLE_4_3[name], unit, text, model.RULES[name])

    def build(self) -> model.RotaryPendulumParameters:
        return model.RotaryPendulumParameters(**{n: getattr(self, n) for n in PARAMETERS})

    def derivative_at(self, params):
        tau1 = self.tau + self.tau_d
        return lambda x: model.derivative(params, x, tau1, 0.0)

    def energy_of(self, params, x):
        return model.energy(params, x)
