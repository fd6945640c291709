"""Test FMU (plain pythonfmu) whose fmi2DoStep returns fmi2Discard after 50 ms."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class DiscardSource(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.y = current_time
        return current_time + step_size <= 0.05
