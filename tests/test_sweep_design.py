"""Sweep designs: grid, list, random and Latin hypercube factors, product and zip."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.errors import InputError
from cosim.sweep_design import expand, parse_factor


def factors(**specs):
    return tuple(parse_factor(name.replace("__", "."), spec, "s.toml") for name, spec in specs.items())


def test_product_of_a_list_and_a_grid_last_factor_fastest():
    f = factors(a__x={"values": [1, 2]}, b__y={"grid": {"start": 0.0, "stop": 1.0, "num": 3}})
    runs = expand(f, "product", None, None, "s.toml")
    assert runs == [{"a.x": 1, "b.y": 0.0}, {"a.x": 1, "b.y": 0.5}, {"a.x": 1, "b.y": 1.0},
                    {"a.x": 2, "b.y": 0.0}, {"a.x": 2, "b.y": 0.5}, {"a.x": 2, "b.y": 1.0}]


def test_zip_pairs_the_values():
    f = factors(a__x={"values": [1, 2, 3]}, b__y={"values": [True, False, True]})
    assert expand(f, "zip", None, None, "s.toml") == [
        {"a.x": 1, "b.y": True}, {"a.x": 2, "b.y": False}, {"a.x": 3, "b.y": True}]


def test_latin_hypercube_puts_one_point_in_each_stratum():
    f = factors(a__x={"lhs": {"low": 2.0, "high": 4.0}}, a__y={"lhs": {"low": -1.0, "high": 0.0}})
    runs = expand(f, "product", 7, 10, "s.toml")
    assert len(runs) == 10
    x = np.array([r["a.x"] for r in runs])
    y = np.array([r["a.y"] for r in runs])
    assert sorted(np.floor((x - 2.0) / 0.2).astype(int)) == list(range(10))
    assert sorted(np.floor((y + 1.0) / 0.1).astype(int)) == list(range(10))


def test_random_values_come_from_the_seed_only():
    f = factors(a__x={"random": {"low": 0.0, "high": 1.0}}, b__y={"values": [1, 2]})
    first = expand(f, "product", 3, 4, "s.toml")
    assert first == expand(f, "product", 3, 4, "s.toml")
    assert first != expand(f, "product", 4, 4, "s.toml")
    xs = [r["a.x"] for r in first]
    assert len(first) == 8 and len(set(xs)) == 4 and all(0.0 <= v < 1.0 for v in xs)
    # the same seed and draws whatever factor is combined with them
    alone = expand(factors(a__x={"random": {"low": 0.0, "high": 1.0}}), "product", 3, 4, "s.toml")
    assert sorted(set(xs)) == sorted(r["a.x"] for r in alone)


@pytest.mark.parametrize("spec, message", [
    ({"values": []}, "values = \\[\\]: expected a non-empty list"),
    ({"grid": {"start": 0.0, "stop": 1.0, "num": 0}}, "grid num = 0: expected a whole number >= 1"),
    ({"grid": {"start": 1.0, "stop": 1.0, "num": 3}}, "grid from 1.0 to 1.0 with num = 3: the range is empty"),
    ({"random": {"low": 1.0, "high": 1.0}}, "random low = 1.0, high = 1.0: expected low < high"),
    ({"lhs": {"low": 2.0, "high": 1.0}}, "lhs low = 2.0, high = 1.0: expected low < high"),
    ({"grid": {"start": 0.0, "stop": 1.0}}, "grid = .*: expected \\{ start = ..., stop = ..., num = ... \\}"),
    ({"values": [1], "grid": {}}, "= .*: expected exactly one of values, grid, random, lhs"),
])
def test_empty_or_inconsistent_ranges(spec, message):
    with pytest.raises(InputError, match=f"s.toml: factor 'a.x':? {message}"):
        parse_factor("a.x", spec, "s.toml")


def test_random_without_a_seed_is_refused():
    f = factors(a__x={"random": {"low": 0.0, "high": 1.0}})
    with pytest.raises(InputError, match="s.toml: factors a.x are random or lhs but the sweep has no seed"):
        expand(f, "product", None, 4, "s.toml")
    with pytest.raises(InputError, match="s.toml: samples = None: expected the number"):
        expand(f, "product", 1, None, "s.toml")


def test_zip_of_different_lengths_is_refused():
    f = factors(a__x={"values": [1, 2]}, b__y={"values": [1, 2, 3]})
    with pytest.raises(InputError, match='s.toml: combine = "zip" needs factors of one length; found a.x: 2, b.y: 3'):
        expand(f, "zip", None, None, "s.toml")


def test_a_name_without_instance_is_refused():
    with pytest.raises(InputError, match="s.toml: factor 'mass': expected a name 'instance.variable'"):
        parse_factor("mass", {"values": [1]}, "s.toml")
