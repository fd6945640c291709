"""Parameters declared once: the :class:`Param` tables of the models and their named sets.

Every model module declares each of its parameters once, as a :class:`Param` (name, default,
unit, physical rule, description) in a table ``{name: Param}``; the FMU faces declare their
FMI variables from these tables, and controllers that carry a model of a plant take its units
and rules from the same tables.

A :class:`ParameterSet` is a named set of values from one source (a table of the thesis, the
constants of its appendix code). An FMU that offers several sets selects one as a whole with
:func:`resolve`: the selected set supplies the value of every parameter it lists, the table's
default supplies the others, and a parameter set explicitly wins over both, whatever the
order in which the values were set.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

from .validation import Rule


@dataclass(frozen=True)
class Param:
    """One model parameter.

    Attributes: ``name``; ``default`` (its value when nothing selects another one; a bool for
    a switch); ``unit`` (SI, as written in modelDescription.xml; None for a dimensionless
    number or a switch); ``rule`` (the physical range, None for a switch); ``description``.
    """

    name: str
    default: float | bool
    unit: str | None
    rule: Rule | None
    description: str

    def __post_init__(self) -> None:
        if self.rule is not None:
            self.rule.check(self.name, self.default)


@dataclass(frozen=True)
class ParameterSet:
    """A named set of parameter values taken together from one source.

    Attributes: ``name`` (e.g. ``"Table 4.1"``), ``source`` (where the values come from and
    what they describe), ``values`` (parameter name -> value, in the table's units).
    """

    name: str
    source: str
    values: Mapping[str, float]


@dataclass(frozen=True)
class StateVariable:
    """One state component of a plant: name, unit, description and the rule of its
    initial value (the ``<name>_0`` parameter)."""

    name: str
    unit: str
    description: str
    initial_rule: Rule


def table(*params: Param) -> dict[str, Param]:
    """The table ``{name: Param}`` of ``params``, in their order.

    Raises
    ------
    ValueError
        If two parameters have the same name.
    """
    result: dict[str, Param] = {}
    for p in params:
        if p.name in result:
            raise ValueError(f"parameter {p.name} is declared twice")
        result[p.name] = p
    return result


def sets(*parameter_sets: ParameterSet) -> dict[str, ParameterSet]:
    """The table ``{name: ParameterSet}`` of ``parameter_sets``, in their order (the first is
    the default selection)."""
    return {s.name: s for s in parameter_sets}


def initial_state(states: Iterable[StateVariable], x0: Iterable[float]) -> dict[str, Param]:
    """The ``<name>_0`` parameters of a plant's initial state, defaults ``x0`` (state units)."""
    return table(*(Param(f"{s.name}_0", value, s.unit, s.initial_rule,
                         f"initial value of {s.name}: {s.description}")
                   for s, value in zip(states, x0, strict=True)))


def resolve(params: Mapping[str, Param], selected: ParameterSet,
            explicit: Mapping[str, float]) -> dict[str, float]:
    """The value of every parameter in ``params`` once ``selected`` is chosen.

    Each value is the explicitly set one if there is one, else the selected set's, else the
    table's default: a set supplies defaults for what was not set explicitly.

    Parameters
    ----------
    params
        The parameter table.
    selected
        The chosen set (its names must be in ``params``).
    explicit
        Parameters set explicitly (name -> value, table units).

    Raises
    ------
    KeyError
        If ``selected`` or ``explicit`` names a parameter that is not in ``params``.
    """
    unknown = (set(selected.values) | set(explicit)) - set(params)
    if unknown:
        raise KeyError(f"parameters {sorted(unknown)} are not in the table")
    return {name: explicit.get(name, selected.values.get(name, p.default))
            for name, p in params.items()}
