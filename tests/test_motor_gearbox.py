"""SRV02 motor-gearbox model: limits, no-load speed, stall torque and power balance."""
from __future__ import annotations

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
