"""SRV02 motor-gearbox model: limits, no-load speed, stall torque and power balance."""
from __future__ import annotations

import math

import pytest

from fmus.models import motor_gearbox as mg
from fmus.models.validation import ParameterError

P = mg.MotorGearboxParameters.table_4_3()


def test_no_load_speed_gives_zero_torque():
    V = 4.0
    assert mg.load_torque(P, V, V / (P.Kg * P.km)) == pytest.approx(0.0, abs=1e-15)


def test_stall_torque_from_the_motor_constants():
    # at stall the current is V/Rm and the motor torque kt*I is amplified by Kg, less losses
    assert mg.load_torque(P, 5.0, 0.0) == pytest.approx(0.9 * 0.69 * 70 * 7.68e-3 * 5.0 / 2.6, rel=1e-14)


@pytest.mark.parametrize("V,omega", [(3.0, 2.0), (-6.0, 1.0), (8.0, -4.0)])
def test_power_balance(V, omega):
    """Shaft power = eta_g eta_m (electrical power - copper loss), from D.3, D.18, D.19."""
    current = mg.armature_current(P, V, omega)
    electrical = V * current - P.Rm * current ** 2  # = km Kg omega I, the back-emf power
    assert mg.load_torque(P, V, omega) * omega == pytest.approx(P.eta_g * P.eta_m * electrical, rel=1e-12)


def test_voltage_limit():
    assert mg.applied_voltage(P, 12.0) == 10.0 and mg.applied_voltage(P, -30.0) == -10.0
    free = mg.MotorGearboxParameters(**{**mg.TABLE_4_3_MOTOR, "limit_voltage": False})
    assert mg.applied_voltage(free, 12.0) == 12.0
    assert mg.load_torque(P, 12.0, 0.0) == mg.load_torque(P, 10.0, 0.0)


def test_equivalent_damping_matches_thesis_B_eq():
    # B_eq = eta_g eta_m Kg^2 kt km / Rm + Br (section 2.4.4)
    assert P.back_emf_damping == pytest.approx(0.9 * 0.69 * 70 ** 2 * 7.68e-3 ** 2 / 2.6, rel=1e-14)
    assert P.voltage_gain == pytest.approx(0.9 * 70 * 0.69 * 7.68e-3 / 2.6, rel=1e-14)


@pytest.mark.parametrize("name,value", [("Rm", 0.0), ("eta_m", 0.0), ("Kg", -70.0), ("V_max", float("nan"))])
def test_invalid_parameters(name, value):
    with pytest.raises(ParameterError, match=name):
        mg.MotorGearboxParameters(**{**mg.TABLE_4_3_MOTOR, name: value})


@pytest.mark.parametrize("name,value,bound", [
    ("km", 1e308, "<= 100"), ("kt", 1e308, "<= 100"), ("Kg", 1e308, "<= 1e4"),
    ("Rm", 1e-300, ">= 1e-4"), ("Rm", 1e308, "<= 1e4"), ("V_max", 1e308, "<= 1e4"),
])
def test_finite_parameters_outside_the_physical_range(name, value, bound):
    """Finite values that made the torque overflow (issue #9: km = 1e308 gave tau = nan) are
    refused by their range, named with the value and the bound."""
    with pytest.raises(ParameterError) as err:
        mg.MotorGearboxParameters(**{**mg.TABLE_4_3_MOTOR, name: value})
    assert err.value.name == name and err.value.value == value and bound in err.value.expected


def test_the_physical_range_keeps_the_torque_finite():
    """At the corners of the parameter ranges that maximise the torque, with the voltage at
    its limit and a load-shaft speed of 1000 rad/s, the torque and current are finite: the
    ranges bound what reaches the arithmetic (a huge speed input is left to the FMU's output
    check)."""
    extreme = mg.MotorGearboxParameters(eta_g=1.0, eta_m=1.0, Kg=1e4, kt=100.0, km=100.0,
                                        Rm=1e-4, V_max=1e4)
    for V, omega in ((1e4, -1e3), (-1e4, 1e3)):
        assert math.isfinite(mg.load_torque(extreme, V, omega))
        assert math.isfinite(mg.armature_current(extreme, V, omega))
