"""Test FMU (plain pythonfmu, no status adapter) whose output turns NaN after 50 ms."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class NanSource(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.y = float("nan") if current_time + step_size > 0.05 else current_time
        return True
