"""Pendubot co-simulation FMU (model: :mod:`fmus.models.pendubot`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import pendubot as model
from ..models.params import resolve

from .plant import PlantSlave

#: parameter_set value -> set name, in the model's order (0: the default set).
SET_NAMES: dict[int, str] = dict(enumerate(model.PARAMETER_SETS))

class Pendubot(PlantSlave):
    """Pendubot (thesis eq. 2.40-2.41). q1 from the horizontal, q2 relative; upright is
    q1 = pi/2, q2 = 0. The parameters come from the named set selected by parameter_set:
    0 = Table 4.1 (physical m1..I2, mu1, mu2, g = 9.81; the default), 1 = appendix F (grouped
    theta1..theta5, mu1, mu2, g = 9.8; m1..I2 ignored). A parameter given a value explicitly
    keeps it, whether it is given before or after parameter_set."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)
    state = model.STATE
    state_names = tuple(s.name for s in model.STATE)
    initial_state = model.INITIAL_STATE

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._explicit: dict[str, float] = {}
        self.real_input("tau", "N.m", "torque applied at the shoulder (actuated joint)")
        self.real_input("tau_d1", "N.m", "disturbance torque at the shoulder")
        self.real_input("tau_d2", "N.m", "disturbance torque at the elbow")
        self.declare_state()
        for name in model.TABLE_4_1:
            self._set_member(name)
        self.integer_parameter(
            "parameter_set", 0, SET_NAMES,
            "named parameter set supplying every model parameter not set explicitly; "
            + "; ".join(f"{s.name}: {s.source}" for s in model.PARAMETER_SETS.values()),
            on_set=lambda value: self._select())
        for name in model.PARAMETERS:
            if name not in model.TABLE_4_1:
                self._set_member(name)

    def _set_member(self, name: str) -> None:
        """Declare parameter ``name``; setting it records it as set explicitly."""
        self.parameter(model.PARAMETERS[name],
                       on_set=lambda value, name=name: self._explicit.__setitem__(name, value))

    def _select(self) -> None:
        """Give every parameter not set explicitly its value from the selected set."""
        values = resolve(model.PARAMETERS, model.PARAMETER_SETS[SET_NAMES[self.parameter_set]],
                         self._explicit)
        for name, value in values.items():
            setattr(self, name, value)

    def build(self) -> model.PendubotParameters:
        return model.from_set(SET_NAMES[self.parameter_set],
                              {n: getattr(self, n) for n in model.PARAMETERS})

    def derivative_at(self, params):
        tau1, tau2 = self.tau + self.tau_d1, self.tau_d2
        return lambda x: model.derivative(params, x, tau1, tau2)

    def energy_of(self, params, x):
        return model.energy(params, x)
