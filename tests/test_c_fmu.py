"""A plain C FMU ("made by another tool", tests/c_fmu): valid, exact in FMPy, refuses bad
parameters with fmi2Error and a message, and gives the same numbers in libcosim."""
from __future__ import annotations

import math
import shutil
from contextlib import contextmanager
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from cosim.fmu_logging import LogSink, callbacks_for
from tests.c_fmu.build_c_fmu import build_first_order_lag

ERROR = 3
VR_U, VR_Y, VR_T, VR_Y0 = 0, 1, 2, 3
T_DEFAULT = 0.02
H = 1e-3
STEPS = 100
STEP_NS = 1_000_000  # H in libcosim's nanoseconds


@pytest.fixture(scope="module")
def lag_fmu(tmp_path_factory) -> Path:
    return build_first_order_lag(tmp_path_factory.mktemp("c_fmu"))


@contextmanager
def lag_slave(path: Path, instance_name: str = "lag"):
    """An instantiated FirstOrderLagC (setupExperiment done) and the sink of its messages."""
    md = read_model_description(str(path))
    unzipped = extract(str(path))
    sink = LogSink()
    callbacks = callbacks_for(sink)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
    try:
        slave.instantiate(callbacks=callbacks)  # callbacks stays referenced until freeInstance
        try:
            slave.setupExperiment(startTime=0.0)
            yield slave, sink
        finally:
            slave.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)


def _expect_error(sink: LogSink, call, *words: str) -> str:
    with pytest.raises(FMICallException) as err:
        call()
    assert err.value.status == ERROR, err.value
    messages = " | ".join(sink.errors())
    for word in words:
        assert word in messages, (word, messages)
    return messages


@pytest.fixture(scope="module")
def fmpy_run(lag_fmu) -> list[float]:
    """y after k = 0..STEPS steps of H with u = 1 from y0 = 0, run in FMPy."""
    with lag_slave(lag_fmu) as (slave, _):
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([VR_U], [1.0])
        ys = slave.getReal([VR_Y])
        for k in range(STEPS):
            slave.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
            ys += slave.getReal([VR_Y])
        slave.terminate()
    return ys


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
    with lag_slave(lag_fmu) as (slave, _):
        slave.setReal([VR_Y0], [0.5])
        assert slave.getReal([VR_Y]) == [0.5]
        slave.enterInitializationMode()
        slave.setReal([VR_Y0, VR_T], [-0.25, 0.1])
        assert slave.getReal([VR_Y, VR_T]) == [-0.25, 0.1]
        slave.exitInitializationMode()
        assert slave.getReal([VR_Y]) == [-0.25]
        slave.setReal([VR_U], [0.75])
        slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.05)
        exact = 0.75 + (-0.25 - 0.75) * math.exp(-0.05 / 0.1)
        assert slave.getReal([VR_Y]) == pytest.approx([exact], abs=1e-15)


@pytest.mark.parametrize("value,text", [(0.0, "T = 0"), (math.nan, "T = nan"),
                                        (-0.5, "T = -0.5"), (math.inf, "T = inf")])
def test_bad_time_constant_is_an_error_naming_it(lag_fmu, value, text):
    with lag_slave(lag_fmu) as (slave, sink):
        slave.enterInitializationMode()
        _expect_error(sink, lambda: slave.setReal([VR_T], [value]), "FirstOrderLagC", "'lag'",
                      f"parameter {text}")
        assert slave.getReal([VR_T]) == [T_DEFAULT]  # the refused value was not stored
        # fmi2Error: the instance stays failed, initialisation is refused with the first error
        _expect_error(sink, slave.exitInitializationMode, "failed earlier", f"parameter {text}")


def test_unknown_reference_and_fixed_parameter_after_init_are_errors(lag_fmu):
    with lag_slave(lag_fmu) as (slave, sink):
        _expect_error(sink, lambda: slave.getReal([7]), "unknown value reference 7")
    with lag_slave(lag_fmu) as (slave, sink):
        _expect_error(sink, lambda: slave.setReal([VR_U], [math.nan]), "input u = nan")
    with lag_slave(lag_fmu) as (slave, sink):
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        _expect_error(sink, lambda: slave.setReal([VR_T], [0.1]), "parameter T = 0.1", "fixed")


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
