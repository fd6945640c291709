"""SRV02 motor-gearbox co-simulation FMU (model: :mod:`fmus.models.motor_gearbox`)."""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from ..models import motor_gearbox as model

from .base import UamsSlave, computed
from .plant import declare_parameter_sets

#: parameter_set value -> set name, in the model's order (0: the default set).


class MotorGearbox(UamsSlave):
    """SRV02 DC motor and gearbox without inductance (thesis eq. 2.46, appendix D): load-shaft
    torque from the commanded voltage and the load-shaft speed. Outputs follow the inputs
    directly (direct feedthrough, no state). The parameters come from the named set selected
    by parameter_set: 0 = Table 4.3 (the default), 1 = appendix F.3 (the constants of the
    thesis's F.3 code); a parameter given a value explicitly keeps it, whether it is given
    before or after parameter_set."""

    description = __doc__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)
    output_dependencies = {"tau": ("V", "omega"), "I_m": ("V", "omega"), "V_applied": ("V",)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.params: model.MotorGearboxParameters | None = None
        self.real_input("V", "V", "commanded motor voltage")
        self.real_input("omega", "rad/s", "load-shaft angular velocity")
        self.real_output("tau", "N.m", "torque on the load shaft")
        self.real_output("I_m", "A", "armature current")
        self.real_output("V_applied", "V", "voltage applied after the amplifier's limit")
        self.followers = declare_parameter_sets(self, model.PARAMETERS, model.PARAMETER_SETS)

    tau = computed(lambda self: model.load_torque(self._parameters(), self.V, self.omega))
    I_m = computed(lambda self: model.armature_current(self._parameters(), self.V, self.omega))
    V_applied = computed(lambda self: model.applied_voltage(self._parameters(), self.V))

    def _parameters(self) -> model.MotorGearboxParameters:
        if self.params is None or not self.initialized:
            self.params = model.MotorGearboxParameters(
                **{n: getattr(self, n) for n in model.PARAMETERS})
        return self.params

    def initialize(self) -> None:
        self._parameters()  # not initialized yet: built from the final parameters

    def step(self, t: float, h: float) -> None:
        """No state: the outputs are functions of the present inputs."""
