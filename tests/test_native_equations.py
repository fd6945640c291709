"""One definition of the equations: the C that the native build generates from the model
functions computes what the Python model functions compute, to 1e-12, at 1000 random points
per model (states, inputs, times; parameters at their defaults and, where noted, varied).

The generated model file is compiled with ``tests/native_host/evaluate.c`` into a small
library called through ctypes; the reference is the Python model function the Python FMU
calls, evaluated here directly on floats.
"""
from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from builders.build import slave_class
from fmus.models import blocks, linear, motor_gearbox as mg, pendubot as pb, references
from fmus.models import rotary_pendulum as rp
from tests.native_host.fixtures import equations

N = 1000
RTOL = 1e-12
rng = np.random.default_rng(20261215)


def close(native, python) -> None:
    np.testing.assert_allclose(native, python, rtol=RTOL, atol=RTOL)


class Values:
    """The variable values of an FMU (its start values), as the C arrays v and d."""

    def __init__(self, name: str):
        slave = slave_class(name)(instance_name="test")
        self.index = {var.name: vr for vr, var in slave.vars.items()}
        self.v = (ctypes.c_double * len(self.index))(
            *(float(getattr(slave, var.name)) for _, var in sorted(slave.vars.items())))
        self.d = (ctypes.c_double * 16)()
        self.lib = equations(name)

    def set(self, **values) -> None:
        for key, value in values.items():
            self.v[self.index[key]] = float(value)

    def rhs(self, x) -> list[float]:
        dx = (ctypes.c_double * 4)()
        self.lib.test_rhs(self.v, self.d, (ctypes.c_double * 4)(*x), dx)
        return list(dx)

    def energy(self, x) -> float:
        self.lib.test_energy.restype = ctypes.c_double
        return self.lib.test_energy(self.v, self.d, (ctypes.c_double * 4)(*x))

    def compute(self, t: float, n: int) -> list[float]:
        out = (ctypes.c_double * n)()
        self.lib.test_compute(self.v, self.d, ctypes.c_double(t), out)
        return list(out)

    def update(self, h: float, x) -> list[float]:
        out = (ctypes.c_double * len(x))()
        self.lib.test_update(self.v, self.d, ctypes.c_double(h), (ctypes.c_double * len(x))(*x), out)
        return list(out)


def random_state() -> list[float]:
    return [*rng.uniform(-math.pi, math.pi, 2), *rng.uniform(-10.0, 10.0, 2)]


@pytest.mark.parametrize("parameter_set", [0, 1], ids=["Table 4.1", "appendix F"])
def test_pendubot_rhs_and_energy(parameter_set):
    fmu = Values("Pendubot")
    fmu.set(parameter_set=parameter_set)
    if parameter_set == 1:
        fmu.set(**pb.APPENDIX_F_THETA)
    p = pb.PendubotParameters.table_4_1() if parameter_set == 0 else pb.PendubotParameters.appendix_f()
    for _ in range(N):
        x = random_state()
        tau, tau_d1, tau_d2 = rng.uniform(-2.0, 2.0, 3)
        fmu.set(tau=tau, tau_d1=tau_d1, tau_d2=tau_d2)
        close(fmu.rhs(x), pb.derivative(p, x, tau + tau_d1, tau_d2))
        close(fmu.energy(x), pb.energy(p, x))


def test_pendubot_grouping_of_random_physical_parameters():
    fmu = Values("Pendubot")
    for _ in range(N):
        phys = dict(pb.TABLE_4_1)
        phys.update(m1=rng.uniform(0.1, 2), m2=rng.uniform(0.1, 2), I1=rng.uniform(0, 0.01),
                    I2=rng.uniform(0, 0.01), mu1=rng.uniform(0, 0.01), g=rng.uniform(9, 10))
        fmu.set(**phys)
        p = pb.PendubotParameters.from_physical(**phys)
        x = random_state()
        close(fmu.rhs(x), pb.derivative(p, x, 0.0, 0.0))


@pytest.mark.parametrize("set_name", list(rp.PARAMETER_SETS))
def test_rotary_pendulum_rhs_and_energy(set_name):
    fmu = Values("RotaryPendulum")
    values = rp.PARAMETER_SETS[set_name].values
    fmu.set(**values)
    p = rp.RotaryPendulumParameters(**{**rp.TABLE_4_3, **values})
    for _ in range(N):
        x = random_state()
        tau, tau_d = rng.uniform(-1.0, 1.0, 2)
        fmu.set(tau=tau, tau_d=tau_d)
        close(fmu.rhs(x), rp.derivative(p, x, tau + tau_d, 0.0))
        close(fmu.energy(x), rp.energy(p, x))


@pytest.mark.parametrize("set_name", list(mg.PARAMETER_SETS))
@pytest.mark.parametrize("limit", [True, False])
def test_motor_gearbox_outputs(limit, set_name):
    fmu = Values("MotorGearbox")
    values = mg.PARAMETER_SETS[set_name].values
    fmu.set(**values, limit_voltage=limit)
    p = mg.MotorGearboxParameters(**{**mg.TABLE_4_3_MOTOR, **values, "limit_voltage": limit})
    for _ in range(N):
        V, omega = rng.uniform(-20.0, 20.0), rng.uniform(-50.0, 50.0)
        fmu.set(V=V, omega=omega)
        close(fmu.compute(0.0, 3), [mg.load_torque(p, V, omega), mg.armature_current(p, V, omega),
                                    mg.applied_voltage(p, V)])


def test_state_feedback_output():
    fmu = Values("StateFeedback")
    for _ in range(N):
        k, x, r = (rng.uniform(-10.0, 10.0, 4) for _ in range(3))
        u0, u_max = rng.uniform(-1.0, 1.0), rng.choice([0.0, rng.uniform(0.0, 20.0)])
        fmu.set(**{f"k{i + 1}": k[i] for i in range(4)}, **{f"x{i + 1}": x[i] for i in range(4)},
                **{f"r{i + 1}": r[i] for i in range(4)}, u0=u0, u_max=u_max)
        close(fmu.compute(0.0, 1), [linear.state_feedback(k, x, r, u0, u_max)])


def test_sine_and_exosystem_outputs():
    sine, exo = Values("Sine"), Values("Exosystem")
    for _ in range(N):
        t = rng.uniform(0.0, 200.0)
        A, omega, offset = rng.uniform(-2, 2, 3)
        sine.set(A=A, omega=omega, offset=offset)
        close(sine.compute(t, 2), references.sine(t, A, omega, offset))
        w1, w2, alpha = rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.01, 2)
        exo.set(w1_0=w1, w2_0=w2, alpha=alpha)
        close(exo.compute(t, 2), references.exosystem(t, w1, w2, alpha))


def test_schedule_4_29_outputs_between_and_at_its_breakpoints():
    fmu = Values("Schedule429")
    starts = [p.start for p in references.SCHEDULE_4_29[1:]]
    times = [*rng.uniform(-10.0, 130.0, N), *starts, *np.nextafter(starts, -np.inf)]
    for t in times:
        scale, shift = rng.uniform(-2, 2), rng.choice([0.0, rng.uniform(-1, 1)])
        fmu.set(scale=scale, time_shift=shift)
        r, dr = references.schedule_4_29(t - shift)
        close(fmu.compute(t, 2), [scale * r, scale * dr])


def test_steps_and_ramps_outputs():
    fmu = Values("StepsAndRamps")
    for _ in range(N):
        times = np.sort(rng.uniform(0.0, 8.0, 4))
        if rng.random() < 0.3:
            times[2] = times[1]  # two changes at once
        levels = rng.uniform(-2, 2, 5)
        ramp = rng.choice([0.0, rng.uniform(0.0, 3.0)])
        t = rng.choice([rng.uniform(-1.0, 12.0), rng.choice(times)])
        fmu.set(**{f"t{i + 1}": times[i] for i in range(4)}, **{f"v{i}": levels[i] for i in range(5)},
                ramp=ramp)
        close(fmu.compute(t, 2), references.steps_and_ramps(t, [-math.inf, *times], levels, ramp))


def test_first_order_lag_update():
    fmu = Values("FirstOrderLag")
    for _ in range(N):
        y, u, h, T = rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(1e-4, 0.1), rng.uniform(1e-3, 1)
        fmu.set(u=u, T=T)
        close(fmu.update(h, [y]), [blocks.first_order_lag_step(y, u, h, T)])
