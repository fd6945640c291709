"""Rotary inverted pendulum co-simulation FMU (model: :mod:`fmus.models.rotary_pendulum`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import rotary_pendulum as model
from ..models.params import resolve

from .plant import Followers, PlantSlave

#: parameter_set value -> set name, in the model's order (0: the default set).
SET_NAMES: dict[int, str] = dict(enumerate(model.PARAMETER_SETS))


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
        self.followers = Followers(self, lambda: resolve(
            model.PARAMETERS, model.PARAMETER_SETS[SET_NAMES[self.parameter_set]], {}))
        self.real_input("tau", "N.m", "torque applied to the arm at the pivot")
        self.real_input("tau_d", "N.m", "disturbance torque at the arm pivot")
        self.declare_state()
        self.integer_parameter(
            "parameter_set", 0, SET_NAMES,
            "named parameter set supplying every model parameter not set explicitly; "
            + "; ".join(f"{s.name}: {s.source}" for s in model.PARAMETER_SETS.values()),
            on_set=lambda value: self.followers.follow())
        for param in model.PARAMETERS.values():
            self.parameter(param, on_set=self.followers.on_set(param.name))

    def build(self) -> model.RotaryPendulumParameters:
        return model.RotaryPendulumParameters(**{n: getattr(self, n) for n in model.PARAMETERS})

    def derivative_at(self, params):
        tau1 = self.tau + self.tau_d
        return lambda x: model.derivative(params, x, tau1, 0.0)

    def energy_of(self, params, x):
        return model.energy(params, x)
