"""Each parameter is declared once, in a model table, and the FMUs declare theirs from it; the
Pendubot's named parameter sets are selected whole, and explicitly set values win."""
from __future__ import annotations

import pytest

from builders.catalog import CATALOG
from cosim.fmu_info import read_fmu
from fmus.models import lag, linear, references
from fmus.models import motor_gearbox as mg
from fmus.models import pendubot as pb
from fmus.models import rotary_pendulum as rp
from fmus.models.integration import MAX_SUBSTEP
from fmus.models.params import Param, ParameterSet, resolve, table
from fmus.models.validation import FINITE, POSITIVE
from tests.fmi_harness import instance

# The tables each FMU whose face is built from the model tables must declare, and nothing else.
FMU_TABLES: dict[str, tuple[dict[str, Param], ...]] = {
    "Pendubot": (pb.PARAMETERS, pb.INITIAL_STATE, table(MAX_SUBSTEP)),
    "RotaryPendulum": (rp.PARAMETERS, rp.INITIAL_STATE, table(MAX_SUBSTEP)),
    "MotorGearbox": (mg.PARAMETERS,),
    "StateFeedback": (linear.STATE_FEEDBACK_PARAMETERS,),
    "Sine": (references.SINE_PARAMETERS,),
    "Schedule429": (references.SCHEDULE_4_29_PARAMETERS,),
    "StepsAndRamps": (references.STEPS_AND_RAMPS_PARAMETERS,),
    "Exosystem": (references.EXOSYSTEM_PARAMETERS,),
    "FirstOrderLag": (lag.PARAMETERS,),
}
# Selectors of named sets: FMU -> (variable, the model's sets in the order of their values).
SELECTORS = {"Pendubot": ("parameter_set", pb.PARAMETER_SETS)}
# The controllers carry a model of their plant: FMU -> (its tables, the named set of its defaults).
CONTROLLER_MODELS = {
    "SdrePendubot": ((pb.PARAMETERS,), pb.PARAMETER_SETS["appendix F"].values),
    "SdreIntegralPendubot": ((pb.PARAMETERS,), pb.PARAMETER_SETS["appendix F"].values),
    "SmcPendubot": ((pb.PARAMETERS,), pb.PARAMETER_SETS["appendix F"].values),
    "SdreRotaryPendulum": ((rp.PARAMETERS, mg.PARAMETERS),
                           {**rp.PARAMETER_SETS["Table 4.3"].values,
                            **mg.PARAMETER_SETS["Table 4.3"].values}),
}


def _parameters(path) -> dict:
    return {v.name: v for v in read_fmu(path).description.modelVariables if v.causality == "parameter"}


def _start(variable) -> float | bool:
    if variable.type == "Boolean":
        return variable.start == "true"
    return float(variable.start)


def _same_start(written: float | bool, default: float | bool) -> bool:
    """pythonfmu writes Real starts with 16 significant digits (9.8 as 9.800000000000001)."""
    if isinstance(default, bool):
        return written is default
    return written == pytest.approx(default, rel=1e-15, abs=0.0)


def test_every_fmu_of_the_catalog_is_covered():
    assert set(FMU_TABLES) | set(CONTROLLER_MODELS) == set(CATALOG)


@pytest.mark.parametrize("name", list(FMU_TABLES))
def test_every_fmi_parameter_comes_from_a_model_table(fmu_paths, name):
    declared = _parameters(fmu_paths[name])
    tables = {p.name: p for t in FMU_TABLES[name] for p in t.values()}
    selector = SELECTORS.get(name)
    expected = set(tables) | ({selector[0]} if selector else set())
    assert set(declared) == expected
    for pname, param in tables.items():
        var = declared[pname]
        assert (var.unit, var.description) == (param.unit, param.description), pname
        assert _same_start(_start(var), param.default), (pname, var.start, param.default)
        assert var.type == ("Boolean" if isinstance(param.default, bool) else "Real"), pname


def test_parameter_set_selector_lists_the_model_sets(fmu_paths):
    var = _parameters(fmu_paths["Pendubot"])["parameter_set"]
    assert (var.type, var.start) == ("Integer", "0")
    assert var.description.endswith("(0 = Table 4.1, 1 = appendix F)")
    for s in pb.PARAMETER_SETS.values():
        assert f"{s.name}: {s.source}" in var.description


@pytest.mark.parametrize("name", list(CONTROLLER_MODELS))
def test_controller_plant_model_takes_units_and_defaults_from_the_model_tables(fmu_paths, name):
    tables, defaults = CONTROLLER_MODELS[name]
    units = {p.name: p.unit for t in tables for p in t.values()}
    declared = _parameters(fmu_paths[name])
    model_parameters = [n for n in declared if n in defaults]
    assert model_parameters  # each controller carries a model of its plant
    for pname in model_parameters:
        var = declared[pname]
        assert var.unit == units[pname], pname
        assert _same_start(_start(var), defaults[pname]), (pname, var.start)


def test_appendix_f_set_has_the_appendix_gravity():
    """Thesis appendix F.1 code: g = 9.8 (Table 4.1: 9.81)."""
    assert pb.PARAMETER_SETS["appendix F"].values["g"] == 9.8
    assert pb.PARAMETER_SETS["Table 4.1"].values["g"] == 9.81


@pytest.mark.parametrize("set_name,expected", [("Table 4.1", pb.PendubotParameters.table_4_1()),
                                               ("appendix F", pb.PendubotParameters.appendix_f())])
def test_from_set_builds_the_form_of_the_set(set_name, expected):
    values = resolve(pb.PARAMETERS, pb.PARAMETER_SETS[set_name], {})
    assert pb.from_set(set_name, values) == expected


def test_resolve_explicit_over_set_over_default():
    params = table(Param("a", 1.0, None, FINITE, "a"), Param("b", 2.0, None, FINITE, "b"),
                   Param("c", 3.0, None, FINITE, "c"))
    chosen = ParameterSet("s", "test", {"a": 10.0, "b": 20.0})
    assert resolve(params, chosen, {"b": 200.0}) == {"a": 10.0, "b": 200.0, "c": 3.0}


def test_resolve_refuses_names_outside_the_table():
    params = table(Param("a", 1.0, None, FINITE, "a"))
    with pytest.raises(KeyError, match="'z'"):
        resolve(params, ParameterSet("s", "test", {"a": 2.0}), {"z": 1.0})


def test_param_refuses_a_default_outside_its_rule_and_a_table_a_duplicate():
    with pytest.raises(ValueError, match="x = -1.0"):
        Param("x", -1.0, "s", POSITIVE, "x")
    with pytest.raises(ValueError, match="declared twice"):
        table(Param("x", 1.0, None, FINITE, "x"), Param("x", 2.0, None, FINITE, "x"))


# -- the Pendubot FMU: sets selected whole, explicit values win in either order ---------------
_SET_NAMES = ("g", "mu1", "mu2", "theta1", "theta2", "theta3", "theta4", "theta5")


def _initialised(path, steps):
    """Apply ``steps`` (dicts of values, in order) in initialisation mode, leave it, and return
    the values of _SET_NAMES and the plant's energy output."""
    with instance(path) as inst:
        inst.slave.enterInitializationMode()
        for values in steps:
            inst.set(**values)
        inst.slave.exitInitializationMode()
        assert inst.sink.errors() == []
        return dict(zip(_SET_NAMES, inst.get(*_SET_NAMES))), inst.get("energy")[0]


def test_appendix_f_is_selected_whole(fmu_paths):
    x0 = (0.3, -0.2, 0.0, 0.0)
    start = dict(zip(("q1_0", "q2_0", "dq1_0", "dq2_0"), x0))
    values, energy = _initialised(fmu_paths["Pendubot"], [start, dict(parameter_set=1)])
    assert values == {n: pb.APPENDIX_F_THETA[n] for n in _SET_NAMES}
    assert energy == pb.energy(pb.PendubotParameters.appendix_f(), x0)


def test_selecting_table_4_1_again_restores_its_values(fmu_paths):
    x0 = (0.3, -0.2, 0.0, 0.0)
    start = dict(zip(("q1_0", "q2_0", "dq1_0", "dq2_0"), x0))
    values, energy = _initialised(fmu_paths["Pendubot"],
                                  [start, dict(parameter_set=1), dict(parameter_set=0)])
    assert (values["g"], values["mu1"], values["mu2"]) == (9.81, 0.00545, 0.00047)
    assert energy == pb.energy(pb.PendubotParameters.table_4_1(), x0)


@pytest.mark.parametrize("order", ["set first", "set last"])
def test_explicit_value_overrides_the_set_in_either_order(fmu_paths, order):
    x0 = (0.3, -0.2, 0.0, 0.0)
    start = dict(zip(("q1_0", "q2_0", "dq1_0", "dq2_0"), x0))
    steps = [dict(parameter_set=1), dict(g=9.7, theta5=0.05)]
    values, energy = _initialised(fmu_paths["Pendubot"],
                                  [start, *(steps if order == "set first" else steps[::-1])])
    assert values == {**{n: pb.APPENDIX_F_THETA[n] for n in _SET_NAMES}, "g": 9.7, "theta5": 0.05}
    model = pb.PendubotParameters(**{**pb.APPENDIX_F_THETA, "g": 9.7, "theta5": 0.05})
    assert energy == pb.energy(model, x0)
