"""No call of our FMUs does unbounded work (project issue #9): sub-step counts beyond the
bound are refused, through the real FMUs in FMPy."""
from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException

from fmus.models.integration import MAX_SUBSTEPS
from fmus.models.sdre import MAX_SUBSTEPS as RICCATI_MAX_SUBSTEPS
from fmus.models.validation import MIN_SUBSTEP
from tests.fmi_harness import ERROR, Instance, instance

ZERO = 2  # on_failure of the controllers: output zero


def fails_once(inst: Instance, call, *words: str) -> str:
    """``call()`` returns fmi2Error after logging exactly one error, which names the FMU, the
    instance and every word; that message."""
    before = len(inst.sink.errors())
    with pytest.raises(FMICallException) as err:
        call()
    assert err.value.status == ERROR, err.value
    new = inst.sink.errors()[before:]
    assert len(new) == 1, new
    for word in (inst.info.name, "'under_test'", *words):
        assert word in new[0], (word, new[0])
    return new[0]


def finite_read(inst: Instance, *names: str) -> list[float]:
    """Values read with fmi2OK (FMPy raises otherwise): all must be finite."""
    values = inst.get(*names)
    assert all(math.isfinite(v) for v in values), dict(zip(names, values))
    return values


def refuses_steps(inst: Instance, *words: str) -> None:
    """The instance stays failed: a step is refused, naming the first error again."""
    fails_once(inst, lambda: inst.slave.doStep(10.0, 1e-3), "failed earlier", *words)


def initialised(inst: Instance, **start) -> Instance:
    inst.slave.enterInitializationMode()
    inst.set(**start)
    inst.slave.exitInitializationMode()
    return inst


# -- bounded work per step ---------------------------------------------------------------
@pytest.mark.parametrize("name", ["Pendubot", "RotaryPendulum"])
def test_plant_step_beyond_the_substep_bound_is_refused(fmu_paths, name):
    """At the shortest sub-step a step of MAX_SUBSTEPS sub-steps runs, a longer one is
    refused at once (naming the step and max_substep) instead of running for minutes."""
    with instance(fmu_paths[name]) as p:
        initialised(p, max_substep=MIN_SUBSTEP)
        too_long = 2 * MAX_SUBSTEPS * MIN_SUBSTEP
        fails_once(p, lambda: p.slave.doStep(0.0, too_long), f"communication step {too_long!r} s",
                   f"max_substep = {MIN_SUBSTEP!r} s", str(MAX_SUBSTEPS))
        refuses_steps(p, "communication step")


def test_plant_step_within_the_substep_bound_runs(fmu_paths):
    with instance(fmu_paths["Pendubot"]) as p:
        initialised(p, max_substep=MIN_SUBSTEP)
        p.slave.doStep(0.0, 1e-3)  # 10^4 sub-steps
        finite_read(p, "q1", "dq1", "energy")
        assert p.sink.errors() == []


@pytest.mark.parametrize("on_failure", [0, ZERO])
def test_online_riccati_step_beyond_the_substep_bound_is_an_error_not_a_safe_mode(fmu_paths, on_failure):
    with instance(fmu_paths["SdrePendubot"]) as c:
        initialised(c, max_substep=MIN_SUBSTEP, on_failure=on_failure)
        c.set(q1=math.pi / 2)
        too_long = 2 * RICCATI_MAX_SUBSTEPS * MIN_SUBSTEP
        fails_once(c, lambda: c.slave.doStep(0.0, too_long), f"communication step {too_long!r} s",
                   f"max_substep = {MIN_SUBSTEP!r} s", str(RICCATI_MAX_SUBSTEPS))


def test_overflowing_riccati_sub_step_count_is_a_controller_failure(fmu_paths):
    """online_speed = 1e308 makes the stability count 2 rho gamma h / 2.5 overflow to inf: a
    failure of the law ("too stiff"), not an internal error from ceil(inf)."""
    with instance(fmu_paths["SdrePendubot"]) as c:
        initialised(c, online_speed=1e308)
        c.set(q1=math.pi / 2)
        fails_once(c, lambda: c.slave.doStep(0.0, 1.0), "too stiff to integrate")
