"""Rotary inverted pendulum co-simulation FMU (model: :mod:`fmus.models.rotary_pendulum`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import rotary_pendulum as model

from .plant import PlantSlave, declare_parameter_sets

#: parameter_set value -> set name, in the model's order (0: the default set).


class RotaryPendulum(PlantSlave):
    """Rotary inverted pendulum, Quanser ROTPEN (thesis eq. 2.44-2.45). theta is the arm
    angle, alpha the pendulum angle with alpha = 0 upright. The motor is a separate FMU:
    connect its torque to tau and dtheta to its speed input. The parameters come from the
    named set selected by parameter_set: 0 = Table 4.3 (the default), 1 = appendix F.3 (the
    constants of the thesis's F.3 code). A parameter given a value explicitly keeps it,
    whether it is given before or after parameter_set."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)
    state = model.STATE
    state_names = tuple(s.name for s in model.STATE)
    initial_state = model.INITIAL_STATE

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_input("tau", "N.m", "torque applied to the arm at the pivot")
        self.real_input("tau_d", "N.m", "disturbance torque at the arm pivot")
        self.declare_state()
        self.followers = declare_parameter_sets(self, model.PARAMETERS, model.PARAMETER_SETS)

    def build(self) -> model.RotaryPendulumParameters:
        return model.RotaryPendulumParameters(**{n: getattr(self, n) for n in model.PARAMETERS})

    def derivative_at(self, params):
        tau1 = self.tau + self.tau_d
        return lambda x: model.derivative(params, x, tau1, 0.0)

    def energy_of(self, params, x):
        return model.energy(params, x)
