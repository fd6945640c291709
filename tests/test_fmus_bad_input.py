"""Bad input makes our FMUs return fmi2Error with a message naming the variable and value;
never a Python traceback, never a non-finite output."""
from __future__ import annotations

import math

import pytest

from tests.fmi_harness import expect_error, instance


# (FMU, parameters to set before initialisation, where the error comes, words in the message)
PARAMETER_CASES = [
    ("Pendubot", dict(m1=-1.0), "set", ["m1", "-1.0", "> 0"]),
    ("Pendubot", dict(I2=math.nan), "set", ["I2", "nan", "finite"]),
    ("Pendubot", dict(g=math.inf), "set", ["g", "inf"]),
    ("Pendubot", dict(l2=0.1), "init", ["lc2", "0.164", "l2 = 0.1"]),
    ("Pendubot", dict(parameter_set=1, theta3=0.05), "init", ["theta3", "0.05", "positive definite"]),
    ("Pendubot", dict(parameter_set=2), "set", ["parameter_set", "2", "0 = Table 4.1, 1 = appendix F"]),
    ("Pendubot", dict(theta3=0.05, parameter_set=1), "init", ["theta3", "0.05", "positive definite"]),
    ("Pendubot", dict(q1_0=math.nan), "set", ["q1_0", "nan"]),
    ("Pendubot", dict(max_substep=0.0), "set", ["max_substep", "0.0", ">= 1e-07 s"]),
    ("RotaryPendulum", dict(mp=-0.1), "set", ["mp", "-0.1"]),
    ("RotaryPendulum", dict(Jr=0.0, Jp=0.0), "init", ["Jr", "0.0", "positive definite"]),
    ("MotorGearbox", dict(Rm=0.0), "set", ["Rm", "0.0", ">= 1e-4"]),
    ("MotorGearbox", dict(eta_g=1.5), "set", ["eta_g", "1.5", "(0, 1]"]),
    # finite but outside the physical range (issue #9: each led to a non-finite output or a
    # step that never returned)
    ("MotorGearbox", dict(km=1e308), "set", ["km", "1e+308", "<= 100 V.s/rad"]),
    ("MotorGearbox", dict(kt=1e308), "set", ["kt", "1e+308", "<= 100 N.m/A"]),
    ("MotorGearbox", dict(Kg=1e308), "set", ["Kg", "1e+308", "<= 1e4"]),
    ("MotorGearbox", dict(Rm=1e-300), "set", ["Rm", "1e-300", ">= 1e-4"]),
    ("MotorGearbox", dict(V_max=1e308), "set", ["V_max", "1e+308", "<= 1e4 V"]),
    ("Pendubot", dict(dq1_0=1e308), "set", ["dq1_0", "1e+308", "<= 1000 rad/s"]),
    ("Pendubot", dict(q2_0=-1e308), "set", ["q2_0", "-1e+308", "<= 1000 rad"]),
    ("Pendubot", dict(max_substep=1e-308), "set", ["max_substep", "1e-308", ">= 1e-07 s"]),
    ("Pendubot", dict(m2=1e308), "set", ["m2", "1e+308", "<= 1000 kg"]),
    ("Pendubot", dict(l1=1e308), "set", ["l1", "1e+308", "<= 10 m"]),
    ("Pendubot", dict(I1=1e308), "set", ["I1", "1e+308", "<= 1e5 kg.m2"]),
    ("Pendubot", dict(mu2=1e308), "set", ["mu2", "1e+308", "<= 1000 N.m.s/rad"]),
    ("Pendubot", dict(g=1e308), "set", ["g", "1e+308", "<= 100 m/s2"]),
    ("Pendubot", dict(theta1=1e308), "set", ["theta1", "1e+308", "<= 3e5 kg.m2"]),
    ("Pendubot", dict(theta4=-1e308), "set", ["theta4", "-1e+308", "<= 2e4 kg.m"]),
    ("RotaryPendulum", dict(dalpha_0=1e308), "set", ["dalpha_0", "1e+308", "<= 1000 rad/s"]),
    ("RotaryPendulum", dict(Lp=1e308), "set", ["Lp", "1e+308", "<= 10 m"]),
    ("SdrePendubot", dict(max_substep=1e-308), "set", ["max_substep", "1e-308", ">= 1e-07 s"]),
    ("SdreRotaryPendulum", dict(km=1e308), "set", ["km", "1e+308", "<= 100 V.s/rad"]),
]


@pytest.mark.parametrize("name,params,where,words", PARAMETER_CASES,
                         ids=[f"{c[0]}-{'-'.join(c[1])}" for c in PARAMETER_CASES])
def test_invalid_parameter_returns_error(fmu_paths, capfd, name, params, where, words):
    with instance(fmu_paths[name]) as inst:
        inst.slave.enterInitializationMode()
        if where == "set":
            expect_error(inst, lambda: inst.set(**params), name, *words)
        else:
            inst.set(**params)
            expect_error(inst, inst.slave.exitInitializationMode, name, *words)
        # the instance stays failed: stepping is refused with the first error again
        expect_error(inst, lambda: inst.slave.doStep(0.0, 1e-3), "failed earlier", words[0])
    assert "Traceback" not in capfd.readouterr().err


@pytest.mark.parametrize("name,inputs,outputs", [
    ("Pendubot", dict(tau=math.nan), ("q1", "q2", "dq1", "dq2")),
    ("Pendubot", dict(tau_d2=-math.inf), ("q1", "q2")),
    ("RotaryPendulum", dict(tau=math.inf), ("theta", "alpha")),
    ("MotorGearbox", dict(V=math.nan), ("tau", "I_m")),
    ("MotorGearbox", dict(omega=math.inf), ("tau",)),
])
def test_non_finite_input_returns_error_and_outputs_stay_finite(fmu_paths, capfd, name, inputs, outputs):
    with instance(fmu_paths[name]) as inst:
        inst.slave.enterInitializationMode()
        inst.slave.exitInitializationMode()
        (var, value), = inputs.items()
        expect_error(inst, lambda: inst.set(**inputs), name, f"input {var} = {value!r}")
        assert all(math.isfinite(v) for v in inst.get(*outputs))
    assert "Traceback" not in capfd.readouterr().err


def test_setting_an_output_returns_error_and_keeps_it(fmu_paths):
    with instance(fmu_paths["Pendubot"]) as inst:
        inst.slave.enterInitializationMode()
        inst.slave.exitInitializationMode()
        before = inst.get("q1")
        expect_error(inst, lambda: inst.set(q1=math.nan), "output q1 = nan refused")
        assert inst.get("q1") == before


def test_state_overflow_is_an_error_not_a_nan(fmu_paths, capfd):
    with instance(fmu_paths["Pendubot"]) as inst:
        inst.slave.enterInitializationMode()
        inst.slave.exitInitializationMode()
        inst.set(tau=1e305)
        before = inst.get("q1", "dq1")
        expect_error(inst, lambda: inst.slave.doStep(0.0, 1e-2), "became", "t = 0.01")
        assert inst.get("q1", "dq1") == before
    assert "Traceback" not in capfd.readouterr().err


@pytest.mark.parametrize("call", ["setReal", "getReal", "setBoolean"])
def test_unknown_value_reference_returns_error(fmu_paths, capfd, call):
    with instance(fmu_paths["Pendubot"]) as inst:
        fn = getattr(inst.slave, call)
        args = ([999], [1.0]) if call == "setReal" else ([999], [True]) if call == "setBoolean" else ([999],)
        expect_error(inst, lambda: fn(*args), "unknown value reference 999")
    assert "Traceback" not in capfd.readouterr().err


def test_type_mismatch_returns_error(fmu_paths):
    with instance(fmu_paths["Pendubot"]) as inst:
        expect_error(inst, lambda: inst.slave.setBoolean([inst.ref("m1")], [True]),
                      "m1", "is a Real, not a Boolean")


def test_parameter_change_after_initialisation_returns_error(fmu_paths):
    with instance(fmu_paths["MotorGearbox"]) as inst:
        inst.slave.enterInitializationMode()
        inst.slave.exitInitializationMode()
        expect_error(inst, lambda: inst.set(Kg=50.0), "Kg", "50.0", "fixed")


def test_valid_input_is_silent(fmu_paths):
    with instance(fmu_paths["Pendubot"]) as inst:
        inst.slave.enterInitializationMode()
        inst.set(m1=0.9, parameter_set=0)
        inst.slave.exitInitializationMode()
        inst.set(tau=0.1)
        inst.slave.doStep(0.0, 1e-3)
        assert inst.sink.errors() == []
