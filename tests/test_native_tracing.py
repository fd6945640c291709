"""The generator's tracing of Python functions on sympy symbols (builders/native/tracing.py),
and that a change in a model function reaches the generated C."""
from __future__ import annotations

import ctypes
import math

import pytest
import sympy

from builders.native import build, tracing
from fmus.models import blocks, references
from fmus.models.validation import MASS, ParameterError
from tests.native_host.fixtures import equations_of

x = sympy.Symbol("x", real=True)
y = sympy.Symbol("y", real=True)


def values_at(expr, **point) -> float:
    return float(expr.subs({sympy.Symbol(k, real=True): v for k, v in point.items()}))


def test_a_branch_on_a_symbolic_comparison_becomes_a_piecewise():
    def clipped(a, b):
        if a > b:
            return b, a - b
        return a, 0.0
    low, excess = tracing.trace(lambda: clipped(x, y))
    for a, b in [(1.0, 2.0), (3.0, 2.0), (-1.0, -5.0)]:
        assert values_at(low, x=a, y=b) == clipped(a, b)[0]
        assert values_at(excess, x=a, y=b) == clipped(a, b)[1]


def test_paths_that_raise_are_left_out_and_all_raising_is_an_error():
    def checked(a):
        if a < 0.0:
            raise ValueError("negative")
        return 2.0 * a
    assert tracing.trace(lambda: checked(x)) == (2.0 * x,)
    with pytest.raises(tracing.TraceError, match="every path raised"):
        tracing.trace(lambda: checked(-x * x - 1.0))


def test_a_rule_becomes_its_condition():
    condition = tracing.trace_predicate(lambda: MASS.ok(x))
    for value in (-1.0, 0.0, 1e-9, 5.0, 1e3, 1e3 + 1e-9):
        assert bool(condition.subs(x, value)) == MASS.ok(value)


def test_refusals_carry_their_condition_and_marked_text():
    def build(a, b):
        if b < a:
            raise ParameterError("b", b, f"b >= a = {a!r}")
    marks = []
    [(condition, err)] = tracing.trace_refusals(lambda: build(x, y), ParameterError,
                                                lambda e: marks.append(e) or f"<{len(marks)}>")
    assert err.name == "b" and err.value == y
    assert "b >= a = <" in err.expected and x in marks
    assert bool(condition.subs({x: 2.0, y: 1.0})) and not bool(condition.subs({x: 1.0, y: 2.0}))


def test_symbolic_modules_restores_the_modules():
    with pytest.raises(RuntimeError):
        with tracing.symbolic_modules(references):
            assert references.math is tracing.SYMPY_MATH and references.min is sympy.Min
            raise RuntimeError
    assert references.math is math and "min" not in vars(references)
    assert references.sine(1.0, 2.0, 3.0) == (2.0 * math.sin(3.0), 6.0 * math.cos(3.0))


def test_a_change_in_a_model_function_reaches_the_generated_c(monkeypatch):
    def changed(y0, u, h, T):  # a first-order lag by backward Euler instead of the exact step
        return (y0 + h / T * u) / (1.0 + h / T)
    monkeypatch.setattr(blocks, "first_order_lag_step", changed)
    source = build.model_source("FirstOrderLag")[0]
    lib = equations_of(source, "changed_lag")
    v = (ctypes.c_double * 4)(2.0, 0.0, 0.5, 0.0)  # u, y, T, y0
    out = (ctypes.c_double * 1)()
    lib.test_update(v, (ctypes.c_double * 1)(), ctypes.c_double(0.1), (ctypes.c_double * 1)(1.0), out)
    assert out[0] == pytest.approx(changed(1.0, 2.0, 0.1, 0.5), rel=1e-15)
    assert out[0] != pytest.approx(2.0 + (1.0 - 2.0) * math.exp(-0.2), rel=1e-6)
