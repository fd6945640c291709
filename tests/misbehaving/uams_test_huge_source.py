"""Test FMU (plain pythonfmu, no status adapter): huge finite outputs, any input taken.

* output ``y`` = parameter ``value`` once the time reached is at least ``switch_at`` [s], 0
  before (``value`` = 1e300 is finite, but not once a connection's factor scales it);
* input ``u`` is taken whatever it is (NaN or infinite too: no check) and shown as ``u_seen``.
"""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class HugeSource(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.value, self.switch_at, self.u, self.time = 0.0, 0.0, 0.0, 0.0
        for name in ("value", "switch_at"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous,
                                    getter=lambda: self.value if self.time >= self.switch_at else 0.0))
        self.register_variable(Real("u_seen", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous, getter=lambda: self.u))

    def do_step(self, current_time, step_size):
        self.time = current_time + step_size
        return True
