"""The master with FMUs unlike ours (issue #9): Integer and Boolean ports connected and
recorded, String start values, fmi2Discard ending a run, FMUs without dependency
information. The FMUs are the small C FMUs of tests/foreign_fmus; expected values follow
from their laws by hand."""
from __future__ import annotations

import dataclasses
import shutil

import pytest

from cosim.errors import InputError
from cosim.master import run
from cosim.scenario import from_dict
from cosim.interop.ssp_import import import_ssp
from tests.closed_loop import cosim
from tests.foreign_fmus import RING_SSD, build_all
from tests.loops import each_loop  # noqa: F401 (a fixture)

pytestmark = pytest.mark.usefixtures("each_loop")  # every test with both stepping loops


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    return build_all(tmp_path_factory.mktemp("foreign"))


def _chain(foreign, connections, algorithm="gauss-seidel", **a_parameters):
    """Instance a (TypesC, inputs held at start values) feeding instance b (TypesC)."""
    return from_dict({
        "experiment": {"stop_time": 0.005, "step": 1e-3, "algorithm": algorithm},
        "instances": {"a": {"fmu": str(foreign["TypesC"]),
                            "parameters": {"u_real": 1.5, "u_int": 3, "u_bool": True, "gain": 2.0,
                                           "offset_int": 4, "label": "alpha", **a_parameters}},
                      "b": {"fmu": str(foreign["TypesC"])}},
        "connections": connections,
        "record": {"variables": ["a.y_real", "a.y_int", "a.y_bool", "a.count", "b.y_real",
                                 "b.y_int", "b.y_bool", "b.positive"]}}, source="chain.toml")


CHAIN = [{"from": "a.y_int", "to": "b.u_int"}, {"from": "a.y_bool", "to": "b.u_bool"},
         {"from": "a.y_int", "to": "b.u_real", "factor": 0.5, "offset": 1.0}]


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_integer_and_boolean_values_move_and_are_recorded(foreign, tmp_path, algorithm):
    r = run(_chain(foreign, CHAIN, algorithm), tmp_path / "out")
    d = r.data
    # a: y_real = 2 * 1.5 + 3, y_int = 3 + 4, y_bool = not True, count = steps made
    assert list(d["a.y_real"]) == [6.0] * 6 and list(d["a.y_int"]) == [7] * 6
    assert list(d["a.y_bool"]) == [0] * 6 and list(d["a.count"]) == [0, 1, 2, 3, 4, 5]
    # b: u_int = 7, u_bool = False, u_real = 0.5 * 7 + 1 (Integer -> Real, declared)
    assert list(d["b.y_real"]) == [4.5 + 7] * 6 and list(d["b.y_int"]) == [7] * 6
    assert list(d["b.y_bool"]) == [1] * 6 and list(d["b.positive"]) == [1] * 6
    lines = (tmp_path / "out" / "results.csv").read_text().splitlines()
    # columns by instance (in order of first mention), then by type
    assert lines[0] == ("time [s],a.y_real,a.y_int,a.count,a.y_bool,b.y_real,b.y_int,"
                        "b.y_bool,b.positive")
    assert lines[2] == "0.001,6.0,7,1,0,11.5,7,1,1"  # Integer and Boolean as whole numbers
    assert r.metadata["start_values"]["a"] == {"u_real": 1.5, "u_int": 3, "u_bool": True,
                                               "gain": 2.0, "offset_int": 4, "label": "alpha"}


def test_integer_to_real_needs_a_declared_conversion(foreign):
    with pytest.raises(InputError, match="Integer output to Real input; declare the conversion"):
        run(_chain(foreign, [{"from": "a.y_int", "to": "b.u_real"}]))


@pytest.mark.parametrize("connection,words", [
    ({"from": "a.y_bool", "to": "b.u_real"}, "type mismatch, Boolean output to Real input"),
    ({"from": "a.y_real", "to": "b.u_int"}, "type mismatch, Real output to Integer input"),
    ({"from": "a.y_int", "to": "b.u_int", "factor": 2.0}, "a factor/offset needs a Real input"),
])
def test_type_mismatches(foreign, connection, words):
    with pytest.raises(InputError, match=words):
        run(_chain(foreign, [connection]))


@pytest.mark.parametrize("name,value,words", [
    ("label", 3, "label is String; value 3: expected a string"),
    ("u_int", 2.5, "u_int is Integer; value 2.5: expected a whole number"),
    ("u_bool", 1, "u_bool is Boolean; value 1: expected true or false"),
])
def test_start_values_typed_per_variable(foreign, name, value, words):
    with pytest.raises(InputError, match=words):
        run(_chain(foreign, CHAIN, **{name: value}))


def test_fmu_ending_the_simulation_with_discard(foreign, tmp_path):
    """StairC returns fmi2Discard, terminated, on the step that reaches 8.8 s: the run ends
    cleanly at the communication point before it (8.7 s at a 0.1 s step), exit code 0."""
    result = cosim("simulate", str(foreign["StairC"]), "--stop-time", "10", "--step", "0.1",
                   "--out", str(tmp_path / "stair"))
    assert result.returncode == 0, result.stderr
    assert "stopped by FMU: instance fmu ended the simulation at t = 8.7 s" in result.stdout
    assert "last successful time is 8.8 s" in result.stdout
    assert "rows, t = 0..8.7 s" in result.stdout  # the time reached, not the stop time
    lines = (tmp_path / "stair" / "results.csv").read_text().splitlines()
    assert lines[0] == "time [s],fmu.counter" and len(lines) == 1 + 88
    t, counter = lines[-1].split(",")
    assert float(t) == pytest.approx(8.7, abs=1e-12) and counter == "9"  # 1, +1 every second


def _ring(foreign, tmp_path):
    shutil.copy(foreign["NoDepsC"], tmp_path / "NoDepsC.fmu")
    shutil.copy(RING_SSD, tmp_path / "ring.ssd")
    return import_ssp(tmp_path / "ring.ssd")


def test_loop_through_fmus_without_dependencies_runs_in_jacobi(foreign, tmp_path):
    s = dataclasses.replace(_ring(foreign, tmp_path), algorithm="jacobi", stop_time=0.2,
                            record=("a.y", "b.y"))
    d = run(s).data
    # y_a = 0.5 y_b + 1, y_b = -0.25 y_a + 2: the fixed point 16/9, 14/9, reached geometrically
    assert d["a.y"][-1] == pytest.approx(16 / 9, abs=1e-12)
    assert d["b.y"][-1] == pytest.approx(14 / 9, abs=1e-12)


def test_the_same_loop_in_gauss_seidel_is_refused_saying_why(foreign, tmp_path):
    s = dataclasses.replace(_ring(foreign, tmp_path), algorithm="gauss-seidel")
    with pytest.raises(InputError) as err:
        run(s)
    message = str(err.value)
    for words in ("algebraic loop", "Gauss-Seidel", "a.y -> b.u", "b.y -> a.u",
                  "declare no output dependencies", 'algorithm = "jacobi"'):
        assert words in message, (words, message)
