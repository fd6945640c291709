"""Shared FMI behaviour of the two-degree-of-freedom plants (Pendubot, rotary pendulum), and
of every FMU whose parameters follow a selector (:class:`Followers`: the plants' and the
motor's ``parameter_set``, the controllers' ``configuration``)."""
from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Sequence

from ..models.integration import MAX_SUBSTEP, TooManySubsteps, integrate
from ..models.params import Param, ParameterSet, StateVariable, resolve

from .base import SlaveError, UamsSlave

Derivative = Callable[[Sequence[float]], tuple[float, ...]]


def declare_parameter_sets(slave: UamsSlave, parameters: Mapping[str, Param],
                           sets: Mapping[str, ParameterSet]) -> Followers:
    """Declare the Integer parameter ``parameter_set`` (value k selects the k-th of ``sets``)
    and every one of ``parameters``, each following the selected set unless set explicitly.

    Returns the :class:`Followers`, which the slave keeps as ``slave.followers``.
    """
    names = dict(enumerate(sets))
    followers = Followers(slave, lambda: resolve(parameters, sets[names[slave.parameter_set]], {}))
    slave.integer_parameter(
        "parameter_set", 0, names,
        "named parameter set supplying every model parameter not set explicitly; "
        + "; ".join(f"{s.name}: {s.source}" for s in sets.values()),
        on_set=lambda value: followers.follow())
    for param in parameters.values():
        slave.parameter(param, on_set=followers.on_set(param.name))
    return followers


class Followers:
    """Parameters of a slave whose values follow its selectors (Integer parameters such as
    ``parameter_set`` or ``configuration``) unless they are set explicitly: a parameter given
    a value explicitly keeps it, whether it is given before or after a selector.

    Parameters
    ----------
    slave : UamsSlave
        The slave whose attributes are the parameters.
    values : callable
        ``values()`` -> {name: value} the followers take at the selectors' present values.
    """

    def __init__(self, slave: UamsSlave, values: Callable[[], Mapping[str, Any]]):
        self.slave, self.values = slave, values
        self.explicit: set[str] = set()

    def on_set(self, name: str) -> Callable[[Any], None]:
        """The ``on_set`` of parameter ``name``: it is set explicitly from now on (and, for a
        selector, the others follow its new value)."""
        def record(value) -> None:
            self.explicit.add(name)
            self.follow()
        return record

    def follow(self) -> None:
        """Give every follower not set explicitly its value at the present selectors."""
        for name, value in self.values().items():
            if name not in self.explicit:
                setattr(self.slave, name, value)


class PlantSlave(UamsSlave):
    """A plant integrated inside fmi2DoStep with RK4 on sub-steps <= ``max_substep``.

    Subclasses take the four state components (positions then velocities) and their initial
    value parameters from the model (``state``, ``state_names``, ``initial_state``), declare
    parameters and inputs, and implement :meth:`build` and :meth:`derivative_at`.
    """

    state: tuple[StateVariable, ...]
    state_names: tuple[str, ...]  # the names of ``state``, in its order
    initial_state: dict[str, Param]

    def declare_state(self) -> None:
        """Outputs for the state and ``<name>_0`` parameters for the initial state."""
        for s in self.state:
            self.real_output(s.name, s.unit, s.description, self.initial_state[f"{s.name}_0"].default)
        for s in self.state:
            # during initialisation the state outputs are the initial values (InitialUnknowns)
            self.parameter(self.initial_state[f"{s.name}_0"],
                           on_set=lambda value, name=s.name: setattr(self, name, value))
        self.real_output("energy", "J", "total mechanical energy (kinetic + potential)")
        self.parameter(MAX_SUBSTEP)

    def build(self):
        """Return the model parameter object (raises ParameterError when invalid)."""
        raise NotImplementedError

    def derivative_at(self, params) -> Derivative:
        """Return x -> dx/dt for the inputs held over the coming step."""
        raise NotImplementedError

    def energy_of(self, params, x: Sequence[float]) -> float:
        raise NotImplementedError

    def initialize(self) -> None:
        self.params = self.build()
        self.publish(tuple(getattr(self, f"{name}_0") for name in self.state_names))

    def publish(self, x: Sequence[float]) -> None:
        """Make ``x`` and its energy the outputs, unless one of them is not finite (then
        SlaveError names it at the present time and the outputs keep their values)."""
        if not all(map(math.isfinite, x)):
            self.check_finite(self.time, dict(zip(self.state_names, x)))
        energy = self.energy_of(self.params, x)  # of a finite state: math.sin(inf) would raise
        if not math.isfinite(energy):
            self.check_finite(self.time, {"energy": energy})
        self.x = tuple(x)
        for name, value in zip(self.state_names, x):
            setattr(self, name, value)
        self.energy = energy

    def step(self, t: float, h: float) -> None:
        if not self.initialized:
            raise SlaveError("fmi2DoStep before fmi2ExitInitializationMode")
        try:
            x = integrate(self.derivative_at(self.params), self.x, h, self.max_substep)
        except TooManySubsteps as err:
            raise SlaveError(str(err)) from None
        except (ValueError, ArithmeticError) as err:  # e.g. math.cos of an overflowed angle
            raise SlaveError(f"the state overflowed within the step to t = {self.time:.9g} s "
                             f"({err}){self.inputs_text()}; the outputs keep their last finite "
                             "values") from None
        self.publish(x)
