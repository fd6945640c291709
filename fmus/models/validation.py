"""Parameter rules shared by the plant and actuator models.

Each model declares, per parameter, what a physically meaningful value is. The same rule is
applied by the FMI-free model constructors and by the FMU setters, so an invalid value is
rejected with one message wherever it enters.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable


class ParameterError(ValueError):
    """A parameter value that is not finite or not physically possible.

    Attributes: ``name`` (the parameter), ``value`` (what was given), ``expected`` (a phrase
    saying what a valid value is).
    """

    def __init__(self, name: str, value: float, expected: str):
        self.name, self.value, self.expected = name, value, expected
        super().__init__(f"parameter {name} = {value!r} is invalid: expected {expected}")


@dataclass(frozen=True)
class Rule:
    """A one-parameter constraint: ``ok(value)`` is true for valid values."""

    ok: Callable[[float], bool]
    expected: str

    def check(self, name: str, value: float) -> None:
        """Raise :class:`ParameterError` unless ``value`` is finite and satisfies the rule."""
        if not _is_finite_number(value) or not self.ok(value):
            raise ParameterError(name, value, self.expected)


def _is_finite_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


FINITE = Rule(lambda v: True, "a finite number")
POSITIVE = Rule(lambda v: v > 0.0, "a finite number > 0")
NON_NEGATIVE = Rule(lambda v: v >= 0.0, "a finite number >= 0")
EFFICIENCY = Rule(lambda v: 0.0 < v <= 1.0, "an efficiency in (0, 1]")


def check_all(rules: dict[str, Rule], values: dict[str, float]) -> None:
    """Apply ``rules`` to every named value (all rules must have a value)."""
    for name, rule in rules.items():
        rule.check(name, values[name])
