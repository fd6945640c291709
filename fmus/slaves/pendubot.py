"""Pendubot co-simulation FMU (model: :mod:`fmus.models.pendubot`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import pendubot as model

from .plant import PlantSlave

PHYSICAL = dict(
    m1=("kg", "mass of link 1"), m2=("kg", "mass of link 2"),
    l1=("m", "length of link 1"), l2=("m", "length of link 2"),
    lc1=("m", "distance from the shoulder to the centre of mass of link 1"),
    lc2=("m", "distance from the elbow to the centre of mass of link 2"),
    I1=("kg.m2", "inertia of link 1 about its centre of mass"),
    I2=("kg.m2", "inertia of link 2 about its centre of mass"),
)
COMMON = dict(
    mu1=("N.m.s/rad", "viscous friction of the shoulder joint"),
    mu2=("N.m.s/rad", "viscous friction of the elbow joint"),
    g=("m/s2", "gravitational acceleration"),
)
THETA = dict(
    theta1=("kg.m2", "m1 lc1^2 + m2 l1^2 + I1"), theta2=("kg.m2", "m2 lc2^2 + I2"),
    theta3=("kg.m2", "m2 l1 lc2"), theta4=("kg.m", "m1 lc1 + m2 l1"), theta5=("kg.m", "m2 lc2"),
)


class Pendubot(PlantSlave):
    """Pendubot (thesis eq. 2.40-2.41). q1 from the horizontal, q2 relative; upright is
    q1 = pi/2, q2 = 0. Parameters by default from Table 4.1; with use_theta = true the grouped
    theta1..theta5 (default: the appendix F code values) are used instead and m1..I2 ignored."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)
    state_names = ("q1", "q2", "dq1", "dq2")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_input("tau", "N.m", "torque applied at the shoulder (actuated joint)")
        self.real_input("tau_d1", "N.m", "disturbance torque at the shoulder")
        self.real_input("tau_d2", "N.m", "disturbance torque at the elbow")
        self.declare_state(
            ("link 1 angle from the horizontal", "elbow angle, link 2 relative to link 1",
             "link 1 angular velocity", "elbow angular velocity"),
            model.X0_4_1_3)
        for name, (unit, text) in (PHYSICAL | COMMON).items():
            rule = model.PHYSICAL_RULES[name]
            self.real_parameter(name, model.TABLE_4_1[name], unit, text, rule)
        self.boolean_parameter("use_theta", False,
                               "true: the plant is given by theta1..theta5 (m1..I2 ignored); "
                               "false: by the physical parameters m1..I2")
        for name, (unit, text) in THETA.items():
            self.real_parameter(name, model.APPENDIX_F_THETA[name], unit,
                                f"grouped parameter {text} (used when use_theta = true)",
                                model.THETA_RULES[name])

    def build(self) -> model.PendubotParameters:
        common = {name: getattr(self, name) for name in COMMON}
        if self.use_theta:
            return model.PendubotParameters(**{n: getattr(self, n) for n in THETA}, **common)
        return model.PendubotParameters.from_physical(
            **{n: getattr(self, n) for n in PHYSICAL}, **common)

    def derivative_at(self, params):
        tau1, tau2 = self.tau + self.tau_d1, self.tau_d2
        return lambda x: model.derivative(params, x, tau1, tau2)

    def energy_of(self, params, x):
        return model.energy(params, x)
