"""A plain C FMU ("made by another tool", tests/c_fmu): valid, exact in FMPy, refuses bad
parameters with fmi2Error and a message, and gives the same numbers in libcosim."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from tests.single_runs import rows
from tests.c_fmu.build_c_fmu import build_first_order_lag
from tests.fmi_harness import expect_error, instance

VR_U, VR_Y, VR_T, VR_Y0 = 0, 1, 2, 3
T_DEFAULT = 0.02
H = 1e-3
STEPS = 100
STEP_NS = 1_000_000  # H in libcosim's nanoseconds


@pytest.fixture(scope="module")
def lag_fmu(tmp_path_factory) -> Path:
    return build_first_order_lag(tmp_path_factory.mktemp("c_fmu"))


@pytest.fixture(scope="module")
def fmpy_run(lag_fmu):
    """y after k = 0..STEPS steps of H with u = 1 from y0 = 0, run in FMPy."""
    return rows(lag_fmu, ("y",), H, STEPS, {"u": 1.0})[:, 1]


def test_c_fmu_passes_fmpy_validation(lag_fmu):
    assert validate_fmu(str(lag_fmu)) == []


def test_c_fmu_declares_no_feedthrough_and_y0_for_the_start(lag_fmu):
    md = read_model_description(str(lag_fmu))
    assert [(o.variable.name, o.dependencies) for o in md.outputs] == [("y", [])]
    assert [(u.variable.name, [d.name for d in u.dependencies])
            for u in md.initialUnknowns] == [("y", ["y0"])]
    assert {v.name: (v.valueReference, v.unit) for v in md.modelVariables} == {
        "u": (VR_U, "N.m"), "y": (VR_Y, "N.m"), "T": (VR_T, "s"), "y0": (VR_Y0, "N.m")}


def test_fmpy_steps_are_the_exact_step_response(fmpy_run):
    assert fmpy_run[0] == 0.0
    for k in range(1, STEPS + 1):
        exact = 1.0 - math.exp(-k * H / T_DEFAULT)
        assert abs(fmpy_run[k] - exact) <= 1e-12, (k, fmpy_run[k], exact)


def test_y_is_y0_before_and_at_the_end_of_initialization(lag_fmu):
    with instance(lag_fmu, instance_name="lag") as lag:
        lag.slave.setReal([VR_Y0], [0.5])
        assert lag.slave.getReal([VR_Y]) == [0.5]
        lag.slave.enterInitializationMode()
        lag.slave.setReal([VR_Y0, VR_T], [-0.25, 0.1])
        assert lag.slave.getReal([VR_Y, VR_T]) == [-0.25, 0.1]
        lag.slave.exitInitializationMode()
        assert lag.slave.getReal([VR_Y]) == [-0.25]
        lag.slave.setReal([VR_U], [0.75])
        lag.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.05)
        exact = 0.75 + (-0.25 - 0.75) * math.exp(-0.05 / 0.1)
        assert lag.slave.getReal([VR_Y]) == pytest.approx([exact], abs=1e-15)


@pytest.mark.parametrize("value,text", [(0.0, "T = 0"), (math.nan, "T = nan"),
                                        (-0.5, "T = -0.5"), (math.inf, "T = inf")])
def test_bad_time_constant_is_an_error_naming_it(lag_fmu, value, text):
    with instance(lag_fmu, instance_name="lag") as lag:
        lag.slave.enterInitializationMode()
        expect_error(lag, lambda: lag.slave.setReal([VR_T], [value]), "FirstOrderLagC", "'lag'",
                     f"parameter {text}")
        assert lag.slave.getReal([VR_T]) == [T_DEFAULT]  # the refused value was not stored
        # fmi2Error: the instance stays failed, initialisation is refused with the first error
        expect_error(lag, lag.slave.exitInitializationMode, "failed earlier", f"parameter {text}")


def test_unknown_reference_and_fixed_parameter_after_init_are_errors(lag_fmu):
    with instance(lag_fmu, instance_name="lag") as lag:
        expect_error(lag, lambda: lag.slave.getReal([7]), "unknown value reference 7")
    with instance(lag_fmu, instance_name="lag") as lag:
        expect_error(lag, lambda: lag.slave.setReal([VR_U], [math.nan]), "input u = nan")
    with instance(lag_fmu, instance_name="lag") as lag:
        lag.slave.enterInitializationMode()
        lag.slave.exitInitializationMode()
        expect_error(lag, lambda: lag.slave.setReal([VR_T], [0.1]), "parameter T = 0.1", "fixed")


def test_libcosim_gives_the_fmpy_numbers(lag_fmu, fmpy_run):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(STEP_NS)
    index = execution.add_local_slave(CosimLocalSlave(str(lag_fmu), "lag"))
    assert execution.real_initial_value(index, VR_U, 1.0)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer)
    # libcosim initialises the slaves inside its first step() and then does that step's
    # fmi2DoStep too: after step() number k the slave has made k steps of H (time = k H).
    for k in range(1, STEPS + 1):
        assert execution.step(1)
        assert execution.status().current_time == k * STEP_NS
        (y,) = observer.last_real_values(index, [VR_Y])
        assert abs(y - fmpy_run[k]) <= 1e-12, (k, y, fmpy_run[k])
